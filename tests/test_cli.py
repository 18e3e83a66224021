"""The model's command line: simulate and tensile."""

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

import tethernet_gym as tg

REQUIRED = {
    "de",
    "w_max",
    "flight_distance",
    "max_tension",
    "max_tension_distance",
    "t_end",
    "steps",
    "end_reason",
    "diverged",
}


def _cli(*args):
    r = subprocess.run(
        [sys.executable, "-m", "tethernet_gym", *args], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    return r


def test_simulate_json_matches_python(x_star):
    r = _cli("simulate", "--preset", "chen2019", "--design", ",".join(map(str, x_star)), "--json")
    payload = json.loads(r.stdout)
    assert REQUIRED | {"design", "preset", "wall_time_s"} <= set(payload)
    assert payload["de"] == pytest.approx(tg.simulate(x_star).metrics["de"], rel=1e-12)
    assert payload["preset"] == "chen2019"


def test_simulate_set_overrides_and_plots(tmp_path):
    r = _cli(
        "simulate",
        "--preset",
        "chen2019-coarse",
        "--design",
        "1,2,3",
        "--set",
        "t_max=1.5",
        "--json",
        "--plot",
        str(tmp_path),
    )
    payload = json.loads(r.stdout)
    assert payload["t_end"] <= 1.5 + 1e-9
    names = {p.name for p in tmp_path.iterdir()}
    assert {
        "fig19_expanded_area.png",
        "fig22_23_pilot_speeds.png",
        "fig24_25_peak_tension.png",
        "fig21_pilot_trajectories.png",
    } <= names


def test_tensile_json_and_csv(tmp_path):
    csv = tmp_path / "curve.csv"
    r = _cli("tensile", "--json", "--csv", str(csv), "--set", "pull_speed_m_per_s=0.01")
    payload = json.loads(r.stdout)
    assert {"mean_force_N", "max_force_N", "energy_J", "broken_stitches"} <= set(payload)
    curve = pd.read_csv(csv)
    assert list(curve.columns) == ["time_s", "elongation_m", "force_N"]
    assert np.trapezoid(curve.force_N, curve.elongation_m) == pytest.approx(
        payload["energy_J"], rel=1e-9
    )
    assert payload["broken_stitches"] == 16


def test_help_for_every_command():
    for cmd in ([], ["simulate"], ["tensile"]):
        r = subprocess.run(
            [sys.executable, "-m", "tethernet_gym", *cmd, "--help"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0 and "usage" in r.stdout


def test_atomic_writes_get_ordinary_permissions(tmp_path):
    import os
    import stat

    from tethernet_gym.io import write_text_atomic

    path = write_text_atomic(tmp_path / "a.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
