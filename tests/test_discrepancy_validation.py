"""Bad input to the discrepancy workflow (issue 16): each case once gave a traceback, a
silent wrong result or a misleading message; now one line naming the file and the field,
exit status 2. Each test fails on the code before its fix (the failure named in its
docstring)."""

import json

import numpy as np
import pandas as pd
import pytest

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import DataError, ModelFileError, limits
from tethernet_gym.discrepancy import data as D
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.discrepancy.synth import SynthSpec, synthesize


@pytest.fixture(scope="module")
def tensile(tmp_path_factory):
    path = tmp_path_factory.mktemp("tensile") / "run.csv"
    synthesize(SynthSpec("tensile", [], 0.1, 1), path)
    return path


@pytest.fixture(scope="module")
def deployment(tmp_path_factory):
    path = tmp_path_factory.mktemp("deployment") / "run.csv"
    synthesize(SynthSpec("deployment", [], 0.01, 1, duration_s=0.5), path)
    return path


def _copy(src, dst_dir, sidecar=None, frame=None):
    dst = dst_dir / "case.csv"
    (frame if frame is not None else pd.read_csv(src)).to_csv(dst, index=False)
    side = sidecar if sidecar is not None else json.loads(src.with_suffix(".json").read_text())
    dst.with_suffix(".json").write_text(json.dumps(side) if isinstance(side, dict) else side)
    return dst


def _model(tmp_path, payload):
    p = tmp_path / "model.json"
    p.write_text(json.dumps(payload) if not isinstance(payload, (str, bytes)) else "")
    if isinstance(payload, bytes):
        p.write_bytes(payload)
    return p


DEPLOY_MODEL = {
    "format": "tethernet-model",
    "version": 1,
    "experiment": "deployment",
    "preset": "chen2019",
    "design": [0, 0, 0, 0, 0],
    "effects": [],
}
TENSILE_MODEL = {"format": "tethernet-model", "version": 1, "experiment": "tensile"}


def test_design_as_a_string_is_refused(tmp_path):
    """Before: list("12345") simulated the design [1, 2, 3, 4, 5]."""
    with pytest.raises(ModelFileError, match=r"design='12345'"):
        load_model(_model(tmp_path, {**DEPLOY_MODEL, "design": "12345"}))


@pytest.mark.parametrize("value", [float("nan"), -100.0, "1.0", True])
def test_effect_values_are_validated(tmp_path, value):
    """Before: friction_N NaN gave mean_force_N null, -100 a negative mean force."""
    effects = [{"name": "stitch_friction", "parameters": {"friction_N": value}}]
    path = _model(tmp_path, {**TENSILE_MODEL, "effects": effects})
    with pytest.raises(ModelFileError, match=r"stitch_friction\.friction_N"):
        load_model(path)


@pytest.mark.parametrize(
    "key, value", [("effects", "abc"), ("config", [1]), ("source", 3), ("config", {"Ks": 1})]
)
def test_fields_of_the_wrong_type_name_the_field(tmp_path, key, value):
    """Before: AttributeError/TypeError tracebacks (exit 1) for a string or list."""
    with pytest.raises(ModelFileError, match=key):
        load_model(_model(tmp_path, {**TENSILE_MODEL, key: value}))


def test_model_dir_and_non_utf8_and_nesting(tmp_path):
    """Before: IsADirectoryError and UnicodeDecodeError tracebacks, RecursionError."""
    with pytest.raises(ModelFileError, match="is a directory"):
        load_model(tmp_path)
    with pytest.raises(ModelFileError, match="not UTF-8"):
        load_model(_model(tmp_path, b'{"format": "\xff\xfe"}'))
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ModelFileError, match="nested deeper"):
        load_model(deep)


def test_messages_name_the_real_path(tmp_path):
    """Before: "model.json: experiment='tensile' ..." whatever the file was called."""
    p = tmp_path / "fitted-band.json"
    p.write_text(json.dumps(TENSILE_MODEL))
    with pytest.raises(ModelFileError, match="fitted-band.json"):
        load_model(p).simulate()


def test_model_overrides_that_would_hang_are_refused(tmp_path):
    """Before: nominal_overrides dt=1e-9 ran 2e10 steps (hours)."""
    payload = {**DEPLOY_MODEL, "nominal_overrides": {"dt": 1e-9}}
    with pytest.raises(ModelFileError, match="dt=1e-09"):
        load_model(_model(tmp_path, payload))


def test_cli_exit_2_for_a_bad_model(tmp_path, capsys):
    assert main(["tensile", "--model", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_deeply_nested_and_non_utf8_sidecars(tmp_path, tensile):
    """Before: RecursionError (exit 1) and UnicodeDecodeError tracebacks."""
    with pytest.raises(DataError, match="nested deeper"):
        D.load(_copy(tensile, tmp_path, sidecar='{"a": ' + "[" * 50_000 + "]" * 50_000 + "}"))
    p = _copy(tensile, tmp_path)
    p.with_suffix(".json").write_bytes(b'{"experiment": "tensile\xff"}')
    with pytest.raises(DataError, match="not UTF-8"):
        D.load(p)


def test_huge_band_constant_is_refused(tmp_path, tensile):
    """Before: "array must not contain infs or NaNs" from deep inside the fit."""
    side = json.loads(tensile.with_suffix(".json").read_text())
    side["band"]["Ks_N_per_m"] = 1e300
    with pytest.raises(DataError, match=r"band\.Ks_N_per_m=1e\+300"):
        D.load(_copy(tensile, tmp_path, sidecar=side))


def test_time_in_milliseconds_is_hinted_as_such(tmp_path, tensile):
    """Before: the hint said "elongation_m in mm?" for a time column in ms."""
    frame = pd.read_csv(tensile)
    frame["time_s"] *= 1000.0
    side = json.loads(tensile.with_suffix(".json").read_text())
    side.pop("sample_rate_hz")
    with pytest.raises(DataError, match="time_s in milliseconds") as exc:
        D.load(_copy(tensile, tmp_path, sidecar=side, frame=frame))
    assert "in mm" not in str(exc.value)


def test_sidecar_overrides_that_would_hang_are_refused(tmp_path, deployment):
    """Before: a sidecar's overrides dt=1e-9 hung the analysis."""
    side = json.loads(deployment.with_suffix(".json").read_text())
    side["overrides"] = {"dt": 1e-9}
    with pytest.raises(DataError, match=r"overrides: dt=1e-09"):
        D.load(_copy(deployment, tmp_path, sidecar=side))


def test_long_records_are_thinned_with_the_cost_stated(tmp_path, tensile, monkeypatch):
    """A record beyond MAX_SAMPLES is thinned to every k-th sample and says so; the
    analysis still finds no effect in null data (thinning keeps the noise white). Before:
    a 10^6-row CSV had printed nothing after 240 s."""
    monkeypatch.setitem(limits.MAX_SAMPLES, "tensile", 600)
    from tethernet_gym.discrepancy import analyse

    js = analyse(tensile).summary()
    dec = js["decimation"]
    assert dec["factor"] == int(np.ceil(dec["samples_read"] / 600)) and dec["samples_used"] <= 600
    assert "standard errors" in dec["cost"]
    assert js["named_effect"] == "none"
