"""The EDB model, eqs. (1)-(5), against an independent implementation written here."""

import numpy as np
import pytest

from tethernet_gym.bands import BandGeometry
from tethernet_gym.tensile import TensileConfig, run_tensile


def reference_band_force(lengths, L0, LN, n, a, ks, cs=0.0, rate=0.0):
    """A straightforward reading of eqs. (1)-(5): loop over stitches, remember breaks."""
    lsmax = (LN - L0) / (a * (n - 1) + 1)
    broken = [False] * n
    out = []
    for L in lengths:
        f_total = 0.0
        for k in range(1, n + 1):
            l0k = L0 + (k - 1) * a * lsmax
            if broken[k - 1]:
                continue
            if L >= l0k + lsmax:
                broken[k - 1] = True
                continue
            if L > l0k:
                f_total += max(0.0, ks * (L - l0k) + cs * rate)
        out.append(f_total)
    return np.array(out)


def test_eq1_eq2_stitch_lengths():
    g = BandGeometry(0.0065, 0.1134, 16, 0.3)
    lsmax = (0.1134 - 0.0065) / (0.3 * 15 + 1)
    assert g.max_stitch_stretch == pytest.approx(lsmax, rel=1e-14)
    assert g.stitch_rest_lengths[0] == pytest.approx(0.0065)
    assert np.diff(g.stitch_rest_lengths) == pytest.approx(np.full(15, 0.3 * lsmax))
    # the last stitch breaks exactly at L_N
    assert g.stitch_break_lengths[-1] == pytest.approx(0.1134, rel=1e-12)


@pytest.mark.parametrize("n,a", [(16, 0.3), (10, 0.3), (5, 1.0), (1, 0.5), (7, 0.05)])
def test_quasi_static_force_matches_reference(n, a):
    cfg = TensileConfig(n_stitches=n, a=a, Cs_Ns_per_m=0.0, sample_rate_hz=2000.0)
    res = run_tensile(cfg)
    L = res.curve["elongation_m"].to_numpy()
    ref = reference_band_force(L, cfg.L0_m, cfg.LN_m, n, a, cfg.Ks_N_per_m)
    np.testing.assert_allclose(res.curve["force_N"].to_numpy(), ref, rtol=1e-12, atol=1e-12)
    assert res.summary["broken_stitches"] == n


def test_damping_term_adds_cs_times_rate_per_taut_stitch():
    slow = run_tensile(TensileConfig(pull_speed_m_per_s=1e-3, sample_rate_hz=1000))
    fast = run_tensile(TensileConfig(pull_speed_m_per_s=1e-1, sample_rate_hz=100000))
    L_probe = 0.05
    f_slow = np.interp(L_probe, slow.curve.elongation_m, slow.curve.force_N)
    f_fast = np.interp(L_probe, fast.curve.elongation_m, fast.curve.force_N)
    ref0 = reference_band_force([L_probe], 0.0065, 0.1134, 16, 0.3, 628.7, 0.923, 1e-3)[0]
    ref1 = reference_band_force([L_probe], 0.0065, 0.1134, 16, 0.3, 628.7, 0.923, 1e-1)[0]
    assert f_slow == pytest.approx(ref0, rel=2e-2)
    assert f_fast == pytest.approx(ref1, rel=2e-2)
    assert f_fast > f_slow


def test_paper_tensile_mean_force_is_the_quasi_static_value():
    """N_xi Ks lsmax^2 / (2 (LN - L0)) = 17.8 N with section III.B's values (not 4.82 N)."""
    s = run_tensile().summary
    lsmax = (0.1134 - 0.0065) / 5.5
    analytic = 16 * 628.7 * lsmax**2 / (2 * (0.1134 - 0.0065))
    assert analytic == pytest.approx(17.77, abs=0.01)
    assert s["mean_force_N"] == pytest.approx(analytic, rel=2e-3)
    assert s["energy_J"] == pytest.approx(0.5 * 16 * 628.7 * lsmax**2, rel=3e-3)
    assert s["broken_stitches"] == 16


def test_band_never_pushes_and_broken_stitches_stay_broken():
    t = np.linspace(0, 4, 4001)
    L = 0.06 + 0.05 * np.sin(2 * np.pi * t)  # stretch past breaks, then compress fast
    res = run_tensile(TensileConfig(), elongation=L, time_s=t)
    F = res.curve["force_N"].to_numpy()
    assert (F >= 0).all()
    broken = res.curve["broken_stitches"].to_numpy()
    assert (np.diff(broken) >= 0).all()
    # after the first peak (L = 0.11) every stitch with l0k + lsmax <= 0.11 is gone for good
    g = BandGeometry(0.0065, 0.1134, 16, 0.3)
    assert broken[-1] == int((g.stitch_break_lengths <= L.max() + 1e-12).sum())


@pytest.mark.parametrize(
    "bad",
    [
        dict(LN_m=0.005),
        dict(n_stitches=0),
        dict(a=0.0),
        dict(a=1.5),
        dict(Ks_N_per_m=-1.0),
        dict(L0_m=float("nan")),
    ],
)
def test_impossible_band_is_a_value_error(bad):
    with pytest.raises(ValueError):
        TensileConfig().replace(**bad)
