"""A small Gaussian-process regressor with a nugget, the surrogate of ``rbfbs-plus``.

Matern 5/2 kernel with one lengthscale ``l`` (unit-box inputs), a constant mean, and a nugget
``g`` (noise variance as a fraction of the signal variance), so the model smooths noise instead
of interpolating it. The signal variance is profiled out of the likelihood (it has a closed
form), leaving two hyperparameters ``(log l, log g)`` fitted by maximum marginal likelihood with
L-BFGS-B from a few starts (the previous fit's optimum among them, when given).

Hand-written rather than scikit-learn's or BoTorch's: two hyperparameters with a concentrated
likelihood need a hundred Cholesky factorisations per fit (about 0.1 s at 200 points), where a
torch GP costs seconds per iteration on this machine, and scikit-learn is not a dependency.

Output warps (``warp``) are applied before the fit, because heavy-tailed or chaotic values
(TetherNet's lucky designs) pull a Gaussian model around:

- ``"rank"``: normal scores of the ranks, ``Phi^-1((rank - 1/2) / n)``;
- ``"yeojohnson"`` (default): the Yeo-Johnson power transform (Box-Cox extended to any sign) of the
  standardised values, its exponent by maximum likelihood (``scipy.stats.yeojohnson``), then
  standardised: pulls in a long tail while keeping the order and the smooth shape;
- ``"none"``: standardised values.

Predictions are in the warped units; the warps are monotone, so the order of predicted means
is what the optimiser uses.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize
from scipy.spatial.distance import cdist
from scipy.stats import norm, rankdata, yeojohnson

WARPS = ("rank", "yeojohnson", "none")
_SQRT5 = np.sqrt(5.0)


def _standardised(y: np.ndarray) -> np.ndarray:
    return (y - np.mean(y)) / (float(np.std(y)) or 1.0)


def _transformable(u: np.ndarray) -> bool:
    """Whether Yeo-Johnson's exponent can be fitted to these values."""
    return len(u) > 2 and bool(np.ptp(u) > 0)


def warp_values(y: np.ndarray, warp: str) -> np.ndarray:
    """``y`` mapped by ``warp`` (see the module docstring), mean 0 and of order one."""
    y = np.asarray(y, dtype=float)
    if warp == "rank":
        return norm.ppf((rankdata(y) - 0.5) / len(y))
    if warp in ("none", "yeojohnson"):
        z = _standardised(y)
        if warp == "yeojohnson" and _transformable(z):
            z = np.asarray(yeojohnson(z)[0])
            z = (z - z.mean()) / (float(np.std(z)) or 1.0)
        return z
    raise ValueError(f"warp: expected one of {WARPS}, got {warp!r}")


def warp_log_jacobian(y: np.ndarray, warp: str) -> np.ndarray:
    """``log |dz/du|`` at each value, ``z = warp_values(y, warp)`` and ``u`` the standardised
    ``y``: what turns a density of ``z`` into one of ``u``, so that models fitted under
    different warps are compared in the same units (``"none"``: 0; ``"yeojohnson"``; not for
    ``"rank"``, which has no derivative)."""
    y = np.asarray(y, dtype=float)
    if warp == "none":
        return np.zeros(len(y))
    if warp != "yeojohnson":
        raise ValueError(f"warp: a log Jacobian exists for 'none' and 'yeojohnson', got {warp!r}")
    u = _standardised(y)
    if not _transformable(u):
        return np.zeros(len(y))
    w, lam = yeojohnson(u)
    sw = float(np.std(w)) or 1.0
    # d/du of the Yeo-Johnson transform: (1 + u)^(lam - 1) for u >= 0, (1 - u)^(1 - lam) below
    logd = np.where(u >= 0, (lam - 1.0) * np.log1p(np.abs(u)), (1.0 - lam) * np.log1p(np.abs(u)))
    return logd - np.log(sw)


def matern52(r: np.ndarray, lengthscale: float) -> np.ndarray:
    s = _SQRT5 * r / lengthscale
    return (1.0 + s + s * s / 3.0) * np.exp(-s)


