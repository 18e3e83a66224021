"""The second tier (nominal parameters), identifiability groups and the localisation of what
stays unexplained, on seeded synthetic data whose truth is known."""

import json

import numpy as np
import pytest

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import analyse
from tethernet_gym.discrepancy import identifiability as I
from tethernet_gym.discrepancy.fitting import Fit
from tethernet_gym.discrepancy.localisation import _fit_shape
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.discrepancy.parameters import parameter_effect
from tethernet_gym.discrepancy.selection import Candidate
from tethernet_gym.discrepancy.spec import ModelSpec, Term
from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize
from tethernet_gym.tensile import TensileConfig, run_tensile


def _run(tmp_path, experiment, effects, params, noise, seed):
    path = tmp_path / f"{'+'.join(effects) or 'none'}-{seed}.csv".replace(":", "_")
    spec = SynthSpec(experiment, resolve_effects(experiment, effects, params), noise, seed)
    truth = synthesize(spec, path)
    return truth, analyse(path), path


GAIN_GROUP = {"Ks_N_per_m", "load_cell_gain"}


@pytest.mark.parametrize(
    "field, factor",
    [
        ("Ks_N_per_m", 1.15),
        ("Ks_N_per_m", 0.9),
        ("load_cell_gain", 1.08),
        ("a", 1.2),
        ("LN_m", 0.95),
    ],
)
def test_tensile_parameter_error_is_named_with_its_value(tmp_path, field, factor):
    """A wrong band constant hidden by synth is named parameter:FIELD with the true value
    (within 10 %, here far closer); fails if the tier is skipped (the library alone says
    "unexplained") or if the fit reports the nominal. A stiffness error is, at one pull
    speed, the same data as an error of the rig's load-cell gain: either is named as the
    group of the two with their correlation (-1: the data see only their product), never as
    one confident name, and no measurement artefact is left as a rival of the group."""
    truth, res, _ = _run(tmp_path, "tensile", [f"parameter:{field}"], {"factor": factor}, 0.1, 4)
    js = res.summary()
    name = js["effects"][0]
    assert js["named_effect"] == name and js["unexplained"] is None, js["ambiguity"]
    if field in GAIN_GROUP:
        assert set(name.split(":", 1)[1].split("+")) == GAIN_GROUP, name
        (group,) = js["identifiability"]
        assert group["group"] == name and group["correlation"][0][1] < -0.999
        assert js["ambiguity"] == []
    else:
        assert name == f"parameter:{field}"
    true_value = truth["parameters"][f"parameter:{field}"][field]
    assert true_value == pytest.approx(factor * getattr(TensileConfig(), field))
    got = js["parameters"][name]
    assert abs(got[field] - true_value) / true_value < 0.02
    assert got[f"{field}_relative_change"] == pytest.approx(factor - 1.0, abs=0.02)
    assert got[f"{field}_stderr"] > 0
    assert js["tier"] == "parameter" and js["library_stage"]["explained"] is False
    assert js["check_after"]["holdout"]["passed"]  # the interleaved held-out blocks


def test_model_json_applies_the_correction_to_tensile(tmp_path):
    """model.json carries the correction the group applies (Ks or the load-cell gain); the
    model's tensile test equals the simulator's run_tensile with the true Ks (an independent
    implementation) to the fit's precision either way."""
    truth, res, _ = _run(tmp_path, "tensile", ["parameter:Ks_N_per_m"], {"factor": 1.2}, 0.05, 2)
    res.write(tmp_path / "out")
    model = load_model(tmp_path / "out" / "model.json")
    js = res.summary()
    (group,) = js["identifiability"]
    applied = group["applied_in_model"]
    assert applied in GAIN_GROUP
    fitted = js["parameters"][group["group"]][applied]
    assert getattr(model.config(), applied) == pytest.approx(fitted)
    ours = model.tensile().curve["force_N"].to_numpy()
    true_ks = truth["parameters"]["parameter:Ks_N_per_m"]["Ks_N_per_m"]
    ref = run_tensile(TensileConfig(Ks_N_per_m=true_ks)).curve["force_N"].to_numpy()
    assert np.max(np.abs(ours - ref)) < 0.01 * np.max(ref)


def test_load_cell_gain_scales_the_recorded_force():
    """The rig's gain multiplies what the load cell records, in the simulator and in the
    discrepancy workflow's band law alike (and 1 changes nothing, bit for bit)."""
    from tethernet_gym.discrepancy.tensile_model import tensile_curve

    base = run_tensile(TensileConfig()).curve
    high = run_tensile(TensileConfig(load_cell_gain=1.25)).curve
    np.testing.assert_array_equal(high.force_N, 1.25 * base.force_N)
    np.testing.assert_array_equal(high.elastic_energy_J, base.elastic_energy_J)
    law = tensile_curve(TensileConfig(load_cell_gain=1.25))
    np.testing.assert_allclose(law.force_N, high.force_N, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="load_cell_gain=0.0: must be positive"):
        TensileConfig(load_cell_gain=0.0)


