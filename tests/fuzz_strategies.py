"""Hypothesis strategies of the fuzz suite (issue 16): argument vectors of ``tethernet
simulate``, ``tensile``, ``optimize`` and ``synth``, and ``model.json`` files, each a
:class:`fuzz_support.Case` that says what the input means (for the silent-wrong check) and
where it may write. Mostly plausible values, so that some inputs pass, mixed with garbage.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from fuzz_support import BOUND, COARSE, Case
from hypothesis import strategies as st

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
number_text = st.one_of(
    finite.map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e309", "-0", "0x10", "1_0", "", " ", "1e-320"]),
    st.integers(-(10**6), 10**6).map(str),
    st.text(max_size=6),
)
json_scalar = st.one_of(
    st.none(), st.booleans(), st.integers(-(10**9), 10**9), finite, st.text(max_size=8)
)
json_value = st.recursive(
    json_scalar,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=5), inner, max_size=3)
    ),
    max_leaves=8,
)
json_text = st.one_of(
    json_value.map(json.dumps),
    st.sampled_from(["NaN", "Infinity", "-Infinity", "[1, NaN]", "{", "1e999", "'x'"]),
    st.text(max_size=10),
)

#: NetConfig fields whose values keep a run short whatever they are (no size or step knobs;
#: those belong to the simulator's work limits and the campaign's timeouts).
SIM_KEYS = [
    "launch_speed",
    "launch_angle_deg",
    "seed",
    "start_noise",
    "air_density",
    "gravity_model",
    "band_start_ratio",
    "band_end_ratio",
    "stiffness_unit",
    "w_open",
    "no_such_key",
    "",
]
#: NetConfig fields that scale the work: only in the campaign (with a time limit).
WORK_KEYS = ["n_knots", "dt", "t_max", "n_stitches", "sample_interval", "snapshot_interval"]
TENSILE_KEYS = [
    "L0_m",
    "LN_m",
    "n_stitches",
    "a",
    "Ks_N_per_m",
    "Cs_Ns_per_m",
    "final_length_m",
    "initial_length_m",
    "nope",
]


def _sim_value(key: str) -> st.SearchStrategy:
    """Plausible values of ``key`` (so that some inputs pass) mixed with JSON garbage."""
    plausible = {
        "launch_speed": st.floats(5, 40),
        "launch_angle_deg": st.floats(10, 80),
        "seed": st.integers(0, 100),
        "start_noise": st.floats(0, 1e-3),
        "air_density": st.floats(0, 1e-6),
        "gravity_model": st.sampled_from(["none", "uniform", "tidal"]),
        "band_start_ratio": st.floats(0.05, 0.45),
        "band_end_ratio": st.floats(0.5, 0.95),
        "stiffness_unit": st.floats(0.5, 8),
        "w_open": st.floats(0.3, 0.9),
    }.get(key)
    garbage = json_text
    if plausible is None:
        return garbage
    good = plausible.map(json.dumps)
    return st.one_of(good, good, good, garbage)  # 3 in 4 plausible: some inputs must pass


@st.composite
def set_items(draw, keys: list[str], value=_sim_value, max_size: int = 3):
    items = []
    for _ in range(draw(st.integers(0, max_size))):
        key = draw(st.sampled_from(keys))
        items.append((key, draw(value(key))))
    return items


@st.composite
def design_text(draw, d: int = 3):
    """A design as typed: mostly d plausible numbers, sometimes wrong in one way."""
    kind = draw(st.sampled_from(["good", "good", "good", "length", "entry", "garbage"]))
    values = draw(st.lists(st.floats(-1, 12), min_size=d, max_size=d))
    if kind == "length":
        values = draw(
            st.lists(st.floats(0, 10), min_size=0, max_size=d + 2).filter(lambda v: len(v) != d)
        )
    parts = [repr(v) for v in values]
    if kind == "entry" and parts:
        parts[draw(st.integers(0, len(parts) - 1))] = draw(number_text)
    if kind == "garbage":
        return draw(st.text(max_size=12)), None
    meant = values if kind == "good" else None
    return ",".join(parts), meant


def _meant(items: list[tuple[str, str]]) -> dict[str, Any] | None:
    """The overrides ``--set`` items mean, or None when some value is not a clean literal."""
    out: dict[str, Any] = {}
    for key, raw in items:
        try:
            value = json.loads(raw)
        except (json.JSONDecodeError, RecursionError):
            value = raw
        if isinstance(value, list):
            value = tuple(value)
        out[key] = value
    return out


@st.composite
def simulate_case(draw, work_keys: bool = False) -> Case:
    argv = ["simulate"]
    preset = draw(st.sampled_from([*[COARSE] * 6, "", "nope", " chen2019-coarse"]))
    argv += ["--preset", preset]
    meant_design: list[float] | None = [0.0, 0.0, 0.0]
    if draw(st.booleans()):
        text, meant_design = draw(design_text())
        if draw(st.booleans()):
            argv.append("--design=" + text)
        else:
            argv += ["--design", text]
    keys = SIM_KEYS + (WORK_KEYS if work_keys else [])
    items = draw(set_items(keys))
    for key, raw in items:
        argv += ["--set", f"{key}={raw}"]
    case = Case(argv)
    if draw(st.integers(0, 5)) == 0:
        where = draw(st.sampled_from(["plots", "file.txt", "", "file.txt/sub"]))
        case.files["file.txt"] = b"keep me"
        argv += ["--plot", where]
        case.outputs.append("plots")
    if draw(st.integers(0, 6)) == 0:
        argv.append(draw(st.sampled_from(["--bogus", "-x", "extra", "--json=1", "--allow-large"])))
    argv += ["--json", *BOUND]
    if preset == COARSE and meant_design is not None and "--allow-large" not in argv:
        overrides = _meant(items)
        overrides.update(t_max=0.05, snapshot_interval=0.0)
        case.expect = {"kind": "simulate", "design": meant_design, "overrides": overrides}
    return case


@st.composite
def tensile_case(draw) -> Case:
    argv = ["tensile"]
    value = lambda key: st.one_of(  # noqa: E731 - a small local strategy
        st.floats(1e-3, 0.2).map(json.dumps), st.integers(1, 30).map(json.dumps), json_text
    )
    items = draw(set_items(TENSILE_KEYS, value=value))
    for key, raw in items:
        argv += ["--set", f"{key}={raw}"]
    case = Case(argv)
    if draw(st.booleans()):
        where = draw(st.sampled_from(["curve.csv", "file.txt", "dir", "", "dir/x.csv"]))
        case.files["file.txt"] = b"keep me"
        case.dirs.append("dir")
        argv += ["--csv", where]
        case.outputs.append(where)
    argv.append("--json")
    case.expect = {"kind": "tensile", "overrides": _meant(items)}
    return case


@st.composite
def optimize_case(draw) -> Case:
    argv = ["optimize"]
    argv += ["--optimizer", draw(st.sampled_from(["random", "lhs", "nope", "", "random "]))]
    # the budget is the user's explicit request for work (a budget of 1e5 runs for hours, with
    # a progress bar): only small or malformed budgets here, not a test of patience
    bad_budget = st.sampled_from(["", "nan", "4.5", "0x4", "1e3", "-0", "four", "9e99x"])
    argv += ["--budget", draw(st.one_of(st.integers(-2, 6).map(str), bad_budget))]
    argv += ["--seed", draw(st.one_of(st.integers(-2, 5).map(str), number_text))]
    if draw(st.booleans()):
        argv += ["--batch-size", draw(st.one_of(st.integers(-1, 3).map(str), number_text))]
    if draw(st.booleans()):
        argv += ["--option", draw(st.sampled_from(["n0=2", "nope=1", "x", "=1", "n0=NaN"]))]
    case = Case(argv)
    if draw(st.booleans()):
        where = draw(st.sampled_from(["h.csv", "h.parquet", "h.txt", "dir", ""]))
        case.dirs.append("dir")
        argv += ["--history", where]
        case.outputs.append(where)
    argv += ["--preset", COARSE, "--no-progress", "--json", *BOUND]
    return case


@st.composite
def synth_case(draw) -> Case:
    argv = ["synth", "--experiment", draw(st.sampled_from(["tensile", "tensile", "film", ""]))]
    argv += ["--effect", draw(st.sampled_from(["none", "stitch_friction", "nope", "", "none,x"]))]
    argv += ["--noise", draw(st.one_of(st.floats(0, 0.5).map(repr), number_text))]
    argv += ["--seed", draw(st.one_of(st.integers(-1, 9).map(str), number_text))]
    where = draw(st.sampled_from(["data/run.csv", "run.csv", "file.txt", "file.txt/run.csv", ""]))
    case = Case(argv, files={"file.txt": b"keep me"})
    argv += ["--out", where]
    if where:
        stem = Path(where)
        case.outputs += [
            where,
            str(stem.with_suffix(".json")),
            str(stem.with_suffix(".truth.json")),
        ]
    if draw(st.booleans()):
        argv += [
            "--param",
            draw(st.sampled_from(["friction_N=2", "friction_N=NaN", "x=1", "=", "friction_N=-5"])),
        ]
    argv.append("--json")
    return case


VALID_MODEL = {
    "format": "tethernet-model",
    "version": 1,
    "experiment": "deployment",
    "preset": COARSE,
    "design": [1.0, 2.0, 3.0],
    "nominal_overrides": {},
    "effects": [],
}


@st.composite
def model_case(draw) -> Case:
    """``tethernet simulate --model F`` with a mutated, truncated or binary model file."""
    kind = draw(st.sampled_from(["mutate", "mutate", "mutate", "bytes", "truncate"]))
    payload = dict(VALID_MODEL)
    if kind == "mutate":
        for _ in range(draw(st.integers(1, 2))):
            key = draw(st.sampled_from([*VALID_MODEL, "extra"]))
            payload[key] = draw(
                st.one_of(
                    json_value,
                    st.sampled_from(
                        ["12345", "123", [True, False, True], [1, 2, "3"], [1e300] * 3]
                    ),
                    st.dictionaries(st.sampled_from(SIM_KEYS), json_scalar, max_size=2),
                )
            )
        content = json.dumps(payload).encode()
    elif kind == "bytes":
        content = draw(st.binary(max_size=40))
    else:
        text = json.dumps(payload).encode()
        content = text[: draw(st.integers(0, len(text) - 1))]
    case = Case(
        ["simulate", "--model", "model.json", "--json", *BOUND], files={"model.json": content}
    )
    return case
