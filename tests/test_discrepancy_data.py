"""Data in: the CSV and sidecar formats, and every way they can be wrong."""

import json

import numpy as np
import pandas as pd
import pytest

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import DataError
from tethernet_gym.discrepancy import data as D
from tethernet_gym.discrepancy.synth import SynthSpec, synthesize


@pytest.fixture(scope="module")
def tensile_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("tensile")
    synthesize(SynthSpec("tensile", [], 0.05, 1), d / "run.csv")
    return d / "run.csv"


@pytest.fixture(scope="module")
def deployment_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("deployment")
    synthesize(SynthSpec("deployment", [], 0.005, 1, duration_s=0.3), d / "run.csv")
    return d / "run.csv"


def _copy(src, dst_dir, frame=None, sidecar=None):
    dst = dst_dir / "case.csv"
    (frame if frame is not None else pd.read_csv(src)).to_csv(dst, index=False)
    side = sidecar if sidecar is not None else json.loads(src.with_suffix(".json").read_text())
    dst.with_suffix(".json").write_text(json.dumps(side))
    return dst


def test_good_files_load(tensile_files, deployment_files):
    t = D.load(tensile_files)
    assert t.experiment == "tensile" and t.n_samples > 1000
    d = D.load(deployment_files)
    assert d.experiment == "deployment" and d.positions.shape[1:] == (4, 3)
    assert d.frame_rate_hz == 120.0


def test_values_read_back_bit_for_bit(tensile_files, tmp_path):
    # pandas 2.1's parser reads 0.006500000000000001 as 0.0065: a sample on a stitch's rest
    # length then falls on the other side of the kink (a verdict changed on the floors)
    text = pd.read_csv(tensile_files, dtype=str)
    text.loc[130, "elongation_m"] = "0.006500000000000001"
    path = _copy(tensile_files, tmp_path, frame=text)
    got = D.load(path).elongation_m
    want = np.array([float(s) for s in text["elongation_m"]])
    assert np.array_equal(got, want) and got[130] == 0.006500000000000001 != 0.0065


def test_sidecar_never_reveals_the_effect(tmp_path):
    synthesize(SynthSpec("tensile", D_effect("stitch_friction"), 0.05, 1), tmp_path / "a.csv")
    text = (tmp_path / "a.json").read_text() + (tmp_path / "a.csv").read_text()[:2000]
    assert "friction" not in text
    assert json.loads((tmp_path / "a.truth.json").read_text())["effects"] == ["stitch_friction"]


def D_effect(name):
    from tethernet_gym.discrepancy.synth import resolve_effects

    return resolve_effects("tensile", [name], {})


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda f: f.drop(columns="force_N"), "missing column force_N"),
        (lambda f: f.assign(extra=1.0), "unexpected column extra"),
        (lambda f: f.rename(columns={"force_N": "force_kN"}), "column force_kN has the wrong unit"),
        (lambda f: f.assign(force_N=f.force_N.where(f.index != 7)), "column force_N, row 9"),
        (
            lambda f: f.assign(time_s=f.time_s.where(f.index != 5, f.time_s[4])),
            "row 7: duplicate time stamp",
        ),
        (
            lambda f: f.assign(time_s=f.time_s.where(f.index != 5, f.time_s[3])),
            "row 7: time goes backwards",
        ),
        (lambda f: f.iloc[:20], "20 samples"),
        (lambda f: f.assign(elongation_m=f.elongation_m * 1000), "millimetres"),
    ],
)
def test_bad_tensile_csv(tensile_files, tmp_path, mutate, message):
    frame = mutate(pd.read_csv(tensile_files))
    path = _copy(tensile_files, tmp_path, frame=frame)
    with pytest.raises(DataError, match=message) as err:
        D.load(path)
    assert str(path) in str(err.value)


def test_non_numeric_cell_names_row(tensile_files, tmp_path):
    frame = pd.read_csv(tensile_files).astype(object)
    frame.loc[3, "force_N"] = "abc"
    path = _copy(tensile_files, tmp_path, frame=frame)
    with pytest.raises(DataError, match=r"column force_N, row 5: value 'abc'"):
        D.load(path)


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s: s.update(pull_speed_m_per_s=0.05), "sidecar disagrees with the CSV"),
        (lambda s: s.update(nosie_std={}), "unknown key 'nosie_std'"),
        (lambda s: s.update(experiment="tensil"), "experiment='tensil'"),
        (lambda s: s["band"].pop("Ks_N_per_m"), "band.Ks_N_per_m: missing"),
        (lambda s: s.update(noise_std={"force_N": -1}), "noise_std.force_N=-1"),
        (lambda s: s.update(sample_rate_hz=33.0), "off the 33 Hz grid"),
        (lambda s: s["band"].update(L0_m=0.5), "LN"),
    ],
)
def test_bad_tensile_sidecar(tensile_files, tmp_path, change, message):
    side = json.loads(tensile_files.with_suffix(".json").read_text())
    change(side)
    path = _copy(tensile_files, tmp_path, sidecar=side)
    with pytest.raises(DataError, match=message):
        D.load(path)


