"""RBFBS: RBF-assisted optimisation with a batch infill sampling criterion.

The optimiser of the paper (Chen et al. 2019, section V.C, Algorithm 1; the method of G. Li,
Q. Zhang, J. Sun and Z. Han, IEEE CEC 2019). No public implementation exists; this one follows
the paper's text. Algorithm 1, line by line, and where each line lives here:

=====  ==========================================================  ============================
line   paper                                                       here
=====  ==========================================================  ============================
in     shape parameter ``c``; number of initial solutions ``n0``  ``c=0.8``, ``n0=12``
1      initial dataset D_I: ``n0`` points by Latin hypercube       first ``ask``: scipy
       sampling over the whole search space, evaluated            ``qmc.LatinHypercube``
2      D = D_I                                                     ``tell`` stores every point
3      while the stopping criterion is not met                     the caller (``minimize``:
                                                                   the budget)
4      train ``s(x, c)`` on D (eqs. 15-19)                         ``RBFSurrogate`` on the
                                                                   finite values of D
5      NF and NS of eq. (20) by NSGA-II (printed "Eq. (12)", a     ``nsde``: NSGA-II with
       typo: eq. 20 is meant) with DE/rand/1 and binomial           DE/rand/1/bin, F=0.5,
       crossover                                                   CR=0.9, 100 x 100
6      ``{x_f1, x_s}`` from NS: least ``f1``, largest slope        ``select_f1_and_slope``
       eq. (22)
7      ``x*`` of eq. (21) by JADE (printed "Eq. (13)", a typo:      ``jade``, 100 x 100,
       eq. 21)                                                     c=0.1, p=0.05
8      simulate ``{x_f1, x_s, x*}`` (in parallel)                  the caller evaluates the
                                                                   batch ``ask`` returns
9      D = D + the three new points                                ``tell``
out    the best solution in D                                      ``recommend()`` = best seen
=====  ==========================================================  ============================

with ``f1(x) = s(x, c)`` and ``f2(x) = -min_{x_i in D} ||x - x_i||`` (eq. 20-21), and eq. (22)
``slope(x_i) = (f2(x_f1) - f2(x_i)) / (f1(x_i) - f1(x_f1))``: the distance gained per unit of
predicted value given up, relative to ``x_f1``.

Choices the paper leaves open, made here:

- Everything runs in the unit box ``u = (x - lower) / (upper - lower)``: ``c = 0.8`` and the
  distances of ``f2`` are in those units (the paper does not say; its designs span 0..10).
- The RBF is the paper's toolbox form (``Phi w = y - mean(y)``, the mean added back), guarded
  against ill-conditioning (see ``optimizers.rbf``); ``rbf_form="constant"`` takes a fitted
  constant with ``sum w = 0`` instead (not in the paper; an option).
- ``c_scale="unit"`` (default) measures the RBF's distances, and ``f2``'s, in the unit box;
  ``c_scale="raw"`` in the problem's own units (the paper's designs span 0..10, so its c = 0.8
  may have been meant there; the paper does not say). The ablation is in docs/optimizers.md.
- Failed evaluations (NaN/inf) are left out of the RBF but stay in D
  for ``f2`` and for the no-duplicate rule, so RBFBS neither models them nor goes back.
- The NSGA-II and JADE populations start uniform in the box, fresh in every iteration.
- **No point is evaluated twice**: a candidate closer than ``min_distance`` (unit box) to a
  point of D or to a point already in the batch is replaced by a *maximin* point: of
  ``n_maximin_candidates`` uniform random points plus the non-dominated set, the one farthest
  from D and the batch (origin ``maximin``). The same maximin rule fills a batch while fewer
  than two successful evaluations exist (no RBF can be fitted).
- If NS holds no point other than ``x_f1`` (no slope can be computed), ``x_s`` is the maximin
  point.
- ``batch_size`` (the paper: 3): q = 3 gives ``[x_f1, x_s, x*]``; q = 1 or 2 gives the first q
  of that list (JADE is skipped); q > 3 adds ``q - 3`` more members of NS, chosen greedily
  farthest from D and the batch (origin ``front``), exploring along the front; when NS runs out
  the maximin rule fills the rest. The last batch of a budget is cut by the caller, keeping the
  paper's order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial.distance import cdist
from scipy.stats import qmc

from optimizers.base import AskTellOptimizer
from optimizers.jade import jade
from optimizers.nsde import nsde
from optimizers.rbf import FORMS, RBFSurrogate


def select_f1_and_slope(f1: np.ndarray, f2: np.ndarray) -> tuple[int, int | None]:
    """Indices of ``x_f1`` (least ``f1``) and ``x_s`` (largest slope, eq. 22) on a front.

    ``f1``, ``f2`` are the two objectives (both minimised) of the non-dominated set. Members
    with the same ``f1`` as ``x_f1`` have no slope and are skipped; ``None`` for ``x_s`` when no
    member has a slope.
    """
    f1 = np.asarray(f1, dtype=float)
    f2 = np.asarray(f2, dtype=float)
    i_f1 = int(np.argmin(f1))
    denom = f1 - f1[i_f1]
    valid = denom > 0
    if not valid.any():
        return i_f1, None
    slope = np.full(f1.shape, -np.inf)
    slope[valid] = (f2[i_f1] - f2[valid]) / denom[valid]
    return i_f1, int(np.argmax(slope))


class RBFBS(AskTellOptimizer):
    """RBFBS (paper section V.C): RBF surrogate, NSGA-II on {prediction, -distance}, JADE.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``. ``batch_size`` defaults to 3 (the paper's
        ``{x_f1, x_s, x*}``); see the module docstring for other values.
    n0 : int, default 12
        Initial Latin hypercube design (paper: 12).
    c : float, default 0.8
        Multiquadric shape parameter, in the unit box (paper: 0.8).
    nsga_pop_size, nsga_generations : int, default 100, 100
        NSGA-II population and generations (paper: 100 and 100).
    de_f, de_cr : float, default 0.5, 0.9
        DE scale factor and crossover rate in NSGA-II (paper: 0.5 and 0.9).
    jade_pop_size, jade_generations : int, default 100, 100
        JADE population and generations (paper: 100 and 100).
    jade_c, jade_p : float, default 0.1, 0.05
        JADE's adaptation rate and greediness (Zhang and Sanderson's values; the paper uses
        JADE without changing them).
    min_distance : float, default 1e-6
        Candidates closer than this (unit box, Euclidean) to an evaluated point or to another
        point of the batch are replaced (no point is evaluated twice).
    n_maximin_candidates : int, default 1000
        Random candidates of the maximin fallback.
    rbf_form : {"paper", "constant"}, default "paper"
        Eq. (15) as the paper's toolbox solves it, or with a fitted constant and ``sum w = 0``
        (``optimizers.rbf``).
    c_scale : {"unit", "raw"}, default "unit"
        Coordinates in which ``c`` and the distances of ``f2`` are measured: the unit box or
        the problem's own units.
    """

    name = "rbfbs"
    default_batch_size = 3

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n0: int = 12,
        c: float = 0.8,
        nsga_pop_size: int = 100,
        nsga_generations: int = 100,
        de_f: float = 0.5,
        de_cr: float = 0.9,
        jade_pop_size: int = 100,
        jade_generations: int = 100,
        jade_c: float = 0.1,
        jade_p: float = 0.05,
        min_distance: float = 1e-6,
        n_maximin_candidates: int = 1000,
        rbf_form: str = "paper",
        c_scale: str = "unit",
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        if int(n0) < 2:
            raise ValueError(f"n0: the initial design needs at least 2 points, got {n0!r}")
        if not c > 0:
            raise ValueError(f"c: the shape parameter must be > 0, got {c!r}")
        self.n0 = int(n0)
        self.c = float(c)
        self.nsga_pop_size = int(nsga_pop_size)
        self.nsga_generations = int(nsga_generations)
        self.de_f, self.de_cr = float(de_f), float(de_cr)
        self.jade_pop_size = int(jade_pop_size)
        self.jade_generations = int(jade_generations)
        self.jade_c, self.jade_p = float(jade_c), float(jade_p)
        self.min_distance = float(min_distance)
        self.n_maximin_candidates = int(n_maximin_candidates)
        if rbf_form not in FORMS:
            raise ValueError(f"rbf_form: expected one of {FORMS}, got {rbf_form!r}")
        if c_scale not in ("unit", "raw"):
            raise ValueError(f"c_scale: expected 'unit' or 'raw', got {c_scale!r}")
        self.rbf_form, self.c_scale = rbf_form, c_scale
        # unit box -> the coordinates the RBF and f2 measure distances in
        self._scale = (self.upper - self.lower) if c_scale == "raw" else np.ones(self.dim)
        self.surrogate: RBFSurrogate | None = None  # the model of the last iteration
        self.last_front: np.ndarray | None = None  # NS of the last iteration (unit box)

    @property
    def min_budget(self) -> int:
        return self.n0

    # -- Algorithm 1 --------------------------------------------------------------------------
    def _ask(self) -> np.ndarray:
        n_told = len(self.y)
        if n_told < self.n0 and self.n_asks == 0:
            # line 1: the initial design (over the whole box)
            lhs = qmc.LatinHypercube(d=self.dim, rng=self.rng)
            U = lhs.random(self.n0 - n_told)
            self._origins = ["lhs"] * len(U)
            return self.from_unit(U)
        D = self.to_unit(self.X)
        ok = np.isfinite(self.y)
        if ok.sum() < 2:
            return self.from_unit(self._maximin_batch(D, self.batch_size))

        # line 4: the surrogate on the successful evaluations of D
        scale = self._scale
        surrogate = RBFSurrogate(D[ok] * scale, self.y[ok], c=self.c, form=self.rbf_form)
        self.surrogate = surrogate
        lower, upper = np.zeros(self.dim), np.ones(self.dim)
        DS = D * scale

        def model(U: np.ndarray) -> np.ndarray:
            return surrogate(np.asarray(U) * scale)

        def bi_objective(U: np.ndarray) -> np.ndarray:  # eq. (20)
            return np.column_stack([model(U), -cdist(U * scale, DS).min(axis=1)])

        # line 5: NSGA-II (DE/rand/1/bin) on eq. (20)
        res = nsde(
            bi_objective,
            lower,
            upper,
            self.rng,
            pop_size=self.nsga_pop_size,
            generations=self.nsga_generations,
            F=self.de_f,
            CR=self.de_cr,
        )
        front_U, front_F = self._unique_front(res.X[res.front], res.F[res.front])
        self.last_front = front_U
        # line 6: x_f1 and x_s by eq. (22)
        i_f1, i_s = select_f1_and_slope(front_F[:, 0], front_F[:, 1])
        proposals: list[tuple[str, np.ndarray | None]] = [
            ("x_f1", front_U[i_f1]),
            ("x_s", None if i_s is None else front_U[i_s]),
        ]
        # line 7: JADE on eq. (21), only when the batch has room for x*
        if self.batch_size >= 3:
            star = jade(
                model,
                (lower, upper),
                pop_size=self.jade_pop_size,
                generations=self.jade_generations,
                c=self.jade_c,
                p=self.jade_p,
                seed=self.rng,
            )
            proposals.append(("x_star", star.x))
        return self.from_unit(self._assemble(proposals[: self.batch_size], D, front_U))

    # -- the batch: no duplicates, fallbacks, extra points ----------------------------------------
    @staticmethod
    def _unique_front(U: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        _, first = np.unique(U, axis=0, return_index=True)
        first = np.sort(first)
        return U[first], F[first]

    def _far_enough(self, u: np.ndarray, taken: np.ndarray) -> bool:
        return len(taken) == 0 or float(np.min(cdist(u[None, :], taken))) >= self.min_distance

    def _maximin(self, taken: np.ndarray, extra: np.ndarray | None = None) -> np.ndarray:
        cand = self.rng.random((self.n_maximin_candidates, self.dim))
        if extra is not None and len(extra):
            cand = np.vstack([cand, extra])
        if len(taken) == 0:
            return cand[0]
        return cand[int(np.argmax(cdist(cand, taken).min(axis=1)))]

    def _maximin_batch(self, D: np.ndarray, q: int) -> np.ndarray:
        taken, out = D, []
        for _ in range(q):
            u = self._maximin(taken)
            out.append(u)
            taken = np.vstack([taken, u])
        self._origins = ["maximin"] * q
        return np.array(out)

    def _assemble(
        self, proposals: list[tuple[str, np.ndarray | None]], D: np.ndarray, front: np.ndarray
    ) -> np.ndarray:
        taken = D
        out: list[np.ndarray] = []
        origins: list[str] = []

        def accept(u: np.ndarray, origin: str) -> None:
            nonlocal taken
            out.append(u)
            origins.append(origin)
            taken = np.vstack([taken, u])

        for origin, u in proposals:
            if u is not None and self._far_enough(u, taken):
                accept(u, origin)
            else:
                accept(self._maximin(taken, front), "maximin")
        while len(out) < self.batch_size:  # q > 3: more of the front, farthest first
            if len(front):
                dist = cdist(front, taken).min(axis=1)
                j = int(np.argmax(dist))
                if dist[j] >= self.min_distance:
                    accept(front[j], "front")
                    continue
            accept(self._maximin(taken), "maximin")
        self._origins = origins
        return np.array(out)
