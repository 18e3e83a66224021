"""The sixth session's options of ``rbfbs-plus``: the noise-to-spread ratio and the region of a
noisy batch (``noise_threshold``, ``noise_region``), and the warp chosen by leave-one-out
likelihood (``warp="auto"``): each on a constructed case where a wrong rule fails."""

import numpy as np
import pytest
from scipy.stats import qmc

import optimizers
from optimizers.gp_nugget import NuggetGP, matern52, warp_log_jacobian, warp_values
from optimizers.rbfbs_plus import RBFBSPlus
from optimizers.rbfbs_plus_surrogate import fit_gp

BOUNDS = ([0.0] * 3, [1.0] * 3)


def _design(d: int, n: int, seed: int = 1) -> np.ndarray:
    return qmc.LatinHypercube(d=d, rng=np.random.default_rng(seed)).random(n)


def _bowl(U: np.ndarray) -> np.ndarray:
    return np.sum(np.arange(1, U.shape[1] + 1) * (U - 0.4) ** 2, axis=1)


def _pure_noise(X: np.ndarray) -> np.ndarray:
    """Values with no structure at all: a hash of the point (the same point, the same value)."""
    from benchmarks.functions import point_normals

    return point_normals(np.asarray(X, dtype=float))


def test_noise_ratio_is_small_on_a_smooth_bowl_and_large_on_pure_noise():
    """The ratio (noise sd / sd of the posterior mean at the data) separates the two: a ratio
    without the nugget, or with the spread of the data instead of the predictions, fails."""
    U = _design(3, 40)
    smooth = NuggetGP(U, _bowl(U) + 0.01 * np.random.default_rng(0).standard_normal(40))
    noise = NuggetGP(U, _pure_noise(U))
    assert RBFBSPlus.noise_ratio(smooth) < 0.2
    assert RBFBSPlus.noise_ratio(noise) > 1.0


def _run(fun, **kw):
    opt = optimizers.get("rbfbs-plus", bounds=BOUNDS, seed=3, batch_size=4, n0=8, **kw)
    optimizers.minimize(fun, BOUNDS, 40, optimizer=opt)
    return opt


def test_noisy_batches_pause_the_schedule():
    """On pure noise most batches after the start are noisy; across a noisy batch the side
    never changes (``"box"``: no failure halves it), while the default (no threshold) halves
    it on the same function."""
    box = _run(_pure_noise, noise_threshold=1.0, noise_region="box")
    noisy = np.array(box.noise_history) >= 1.0
    assert noisy.mean() > 0.5
    sides = np.array([box.length_init, *box.length_history])
    assert len(sides) == len(noisy) + 1
    np.testing.assert_array_equal(sides[1:][noisy], sides[:-1][noisy])
    default = _run(_pure_noise)
    assert min(default.length_history) < default.length_init


@pytest.mark.parametrize("region", ["box", "widen", "hold"])
def test_a_noisy_batchs_candidates_cover_the_region_of_its_rule(region):
    """Candidates of a noisy batch: the whole box (``"box"``), side ``length_max`` around the
    centre (``"widen"``), the trust region itself (``"hold"``); of a batch that is not noisy:
    the trust region, whatever the rule."""
    opt = RBFBSPlus(BOUNDS, seed=0, noise_threshold=1.0, noise_region=region, length_max=0.8)
    centre = np.full(3, 0.9)
    reach = {"box": (0.0, 1.0), "widen": (0.5, 1.0), "hold": (0.7, 1.0)}[region]
    for noisy, (lo, hi) in [(True, reach), (False, (0.7, 1.0))]:
        opt._noisy = noisy
        C = opt._candidates(centre)
        assert C.min() == pytest.approx(lo, abs=0.02) and C.max() <= hi + 1e-12
        assert C.min() >= lo - 1e-12


def test_hold_never_halves_the_side_across_a_noisy_batch():
    """``"hold"``: successes still double the side, a noisy failure does not halve it."""
    hold = _run(_pure_noise, noise_threshold=1.0, noise_region="hold")
    noisy = np.array(hold.noise_history) >= 1.0
    assert noisy.mean() > 0.5
    sides = np.array([hold.length_init, *hold.length_history])
    assert np.all(sides[1:][noisy] >= sides[:-1][noisy])


def test_smooth_function_is_never_noisy_and_runs_as_without_the_option():
    """On a noiseless bowl the ratio stays below 1, so the run is point for point the run
    without the option (the option changes nothing where the model resolves the data)."""
    a = _run(_bowl, noise_threshold=1.0)
    b = _run(_bowl)
    assert max(a.noise_history, default=0.0) < 1.0
    np.testing.assert_array_equal(a.X, b.X)


@pytest.mark.parametrize("kw", [dict(noise_threshold=1.0), dict(warp="auto")])
def test_same_seed_same_points(kw):
    a, b = _run(_pure_noise, **kw), _run(_pure_noise, **kw)
    np.testing.assert_array_equal(a.X, b.X)