def test_unexplained_jump_is_localised(tmp_path):
    """A load-cell zero jumping by 0.5 N at 12 s is outside both tiers: "unexplained", the
    block says force_N, from about 12 s, a jump of about 0.5 N. Fails if localisation
    reads the corrected model (whose friction absorbs part of it) or misplaces t0."""
    _, res, _ = _run(tmp_path, "tensile", ["load_cell_jump"], {"jump_N": 0.5, "at_s": 12.0}, 0.1, 5)
    js = res.summary()
    assert js["named_effect"] == "unexplained"
    u = js["unexplained"]
    assert u["channels"] == ["force_N"] and u["shape"] == "jump"
    assert abs(u["size"]["t0"] - 12.0) < 0.3 and abs(u["window"]["start"] - 12.0) < 0.5
    assert u["size"]["jump_N"] == pytest.approx(0.5, rel=0.2)


def test_unexplained_offset_is_constant(tmp_path):
    _, res, _ = _run(tmp_path, "tensile", ["load_cell_offset"], {"offset_N": 0.5}, 0.1, 5)
    u = res.summary()["unexplained"]
    assert u["shape"] == "constant" and u["size"]["offset_N"] == pytest.approx(0.5, rel=0.1)


@pytest.mark.parametrize(
    "shape, make",
    [
        ("constant", lambda t, y: 0.3 + 0 * t),
        ("jump", lambda t, y: np.where(t >= 0.6, -0.4, 0.0)),
        ("drift", lambda t, y: np.where(t >= 0.3, 2.0 * (t - 0.3), 0.0)),
        ("delay", lambda t, y: -0.01 * np.gradient(y, t)),
        ("gain", lambda t, y: 0.05 * y),
    ],
)
def test_shapes_are_told_apart(shape, make):
    """Each template, plus noise, is classified as itself (a misclassification fails)."""
    t = np.linspace(0, 1, 400)
    y = 3 * np.sin(2 * np.pi * 1.3 * t) + 5 * t
    r = make(t, y) + np.random.default_rng(0).normal(0, 0.01, t.size)
    best = _fit_shape(t, r, np.full(t.size, 0.01), y)
    assert best["shape"] == shape


def _fake(field, column, delta_bic):
    eff = parameter_effect("tensile", field, 1.0)
    fit = Fit(ModelSpec((Term(eff, {field: 1.1}),)), 0.0, 1, 100)
    fit.jacobian = np.asarray(column)[:, None]
    return Candidate(eff.name, fit, delta_bic, 0.0)


def test_group_of_indistinguishable_parameters_and_its_correlation():
    """Two candidates within the margin form a group whose correlation is -cos of the angle
    between their sensitivities (the joint linearised fit's, computed by hand here); a third
    far behind stays out; a clear winner is not grouped."""
    rng = np.random.default_rng(1)
    a = rng.normal(size=200)
    b = a + 0.1 * rng.normal(size=200)
    c = rng.normal(size=200)
    A, B, C = _fake("Ks_N_per_m", a, -500.0), _fake("L0_m", b, -495.0), _fake("a", c, -100.0)
    g = I.group_of(A, [A, B, C], 10.0)
    assert g.name == "parameter:Ks_N_per_m+L0_m"
    cos = a @ b / np.linalg.norm(a) / np.linalg.norm(b)
    assert g.correlation[0, 1] == pytest.approx(-cos, rel=1e-9)
    assert I.group_of(A, [A, C], 10.0) is None


def test_synth_cli_hides_a_parameter_error_and_rejects_unknown_fields(tmp_path, capsys):
    out = tmp_path / "run.csv"
    argv = ["synth", "--experiment", "tensile", "--noise", "0.1", "--seed", "1"]
    assert main(argv + ["--effect", "parameter:a", "--param", "value=0.36", "--out", str(out)]) == 0
    truth = json.loads(out.with_suffix(".truth.json").read_text())
    assert truth["parameters"] == {"parameter:a": {"a": 0.36}}
    assert "0.36" not in out.with_suffix(".json").read_text()  # the sidecar keeps the nominal
    code = main(argv + ["--effect", "parameter:pilot_mass", "--out", str(out)])
    assert code == 2 and "parameter:FIELD" in capsys.readouterr().err


@pytest.mark.slow
def test_deployment_launch_angle_error_is_named(tmp_path):
    """Pilots launched 3 degrees wide (outside the effect library, the old off-library
    test) are now named parameter:launch_angle_deg with the angle within 10 %."""
    truth, res, _ = _run(
        tmp_path, "deployment", ["parameter:launch_angle_deg"], {"value": 48.0}, 0.01, 5
    )
    js = res.summary()
    assert js["named_effect"] == "parameter:launch_angle_deg", js["effects"]
    got = js["parameters"]["parameter:launch_angle_deg"]["launch_angle_deg"]
    assert abs(got - 48.0) / 48.0 < 0.1


