"""Deployment: each effect found on a seeded ground test, the null case, an effect outside
the library, model.json through ``tethernet simulate --model``."""

import json

import numpy as np
import pytest

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import analyse
from tethernet_gym.discrepancy.deployment_problem import features
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize


def _run(tmp_path, effects, params, noise=0.01, seed=1, hide=False):
    path = tmp_path / f"{'+'.join(effects) or 'none'}-{seed}.csv"
    spec = SynthSpec(
        "deployment", resolve_effects("deployment", effects, params), noise, seed, hide_noise=hide
    )
    truth = synthesize(spec, path)
    return truth, analyse(path)


def _error(fit, truth):
    keys = sorted(truth)
    t = np.array([truth[k] for k in keys])
    return np.linalg.norm(np.array([fit[k] for k in keys]) - t) / np.linalg.norm(t)


@pytest.mark.parametrize(
    "effect, params, seed",
    [
        ("aero_drag", {"air_density_kg_per_m3": 0.5}, 1),
        ("gravity", {"g_x_m_per_s2": -3.0, "g_y_m_per_s2": 1.0, "g_z_m_per_s2": -1.0}, 2),
        ("launch_speed_loss", {"speed_loss_m_per_s": 1.0}, 3),
    ],
)
def test_each_effect_is_found(tmp_path, effect, params, seed):
    truth, res = _run(tmp_path, [effect], params, seed=seed, hide=seed == 2)
    js = res.summary()
    assert js["named_effect"] == effect
    assert _error(js["parameters"][effect], truth["parameters"][effect]) < 0.2
    assert js["rms_after"] <= 1.3 * js["noise_floor"]
    assert js["rms_after"] <= 0.5 * js["rms_before"]


def test_null_is_none(tmp_path):
    _, res = _run(tmp_path, [], {}, seed=4)
    js = res.summary()
    assert js["named_effect"] == "none" and js["disagreement"] == []
    # the analysis window is the opening phase: launch to the nominal w peak
    assert 0.3 < js["analysis_window"]["end"] < 1.5


def test_off_library_is_unexplained(tmp_path):
    """A tracking jump of pilot 2 by 5 cm at 0.6 s is outside both tiers: "unexplained",
    localised to pilot 2's x channel from about 0.6 s as a jump."""
    _, res = _run(tmp_path, ["tracking_jump"], {"jump_m": 0.05, "at_s": 0.6}, seed=5)
    js = res.summary()
    assert js["named_effect"] == "unexplained"
    u = js["unexplained"]
    assert u["channels"][0] == "p2_x_m" and u["shape"] == "jump"
    assert abs(u["window"]["start"] - 0.6) < 0.05


def test_features_are_symmetric_averages():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(5, 4, 3))
    f = features(P)
    np.testing.assert_allclose(f[:, :3], P.mean(axis=1))
    shifted = features(P + np.array([1.0, -2.0, 3.0]))
    np.testing.assert_allclose(shifted[:, 3], f[:, 3])  # radius ignores a uniform shift


@pytest.mark.slow
def test_ground_test_drag_and_gravity(tmp_path, capsys):
    """The README's second worked example, through the command line."""
    csv = tmp_path / "ground.csv"
    assert (
        main(
            [
                "synth",
                "--experiment",
                "deployment",
                "--effect",
                "aero_drag,gravity",
                "--param",
                "air_density_kg_per_m3=1.2",
                "--param",
                "g_y_m_per_s2=-9.81",
                "--noise",
                "0.01",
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
    assert set(js["effects"]) == {"aero_drag", "gravity"} and js["named_effect"] == "gravity"
    assert js["parameters"]["aero_drag"]["air_density_kg_per_m3"] == pytest.approx(1.2, rel=0.1)
    model = load_model(out / "model.json")
    assert model.overrides()["gravity_model"] == "uniform"
    assert main(["simulate", "--model", str(out / "model.json"), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["preset"] == "chen2019"
    assert main(["tensile", "--model", str(out / "model.json")]) == 2


def test_model_json_drives_simulate(tmp_path, capsys):
    from tethernet_gym.discrepancy.effects import EFFECTS
    from tethernet_gym.discrepancy.model import CorrectedModel
    from tethernet_gym.discrepancy.spec import ModelSpec, Term

    spec = ModelSpec((Term(EFFECTS["aero_drag"], {"air_density_kg_per_m3": 1.0}),))
    m = CorrectedModel("deployment", spec, preset="chen2019", design=[0.0] * 5)
    path = m.save(tmp_path / "model.json")
    assert main(["simulate", "--model", str(path), "--set", "t_max=0.5", "--json"]) == 0
    with_drag = json.loads(capsys.readouterr().out)
    assert main(["simulate", "--set", "t_max=0.5", "--json"]) == 0
    without = json.loads(capsys.readouterr().out)
    assert with_drag["flight_distance"] < without["flight_distance"]
    assert load_model(path).simulate(t_max=0.2).config.air_density == 1.0
