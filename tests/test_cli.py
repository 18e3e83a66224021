"""The model's command line: simulate and tensile."""

import json
import os
import subprocess
import sys

import pandas as pd
import pytest
from scipy.integrate import trapezoid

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
    assert trapezoid(curve.force_N, curve.elongation_m) == pytest.approx(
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


# -- issue 16: the command line's input checks, run in-process through main() -------------
COARSE = "chen2019-coarse"
SHORT = ["--preset", COARSE, "--set", "t_max=0.05"]


def _main(capsys, *argv):
    from tethernet_gym.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _one_error_line(err, *needles):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, err)


def test_design_may_start_with_a_minus_sign(capsys):
    """argparse read ``--design -1,1,...`` as an option ("expected one argument") before
    issue 16; now the value is parsed and judged: -0 is a valid stiffness, -1 is not."""
    code, out, err = _main(capsys, "simulate", *SHORT, "--design", "-0,0,0", "--json")
    assert code == 0, err
    assert json.loads(out)["design"] == [0.0, 0.0, 0.0]
    code, out, err = _main(capsys, "simulate", *SHORT, "--design", "-1,1,1")
    assert code == 2 and out == ""
    _one_error_line(err, "--design[0]=-1.0", ">= 0")


@pytest.mark.parametrize(
    "argv, needles",
    [
        (["simulate", "--preset", ""], ["--preset", "empty"]),
        (["simulate", "--set", "t_max=NaN"], ["t_max", "nan"]),
        (["simulate", "--set", "dt=-Infinity"], ["dt", "-inf"]),
        (["simulate", "--set", "launch_speed=[1, NaN]"], ["launch_speed"]),
        (["simulate", "--design", "1,,2"], ["--design"]),
        (["simulate", "--design", "1,inf,2"], ["--design", "inf"]),
        (["simulate", "--set", "=3"], ["--set"]),
        (["optimize", "--optimizer", "random", "--budget", "0", "--seed", "0"], ["--budget"]),
        (["optimize", "--optimizer", "random", "--budget", "2", "--seed", "-1"], ["--seed"]),
        (["optimize", "--optimizer", "", "--budget", "2", "--seed", "0"], ["--optimizer"]),
        (["animate", "--out", "a.gif", "--fps", "nan"], ["--fps"]),
        (["tensile", "--set", "a=Infinity"], ["a=Infinity"]),
        (["simulate", "--set", "side_length=1e300"], ["side_length", "1e+300"]),
        (["tensile", "--set", "Ks_N_per_m=1e300"], ["Ks_N_per_m", "1e+300"]),
    ],
)
def test_bad_values_exit_2_naming_the_field(capsys, argv, needles):
    """Before issue 16 ``--preset ""`` meant chen2019 silently, JSON's NaN/Infinity went
    into the config unchecked (t_max=NaN ran without end), side_length=1e300 failed with an
    OverflowError (exit 1) and Ks_N_per_m=1e300 printed a 1e298 N mean force (exit 0)."""
    code, out, err = _main(capsys, *argv)
    assert code == 2 and out == ""
    _one_error_line(err, *needles)


def test_paths_are_checked_and_named(capsys, tmp_path):
    """--model DIR, a missing file and a non-UTF-8 file gave exit 1 or a message without the
    path; an existing file where a directory is expected was written over or failed late."""
    not_utf8 = tmp_path / "model.json"
    not_utf8.write_bytes(b'{"format": "\xff\xfe"}')
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    cases = [
        (["simulate", "--model", str(tmp_path)], [str(tmp_path), "directory"]),
        (["simulate", "--model", str(tmp_path / "nope.json")], ["nope.json", "does not exist"]),
        (["simulate", "--model", str(not_utf8)], [str(not_utf8), "UTF-8"]),
        (["tensile", "--model", str(not_utf8)], [str(not_utf8), "UTF-8"]),
        (["simulate", *SHORT, "--plot", str(a_file)], ["--plot", str(a_file)]),
        (["simulate", *SHORT, "--plot", str(a_file / "sub")], ["--plot", str(a_file)]),
        (["tensile", "--csv", str(tmp_path)], ["--csv", "directory"]),
        (["tensile", "--plot", ""], ["--plot", "empty"]),
        (["animate", "--out", str(a_file / "a.gif")], ["--out", str(a_file)]),
    ]
    for argv, needles in cases:
        code, out, err = _main(capsys, *argv)
        assert code == 2 and out == "", (argv, err)
        _one_error_line(err, *needles)
    assert a_file.read_text() == "x"


def test_model_design_given_as_text_is_refused(capsys, tmp_path):
    """``"design": "12345"`` in a model.json simulated [1, 2, 3, 4, 5] before issue 16."""
    model = tmp_path / "model.json"
    model.write_text(
        json.dumps(
            {
                "format": "tethernet-model",
                "version": 1,
                "experiment": "deployment",
                "preset": COARSE,
                "design": "123",
                "effects": [],
            }
        )
    )
    code, out, err = _main(capsys, "simulate", "--model", str(model), "--set", "t_max=0.05")
    assert code == 2 and out == ""
    _one_error_line(err, str(model), "design", "'123'")


