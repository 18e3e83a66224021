"""Property-based fuzzing of the command line (issue 16): every argument vector of
``tethernet simulate``, ``tensile``, ``optimize`` and ``synth`` exits 0 or 2; a 2 comes with
exactly one stderr line naming a field; nothing is written outside the outputs named; an exit
0 agrees with the Python API for what the input meant.

The default run is cheap (a few dozen examples, in this process, runs of 0.05 s of flight);
``tests/fuzz_campaign.py`` runs the large campaign in subprocesses with time limits and
writes the counts to docs/robustness.md. A test here fails when hypothesis finds one input
that breaks a rule; its message is the judgement (outcome and note) of that input.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import fuzz_strategies as S  # tests/fuzz_*.py: pytest puts tests/ on sys.path
import fuzz_support as F
import pytest
from hypothesis import HealthCheck, given, settings

#: Per-input time limit in this process (s): generous, the machine is shared.
TIME_LIMIT = 120.0

FAST = settings(
    max_examples=12,
    deadline=None,
    database=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def check(case: F.Case) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        F.prepare(case, root)
        result = F.run_in_process(case, root)
        outcome, note = F.judge(case, result, TIME_LIMIT)
    assert outcome in ("ok", "clean_error"), f"{outcome}: {case.argv} -> {note}"


@FAST
@given(S.simulate_case())
def test_fuzz_simulate(case):
    check(case)


@FAST
@given(S.tensile_case())
def test_fuzz_tensile(case):
    check(case)


@settings(FAST, max_examples=8)
@given(S.optimize_case())
def test_fuzz_optimize(case):
    check(case)


@settings(FAST, max_examples=6)
@given(S.synth_case())
def test_fuzz_synth(case):
    check(case)


@FAST
@given(S.model_case())
def test_fuzz_model_json(case):
    check(case)


def test_judge_catches_what_it_should(tmp_path):
    """The judge itself: a traceback, exit 1, a two-line error and a file written outside the
    outputs are each caught (else the suite above could not fail)."""
    case = F.Case(["simulate"], outputs=["plots"])
    r = F.Result(1, "", "Traceback (most recent call last):\n  x\nKeyError: 1\n", 0.1, [])
    assert F.judge(case, r, 10)[0] == "traceback"
    assert F.judge(case, F.Result(1, "", "failed: X\n", 0.1, []), 10)[0] == "exit_1"
    assert F.judge(case, F.Result(2, "", "a: error: x\nmore\n", 0.1, []), 10)[0] == "unclear_error"
    assert F.judge(case, F.Result(0, "{}", "", 0.1, ["elsewhere.txt"]), 10)[0] == "data_loss"
    assert F.judge(case, F.Result(0, "{}", "", 0.1, ["plots/fig.png"]), 10)[0] == "ok"
    assert F.judge(case, F.Result(None, "", "", 11.0, []), 10)[0] == "hang"
    wrong = F.Case(
        ["simulate"],
        expect={
            "kind": "simulate",
            "design": [0.0, 0.0, 0.0],
            "overrides": {"t_max": 0.05, "snapshot_interval": 0.0},
        },
    )
    assert F.judge(wrong, F.Result(0, '{"de": 123.0}', "", 0.1, []), 10)[0] == "silent_wrong"


@pytest.mark.slow
@settings(FAST, max_examples=200)
@given(S.simulate_case())
def test_fuzz_simulate_many(case):
    check(case)


def test_an_error_must_name_something_of_the_input():
    """``tethernet simulate: error: bad`` names nothing of the input: unclear."""
    case = F.Case(["simulate", "--set", "launch_speed=abc"])
    vague = F.Result(2, "", "tethernet simulate: error: bad value (see --help)\n", 0.1, [])
    named = F.Result(2, "", "tethernet simulate: error: launch_speed: expected a number\n", 0.1, [])
    assert F.judge(case, vague, 10)[0] == "unclear_error"
    assert F.judge(case, named, 10)[0] == "clean_error"
