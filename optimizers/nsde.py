"""NSGA-II with differential-evolution offspring (DE/rand/1/bin), vectorised: the
multi-objective solver of RBFBS for eq. (20).

Paper section V.C.2: "in NSGA-II, we use differential mutation DE/rand/1 and binary crossover
to generate offspring" (their ref. [48]; "binary" read as binomial, the DE crossover). Each
generation: one trial per member, ``v = x_r1 + F (x_r2 - x_r3)`` (``r1, r2, r3`` distinct and
different from the member), binomial crossover with ``CR`` and one forced coordinate, repair of
out-of-box coordinates half-way to the violated bound; then NSGA-II environmental selection
(Deb et al. 2002) on parents plus trials: non-dominated sorting, then crowding distance within
the last front admitted.

Hand-written rather than pymoo's ``NSGA2`` with DE mating (pymoo's NSDE) because of overhead:
RBFBS runs 100 generations of population 100 on a surrogate in every iteration, and pymoo
spends about 5 ms a generation on its own machinery (0.47 s for 100 generations of NSGA-II on a
trivial problem on this machine), which alone breaks the 0.5 s-per-iteration target. The
surrogate evaluations themselves cost well under a millisecond a generation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np


def non_dominated_fronts(F: np.ndarray, n_stop: int | None = None) -> list[np.ndarray]:
    """Indices of the rows of ``F`` (n, m; minimised) front by front (Pareto rank 0, 1, ...).

    Stops once the fronts returned hold at least ``n_stop`` rows (all rows if None).
    """
    F = np.asarray(F, dtype=float)
    n = len(F)
    # objective by objective on (n, n) arrays: cheaper than reductions over an (n, n, m) array
    leq = np.ones((n, n), dtype=bool)
    lt = np.zeros((n, n), dtype=bool)
    for k in range(F.shape[1]):
        col = F[:, k]
        leq &= col[:, None] <= col[None, :]
        lt |= col[:, None] < col[None, :]
    dominates = leq & lt  # dominates[i, j]: i dominates j
    dom_int = dominates.astype(np.float64)
    n_dominators = dom_int.sum(axis=0)
    remaining = np.ones(n, dtype=bool)
    fronts: list[np.ndarray] = []
    taken = 0
    n_stop = n if n_stop is None else n_stop
    while taken < min(n, n_stop):
        front = np.flatnonzero(remaining & (n_dominators == 0))
        fronts.append(front)
        remaining[front] = False
        n_dominators = n_dominators - dom_int[front].sum(axis=0)
        taken += len(front)
    return fronts


def crowding_distance(F: np.ndarray) -> np.ndarray:
    """NSGA-II crowding distance of the rows of one front ``F`` (n, m); extremes get inf."""
    n, m = F.shape
    if n <= 2:
        return np.full(n, np.inf)
    distance = np.zeros(n)
    for k in range(m):
        order = np.argsort(F[:, k], kind="stable")
        fk = F[order, k]
        span = fk[-1] - fk[0]
        gaps = np.full(n, np.inf)
        if span > 0:
            gaps[1:-1] = (fk[2:] - fk[:-2]) / span
        else:
            gaps[1:-1] = 0.0
        distance[order] += gaps
    return distance


def survival(F: np.ndarray, n_survive: int) -> np.ndarray:
    """Indices of the ``n_survive`` rows NSGA-II keeps (rank first, then crowding)."""
    chosen: list[np.ndarray] = []
    count = 0
    for front in non_dominated_fronts(F, n_stop=n_survive):
        if count + len(front) <= n_survive:
            chosen.append(front)
            count += len(front)
        else:
            cd = crowding_distance(F[front])
            order = np.argsort(-cd, kind="stable")
            chosen.append(front[order[: n_survive - count]])
            count = n_survive
        if count >= n_survive:
            break
    return np.concatenate(chosen)


def de_rand_1_bin(
    X: np.ndarray,
    rng: np.random.Generator,
    F: float,
    CR: float,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """One DE/rand/1/bin trial per row of ``X``, repaired into the box."""
    n, d = X.shape
    idx = np.arange(n)
    r = rng.integers(0, n, (n, 3))
    # distinct r1, r2, r3, all different from the target
    while True:
        clash = (
            (r == idx[:, None]).any(axis=1)
            | (r[:, 0] == r[:, 1])
            | (r[:, 0] == r[:, 2])
            | (r[:, 1] == r[:, 2])
        )
        if not clash.any():
            break
        r[clash] = rng.integers(0, n, (int(clash.sum()), 3))
    V = X[r[:, 0]] + F * (X[r[:, 1]] - X[r[:, 2]])
    cross = rng.random((n, d)) < CR
    cross[idx, rng.integers(0, d, n)] = True
    U = np.where(cross, V, X)
    U = np.where(U < lower, (lower + X) / 2.0, U)
    U = np.where(U > upper, (upper + X) / 2.0, U)
    return U


@dataclasses.dataclass
class NSDEResult:
    """Final population of ``nsde``, its objective values, and its first front."""

    X: np.ndarray
    F: np.ndarray
    front: np.ndarray  # indices into X of the non-dominated members


def nsde(
    objectives: Callable[[np.ndarray], np.ndarray],
    lower: np.ndarray,
    upper: np.ndarray,
    rng: np.random.Generator,
    *,
    pop_size: int = 100,
    generations: int = 100,
    F: float = 0.5,
    CR: float = 0.9,
    initial: np.ndarray | None = None,
) -> NSDEResult:
    """Minimise the vectorised ``objectives`` ((n, d) -> (n, m)) with NSGA-II + DE/rand/1/bin.

    ``generations`` counts generations after the initial population (uniform in the box, its
    first rows replaced by ``initial`` if given).
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    d = lower.size
    X = lower + rng.random((pop_size, d)) * (upper - lower)
    if initial is not None:
        m = min(len(initial), pop_size)
        X[:m] = initial[:m]
    Fx = np.asarray(objectives(X), dtype=float)
    for _ in range(int(generations)):
        U = de_rand_1_bin(X, rng, F, CR, lower, upper)
        Fu = np.asarray(objectives(U), dtype=float)
        Xa, Fa = np.vstack([X, U]), np.vstack([Fx, Fu])
        keep = survival(Fa, pop_size)
        X, Fx = Xa[keep], Fa[keep]
    front = non_dominated_fronts(Fx, n_stop=1)[0]
    return NSDEResult(X=X, F=Fx, front=front)
