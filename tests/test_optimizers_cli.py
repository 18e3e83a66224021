"""``tethernet optimize``: JSON keys, the values they report, exit status 2 for bad input."""

import json

import numpy as np
import pandas as pd
import pytest

import tethernet_gym
import tethernet_gym.cli as cli
from tethernet_gym.cli import optimize as cli_optimize


@pytest.fixture
def run_cli(monkeypatch, capsys):
    # only this subcommand (its parser alone: the test reads nothing of the others)
    monkeypatch.setattr(cli, "SUBCOMMANDS", (cli_optimize,))

    def run(*argv):
        try:
            code = cli.main(list(argv))
        except SystemExit as exc:  # argparse errors
            code = exc.code
        out, err = capsys.readouterr()
        return code, out, err

    return run


def test_optimize_json(run_cli, tmp_path):
    hist = tmp_path / "h.csv"
    code, out, err = run_cli(
        "optimize",
        "--optimizer",
        "lhs",
        "--budget",
        "3",
        "--seed",
        "1",
        "--preset",
        "chen2019-coarse",
        "--batch-size",
        "2",
        "--json",
        "--history",
        str(hist),
    )
    assert code == 0, err
    payload = json.loads(out)  # exactly one JSON object on stdout
    for key in ("optimizer", "best_design", "best_de", "n_evaluations"):
        assert key in payload
    assert payload["optimizer"] == "lhs" and payload["n_evaluations"] == 3
    # best_de is the de of best_design, simulated again
    de = tethernet_gym.simulate(payload["best_design"], "chen2019-coarse").metrics["de"]
    assert payload["best_de"] == pytest.approx(de)
    h = pd.read_csv(hist)
    assert len(h) == 3 and -h.f.min() == pytest.approx(payload["best_de"])
    assert "sim" in err  # the progress bar went to stderr


@pytest.mark.parametrize(
    "argv, field",
    [
        (["--optimizer", "nope", "--budget", "3", "--seed", "0"], "--optimizer"),
        (["--optimizer", "rbfbs", "--budget", "5", "--seed", "0"], "budget"),
        (["--optimizer", "lhs", "--budget", "0", "--seed", "0"], "--budget"),
        (["--optimizer", "lhs", "--budget", "3", "--seed", "0", "--preset", "moon"], "preset"),
        (
            ["--optimizer", "lhs", "--budget", "3", "--seed", "0", "--batch-size", "0"],
            "--batch-size",
        ),
        (["--optimizer", "lhs", "--budget", "3", "--seed", "0", "--option", "foo=1"], "options"),
        (["--optimizer", "lhs", "--budget", "x", "--seed", "0"], "--budget"),
        (["--optimizer", "lhs", "--budget", "3"], "--seed"),
    ],
)
def test_bad_input_exits_2_with_one_line(run_cli, argv, field):
    code, out, err = run_cli("optimize", *argv, "--json")
    assert code == 2
    assert out == ""
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 or "usage:" in err  # argparse prints usage, then one error line
    assert field in lines[-1] and "Traceback" not in err


def test_optimize_human_output(run_cli):
    code, out, err = run_cli(
        "optimize",
        "--optimizer",
        "random",
        "--budget",
        "2",
        "--seed",
        "0",
        "--preset",
        "chen2019-coarse",
        "--no-progress",
    )
    assert code == 0 and "best de" in out and err == ""
    assert np.isfinite(float(out.split("best de = ")[1].split()[0]))