def test_options_are_checked():
    with pytest.raises(ValueError, match="noise_threshold"):
        RBFBSPlus(BOUNDS, noise_threshold=0.0)
    with pytest.raises(ValueError, match="noise_region"):
        RBFBSPlus(BOUNDS, noise_region="shrink")
    with pytest.raises(ValueError, match="warp"):
        RBFBSPlus(BOUNDS, warp="log")


def test_yeo_johnson_log_jacobian_matches_finite_differences():
    """``warp_log_jacobian`` is log dz/du, u the standardised values (the transform's exponent
    held at its fitted value): checked against a central difference of the transform."""
    from scipy.stats import yeojohnson

    y = np.exp(np.random.default_rng(0).standard_normal(30))
    u = (y - y.mean()) / y.std()
    w, lam = yeojohnson(u)
    h = 1e-6

    def z(v):
        return (yeojohnson(v, lam) - w.mean()) / w.std()

    numeric = np.log((z(u + h) - z(u - h)) / (2 * h))
    np.testing.assert_allclose(warp_log_jacobian(y, "yeojohnson"), numeric, atol=1e-5)
    np.testing.assert_allclose(warp_values(y, "yeojohnson"), z(u), atol=1e-9)
    assert np.all(warp_log_jacobian(y, "none") == 0.0)


def test_gp_leave_one_out_density_matches_refitting():
    """The leave-one-out log density equals the Gaussian density of each value under the GP
    refitted without it (same hyperparameters, signal variance and GLS mean)."""
    U = _design(2, 20)
    gp = NuggetGP(U, _bowl(U) + 0.05 * np.random.default_rng(1).standard_normal(20), warp="none")
    R = np.sqrt(np.sum((U[:, None] - U[None]) ** 2, axis=-1))
    K = matern52(R, gp.lengthscale) + (gp.nugget + 1e-10) * np.eye(len(U))
    dens = []
    for i in range(len(U)):
        keep = np.arange(len(U)) != i
        Kk = K[np.ix_(keep, keep)]
        mu = gp.mean + K[i, keep] @ np.linalg.solve(Kk, gp.z[keep] - gp.mean)
        var = gp.signal_var * (K[i, i] - K[i, keep] @ np.linalg.solve(Kk, K[keep, i]))
        dens.append(-0.5 * np.log(2 * np.pi * var) - 0.5 * (gp.z[i] - mu) ** 2 / var)
    np.testing.assert_allclose(gp.loo_log_density(), dens, rtol=1e-5)


def test_auto_warp_takes_yeo_johnson_for_a_long_tail_and_none_for_a_plain_bowl():
    """Values exp(8 f) of a bowl (a long right tail) are better modelled after Yeo-Johnson;
    the bowl itself with small Gaussian noise is not helped by it, and the likelihood must say
    so through the Jacobian (a rule without it prefers the warp for both)."""
    U = _design(3, 40)
    f = _bowl(U)
    tail = fit_gp(U, np.exp(8.0 * f), "auto")
    assert tail.warp == "yeojohnson"
    plain = fit_gp(U, f + 0.05 * np.random.default_rng(2).standard_normal(40), "auto")
    assert plain.warp == "none"


def test_noise_surrogate_takes_the_multiquadric_only_when_the_gp_sees_noise():
    """``surrogate="noise"``: on pure noise the GP is noise-dominated and the smoothing
    multiquadric predicts (the GP is still returned, for the region's noise ratio); on a bowl
    with small noise the GP predicts and on the noiseless bowl the multiquadric, as with
    ``"auto"``."""
    from optimizers.rbfbs_plus_surrogate import SmoothingMultiquadric, fit_surrogate, noise_ratio

    U = _design(3, 40)
    model, gp, chosen = fit_surrogate(U, _pure_noise(U), "yeojohnson", "noise")
    assert chosen == "rbf" and isinstance(model, SmoothingMultiquadric)
    assert gp is not None and noise_ratio(gp) >= 1.0
    y = _bowl(U) + 0.01 * np.random.default_rng(0).standard_normal(40)
    model, gp, chosen = fit_surrogate(U, y, "yeojohnson", "noise")
    assert chosen == "gp" and model is gp
    assert fit_surrogate(U, y, "yeojohnson", "auto")[2] == "gp"
    # interpolable (noiseless) data: the multiquadric without a GP, as with "auto"
    U = _design(3, 30)  # the design on which "auto" interpolates (test_rbfbs_plus_surrogate)
    assert fit_surrogate(U, _bowl(U), "yeojohnson", "auto")[2] == "rbf"
    model, gp, chosen = fit_surrogate(U, _bowl(U), "yeojohnson", "noise")
    assert chosen == "rbf" and gp is None


def test_the_region_rule_reads_the_gp_when_the_multiquadric_predicts():
    """With ``surrogate="noise"`` on pure noise the model is the multiquadric (ratio 0), yet
    the batches are judged noisy: the ratio is the GP's."""
    opt = _run(_pure_noise, surrogate="noise", noise_threshold=1.0)
    assert "rbf" in opt.surrogate_history
    assert max(opt.noise_history) >= 1.0