def test_deployment_model_json_carries_the_correction(tmp_path, capsys):
    """A corrected pilot mass is an override of the model (what ``tethernet simulate
    --model`` runs), survives the file round trip, and the CLI's simulate reads it: fails if
    the parameter term were dropped or applied to the wrong field."""
    from tethernet_gym.discrepancy.model import CorrectedModel

    eff = parameter_effect("deployment", "pilot_mass", 0.41)
    spec = ModelSpec((Term(eff, {"pilot_mass": 0.328}),))
    model = CorrectedModel("deployment", spec, preset="chen2019", design=[0.0] * 5)
    assert model.overrides()["pilot_mass"] == 0.328
    path = model.save(tmp_path / "model.json")
    again = load_model(path)
    assert again.overrides() == model.overrides()
    assert again.spec.terms[0].effect.nominal == 0.41
    assert main(["simulate", "--model", str(path), "--set", "t_max=0.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["t_end"] == pytest.approx(0.05, abs=1e-3)


def test_a_groups_twin_takes_no_later_round(tmp_path):
    """Once Ks and the load-cell gain are one group, the twin is not tried again, nor does it
    take one of the few places a screened round keeps: a load-cell jump's second round then
    tries the band's lag ``a`` (the sixth strongest alone), which the twin pushed out. Fails
    if group members stay in the pool (the second round lacks ``a`` and adds friction and
    hardening instead)."""
    _, res, _ = _run(tmp_path, "tensile", ["load_cell_jump"], {"jump_N": 0.5, "at_s": 12.0}, 0.1, 2)
    js = res.summary()
    (group,) = js["identifiability"]
    later = [c["effect"] for step in js["steps"][1:] for c in step]
    assert not {f"parameter:{f}" for f in group["fields"]} & set(later), later
    assert "parameter:a" in [c["effect"] for c in js["steps"][1]]
    # the group's applied member is reported as the completed model (model.json) has it,
    # refitted with a, not as its first-round fit
    res.write(tmp_path / "out")
    applied = group["applied_in_model"]
    model = load_model(tmp_path / "out" / "model.json")
    assert js["parameters"][group["group"]][applied] == getattr(model.config(), applied)


def test_a_tensile_later_round_tries_every_candidate_that_helped(tmp_path):
    """A tensile fit is cheap, so the second tier's later rounds keep every candidate that
    improved the fit alone (the deployment keeps five): fails with a cap (LN_m then never
    met stitch friction)."""
    from tethernet_gym.discrepancy.selection import PARAMETER_THRESHOLD

    _, res, _ = _run(tmp_path, "tensile", ["load_cell_jump"], {"jump_N": 0.5, "at_s": 12.0}, 0.1, 2)
    js = res.summary()
    first, second = js["steps"][0], js["steps"][1]
    (group,) = js["identifiability"]
    taken = {f"parameter:{f}" for f in group["fields"]}
    helped = {c["effect"] for c in first if c["delta_bic"] < -PARAMETER_THRESHOLD["tensile"]}
    assert len(helped - taken) > 5
    assert {c["effect"] for c in second} == helped - taken


def test_net_mass_is_a_candidate_only_when_it_weighs_something():
    from tethernet_gym.discrepancy.parameters import candidates
    from tethernet_gym.presets import resolve_config

    every = resolve_config("chen2019", {})  # all three line densities given
    names = {c.name for c in candidates("deployment", every)}
    assert "parameter:net_mass" not in names and "parameter:pilot_mass" in names
    shared = every.replace(thread_linear_density=0.0)
    assert "parameter:net_mass" in {c.name for c in candidates("deployment", shared)}


def test_a_group_is_judged_again_on_the_completed_model(tmp_path):
    """Ks 15 % high with stitch friction: at the first round friction is still missing and
    its misfit keeps Ks and the load-cell gain more than the margin apart, so one of them
    alone would be named; on the completed model (friction added) they are one group again.
    Fails without the second judgement (``parameter:load_cell_gain`` named alone, a wrong
    field)."""
    params = {"parameter:Ks_N_per_m.factor": 1.15, "stitch_friction.friction_N": 1.0}
    _, res, _ = _run(
        tmp_path, "tensile", ["parameter:Ks_N_per_m", "stitch_friction"], params, 0.05, 601
    )
    js = res.summary()
    groups = [g for g in js["identifiability"] if set(g["fields"]) == GAIN_GROUP]
    assert len(groups) == 1, js["effects"]
    assert groups[0]["group"] in js["effects"] and "stitch_friction" in js["effects"]
    ks = js["parameters"][groups[0]["group"]]["Ks_N_per_m"]
    assert ks == pytest.approx(1.15 * TensileConfig().Ks_N_per_m, rel=0.02)
