"""``rbfbs-plus``: RBFBS's skeleton made fit for noisy, expensive problems (the project's own).

What it keeps from RBFBS (paper Algorithm 1): a Latin hypercube start, a surrogate refitted on
every successful evaluation, and the bi-objective infill of eq. (20), predicted value ``f1``
against distance to the evaluated points ``f2``, with ``x_f1`` and the largest-slope point of
eq. (22). What it changes, each for a reason the review of RBFBS on TetherNet found (and each
switchable, for the ablations in docs/optimizers.md):

- **surrogate**: chosen on every fit by leave-one-out cross-validation of a multiquadric
  (RBFBS's basis and form) with a ridge, over a grid of smoothings that includes 0: when it
  selects (near-)interpolation, the data are interpolable and the multiquadric is the model
  (it extrapolates a bowl, where a GP's constant mean keeps the minimum next to the data);
  otherwise the data are noisy and a GP with a nugget on the warped values (Yeo-Johnson by
  default, ``optimizers.gp_nugget``) smooths them, instead of RBFBS's exact interpolant,
  which fits the noise (``optimizers.rbfbs_plus_surrogate``; ``surrogate``, ``warp``);
- **trust region**: candidates come from a box of side ``length`` (unit box) around the
  evaluated point with the best *predicted* value, not the luckiest observation. The side
  doubles after ``success_tolerance`` successes in a row and halves after
  ``failure_tolerance = ceil(max(4, d) / q)`` failures (TuRBO's rule); a success is a batch
  one of whose points becomes the best predicted point. Below ``length_min`` the side is reset
  to ``length_init`` (the data are kept: one global model) (``trust_region``);
- **infill**: NSGA-II's front of eq. (20) is replaced by the front of ``n_candidates`` points
  drawn in the trust region (uniform in the box, each perturbing a coordinate of the centre with
  probability ``min(1, 20 / d)`` as DYCORS does in high dimension): same two objectives, a
  fraction of the cost;
- **a batch spread apart**: the batch is built greedily: ``x_f1`` (least predicted value), then
  each next point is the largest-slope point of the front *recomputed with the points already
  chosen counted in f2*, so a batch cannot collapse onto one place; with ``q = 1`` the
  iterations alternate ``x_f1`` and ``x_s``;
- **recommendation**: the evaluated point with the best model value (smoothed, or the GP's
  posterior mean) (``recommend``), not the best observation (``recommend="best_seen"``
  restores RBFBS's output).

Failed evaluations stay out of the surrogate and in D for ``f2`` (never re-proposed), as in RBFBS.

The linear algebra runs on one BLAS thread (``threadpoolctl``, when installed): on this shared
2-core machine a 200 x 200 Cholesky took 72 ms on OpenBLAS's two threads and 1.5 ms on one.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from scipy.stats import qmc

from optimizers.base import AskTellOptimizer, Recommendation, positive_int
from optimizers.gp_nugget import WARPS, NuggetGP
from optimizers.rbfbs import RBFBS, select_f1_and_slope
from optimizers.rbfbs_plus_surrogate import (
    CHOSEN_WARPS,
    SURROGATES,
    SmoothingMultiquadric,
    fit_surrogate,
    noise_ratio,
)

_F = TypeVar("_F", bound=Callable[..., Any])
Surrogate = NuggetGP | SmoothingMultiquadric
#: What a noisy batch's region is (``noise_region``)
NOISE_REGIONS = ("box", "widen", "hold")


def single_blas_thread(fn: _F) -> _F:
    """Run ``fn`` with BLAS limited to one thread (``threadpoolctl`` if installed)."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:  # optional: without it BLAS keeps its own threads
            limits: Any = contextlib.nullcontext()
        else:
            limits = threadpool_limits(1)
        with limits:
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def pareto_front_2d(f1: np.ndarray, f2: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated points of two minimised objectives, by one sort
    (O(n log n); the general sorting of ``optimizers.nsde`` is quadratic)."""
    order = np.lexsort((f2, f1))
    best = np.minimum.accumulate(f2[order])
    keep = np.ones(len(order), dtype=bool)
    keep[1:] = f2[order][1:] < best[:-1]
    return order[keep]


class RBFBSPlus(AskTellOptimizer):
    """RBFBS with a smoothing surrogate, a trust region, spread batches and a model-based output.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 3 (RBFBS's).
    n0 : int or None
        Latin hypercube points of the start (default ``max(12, 2 d + 2)``), rounded up to a
        multiple of q and handed out q at a time.
    warp : {"yeojohnson", "rank", "none", "auto", "noise"}, default "yeojohnson"
        Output warp of the surrogate (``optimizers.gp_nugget``; ablation in docs/optimizers.md).
        Chosen on every fit for the GP (``rbfbs_plus_surrogate.fit_gp``; the multiquadric
        keeps Yeo-Johnson): ``"auto"``, "none" or "yeojohnson" by leave-one-out likelihood;
        ``"noise"``, Yeo-Johnson unless that fit is noise-dominated (``noise_ratio() >= 1``).
    surrogate : {"auto", "rbf", "gp", "loo", "noise"}, default "auto"
        ``"auto"``: the smoothing multiquadric when cross-validation selects interpolation,
        else the nugget GP; ``"noise"``: also the multiquadric when the GP is noise-dominated
        (``noise_ratio() >= 1``); ``"rbf"``, ``"gp"``: always that one; ``"loo"``: the one of
        lower leave-one-out error (``optimizers.rbfbs_plus_surrogate``).
    trust_region : bool, default True
        Candidates in the trust region (False: in the whole box).
    length_init, length_min, length_max : float, default 0.4, 0.025, 1.0
        Trust-region side (unit box).
    success_tolerance : int, default 3
        Successes in a row that double the side.
    n_candidates : int or None
        Candidates of the infill (default ``min(5000, max(1000, 200 d))``).
    recommend : {"mean", "best_seen"}, default "mean"
        What ``recommend()`` returns.
    polish : bool, default True
        Refine x_f1 by L-BFGS-B on the surrogate inside the region.
    noise_threshold : float or None, default None
        A batch whose surrogate has a noise-to-spread ratio (``noise_ratio()``: the GP's noise
        sd over the sd of its posterior mean at the evaluated points; 0 for the multiquadric)
        of at least this is "noisy" and its region is set by ``noise_region``. None: never.
    noise_region : {"box", "widen", "hold"}, default "box"
        A noisy batch's region: ``"box"``, the whole box (candidates and polish, the side's
        schedule paused); ``"widen"``, side ``length_max`` around the centre (schedule
        paused); ``"hold"``, the trust region, whose side a noisy failure does not halve.
    """

    name = "rbfbs-plus"
    default_batch_size = RBFBS.default_batch_size  # a batch of RBFBS's size, 3 unless told

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n0: int | None = None,
        warp: str = "yeojohnson",
        trust_region: bool = True,
        length_init: float = 0.4,
        length_min: float = 0.025,
        length_max: float = 1.0,
        success_tolerance: int = 3,
        n_candidates: int | None = None,
        recommend: str = "mean",
        polish: bool = True,
        surrogate: str = "auto",
        noise_threshold: float | None = None,
        noise_region: str = "box",
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        self.n0 = positive_int(n0 if n0 is not None else max(12, 2 * self.dim + 2), "n0", minimum=3)
        self.n0 = -(-self.n0 // self.batch_size) * self.batch_size  # whole batches of q
        if warp not in (*WARPS, *CHOSEN_WARPS):
            raise ValueError(f"warp: expected one of {(*WARPS, *CHOSEN_WARPS)}, got {warp!r}")
        if surrogate not in SURROGATES:
            raise ValueError(f"surrogate: expected one of {SURROGATES}, got {surrogate!r}")
        self.surrogate = surrogate
        if recommend not in ("mean", "best_seen"):
            raise ValueError(f"recommend: expected 'mean' or 'best_seen', got {recommend!r}")
        if not 0 < length_min <= length_init <= length_max:
            raise ValueError(
                f"length_init: expected 0 < length_min <= length_init <= "
                f"length_max, got {length_min}, {length_init}, {length_max}"
            )
        self.warp, self.trust_region, self.recommend_mode = warp, bool(trust_region), recommend
        self.polish = bool(polish)
        if noise_threshold is not None and not float(noise_threshold) > 0:
            raise ValueError(
                f"noise_threshold: expected a positive number or None, got {noise_threshold!r}"
            )
        self.noise_threshold = None if noise_threshold is None else float(noise_threshold)
        if noise_region not in NOISE_REGIONS:
            raise ValueError(f"noise_region: expected one of {NOISE_REGIONS}, got {noise_region!r}")
        self.noise_region = noise_region
        self._noisy = False  # this batch's surrogate is noisy (noise_threshold)
        self.noise_history: list[float] = []  # noise_ratio() of each fit after the start
        self.length_init, self.length_min = float(length_init), float(length_min)
        self.length_max = float(length_max)
        self.length = self.length_init
        self.success_tolerance = positive_int(success_tolerance, "success_tolerance")
        self.failure_tolerance = math.ceil(max(4.0, self.dim) / self.batch_size)
        n_cand = n_candidates if n_candidates is not None else min(5000, max(1000, 200 * self.dim))
        self.n_candidates = positive_int(n_cand, "n_candidates")
        self._successes = self._failures = 0
        self.model: Surrogate | None = None
        self.gp: NuggetGP | None = None
        self.surrogate_history: list[str] = []  # which surrogate each fit used
        self._model_n = -1
        self._hyper: tuple[float, float] | None = None
        self._fits = 0
        self._incumbent = -1  # index in X of the best predicted point
        self.length_history: list[float] = []
        self._lhs = np.zeros((0, self.dim))

    @property
    def min_budget(self) -> int:
        return self.n0

    # -- the model --------------------------------------------------------------------------------
    def _fit(self) -> Surrogate | None:
        if self._model_n == len(self.y):
            return self.model
        ok = np.isfinite(self.y)
        if ok.sum() < 3:
            return None
        # warm-started from the last fit; from the default starts every 5th fit, so that a
        # local optimum of the likelihood is not kept for the whole run
        self._fits += 1
        start = self._hyper if self._fits % 5 else None
        model, gp, chosen = fit_surrogate(
            self.to_unit(self.X[ok]), self.y[ok], self.warp, self.surrogate, start
        )
        self.model, self.gp, self._model_n = model, gp, len(self.y)
        self.surrogate_history.append(chosen)
        if gp is not None:
            self._hyper = (gp.lengthscale, gp.nugget)
        return model

    def _best_predicted(self, model: Surrogate) -> int:
        idx = np.flatnonzero(np.isfinite(self.y))
        return int(idx[np.argmin(model.predict(self.to_unit(self.X[idx])))])

    # -- ask / tell -------------------------------------------------------------------------------
    @single_blas_thread
    def _ask(self) -> np.ndarray:
        q = self.batch_size
        if self.n_asks == 0 and len(self.y) < self.n0:
            self._lhs = qmc.LatinHypercube(d=self.dim, rng=self.rng).random(self.n0 - len(self.y))
        if len(self._lhs):  # the start design, q points at a time (equal batches)
            U, self._lhs = self._lhs[:q], self._lhs[q:]
            self._origins = ["lhs"] * len(U)
            return self.from_unit(U)
        model = self._fit()
        D = self.to_unit(self.X)
        if model is None:  # too few successes for a model: spread points out
            U = self.rng.random((self.n_candidates, self.dim))
            return self.from_unit(self._greedy(U, np.zeros(len(U)), D, q, ["random"] * q))
        centre = self.to_unit(self.X[self._best_predicted(model)])
        self._noisy = False
        if self.noise_threshold is not None and self.trust_region:
            ratio = self.noise_ratio(self.gp if self.gp is not None else model)
            self.noise_history.append(ratio)
            self._noisy = ratio >= self.noise_threshold
        cand = self._candidates(centre)
        f1 = np.asarray(model.predict(cand))
        if self.polish:  # x_f1 as the least model value in the region, not just sampled
            x = self._polish(model, cand[int(np.argmin(f1))], centre)
            cand, f1 = np.vstack([cand, x]), np.append(f1, model.predict(x[None])[0])
        first = "x_f1" if (q > 1 or self.n_asks % 2 == 1) else "x_s"
        return self.from_unit(self._greedy(cand, f1, D, q, [first] + ["x_s"] * (q - 1)))

    #: ``rbfbs_plus_surrogate.noise_ratio``: at 1 or more the best predicted point is no
    #: reliable centre
    noise_ratio = staticmethod(noise_ratio)

    @property
    def _local(self) -> bool:
        """Whether this batch's candidates come from the trust region."""
        return self.trust_region and not (self._noisy and self.noise_region == "box")

    @property
    def _side(self) -> float:
        """This batch's side of the trust region."""
        return self.length_max if self._noisy and self.noise_region == "widen" else self.length

    def _region(self, centre: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not self._local:
            return np.zeros(self.dim), np.ones(self.dim)
        half = self._side / 2.0
        return np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)

    def _polish(self, model: Surrogate, start: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """L-BFGS-B on the surrogate from the best candidate, inside the region (what
        JADE's x* is to RBFBS, on a smooth surrogate a local search suffices)."""
        lo, hi = self._region(centre)
        res = minimize(
            lambda u: float(model.predict(u[None])[0]),
            start,
            method="L-BFGS-B",
            bounds=list(zip(lo, hi, strict=True)),
            options={"maxiter": 50},
        )
        return np.clip(res.x, lo, hi)

    def _candidates(self, centre: np.ndarray) -> np.ndarray:
        n, d = self.n_candidates, self.dim
        if not self._local:
            return self.rng.random((n, d))
        half = self._side / 2.0
        lo, hi = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
        pert = lo + (hi - lo) * self.rng.random((n, d))
        mask = self.rng.random((n, d)) <= min(1.0, 20.0 / d)
        none = np.flatnonzero(~mask.any(axis=1))
        mask[none, self.rng.integers(0, d, size=len(none))] = True
        return np.where(mask, pert, centre)

    def _greedy(
        self, cand: np.ndarray, f1: np.ndarray, D: np.ndarray, q: int, roles: list[str]
    ) -> np.ndarray:
        """The batch: each point x_f1 or the largest-slope point of the front of (f1, f2), with
        f2 counting the points already chosen (eq. 20, 22)."""
        dist = cdist(cand, D).min(axis=1) if len(D) else np.full(len(cand), np.inf)
        fresh = dist > 1e-9  # an evaluated point is never proposed again
        cand, f1, dist = cand[fresh], f1[fresh], dist[fresh]
        out: list[np.ndarray] = []
        origins: list[str] = []
        for role in roles[:q]:
            # chosen points stay in the set with f2 = 0: x_s's slope is measured from the
            # batch's own x_f1, as eq. (22) measures it from x_f1
            free = dist > 1e-9
            if not free.any():  # every candidate taken: a uniform point, farthest of 100
                extra = self.rng.random((100, self.dim))
                taken = np.vstack([D, *out]) if out else D
                out.append(extra[int(np.argmax(cdist(extra, taken).min(axis=1)))])
                origins.append("maximin")
                continue
            f2 = -dist
            front = pareto_front_2d(f1, f2)
            i_f1, i_s = select_f1_and_slope(f1[front], f2[front])
            pick = front[i_f1] if role == "x_f1" or i_s is None else front[i_s]
            if not free[pick]:  # the front's best is already in the batch: the next best
                pick = int(np.flatnonzero(free)[np.argmin(f1[free])])
            out.append(cand[pick])
            origins.append(role)
            dist = np.minimum(dist, np.linalg.norm(cand - cand[pick], axis=1))
        self._origins = origins
        return np.array(out)

    @single_blas_thread
    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        if len(self.y) - len(y) < self.n0 or len(self._lhs) or not self.trust_region:
            return  # the start design is no success or failure
        model = self._fit()
        if model is None:
            return
        best = self._best_predicted(model)
        if self._noisy and self.noise_region != "hold":  # no success or failure of the region
            self._incumbent = best
            self.length_history.append(self.length)
            return
        if best >= len(self.y) - len(y) and best != self._incumbent:
            self._successes, self._failures = self._successes + 1, 0
        else:
            self._successes, self._failures = 0, self._failures + 1
        self._incumbent = best
        if self._successes >= self.success_tolerance:
            self.length, self._successes = min(2.0 * self.length, self.length_max), 0
        elif self._failures >= self.failure_tolerance and not self._noisy:
            self.length, self._failures = self.length / 2.0, 0
        if self.length < self.length_min:
            self.length = self.length_init
        self.length_history.append(self.length)

    @single_blas_thread
    def recommend(self) -> Recommendation:
        """The evaluated point with the best model value (``recommend="mean"``: the smoothed
        value, or the GP's posterior mean), not the luckiest observation."""
        model = self._fit() if self.recommend_mode == "mean" else None
        if model is None:
            return self.best_seen()
        i = self._best_predicted(model)
        return Recommendation(self.X[i].copy(), float(self.y[i]))
