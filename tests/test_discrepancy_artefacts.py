"""The ambiguity rule: a correction that a measurement artefact (a gain, a delay) explains as
well is never named (tethernet_gym.discrepancy.artefacts)."""

from types import SimpleNamespace

import numpy as np
import pytest

from tethernet_gym.discrepancy import analyse
from tethernet_gym.discrepancy import artefacts as A
from tethernet_gym.discrepancy.selection import held_out_judge
from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize


class _Problem:
    """A stand-in for a fitting problem with unit white noise: a prediction ``y`` of the
    data at times ``t`` and optionally a held-out part (prediction, data) after them."""

    def __init__(self, t, y, data, hold=None):
        self.t, self.y, self.data, self.hold = t, y, data, hold
        self.noise = SimpleNamespace(rel_var=0.0)

    def artefact_parts(self, spec, base):
        n = self.t.size
        t, pred = self.t, self.y
        if self.hold is not None:
            t = np.concatenate([t, t + t[-1] + t[1]])
            pred = np.concatenate([pred, self.hold[0]])

        def residual(part, m):
            if part in ("fit", "holdout_fit"):
                return m[:n, 0] - self.data
            if self.hold is None:
                return None
            return m[n:, 0] - self.hold[1] if part == "holdout_test" else None

        return t, pred[:, None], float(self.t[-1] - self.t[0]), residual

    def scan(self, spec, base, raw=None):
        return []


def _rivals(pb):
    return A.fit_rivals(pb, None, None, held_out_judge(pb, None, None))


def _best(delta_bic):
    return SimpleNamespace(effect="parameter:Ks_N_per_m", delta_bic=delta_bic)


def _setup(seed=0, n=400):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    y = 50.0 * t * (1.0 + 0.3 * np.sin(7 * t))
    return rng, t, y


def test_a_gain_in_the_data_is_a_rival_of_a_correction_that_fits_as_well():
    """Data 2 % high: the gain rival's factor is 0.02 (to its standard error) and its
    delta_bic is the chi^2 it removes minus ln n (computed here by hand); a correction whose
    delta_bic is within the threshold of it gets the ambiguity. Fails if the rule ignored
    rivals (None), fitted the wrong sign, or used another penalty."""
    rng, t, y = _setup()
    data = 1.02 * y + rng.normal(size=t.size)
    pb = _Problem(t, y, data)
    rivals = {r.shape: r for r in _rivals(pb)}
    g = rivals["gain"]
    assert g.value == pytest.approx(0.02, abs=3 * g.stderr)
    r0 = y - data
    c = -(y @ r0) / (y @ y)
    want = float(((r0 + c * y) ** 2).sum() - (r0**2).sum() + np.log(t.size))
    assert g.delta_bic == pytest.approx(want, rel=1e-6)
    amb = A.rivals_of(_best(g.delta_bic + 5.0), _rivals(pb), 10.0, None)
    assert amb is not None and amb.rivals[0].shape == "gain"
    assert amb.to_json()["rivals"][0]["name"] == "measurement:gain"


def test_a_correction_that_beats_every_rival_by_the_threshold_is_not_ambiguous():
    """The same data, but the correction's delta_bic 10.5 below the best rival's: the data
    single it out (fails if the margin were not applied, i.e. any significant rival
    counted), while at 9.5 below it stays ambiguous (fails if the margin were wider)."""
    rng, t, y = _setup(1)
    pb = _Problem(t, y, 1.02 * y + rng.normal(size=t.size))
    best_rival = min(r.delta_bic for r in _rivals(pb))
    assert A.rivals_of(_best(best_rival - 10.5), _rivals(pb), 10.0, None) is None
    assert A.rivals_of(_best(best_rival - 9.5), _rivals(pb), 10.0, None) is not None


def test_no_rival_when_the_residual_is_not_a_measurement_artefact():
    """A residual orthogonal to y and dy/dt (a bump in the middle of the record) is not
    explained by a gain or a delay: no significant rival (fails if the delta_bic ignored
    the penalty or the columns were built from the data instead of the model)."""
    rng, t, y = _setup(2)
    bump = 3.0 * np.exp(-(((t - 0.5) / 0.05) ** 2))
    X = np.column_stack([y, np.gradient(y, t)])
    bump -= X @ np.linalg.lstsq(X, bump, rcond=None)[0]  # nothing along gain or delay
    pb = _Problem(t, y, y + bump + rng.normal(size=t.size))
    assert A.rivals_of(_best(-500.0), _rivals(pb), 10.0, None) is None


def test_a_rival_the_held_out_part_refutes_is_not_a_rival():
    """A gain fits the fitted part, but the held-out part holds no gain at all: fitted there
    with the factor from the fitted part, its chi^2 fails and the rival is dropped (fails
    if the held-out check were skipped), unless the correction fails there too (fails if a
    rival were judged more strictly than the correction); with a held-out part that also
    holds the gain it stays a rival."""
    rng, t, y = _setup(3)
    data = 1.05 * y + rng.normal(size=t.size)
    refuting = _Problem(t, y, data, hold=(y, y + rng.normal(size=t.size)))
    rivals = {r.shape: r for r in _rivals(refuting)}
    assert rivals["gain"].holdout_passed is False
    assert rivals["gain"].delta_bic < -100  # it fits the fitted part well
    best = _best(rivals["gain"].delta_bic + 5.0)
    assert A.rivals_of(best, list(rivals.values()), 10.0, True) is None
    # where the correction fails the held-out check too, the held-out part tells nothing apart
    assert A.rivals_of(best, list(rivals.values()), 10.0, False) is not None
    agreeing = _Problem(t, y, data, hold=(y, 1.05 * y + rng.normal(size=t.size)))
    rivals = {r.shape: r for r in _rivals(agreeing)}
    assert rivals["gain"].holdout_passed is True