def test_missing_sidecar_and_bad_json(tensile_files, tmp_path):
    path = tmp_path / "lonely.csv"
    pd.read_csv(tensile_files).to_csv(path, index=False)
    with pytest.raises(DataError, match="sidecar not found"):
        D.load(path)
    path.with_suffix(".json").write_text("{not json")
    with pytest.raises(DataError, match="not valid JSON"):
        D.load(path)


def test_dropped_frames_are_fine(deployment_files, tmp_path):
    frame = pd.read_csv(deployment_files)
    path = _copy(deployment_files, tmp_path, frame=frame.drop(index=[5, 6, 7, 20]))
    assert D.load(path).n_samples == len(frame) - 4


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda s: s.update(design=[0.0, 1.0]), "design: expected 5 values"),
        (lambda s: s.update(preset="nope"), "preset='nope'"),
        (lambda s: s.update(overrides={"thread_EAA": 1.0}), "unknown configuration key"),
        (lambda s: s.update(frame_rate_hz=50.0), "off the 50 Hz grid"),
    ],
)
def test_bad_deployment_sidecar(deployment_files, tmp_path, change, message):
    side = json.loads(deployment_files.with_suffix(".json").read_text())
    change(side)
    path = _copy(deployment_files, tmp_path, sidecar=side)
    with pytest.raises(DataError, match=message):
        D.load(path)


def test_deployment_pilots_swapped_or_in_mm(deployment_files, tmp_path):
    frame = pd.read_csv(deployment_files)
    swapped = frame.copy()
    for a in "xyz":
        swapped[f"p1_{a}_m"], swapped[f"p3_{a}_m"] = frame[f"p3_{a}_m"], frame[f"p1_{a}_m"]
    with pytest.raises(DataError, match="pilot numbering or the frame"):
        D.load(_copy(deployment_files, tmp_path, frame=swapped))
    mm = frame.copy()
    cols = [c for c in frame.columns if c != "time_s"]
    mm[cols] = frame[cols] * 1000
    with pytest.raises(DataError, match="millimetres"):
        D.load(_copy(deployment_files, tmp_path, frame=mm))


def test_cli_bad_input_is_one_line_exit_2(tensile_files, tmp_path, capsys):
    frame = pd.read_csv(tensile_files).drop(columns="force_N")
    path = _copy(tensile_files, tmp_path, frame=frame)
    assert main(["discrepancy", str(path), "--json"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing column force_N" in err[0] and "Traceback" not in err[0]
    assert (
        main(
            [
                "synth",
                "--experiment",
                "tensile",
                "--effect",
                "gravity",
                "--noise",
                "0.1",
                "--seed",
                "1",
                "--out",
                str(tmp_path / "x.csv"),
            ]
        )
        == 2
    )
    assert "belongs to the deployment experiment" in capsys.readouterr().err
    assert (
        main(
            [
                "synth",
                "--experiment",
                "tensile",
                "--effect",
                "stitch_friction",
                "--param",
                "frictio_N=1",
                "--noise",
                "0.1",
                "--seed",
                "1",
                "--out",
                str(tmp_path / "x.csv"),
            ]
        )
        == 2
    )
    assert "stitch_friction.friction_N" in capsys.readouterr().err


def test_noise_estimate_is_close(tensile_files):
    from tethernet_gym.discrepancy.noise import noise_floor

    t = D.load(tensile_files)
    nf = noise_floor("tensile", t.time_s, t.force_N, None)
    assert nf.source == "estimated" and nf.sigma == pytest.approx(0.05, rel=0.1)
    rng = np.random.default_rng(0)
    tt = np.arange(2000) * 0.01
    y = np.abs(np.sin(tt)) * 3 + rng.normal(0, 0.1, tt.size)  # kinks, smooth parts
    est = noise_floor("tensile", tt, y, None).sigma
    assert est == pytest.approx(0.1, rel=0.1)
