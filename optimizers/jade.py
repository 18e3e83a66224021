"""JADE: adaptive differential evolution with an optional external archive.

J. Zhang and A. C. Sanderson, "JADE: Adaptive Differential Evolution With Optional External
Archive", IEEE Trans. Evol. Comput. 13(5), 2009. RBFBS (paper section V.C) uses it to minimise
the RBF surrogate, eq. (21).

Hand-written because no well-kept Python package provides JADE: scipy's
``differential_evolution`` has fixed or dithered F and no current-to-pbest/1 with an archive;
pymoo has DE variants but not JADE's parameter adaptation. The algorithm is short and every
step below is the paper's Algorithm 1, vectorised over the population:

- mutation DE/current-to-pbest/1: ``v_i = x_i + F_i (x_pbest - x_i) + F_i (x_r1 - x~_r2)``,
  ``x_pbest`` uniform among the best ``100 p %`` (at least one), ``r1`` from the population,
  ``x~_r2`` from population plus archive, ``i``, ``r1``, ``r2`` distinct;
- binomial crossover with ``CR_i`` and one coordinate ``j_rand`` always from ``v``;
- a coordinate outside the box is set half-way between the parent's and the violated bound
  (the JADE paper's repair);
- ``CR_i ~ N(mu_CR, 0.1)`` clipped to [0, 1]; ``F_i ~ Cauchy(mu_F, 0.1)``, regenerated while
  <= 0, truncated to 1;
- selection: the trial replaces its parent only if strictly better (``f(x) <= f(u)`` keeps the
  parent); replaced parents go to the archive, which is cut back to ``NP`` members at random;
- ``mu_CR <- (1 - c) mu_CR + c mean(S_CR)``, ``mu_F <- (1 - c) mu_F + c lehmer(S_F)`` with
  ``lehmer(S) = sum S^2 / sum S``; skipped in a generation without successes (the means of an
  empty set are undefined).

A NaN/inf value is a failure: it never wins a selection (an initial member with a failed
value loses to any finite trial).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer, check_bounds


def _clean(f: np.ndarray) -> np.ndarray:
    f = np.asarray(f, dtype=float).copy()
    f[~np.isfinite(f)] = np.inf
    return f


class JADE:
    """The JADE generation loop as a small ask/tell object in a box (any units).

    Parameters
    ----------
    lower, upper : array
        The box.
    rng : numpy.random.Generator
        Source of every random choice.
    pop_size : int, default 100
        ``NP``.
    c : float, default 0.1
        Learning rate of ``mu_CR`` and ``mu_F``.
    p : float, default 0.05
        Greediness: ``x_pbest`` is drawn from the best ``max(1, round(p NP))`` members.
    archive : bool, default True
        Keep the archive of replaced parents ("JADE with archive" of the paper).
    mu_cr, mu_f : float, default 0.5
        Initial means.
    initial : array (m, d) or None
        Points to put in the initial population (the rest uniform in the box).
    """

    def __init__(
        self,
        lower: Any,
        upper: Any,
        rng: np.random.Generator,
        pop_size: int = 100,
        c: float = 0.1,
        p: float = 0.05,
        archive: bool = True,
        mu_cr: float = 0.5,
        mu_f: float = 0.5,
        initial: np.ndarray | None = None,
    ) -> None:
        self.lower, self.upper = (np.asarray(b, dtype=float) for b in (lower, upper))
        self.dim = self.lower.size
        if pop_size < 4:
            raise ValueError(f"pop_size: JADE needs at least 4 members, got {pop_size}")
        self.pop_size = int(pop_size)
        self.c, self.p, self.use_archive = float(c), float(p), bool(archive)
        self.mu_cr, self.mu_f = float(mu_cr), float(mu_f)
        self.rng = rng
        self.X: np.ndarray | None = None
        self.f: np.ndarray | None = None
        self.A = np.zeros((0, self.dim))
        self._initial = None if initial is None else np.asarray(initial, dtype=float)
        self._trial: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.generation = 0

    # -- the two halves of a generation -------------------------------------------------------
    def ask(self) -> np.ndarray:
        """The initial population on the first call, then one trial vector per member."""
        n, d = self.pop_size, self.dim
        if self.X is None:
            X = self.lower + self.rng.random((n, d)) * (self.upper - self.lower)
            if self._initial is not None:
                m = min(len(self._initial), n)
                X[:m] = self._initial[:m]
            self._pending_init = X
            return X.copy()
        assert self.f is not None  # set with X by the first tell
        rng = self.rng
        cr = np.clip(rng.normal(self.mu_cr, 0.1, n), 0.0, 1.0)
        F = self.mu_f + 0.1 * rng.standard_cauchy(n)
        while (bad := F <= 0.0).any():
            F[bad] = self.mu_f + 0.1 * rng.standard_cauchy(int(bad.sum()))
        F = np.minimum(F, 1.0)

        idx = np.arange(n)
        n_best = max(1, int(round(self.p * n)))
        best = np.argsort(self.f, kind="stable")[:n_best]
        pbest = best[rng.integers(0, n_best, n)]
        r1 = rng.integers(0, n - 1, n)
        r1 += r1 >= idx  # uniform over the population without i
        union = np.vstack([self.X, self.A]) if self.use_archive and len(self.A) else self.X
        r2 = rng.integers(0, len(union), n)
        while (clash := (r2 == idx) | (r2 == r1)).any():
            r2[clash] = rng.integers(0, len(union), int(clash.sum()))

        X = self.X
        V = X + F[:, None] * (X[pbest] - X) + F[:, None] * (X[r1] - union[r2])
        cross = rng.random((n, d)) < cr[:, None]
        cross[idx, rng.integers(0, d, n)] = True
        U = np.where(cross, V, X)
        low, high = U < self.lower, U > self.upper
        U = np.where(low, (self.lower + X) / 2.0, U)
        U = np.where(high, (self.upper + X) / 2.0, U)
        self._trial = (U, cr, F)
        return U.copy()

    def tell(self, f: np.ndarray) -> None:
        """Values of the points of the last ``ask``, in order."""
        f = _clean(f)
        if self.X is None:
            self.X, self.f = self._pending_init, f
            return
        assert self.f is not None and self._trial is not None  # an ask came first
        U, cr, F = self._trial
        win = f < self.f  # the paper keeps the parent when f(x) <= f(u)
        if win.any():
            if self.use_archive:
                self.A = np.vstack([self.A, self.X[win]])
                if len(self.A) > self.pop_size:
                    keep = self.rng.choice(len(self.A), self.pop_size, replace=False)
                    self.A = self.A[np.sort(keep)]
            s_cr, s_f = cr[win], F[win]
            self.mu_cr = (1.0 - self.c) * self.mu_cr + self.c * float(np.mean(s_cr))
            self.mu_f = (1.0 - self.c) * self.mu_f + self.c * float(np.sum(s_f**2) / np.sum(s_f))
            self.X = np.where(win[:, None], U, self.X)
            self.f = np.where(win, f, self.f)
        self.generation += 1

    @property
    def best(self) -> tuple[np.ndarray, float]:
        assert self.X is not None and self.f is not None, "best: no generation told yet"
        i = int(np.argmin(self.f))
        return self.X[i].copy(), float(self.f[i])


@dataclasses.dataclass
class JADEResult:
    """Outcome of ``jade``: best point and value, final population, adapted means."""

    x: np.ndarray
    fun: float
    nfev: int
    nit: int
    population: np.ndarray
    fitness: np.ndarray
    mu_cr: float
    mu_f: float


def jade(
    fun: Callable[[np.ndarray], Any],
    bounds: Any,
    *,
    pop_size: int = 100,
    generations: int = 100,
    c: float = 0.1,
    p: float = 0.05,
    archive: bool = True,
    seed: int | np.random.Generator | None = 0,
    initial: np.ndarray | None = None,
    mu_cr: float = 0.5,
    mu_f: float = 0.5,
) -> JADEResult:
    """Minimise a cheap vectorised ``fun`` ((n, d) -> n values) with JADE.

    ``generations`` counts the generations after the initial population, so
    ``nfev = pop_size * (generations + 1)``.

    >>> import numpy as np
    >>> r = jade(lambda X: np.sum(X**2, axis=1), ([-100] * 30, [100] * 30), generations=300)
    >>> bool(r.fun < 1e-6)
    True
    """
    lower, upper = check_bounds(bounds)
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    opt = JADE(
        lower,
        upper,
        rng,
        pop_size=pop_size,
        c=c,
        p=p,
        archive=archive,
        mu_cr=mu_cr,
        mu_f=mu_f,
        initial=initial,
    )
    opt.tell(fun(opt.ask()))
    for _ in range(int(generations)):
        opt.tell(fun(opt.ask()))
    x, fx = opt.best
    assert opt.X is not None and opt.f is not None  # opt.best checked them
    return JADEResult(
        x=x,
        fun=fx,
        nfev=pop_size * (int(generations) + 1),
        nit=int(generations),
        population=opt.X.copy(),
        fitness=opt.f.copy(),
        mu_cr=opt.mu_cr,
        mu_f=opt.mu_f,
    )


class JADESearch(AskTellOptimizer):
    """JADE directly on the (expensive) objective: registry name ``jade``.

    Each ``ask`` is one generation (the initial population first), so the batch is the
    population; ``batch_size`` sets ``pop_size`` when given. Works in the unit box. Failed
    evaluations lose every selection.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``.
    pop_size : int, default 20
        Population (smaller than the paper's 100, for expensive budgets).
    c, p, archive
        As in ``JADE`` (0.1, 0.05, True).
    """

    name = "jade"

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        pop_size: int = 20,
        c: float = 0.1,
        p: float = 0.05,
        archive: bool = True,
    ) -> None:
        pop = batch_size or pop_size
        self.default_batch_size = pop
        super().__init__(bounds, seed, pop, budget)
        self._jade = JADE(
            np.zeros(self.dim), np.ones(self.dim), self.rng, pop_size=pop, c=c, p=p, archive=archive
        )

    @property
    def min_budget(self) -> int:
        return self.batch_size

    def _ask(self) -> np.ndarray:
        U = self._jade.ask()
        self._origins = ["initial" if self._jade.X is None else "trial"] * len(U)
        self._asked = len(U)
        return self.from_unit(U)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        if len(y) < self._asked:  # a generation cut short by the budget: nothing to select
            return
        self._jade.tell(y)
