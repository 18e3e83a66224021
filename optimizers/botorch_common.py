"""What the BoTorch optimisers share: seeded torch, a fitted GP, the best posterior mean.

Everything runs in double precision on the CPU, on unit-box inputs, with values negated
(BoTorch maximises). Torch's global generator is forked for every call (``seeded``) so that
runs do not disturb each other and the same seed gives the same points. Torch runs on one
thread inside (restored after): on this shared 2-core machine its thread pool thrashed (one
q = 4 ask of qLogNEI at 30 points in 5-D took 120 s on two threads, 12 s on one, load 12);
a benchmark runs its parallelism across runs, not inside one.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator
from typing import Any

import numpy as np


@contextlib.contextmanager
def seeded(seed: int) -> Iterator[None]:
    """Torch's global RNG set to ``seed`` inside, the caller's state restored after."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(seed))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # BoTorch's numerical and input warnings
                yield
    finally:
        torch.set_num_threads(threads)


def tensor(a: np.ndarray) -> Any:
    import torch

    return torch.as_tensor(np.asarray(a, dtype=float), dtype=torch.float64)


def fit_gp(U: np.ndarray, y: np.ndarray, **model_kwargs: Any) -> Any:
    """``SingleTaskGP`` on unit-box points ``U`` and values ``-y`` (standardised by its outcome
    transform unless ``model_kwargs`` bring their own), hyperparameters by maximum marginal
    likelihood (``fit_gpytorch_mll``). Without ``likelihood`` the noise is learned."""
    from botorch.fit import fit_gpytorch_mll
    from botorch.models import SingleTaskGP
    from botorch.models.transforms import Standardize
    from gpytorch.mlls import ExactMarginalLogLikelihood

    X = tensor(U)
    Y = tensor(-np.asarray(y, dtype=float)).reshape(-1, 1)
    model_kwargs.setdefault("outcome_transform", Standardize(m=1))
    model = SingleTaskGP(X, Y, **model_kwargs)
    mll = ExactMarginalLogLikelihood(model.likelihood, model)
    try:
        fit_gpytorch_mll(mll)
    except Exception:  # noqa: BLE001 - BoTorch raises several types; keep the prior fit
        pass
    return model


def posterior_mean(model: Any, U: np.ndarray) -> np.ndarray:
    """The model's mean of the *minimised* value at ``U`` (unit box)."""
    import torch

    with torch.no_grad():
        return -model.posterior(tensor(U)).mean.reshape(-1).numpy()


def best_posterior_mean(U: np.ndarray, y: np.ndarray, model: Any = None) -> int:
    """Index of the evaluated point with the best (least) posterior mean; a GP with learned
    noise is fitted when ``model`` is None. The evaluated points are the candidates, so the
    recommendation is a point that was simulated, judged by what the model makes of all data.
    """
    ok = np.isfinite(y)
    idx = np.flatnonzero(ok)
    if len(idx) < 3:
        return int(idx[np.argmin(y[ok])])
    if model is None:
        model = fit_gp(U[ok], y[ok])
    return int(idx[np.argmin(posterior_mean(model, U[ok]))])
