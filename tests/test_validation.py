"""Bad input gives a clear ValueError naming the field, and exit status 2 on the command line."""

import subprocess
import sys

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym import simulation as S


@pytest.mark.parametrize(
    "design, needle",
    [
        ([1, 2, 3], "expected 5 values"),
        ([1, np.nan, 1, 1, 1], "design[1]"),
        ([1, 1, np.inf, 1, 1], "design[2]"),
        ([1, 1, 1, -0.5, 1], "design[3]"),
        ("abc", "design"),
    ],
)
def test_bad_designs(design, needle):
    with pytest.raises(ValueError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        tg.simulate(design)


@pytest.mark.parametrize(
    "overrides, needle",
    [
        ({"no_such_key": 1}, "no_such_key"),
        ({"band_start_ratio": 0.5, "band_end_ratio": 0.4}, "band_end_ratio"),
        ({"n_knots": 1}, "n_knots"),
        ({"dt": 1e-2}, "dt="),
        ({"thread_EA": -5.0}, "thread_EA"),
        ({"n_knots": 2.5}, "n_knots"),
        ({"diagonals": "spiral"}, "diagonals"),
        ({"side_length": float("nan")}, "side_length"),
    ],
)
def test_bad_configurations(overrides, needle):
    with pytest.raises(ValueError, match=needle):
        tg.simulate(np.zeros(5), **overrides)


def test_unknown_preset():
    with pytest.raises(ValueError, match="unknown preset"):
        tg.get_preset("chen2020")


def test_a_time_step_above_the_bound_diverges_and_is_flagged():
    """Forced past the refusal, the kernel's own detector ends the run as diverged."""
    cfg = tg.get_preset("chen2019").replace(
        snapshot_interval=0.0, t_max=2.0, multiple_time_stepping=False
    )
    unstable = cfg.replace(dt=2.5 * tg.stable_time_step(cfg))
    with pytest.raises(ValueError, match="stability bound"):
        tg.simulate(np.zeros(5), unstable)
    (run,) = S._run(unstable, np.zeros((1, 5)), None, parallel=False, check_stability=False)
    m = run.metrics
    assert m["end_reason"] == "diverged" and m["diverged"] is True
    assert np.isnan(m["de"])


def test_runs_at_the_bound_are_stable():
    cfg = tg.get_preset("chen2019")
    bound = tg.stable_time_step(cfg)
    run = tg.simulate(np.zeros(5), dt=0.9 * bound, snapshot_interval=0.0)
    assert not run.metrics["diverged"]


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "tethernet_gym", *args], capture_output=True, text=True, timeout=300
    )


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "--design", "1,2"],
        ["simulate", "--set", "nope=1"],
        ["simulate", "--design", "1,nan,1,1,1"],
        ["simulate", "--preset", "nope"],
        ["simulate", "--set", "n_knots=1"],
        ["simulate", "--set", "band_end_ratio=0.0"],
        ["simulate", "--design", "a,b"],
        ["tensile", "--set", "LN_m=0.001"],
        ["simulate", "--bogus-flag"],
    ],
)
def test_cli_bad_input_exits_2_with_one_line(args):
    r = _cli(*args)
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) <= 2  # argparse adds its usage line
    assert r.stdout == ""


def test_set_values_are_json_literals_never_code(tmp_path):
    marker = tmp_path / "pwned"
    r = _cli("simulate", "--set", f"seed=__import__('os').system('touch {marker}')")
    assert r.returncode == 2 and not marker.exists()
