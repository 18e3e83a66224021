"""The surrogate of ``rbfbs-plus`` (``optimizers.rbfbs_plus_surrogate``): Rippa's leave-one-out
formula against refitting without each point, the smoothing chosen on noiseless and noisy data,
and the effect on the search of a noiseless bowl."""

import numpy as np
import pytest
from scipy.stats import qmc

from benchmarks.functions import get_function
from optimizers.gp_nugget import NuggetGP, warp_values
from optimizers.rbfbs_plus import RBFBSPlus
from optimizers.rbfbs_plus_surrogate import (
    SmoothingMultiquadric,
    fit_surrogate,
    gp_loo_mse,
)


def _design(d: int, n: int, seed: int = 1) -> np.ndarray:
    return qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)


def _bowl(U: np.ndarray) -> np.ndarray:
    return np.sum(np.arange(1, U.shape[1] + 1) * (U - 0.4) ** 2, axis=1)


def test_leave_one_out_error_matches_refitting_without_each_point():
    """The multiquadric's leave-one-out error (``w_i / (A^-1)_ii``) equals the error of
    refitting at the chosen smoothing without point i (mean held fixed) and predicting it; a
    wrong diagonal, sign of the ridge or index would break the equality."""
    U = _design(3, 25)
    y = _bowl(U) + 0.05 * np.random.default_rng(2).standard_normal(25)
    m = SmoothingMultiquadric(U, y, warp="none")
    z, lam = warp_values(y, "none"), m.smoothing * m.c
    Phi = np.sqrt(m.c**2 + np.sum((U[:, None] - U[None]) ** 2, axis=-1))
    errors = []
    for i in range(len(U)):
        keep = np.arange(len(U)) != i
        w = np.linalg.solve(Phi[np.ix_(keep, keep)] - lam * np.eye(keep.sum()), z[keep] - m.b)
        errors.append(z[i] - (Phi[i, keep] @ w + m.b))
    assert m.loo_mse == pytest.approx(np.mean(np.square(errors)), rel=1e-6)


def test_gp_leave_one_out_matches_refitting_at_fixed_hyperparameters():
    """The GP's leave-one-out error equals refitting at the same hyperparameters and GLS mean
    without each point (a missing signal variance or a wrong inverse would break it)."""
    U = _design(2, 20)
    y = _bowl(U)
    gp = NuggetGP(U, y, warp="none")
    R = np.sqrt(np.sum((U[:, None] - U[None]) ** 2, axis=-1))
    from optimizers.gp_nugget import matern52

    K = matern52(R, gp.lengthscale) + (gp.nugget + 1e-10) * np.eye(len(U))
    errors = []
    for i in range(len(U)):
        keep = np.arange(len(U)) != i
        a = np.linalg.solve(K[np.ix_(keep, keep)], gp.z[keep] - gp.mean)
        errors.append(gp.z[i] - (gp.mean + K[i, keep] @ a))
    assert gp_loo_mse(gp) == pytest.approx(np.mean(np.square(errors)), rel=1e-4)


def test_smoothing_is_zero_on_noiseless_data_and_positive_on_noisy_data():
    """On a noiseless quadratic the cross-validated smoothing is 0 (the model interpolates the
    data); with noise of 20 % of the values' spread it is positive and the model no longer
    reproduces the observations. A grid without 0, or a criterion that ignored the noise, fails
    one of the two."""
    U = _design(3, 30)
    f = _bowl(U)
    clean = SmoothingMultiquadric(U, f)
    assert clean.smoothing == 0.0
    np.testing.assert_allclose(clean.predict(U), warp_values(f, "yeojohnson"), atol=1e-6)
    y = f + 0.2 * np.std(f) * np.random.default_rng(1).standard_normal(len(f))
    noisy = SmoothingMultiquadric(U, y)
    assert noisy.smoothing > 0.0
    assert np.max(np.abs(noisy.predict(U) - warp_values(y, "yeojohnson"))) > 0.05


def test_auto_interpolates_noiseless_data_and_smooths_noisy_data_with_the_gp():
    """The default choice: the multiquadric on a noiseless quadratic (selected smoothing 0), the
    nugget GP on the same points with noise of 20 % of the spread (positive smoothing). A rule
    that ignored the cross-validation, or a grid without 0, fails one of the two."""
    U = _design(3, 30)
    f = _bowl(U)
    model, gp, chosen = fit_surrogate(U, f, "yeojohnson", "auto")
    assert chosen == "rbf" and isinstance(model, SmoothingMultiquadric) and gp is None
    y = f + 0.2 * np.std(f) * np.random.default_rng(1).standard_normal(len(f))
    model, gp, chosen = fit_surrogate(U, y, "yeojohnson", "auto")
    assert chosen == "gp" and isinstance(model, NuggetGP) and gp is model


def test_multiquadric_minimiser_beats_the_gp_mean_on_a_sparse_bowl():
    """The reason for the default: on the noiseless 10-D Ellipsoid sampled by 30 Latin
    hypercube points, the minimiser of the smoothing multiquadric (from the best-predicted
    point, L-BFGS-B) has a lower true value than the GP mean's, whose constant mean keeps its
    minimum next to the data (median of 4 designs)."""
    from scipy.optimize import minimize

    fn = get_function("ellipsoid-10d")
    lo, hi = fn.bounds
    out: dict[str, list[float]] = {"rbf": [], "gp": []}
    for seed in range(4):
        U = _design(10, 30, seed)
        y = fn(lo + U * (hi - lo))
        for kind in out:
            model, _, chosen = fit_surrogate(U, y, "yeojohnson", kind)
            assert chosen == kind
            x0 = U[int(np.argmin(model.predict(U)))]
            res = minimize(
                lambda u, m=model: float(m.predict(u[None])[0]),
                x0,
                method="L-BFGS-B",
                bounds=[(0.0, 1.0)] * 10,
            )
            out[kind].append(float(fn(lo + res.x * (hi - lo))[0]))
    assert np.median(out["rbf"]) < 0.5 * np.median(out["gp"])


def _run(surrogate: str, seed: int, fname: str = "ellipsoid-10d", q: int = 4) -> float:
    fn = get_function(fname)
    clean = get_function(fname.replace("noisy-", ""))
    opt = RBFBSPlus(fn.bounds, seed=seed, batch_size=q, surrogate=surrogate)
    while len(opt.y) < 50:
        X = opt.ask()[: 50 - len(opt.y)]
        opt.tell(X, fn(X))
    return float(clean(opt.recommend().x[None])[0])


@pytest.mark.slow
def test_default_surrogate_improves_on_the_gp_on_the_noiseless_10d_ellipsoid():
    """At 50 evaluations and q = 4 on the noiseless 10-D Ellipsoid the default (``"auto"``: the
    smoothing multiquadric on these interpolable data) recommends a better point than the GP
    variant, median of 10 seeds (the seed-to-seed spread is a factor 3, so fewer seeds cannot
    tell; about 40 s)."""
    rbf = np.median([_run("auto", s) for s in range(10)])
    gp = np.median([_run("gp", s) for s in range(10)])
    assert rbf < gp


def test_surrogate_option_is_checked():
    with pytest.raises(ValueError, match="surrogate"):
        RBFBSPlus(([0.0], [1.0]), surrogate="kriging")