class NuggetGP:
    """GP fitted to ``(U, y)`` (unit box) after the output ``warp``.

    Parameters
    ----------
    U, y : arrays (n, d) and (n,)
        Points and finite values.
    warp : {"yeojohnson", "rank", "none"}
        Output warp.
    start : (lengthscale, nugget) or None
        Start the hyperparameter search there alone (e.g. the previous iteration's fit);
        None: two default starts.
    nugget_bounds : (float, float), default (1e-6, 1.0)
        Range of the nugget (noise / signal variance).
    """

    def __init__(
        self,
        U: np.ndarray,
        y: np.ndarray,
        warp: str = "yeojohnson",
        start: tuple[float, float] | None = None,
        nugget_bounds: tuple[float, float] = (1e-6, 1.0),
    ) -> None:
        self.U = np.asarray(U, dtype=float)
        if len(self.U) < 2:
            raise ValueError(f"U: a GP needs at least 2 points, got {len(self.U)}")
        self.z = warp_values(y, warp)
        self.warp = warp
        self._R = cdist(self.U, self.U)
        d = self.U.shape[1]
        bounds = [(np.log(0.01), np.log(2.0 * np.sqrt(d))), tuple(np.log(nugget_bounds))]
        starts = [
            np.array([np.log(0.3 * np.sqrt(d)), np.log(1e-2)]),
            np.array([np.log(0.1 * np.sqrt(d)), np.log(0.3)]),
        ]
        if start is not None:  # warm start: the previous optimum alone
            lo, hi = np.array(bounds).T
            starts = [np.clip(np.log(start), lo, hi)]
        best = None
        for s in starts:
            res = minimize(self._nll, s, method="L-BFGS-B", bounds=bounds, options={"maxiter": 40})
            if best is None or res.fun < best.fun:
                best = res
        assert best is not None
        self.lengthscale, self.nugget = (float(v) for v in np.exp(best.x))
        self._factor(self.lengthscale, self.nugget)

    def _factor(self, lengthscale: float, nugget: float) -> float:
        n = len(self.z)
        K = matern52(self._R, lengthscale)
        K[np.diag_indices(n)] += nugget + 1e-10
        self._cho = cho_factor(K, lower=True)
        ones = np.ones(n)
        Ki1 = cho_solve(self._cho, ones)
        self.mean = float(ones @ cho_solve(self._cho, self.z) / (ones @ Ki1))  # GLS constant
        r = self.z - self.mean
        self._alpha = cho_solve(self._cho, r)
        self.signal_var = max(float(r @ self._alpha) / n, 1e-12)
        return 0.5 * n * np.log(self.signal_var) + float(np.sum(np.log(np.diag(self._cho[0]))))

    def _nll(self, theta: np.ndarray) -> float:
        try:
            return self._factor(*np.exp(theta))
        except (np.linalg.LinAlgError, ValueError):
            return 1e10

    def loo_log_density(self) -> np.ndarray:
        """Leave-one-out log predictive density of each (warped) value, the hyperparameters
        and the GLS mean held fixed (Rasmussen and Williams 2006, eq. 5.12)."""
        Kinv_diag = np.diag(cho_solve(self._cho, np.eye(len(self.z))))
        var = self.signal_var / Kinv_diag
        resid = self._alpha / Kinv_diag
        return -0.5 * np.log(2.0 * np.pi * var) - 0.5 * resid**2 / var

    def predict(self, V: np.ndarray, return_std: bool = False) -> np.ndarray | tuple:
        """Posterior mean (warped units) at ``V``; with ``return_std`` also the latent sd."""
        V = np.asarray(V, dtype=float).reshape(-1, self.U.shape[1])
        k = matern52(cdist(V, self.U), self.lengthscale)
        mu = self.mean + k @ self._alpha
        if not return_std:
            return mu
        v = cho_solve(self._cho, k.T)
        var = np.clip(1.0 - np.einsum("ij,ji->i", k, v), 0.0, None) * self.signal_var
        return mu, np.sqrt(var)
