"""The surrogate of ``rbfbs-plus``: a smoothing multiquadric when the data are interpolable,
a nugget GP when they are noisy, told apart by leave-one-out cross-validation.

Why a multiquadric: a GP with a constant mean reverts to that mean away from the data, so on a
smooth bowl sampled by a sparse design (24 Latin hypercube points in 10-D) its posterior mean is
least next to the best point seen; RBFBS's multiquadric grows like r and extrapolates the bowl.
On the noiseless 10-D Ellipsoid (30 Latin hypercube points, 8 designs) the minimiser of the GP
mean had a median true value of 153, this smoothing multiquadric's 33 (docs/optimizers.md).
Why not always: on TetherNet-v0 (chaotic, start noise) the multiquadric variant lost about 9 m
of held-out de at q = 4 to the GP (docs/optimizers.md). Leave-one-out error over a grid of
smoothings that includes 0 tells the two cases apart: noiseless data select 0 (exact
interpolation), noisy data a positive smoothing. ``fit_surrogate(..., "auto")`` (the default)
uses the multiquadric when the selected smoothing is at most ``INTERPOLABLE`` and the GP with its
nugget otherwise. ``"loo"`` compares the two models' leave-one-out errors instead (an option: on
the noiseless 10-D Ellipsoid it mostly prefers the GP, whose minimiser is the worse one, because
it measures interpolation at the data, not extrapolation).

``SmoothingMultiquadric``: RBFBS's multiquadric in the paper's form (``optimizers.rbf``:
``s(u) = sum_i w_i sqrt(c^2 + ||u - u_i||^2) + mean(z)``, no tail, so with positive total
weight it extrapolates a bowl) with a ridge: ``(Phi - lambda c I) w = z - mean(z)``. The ridge
is subtracted because the multiquadric matrix is negative definite on zero-sum weights (one
positive eigenvalue), so ``-lambda`` moves the others away from zero. The leave-one-out
residual of point i is ``w_i / (A^-1)_ii`` (Rippa 1999; the mean held fixed), one inverse per
``lambda``; hand-written because scipy's ``RBFInterpolator`` gives no leave-one-out error and
insists on a polynomial tail. The GP's leave-one-out residual is the same formula on its kernel
matrix (the GLS mean held fixed).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cho_solve
from scipy.spatial.distance import cdist

from optimizers.gp_nugget import NuggetGP, warp_log_jacobian, warp_values

#: The multiquadric's smoothing grid, relative to the kernel's scale ``c`` (0 = interpolation).
SMOOTHING_GRID = (0.0, 1e-8, 1e-6, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)
SURROGATES = ("auto", "rbf", "gp", "loo", "noise")
#: The warps ``warp="auto"`` chooses between for the GP (the multiquadric keeps Yeo-Johnson)
AUTO_WARPS = ("none", "yeojohnson")
#: Warps of ``rbfbs-plus`` beyond ``gp_nugget.WARPS``, chosen on every fit (``fit_gp``)
CHOSEN_WARPS = ("auto", "noise")
#: The noise-to-spread ratio (``noise_ratio``) from which a GP's data count as noise-dominated
NOISY = 1.0
#: ``"auto"`` takes the multiquadric when its cross-validated smoothing is at most this (relative
#: to c): the data are interpolable as far as the design can tell
INTERPOLABLE = 1e-6


class SmoothingMultiquadric:
    """Multiquadric with a constant tail and the smoothing of least leave-one-out error.

    Parameters
    ----------
    U, y : arrays (n, d) and (n,)
        Points (unit box) and finite values.
    warp : str
        Output warp (``optimizers.gp_nugget.warp_values``).
    c : float, default 0.8
        Shape parameter (RBFBS's, unit box).
    """

    def __init__(self, U: np.ndarray, y: np.ndarray, warp: str = "yeojohnson", c: float = 0.8):
        self.U = np.asarray(U, dtype=float)
        n = len(self.U)
        if n < 3:
            raise ValueError(f"U: a smoothing multiquadric needs at least 3 points, got {n}")
        self.c = float(c)
        self.z = warp_values(y, warp)
        self.b = float(np.mean(self.z))
        Phi = np.sqrt(self.c**2 + cdist(self.U, self.U, "sqeuclidean"))
        rhs = self.z - self.b
        best: tuple[float, float, np.ndarray] | None = None
        for lam in SMOOTHING_GRID:
            # the ridge is subtracted: the multiquadric matrix is negative definite on the
            # weights of zero sum, so -lambda moves its eigenvalues away from 0
            A = Phi - lam * self.c * np.eye(n)
            try:
                Ainv = np.linalg.inv(A)
            except np.linalg.LinAlgError:
                continue
            sol = Ainv @ rhs
            diag = np.diag(Ainv)
            if not (np.all(np.isfinite(sol)) and np.all(np.abs(diag) > 1e-300)):
                continue
            loo = float(np.mean((sol / diag) ** 2))
            if np.isfinite(loo) and (best is None or loo < best[0]):
                best = (loo, lam, sol)
        if best is None:
            raise np.linalg.LinAlgError("no smoothing of the grid gave a finite fit")
        self.loo_mse, self.smoothing, self.w = best

    def predict(self, V: np.ndarray) -> np.ndarray:
        """The fitted surface (warped units) at ``V``."""
        V = np.asarray(V, dtype=float).reshape(-1, self.U.shape[1])
        return np.sqrt(self.c**2 + cdist(V, self.U, "sqeuclidean")) @ self.w + self.b


def gp_loo_mse(gp: NuggetGP) -> float:
    """Mean squared leave-one-out residual of a fitted ``NuggetGP`` (warped units)."""
    Kinv = cho_solve(gp._cho, np.eye(len(gp.z)))
    return float(np.mean((gp._alpha / np.diag(Kinv)) ** 2))


def noise_ratio(model: NuggetGP | SmoothingMultiquadric) -> float:
    """The GP's noise sd over the spread (sd) of its posterior mean at its data: at 1 or more
    the noise is as large as all the model can tell the points apart by. 0 for the
    multiquadric (chosen only when the data are interpolable)."""
    if not isinstance(model, NuggetGP):
        return 0.0
    spread = float(np.std(model.predict(model.U)))
    noise = float(np.sqrt(model.nugget * model.signal_var))
    return noise / spread if spread > 0 else float("inf")


def fit_gp(
    U: np.ndarray, y: np.ndarray, warp: str, start: tuple[float, float] | None = None
) -> NuggetGP:
    """The nugget GP under ``warp``. ``"auto"``: under no warp and under Yeo-Johnson, the one
    of higher leave-one-out log predictive density of the standardised values (each warp's
    density carried back by its Jacobian, ``warp_log_jacobian``). ``"noise"``: Yeo-Johnson,
    refitted without a warp when that fit is noise-dominated (``noise_ratio`` at least
    ``NOISY``): the exponent is then fitted to the noise's tails, not the function's shape."""
    if warp == "noise":
        gp = NuggetGP(U, y, warp="yeojohnson", start=start)
        if noise_ratio(gp) >= NOISY:
            gp = NuggetGP(U, y, warp="none", start=start)
        return gp
    if warp != "auto":
        return NuggetGP(U, y, warp=warp, start=start)
    best: tuple[float, NuggetGP] | None = None
    for w in AUTO_WARPS:
        gp = NuggetGP(U, y, warp=w, start=start)
        score = float(np.sum(gp.loo_log_density() + warp_log_jacobian(y, w)))
        if best is None or score > best[0]:
            best = (score, gp)
    assert best is not None
    return best[1]


def fit_surrogate(
    U: np.ndarray,
    y: np.ndarray,
    warp: str,
    surrogate: str = "auto",
    start: tuple[float, float] | None = None,
) -> tuple[NuggetGP | SmoothingMultiquadric, NuggetGP | None, str]:
    """``(model, gp, chosen)``: the model that predicts, the GP when one was fitted (its
    hyperparameters warm-start the next fit) and which model predicts (``"gp"`` or ``"rbf"``).

    ``"auto"``: the multiquadric when leave-one-out selects (near-)interpolation (smoothing at
    most ``INTERPOLABLE``), else the GP with its nugget; ``"noise"``: as ``"auto"``, and the
    (smoothing) multiquadric also when the GP is noise-dominated (``noise_ratio`` at least
    ``NOISY``: it sees nothing but noise, often with its lengthscale at a bound, where the
    multiquadric keeps the bowl's shape); ``"loo"``: the one of the two with the lower
    leave-one-out error; ``"rbf"``, ``"gp"``: that one."""
    if surrogate not in SURROGATES:
        raise ValueError(f"surrogate: expected one of {SURROGATES}, got {surrogate!r}")
    rbf: SmoothingMultiquadric | None = None
    rbf_warp = "yeojohnson" if warp in CHOSEN_WARPS else warp
    if surrogate != "gp" and len(U) >= 3:
        try:
            rbf = SmoothingMultiquadric(U, y, warp=rbf_warp)
        except np.linalg.LinAlgError:  # no smoothing of the grid solved: the GP instead
            rbf = None
    if rbf is not None and (
        surrogate == "rbf" or (surrogate in ("auto", "noise") and rbf.smoothing <= INTERPOLABLE)
    ):
        return rbf, None, "rbf"
    gp = fit_gp(U, y, warp, start)
    if surrogate == "loo" and rbf is not None and rbf.loo_mse < gp_loo_mse(gp):
        return rbf, gp, "rbf"
    if surrogate == "noise" and rbf is not None and noise_ratio(gp) >= NOISY:
        return rbf, gp, "rbf"
    return gp, gp, "gp"