def _run(tmp_path, effects, params, noise, seed):
    path = tmp_path / f"run-{seed}.csv"
    spec = SynthSpec("tensile", resolve_effects("tensile", effects, params), noise, seed)
    synthesize(spec, path)
    return analyse(path).summary()


def test_a_load_cell_gain_is_reported_as_a_group_with_a_stiffer_band(tmp_path):
    """A load cell reading 5 % high is, at one pull speed, the same data as stitches 5 %
    stiffer (Cs v is 5 mN per stitch). The rig's gain is a parameter candidate, so the honest
    answer is the group of the two, each with its +5 %, never Ks alone; the gain artefact is
    then no rival (the group holds it), so no ambiguity is left. Fails if the rig's gain
    were no candidate (the artefact rule then answers "unexplained") or the group were not
    formed (a confident Ks)."""
    js = _run(tmp_path, ["sensor_gain"], {"gain": 0.05}, 0.1, 5)
    name = js["named_effect"]
    assert set(name.split(":", 1)[1].split("+")) == {"Ks_N_per_m", "load_cell_gain"}, name
    assert js["ambiguity"] == [] and js["unexplained"] is None
    got = js["parameters"][name]
    assert got["load_cell_gain"] == pytest.approx(1.05, abs=0.005)
    assert got["Ks_N_per_m_relative_change"] == pytest.approx(0.05, abs=0.005)


def test_an_artefact_is_no_rival_of_a_group_that_holds_it():
    problem = SimpleNamespace(artefact_fields={"gain": "load_cell_gain"})
    assert A.represented(problem, ["Ks_N_per_m", "load_cell_gain"]) == {"gain"}
    assert A.represented(problem, ["Ks_N_per_m"]) == set()
    assert A.represented(SimpleNamespace(), ["load_cell_gain"]) == set()


def test_a_band_length_error_is_no_measurement_artefact(tmp_path):
    """LN 5 % short moves the stitches' force drops, which neither a gain nor a delay of the
    record does: named parameter:LN_m with no ambiguity (fails if the rule flagged every
    correction that a rival improves on at all)."""
    js = _run(tmp_path, ["parameter:LN_m"], {"factor": 0.95}, 0.1, 4)
    assert js["named_effect"] == "parameter:LN_m", js["ambiguity"]
    assert js["ambiguity"] == []


def test_the_must_show_table_counts_an_ambiguity_apart_from_a_name():
    """Two parameter cases, one named and one reported as an ambiguity listing the field:
    the strict row counts 1 of 2, the inclusive row 2 of 2; an off-tier case named wrongly
    at a small RMS is the confident wrong name the table must flag. Fails if an ambiguity
    were counted as a name, or a wrong name with a small rms passed."""
    import pandas as pd

    from studies.discrepancy_must_show import must_show

    nan = float("nan")
    base = {"max_parameter_error": nan, "value_error": nan, "parameter_named": False}
    base |= {"ambiguous_correction": "", "localised": False, "rms_after": 1.0, "noise_floor": 1.0}
    rows = [
        base | {"group": "parameter", "hidden": "parameter:Ks_N_per_m", "parameter_named": True}
        | {"named_effect": "parameter:Ks_N_per_m", "value_error": 0.01},
        base | {"group": "parameter", "hidden": "parameter:Ks_N_per_m", "parameter_named": True}
        | {"named_effect": "unexplained", "value_error": 0.01}
        | {"ambiguous_correction": "parameter:Ks_N_per_m"},
        base | {"group": "off_tier", "hidden": "camera_scale"}
        | {"named_effect": "parameter:launch_speed"},
    ]  # fmt: skip
    table = {label: (value, ok) for label, value, ok in must_show(pd.DataFrame(rows), {})}
    strict = table["parameter error: right field or group, value within 10 %"]
    incl = table["... counting an ambiguity that lists it (with its value) as right"]
    assert strict[0].startswith("50.0% (1 of 2") and not strict[1]
    assert incl[0].startswith("100.0% (2 of 2") and incl[1]
    wrong = table["... confident wrong name with rms_after <= 1.3 noise floor"]
    assert wrong == ("1 cases (bar 0)", False)


def test_a_rival_is_judged_again_on_the_completed_model(tmp_path):
    """Stitch friction with hardening: at the first round (hardening added, friction still
    missing) a gain is within the margin of the hardening; on the completed model (friction
    refitted, the gain on top of it) it is far worse, so no ambiguity is left and both
    effects are named. Fails without the second judgement (the pair is then "unexplained"
    with a false ambiguity, as it was before the fifth session)."""
    params = {"stitch_friction.friction_N": 0.5, "stiffness_hardening.hardening": 0.1}
    js = _run(tmp_path, ["stitch_friction", "stiffness_hardening"], params, 0.05, 402)
    assert js["ambiguity"] == []
    assert sorted(js["effects"]) == ["stiffness_hardening", "stitch_friction"]
    assert js["named_effect"] != "unexplained"
    assert js["parameters"]["stitch_friction"]["friction_N"] == pytest.approx(0.5, rel=0.05)


def test_the_second_judgement_needs_a_fixed_metric():
    """A problem whose metric is its base ensemble's (the deployment) keeps its round's
    judgement: rejudge leaves the ambiguities alone without fitting anything."""
    amb = {0: A.Ambiguity("x", -50.0, [A.Rival("gain", 0.1, 0.01, -60.0)])}
    A.rejudge(SimpleNamespace(), None, None, amb, None, None)
    assert list(amb) == [0] and amb[0].rivals[0].shape == "gain"
