"""Bad input gives a clear ValueError naming the field, and exit status 2 on the command line."""

import re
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


def test_the_bound_is_computed_for_every_time_step_without_an_arpack_error(x_star):
    """chen2019-v2 (then the default) at x* and dt = 1.5e-4 s asked ARPACK for the largest
    eigenvalue of a group whose constant start vector had no component along it: "ARPACK
    error -9: Starting vector is zero" from deep inside scipy. The net's 312 degrees of
    freedom are now solved dense (``stability.DENSE_DOF``); the plan sub-cycles 14 stiff
    elements and their buffer ring (78 in all) twice, and the step that is too large is
    refused with a ConfigError naming dt."""
    from tethernet_gym.kernel_inputs import prepare

    cfg = tg.get_preset("chen2019-v2")
    plan = prepare(cfg.replace(dt=1.5e-4), np.asarray([x_star])).plan
    assert (plan.substeps, plan.n_stiff, plan.n_slow) == (2, 14, 124)
    with pytest.raises(ValueError, match="dt=0.0002"):
        prepare(cfg.replace(dt=2e-4), np.asarray([x_star]))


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


# -- malformed designs: DesignError from every entry point (issue 16, validation) ---------
MALFORMED = [
    pytest.param("12345", "text", id="string-as-list"),
    pytest.param(["1", "2", "3", "4", "5"], "'1'", id="strings"),
    pytest.param([True, False, True, False, True], "True", id="booleans"),
    pytest.param(np.ones(5, dtype=bool), "booleans", id="bool-array"),
    pytest.param([1 + 2j, 1, 1, 1, 1], "(1+2j)", id="complex"),
    pytest.param(np.ones(5, dtype=complex), "complex", id="complex-array"),
    pytest.param([1, None, 1, 1, 1], "None", id="none"),
    pytest.param([[1, 2], [3], 4, 5, 6], "[3]", id="ragged"),
    pytest.param(
        np.array([1, 2, 3, 4, 5], dtype=object)[:4], "expected 5 values", id="short-object"
    ),
    pytest.param(3.0, "single number", id="scalar"),
    pytest.param([np.float64(0.1), np.nan, 1, 1, 1], "design[1]=nan", id="nan"),
    pytest.param([1, 1, 1, 1, np.inf], "design[4]=inf", id="inf"),
    pytest.param(np.array([0.1, 1, 1, 1, -0.5]), "design[4]=-0.5", id="negative"),
]


@pytest.mark.parametrize("design, needle", MALFORMED)
def test_simulate_raises_design_error(design, needle):
    """Before issue 16 strings of digits, booleans and complex numbers were simulated (numpy
    converts them) and ragged input raised a bare ValueError; this fails if any of them is
    accepted or raises something else than a DesignError naming the field."""
    from tethernet_gym.errors import DesignError

    with pytest.raises(DesignError, match=re.escape(needle)) as info:
        tg.simulate(design, t_max=0.01)
    assert "np.float64" not in str(info.value) and "array(" not in str(info.value)
    assert str(info.value).startswith("design")


@pytest.mark.parametrize(
    "designs, needle",
    [
        pytest.param([[0, 0, 0, 0, 0], [0, 0, 0]], "designs", id="ragged-rows"),
        pytest.param([[0, 0, 0, 0, 0], "00000"], "designs", id="string-row"),
        pytest.param([[0, 0, 0, 0, True]], "True", id="bool"),
        pytest.param(np.zeros((2, 5), dtype=object), "designs", id="object-zeros-ok?"),
        pytest.param(5, "designs", id="scalar"),
        pytest.param([[0, 0, 0, 0, np.float64(np.nan)]], "designs[0][4]=nan", id="nan"),
        pytest.param(np.zeros((2, 4)), "expected 5 values", id="short"),
        pytest.param([np.zeros(5), np.array([True] * 5)], "True", id="bool-array-row"),
    ],
)
def test_simulate_batch_raises_design_error(designs, needle):
    """simulate_batch with ragged or object input raised raw ValueError/TypeError (issue 16)."""
    from tethernet_gym.errors import DesignError

    if isinstance(designs, np.ndarray) and designs.dtype == object:
        # an object array holding plain zeros is a valid batch: it must run
        assert len(tg.simulate_batch(designs, t_max=0.01)) == 2
        return
    with pytest.raises(DesignError, match=re.escape(needle)):
        tg.simulate_batch(designs, t_max=0.01)


def test_a_list_of_design_arrays_is_a_batch():
    """A list of float arrays is the usual batch (found by test_determinism after the
    element check first refused arrays inside a list)."""
    runs = tg.simulate_batch([np.zeros(5), np.full(5, 0.5)], t_max=0.01)
    assert len(runs) == 2


def test_design_error_is_one_class_everywhere():
    from tethernet_gym import errors, simulation

    assert tg.DesignError is errors.DesignError is simulation.DesignError
    assert issubclass(errors.DesignError, ValueError)