def test_design_outside_the_box_warns_and_runs_as_given(capsys):
    """``--design 0,0,0,0,11`` ran silently before issue 16."""
    code, out, err = _main(capsys, "simulate", *SHORT, "--design", "0,0,11", "--json")
    assert code == 0
    assert json.loads(out)["design"] == [0.0, 0.0, 11.0]
    assert "warning" in err and "--design[2]=11.0" in err and "[0.0, 10.0]" in err


def test_allow_large_sets_the_limit_variable(capsys, monkeypatch):
    """--allow-large did not exist (exit 2) before issue 16; it must reach the simulator's
    work limits through TETHERNET_ALLOW_LARGE before the simulation starts."""
    from tethernet_gym.cli import simulate as cli_simulate

    seen = []
    real = cli_simulate.simulate

    def spy(*args, **kwargs):
        seen.append(os.environ.get("TETHERNET_ALLOW_LARGE"))
        return real(*args, **kwargs)

    monkeypatch.delenv("TETHERNET_ALLOW_LARGE", raising=False)
    monkeypatch.setattr(cli_simulate, "simulate", spy)
    code, _, err = _main(capsys, "simulate", *SHORT, "--allow-large", "--json")
    assert code == 0, err
    assert seen == ["1"]
    # for that command only: a leaked variable lifted the limits of every later test in the
    # same worker (CI hung in test_limits on a 2e10-step deployment)
    assert "TETHERNET_ALLOW_LARGE" not in os.environ


def test_help_returns_status_in_process(capsys):
    """main() raised SystemExit for --help and usage errors; callers in the same process (the
    fuzz suite) need the status."""
    from tethernet_gym.cli import main

    assert main(["--help"]) == 0
    assert main(["simulate", "--no-such-flag"]) == 2
    capsys.readouterr()


def test_closed_output_pipe_is_quiet():
    """``tethernet simulate ... | head`` printed "failed: BrokenPipeError" with exit 1."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "tethernet_gym", "simulate", *SHORT, "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    proc.stdout.close()  # the reader leaves before the command writes
    err = proc.stderr.read()
    assert proc.wait(timeout=300) == 0, err
    assert "BrokenPipe" not in err and "Traceback" not in err


def test_optional_optimizer_without_its_extra_is_refused_naming_it():
    """On a core install ``--optimizer ppo`` failed with ModuleNotFoundError (exit 1); the
    listing did not say which optimisers need an extra."""
    code = (
        "import sys; sys.modules['stable_baselines3'] = None\n"
        "from tethernet_gym.cli import main\n"
        "sys.exit(main(['optimize', '--optimizer', 'ppo', '--budget', '4', '--seed', '0',"
        " '--preset', 'chen2019-coarse']))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    import optimizers
    from tethernet_gym.cli.optimize import listing

    extras = {d["name"]: d["extra"] for d in optimizers.describe()}
    assert r.returncode == 2, r.stderr
    assert "rl" in extras["ppo"]
    _one_error_line(r.stderr, "ppo", f"pip install 'tethernet-gym[{extras['ppo']}]'")
    text = listing()
    assert f"ppo (extra {extras['ppo']}" in text
    assert f"optuna-tpe (extra {extras['optuna-tpe']}" in text


def test_compile_notice_once_on_a_cold_cache(tmp_path):
    """A fresh install waited a minute without a word while numba compiled (issue 16): the
    first run on an empty numba cache says so, with the time; the second says nothing."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    argv = [sys.executable, "-m", "tethernet_gym", "tensile", "--json"]
    first = subprocess.run(argv, capture_output=True, text=True, timeout=600, env=env)
    second = subprocess.run(argv, capture_output=True, text=True, timeout=600, env=env)
    assert first.returncode == 0 and second.returncode == 0, first.stderr
    assert "compiling the simulator's numba kernels" in first.stderr
    assert "kernels compiled in" in first.stderr
    assert "compiling" not in second.stderr
    assert json.loads(first.stdout) == json.loads(second.stdout)


def test_model_file_errors_name_the_file(capsys, tmp_path):
    """A model.json whose preset is unknown said ``preset='12345': unknown preset`` without
    the file (found by the fuzz suite)."""
    model = tmp_path / "model.json"
    model.write_text(
        json.dumps(
            {
                "format": "tethernet-model",
                "version": 1,
                "experiment": "deployment",
                "preset": "12345",
                "design": [0, 0, 0],
                "effects": [],
            }
        )
    )
    code, out, err = _main(capsys, "simulate", "--model", str(model))
    assert code == 2 and out == ""
    _one_error_line(err, str(model), "preset='12345'")
