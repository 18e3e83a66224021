"""Tensile test: the vectorised band law against the simulator, each effect found on seeded
synthetic data, the null case, effects outside the library, model.json."""

import json

import numpy as np
import pytest

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import analyse
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize
from tethernet_gym.discrepancy.tensile_model import BandLaw, tensile_curve
from tethernet_gym.tensile import TensileConfig, run_tensile


@pytest.mark.parametrize(
    "cfg",
    [
        TensileConfig(),
        TensileConfig(n_stitches=5, a=1.0, Cs_Ns_per_m=50.0),
        TensileConfig(n_stitches=1, a=0.5, pull_speed_m_per_s=0.2, sample_rate_hz=1000.0),
    ],
)
def test_band_law_is_the_simulators(cfg):
    a, b = run_tensile(cfg).curve, tensile_curve(cfg)
    for col in a.columns:
        np.testing.assert_allclose(b[col], a[col], rtol=0, atol=1e-12)
    t = np.linspace(0, 40, 4001)
    L = 0.07 * (1 - np.cos(t / 6))  # loading, unloading, reloading: breaks stay broken
    a = run_tensile(cfg, elongation=L, time_s=t).curve
    b = tensile_curve(cfg, elongation=L, time_s=t)
    for col in a.columns:
        np.testing.assert_allclose(b[col], a[col], rtol=0, atol=1e-12)


def test_effects_change_the_law_as_documented():
    cfg = TensileConfig()
    base = tensile_curve(cfg)
    fric = tensile_curve(cfg, BandLaw(friction_N=1.0))
    diff = fric.force_N - base.force_N
    tearing = (base.elongation_m > cfg.L0_m) & (base.elongation_m < cfg.LN_m)
    assert np.allclose(diff[tearing], 1.0) and np.allclose(diff[base.elongation_m > cfg.LN_m], 0)
    hard = tensile_curve(cfg, BandLaw(hardening=0.5))
    assert hard.force_N.max() > base.force_N.max()
    assert np.allclose(hard.force_N[base.elongation_m < cfg.L0_m], 0)
    scat = tensile_curve(cfg, BandLaw(break_factors=tuple(np.full(16, 0.5))))
    assert scat.broken_stitches.iloc[-1] == 16 and scat.force_N.max() < base.force_N.max()


def _run(tmp_path, effects, params, noise, seed, hide=False):
    path = tmp_path / f"{'+'.join(effects) or 'none'}-{seed}.csv"
    truth = synthesize(
        SynthSpec(
            "tensile", resolve_effects("tensile", effects, params), noise, seed, hide_noise=hide
        ),
        path,
    )
    return truth, analyse(path)


@pytest.mark.parametrize(
    "effect, params",
    [
        ("stitch_friction", {"friction_N": 0.5}),
        ("stiffness_hardening", {"hardening": 0.2}),
        ("stitch_strength_scatter", {"break_scatter": 0.05}),
        ("extra_damping", {"extra_Cs_Ns_per_m": 60.0}),
    ],
)
@pytest.mark.parametrize("seed, noise", [(1, 0.05), (2, 0.2)])
def test_each_effect_is_found(tmp_path, effect, params, seed, noise):
    truth, res = _run(tmp_path, [effect], params, noise, seed, hide=seed == 2)
    js = res.summary()
    assert js["named_effect"] == effect
    (key,) = truth["parameters"][effect]
    assert js["parameters"][effect][key] == pytest.approx(truth["parameters"][effect][key], rel=0.2)
    assert js["rms_after"] <= 1.3 * js["noise_floor"]
    assert js["disagreement"] and not js["disagreement_after"]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_null_is_none(tmp_path, seed):
    _, res = _run(tmp_path, [], {}, 0.1, seed, hide=seed % 2 == 1)
    js = res.summary()
    assert js["named_effect"] == "none" and js["effects"] == [] and js["disagreement"] == []


@pytest.mark.parametrize("effect", ["load_cell_offset", "stick_slip", "load_cell_jump"])
def test_off_library_is_unexplained(tmp_path, effect):
    """Outside both tiers (sensor_gain and stitch_stiffness_error are now a Ks error:
    tests/test_discrepancy_parameters.py)."""
    _, res = _run(tmp_path, [effect], {}, 0.1, 5)
    assert res.summary()["named_effect"] == "unexplained"


def test_two_effects(tmp_path):
    truth, res = _run(tmp_path, ["stitch_friction", "stitch_strength_scatter"], {}, 0.1, 3)
    js = res.summary()
    assert set(js["effects"]) == {"stitch_friction", "stitch_strength_scatter"}
    assert js["named_effect"] in js["effects"]


def test_json_keys_report_and_model(tmp_path, capsys):
    csv = tmp_path / "run.csv"
    assert (
        main(
            [
                "synth",
                "--experiment",
                "tensile",
                "--effect",
                "stitch_friction",
                "--param",
                "friction_N=1.5",
                "--noise",
                "0.1",
                "--seed",
                "1",
                "--out",
                str(csv),
            ]
        )
        == 0
    )
    capsys.readouterr()
    out = tmp_path / "report"
    assert main(["discrepancy", str(csv), "--json", "--quiet", "--out", str(out)]) == 0
    js = json.loads(capsys.readouterr().out)
    for key in (
        "experiment",
        "effects",
        "named_effect",
        "parameters",
        "rms_before",
        "rms_after",
        "noise_floor",
        "candidates",
        "disagreement",
    ):
        assert key in js
    assert set(js["candidates"][0]) == {"effect", "parameters", "rms", "delta_bic"}
    assert set(js["disagreement"][0]) == {"channel", "start", "end", "peak_residual"}
    assert js["named_effect"] == "stitch_friction"
    for f in ("report.md", "model.json", "overlay.png", "residuals.png"):
        assert (out / f).is_file()
    model = load_model(out / "model.json")
    assert model.band_law().friction_N == pytest.approx(1.5, rel=0.02)
    assert main(["tensile", "--model", str(out / "model.json"), "--json"]) == 0
    corrected = json.loads(capsys.readouterr().out)
    assert main(["tensile", "--json"]) == 0
    nominal = json.loads(capsys.readouterr().out)
    # friction adds 1.5 N over the whole stroke
    assert corrected["mean_force_N"] - nominal["mean_force_N"] == pytest.approx(1.5, rel=0.02)
    assert main(["simulate", "--model", str(out / "model.json")]) == 2
    assert "tensile model" in capsys.readouterr().err
