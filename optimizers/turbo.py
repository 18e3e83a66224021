"""``turbo``: TuRBO-1 (Eriksson et al. 2019) on BoTorch, as BoTorch's TuRBO tutorial writes it.

One trust region, a box centred on the best point of the current run with side ``length``
(scaled per coordinate by the GP's lengthscales, geometric mean 1). After
``success_tolerance`` improving batches in a row the side doubles (up to ``length_max``); after
``failure_tolerance = ceil(max(4, d) / q)`` failing batches it halves; below ``length_min`` the
run restarts from a fresh Sobol design (TuRBO's restart; the tutorial stops there). Candidates:
``min(5000, max(2000, 200 d))`` Sobol points in the region, each perturbing a coordinate of
the centre with probability ``min(1, 20 / d)``; the batch is q draws of batch Thompson sampling
(``MaxPosteriorSampling`` without replacement). The GP is the tutorial's: Matern 5/2 with ARD
(lengthscales in [0.005, 4]), a scale kernel, the noise constrained to [1e-8, 1e-3] of the
standardised values, fitted on the current run's points.

Failed evaluations are left out of the GP and count as no improvement. ``recommend()`` is the
evaluated point with the best posterior mean of a GP with *learned* noise on every successful
evaluation (the run's GP, nearly interpolating, would return the luckiest observation).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any

import numpy as np
from scipy.stats import qmc

from optimizers.base import AskTellOptimizer, Recommendation, positive_int
from optimizers.botorch_common import best_posterior_mean, fit_gp, seeded, tensor


@dataclasses.dataclass
class TurboState:
    """The tutorial's trust-region state (values maximised, as BoTorch does)."""

    dim: int
    batch_size: int
    length: float = 0.8
    length_min: float = 0.5**7
    length_max: float = 1.6
    failure_counter: int = 0
    failure_tolerance: int = 0
    success_counter: int = 0
    success_tolerance: int = 10  # the tutorial's value; the paper uses 3
    best_value: float = -math.inf
    restart_triggered: bool = False

    def __post_init__(self) -> None:
        self.failure_tolerance = math.ceil(max(4.0 / self.batch_size, self.dim / self.batch_size))

    def update(self, y_next: np.ndarray) -> None:
        """The tutorial's ``update_state`` with ``y_next`` (maximised; NaN = failed)."""
        best = float(np.max(y_next)) if np.isfinite(y_next).any() else -math.inf
        if best > self.best_value + 1e-3 * math.fabs(self.best_value):
            self.success_counter += 1
            self.failure_counter = 0
        else:
            self.success_counter = 0
            self.failure_counter += 1
        if self.success_counter == self.success_tolerance:
            self.length = min(2.0 * self.length, self.length_max)
            self.success_counter = 0
        elif self.failure_counter == self.failure_tolerance:
            self.length /= 2.0
            self.failure_counter = 0
        self.best_value = max(self.best_value, best)
        if self.length < self.length_min:
            self.restart_triggered = True


class TuRBO(AskTellOptimizer):
    """TuRBO-1 with batch Thompson sampling, through BoTorch.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 4.
    n_init : int or None
        Sobol points at the start of every run (default ``2 d``, the tutorial's).
    n_candidates : int or None
        Thompson-sampling candidates (default ``min(5000, max(2000, 200 d))``).
    """

    name = "turbo"
    default_batch_size = 4

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n_init: int | None = None,
        n_candidates: int | None = None,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        self.n_init = positive_int(
            n_init if n_init is not None else 2 * self.dim, "n_init", minimum=2
        )
        n_cand = n_candidates if n_candidates is not None else min(5000, max(2000, 200 * self.dim))
        self.n_candidates = positive_int(n_cand, "n_candidates")
        self.state = TurboState(self.dim, int(self.batch_size))
        self._run_start = 0  # index in X/y where the current run began
        self._sobol = qmc.Sobol(self.dim, rng=self.rng)
        self.restarts = 0

    def _ask(self) -> np.ndarray:
        q = int(self.batch_size)
        run_y = self.y[self._run_start :]
        ok = np.isfinite(run_y)
        if ok.sum() < self.n_init:
            self._origins = ["sobol"] * q
            with warnings.catch_warnings():  # one sequence drawn q at a time: balanced over the run
                warnings.simplefilter("ignore", UserWarning)
                return self.from_unit(self._sobol.random(q))
        from botorch.generation import MaxPosteriorSampling
        from gpytorch.constraints import Interval
        from gpytorch.kernels import MaternKernel, ScaleKernel
        from gpytorch.likelihoods import GaussianLikelihood

        U = self.to_unit(self.X[self._run_start :][ok])
        y = run_y[ok]
        seed = int(self.rng.integers(2**31))
        with seeded(seed):
            import torch
            from botorch.models.transforms import Standardize

            likelihood = GaussianLikelihood(noise_constraint=Interval(1e-8, 1e-3))
            covar = ScaleKernel(
                MaternKernel(
                    nu=2.5, ard_num_dims=self.dim, lengthscale_constraint=Interval(0.005, 4.0)
                )
            )
            model = fit_gp(
                U, y, covar_module=covar, likelihood=likelihood, outcome_transform=Standardize(m=1)
            )
            centre = U[int(np.argmin(y))]
            w = covar.base_kernel.lengthscale.detach().numpy().reshape(-1)
            w = w / w.mean()
            w = w / np.prod(w ** (1.0 / len(w)))
            lo = np.clip(centre - w * self.state.length / 2.0, 0.0, 1.0)
            hi = np.clip(centre + w * self.state.length / 2.0, 0.0, 1.0)
            pert = lo + (hi - lo) * qmc.Sobol(self.dim, rng=self.rng).random(self.n_candidates)
            prob = min(20.0 / self.dim, 1.0)
            mask = self.rng.random((self.n_candidates, self.dim)) <= prob
            none = np.flatnonzero(mask.sum(axis=1) == 0)
            mask[none, self.rng.integers(0, self.dim, size=len(none))] = True
            cand = np.where(mask, pert, centre)
            ts = MaxPosteriorSampling(model=model, replacement=False)
            with torch.no_grad():
                nxt = ts(tensor(cand), num_samples=q).numpy()
        self._origins = ["thompson"] * q
        return self.from_unit(np.clip(nxt, 0.0, 1.0))

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        before = self.y[self._run_start : len(self.y) - len(y)]
        if np.isfinite(before).sum() < self.n_init:
            return  # the run's initial design is still being evaluated
        if self.state.best_value == -math.inf:  # the incumbent of the initial design
            self.state.best_value = float(-np.min(before[np.isfinite(before)]))
        self.state.update(-y)
        if self.state.restart_triggered:
            self.state = TurboState(self.dim, int(self.batch_size))
            self._run_start = len(self.y)
            self.restarts += 1

    def recommend(self) -> Recommendation:
        """The evaluated point with the best posterior mean (GP with learned noise, all data)."""
        if not np.isfinite(self.y).any():
            return self.best_seen()
        with seeded(self.seed):
            i = best_posterior_mean(self.to_unit(self.X), self.y)
        return Recommendation(self.X[i].copy(), float(self.y[i]))
