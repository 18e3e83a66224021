"""``botorch-qlognei``: BoTorch's standard Bayesian optimisation loop, as its tutorials write it.

A ``SingleTaskGP`` (Matern 5/2 with ARD, BoTorch's default priors, the noise *learned* by its
Gaussian likelihood, inputs in the unit box, outputs standardised) fitted by maximum marginal
likelihood; the acquisition is ``qLogNoisyExpectedImprovement`` (Ament et al. 2023) with the
evaluated points as baseline, maximised for q points jointly by ``optimize_acqf`` (multi-start
L-BFGS-B from ``raw_samples`` Sobol points). The batch is BoTorch's own q-acquisition.

The initial design is ``n_init`` scrambled Sobol points (default ``2 d + 2``), handed out q at
a time. Failed evaluations are left out of the GP (they are not values). ``recommend()`` is the
evaluated point with the best posterior mean of a GP fitted on every successful evaluation.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from scipy.stats import qmc

from optimizers.base import AskTellOptimizer, Recommendation, positive_int
from optimizers.botorch_common import best_posterior_mean, fit_gp, seeded, tensor


class BoTorchQLogNEI(AskTellOptimizer):
    """GP with learned noise plus qLogNEI, through BoTorch.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1.
    n_init : int or None
        Sobol points before the first GP (default ``2 d + 2``).
    num_restarts, raw_samples : int, default 10, 256
        ``optimize_acqf``'s L-BFGS-B starts and the Sobol points they are chosen from.
    mc_samples : int, default 128
        Quasi-Monte Carlo samples of the acquisition.
    """

    name = "botorch-qlognei"
    default_batch_size = 1

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n_init: int | None = None,
        num_restarts: int = 10,
        raw_samples: int = 256,
        mc_samples: int = 128,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        self.n_init = positive_int(
            n_init if n_init is not None else 2 * self.dim + 2, "n_init", minimum=2
        )
        self.num_restarts = positive_int(num_restarts, "num_restarts")
        self.raw_samples = positive_int(raw_samples, "raw_samples")
        self.mc_samples = positive_int(mc_samples, "mc_samples")
        self._sobol = qmc.Sobol(self.dim, rng=self.rng)
        self.model: Any = None
        self._model_n = -1

    @property
    def min_budget(self) -> int:
        return 1

    def _initial(self, q: int) -> np.ndarray:
        self._origins = ["sobol"] * q
        with warnings.catch_warnings():  # one sequence drawn q at a time: balanced over the run
            warnings.simplefilter("ignore", UserWarning)
            return self._sobol.random(q)

    def _ask(self) -> np.ndarray:
        q = int(self.batch_size)
        ok = np.isfinite(self.y)
        if ok.sum() < self.n_init:
            return self.from_unit(self._initial(q))
        from botorch.acquisition.logei import qLogNoisyExpectedImprovement
        from botorch.optim import optimize_acqf
        from botorch.sampling import SobolQMCNormalSampler

        seed = int(self.rng.integers(2**31))
        U = self.to_unit(self.X[ok])
        with seeded(seed):
            import torch

            model = fit_gp(U, self.y[ok])
            self.model, self._model_n = model, len(self.y)
            sampler = SobolQMCNormalSampler(sample_shape=torch.Size([self.mc_samples]), seed=seed)
            acq = qLogNoisyExpectedImprovement(
                model, X_baseline=tensor(U), sampler=sampler, prune_baseline=True
            )
            box = tensor(np.vstack([np.zeros(self.dim), np.ones(self.dim)]))
            cand, _ = optimize_acqf(
                acq,
                bounds=box,
                q=q,
                num_restarts=self.num_restarts,
                raw_samples=self.raw_samples,
                options={"batch_limit": 5, "maxiter": 200},
            )
        self._origins = ["qlognei"] * q
        return self.from_unit(np.clip(cand.detach().numpy(), 0.0, 1.0))

    def recommend(self) -> Recommendation:
        """The evaluated point with the best posterior mean (GP with learned noise)."""
        ok = np.isfinite(self.y)
        if not ok.any():
            return self.best_seen()
        model = self.model if self._model_n == len(self.y) else None
        with seeded(self.seed):
            i = best_posterior_mean(self.to_unit(self.X), self.y, model)
        return Recommendation(self.X[i].copy(), float(self.y[i]))
