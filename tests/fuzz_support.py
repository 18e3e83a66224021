"""Machinery of the fuzz suite (issue 16): argument vectors and files to try, one runner, and
the judgement of each outcome. Used by ``tests/test_fuzz_*.py`` (few examples, in-process)
and by ``tests/fuzz_campaign.py`` (many, in subprocesses with a time limit).

The rules every input must meet:

- exit status 0 or 2 (1 is a program failure: bad input must never cause one);
- for 2, exactly one ``error:`` line on stderr (``warning:`` lines aside) that names a field:
  an option, a ``--set`` key, a path or a value of the input;
- no traceback, no run over its time limit;
- no file written, changed or removed outside the output paths the input names;
- for 0, the result agrees with the Python API given the values the input meant (otherwise
  it is a *silent wrong result*: a misread input that still exits 0).
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

COARSE = "chen2019-coarse"
#: Appended to every simulating argument vector, last (so it wins): bounded work per input.
BOUND = ["--set", "t_max=0.05", "--set", "snapshot_interval=0.0"]

OUTCOMES = (
    "ok",
    "clean_error",
    "unclear_error",
    "exit_1",
    "traceback",
    "hang",
    "silent_wrong",
    "data_loss",
)


@dataclass
class Case:
    """One input: the argument vector, the files it needs, what it means, where it may write."""

    argv: list[str]
    files: dict[str, bytes] = field(default_factory=dict)  # relative path -> content
    dirs: list[str] = field(default_factory=list)
    outputs: list[str] = field(default_factory=list)  # relative paths it may create or change
    expect: dict[str, Any] | None = None  # what a run with exit 0 must reproduce


@dataclass
class Result:
    code: int | None
    out: str
    err: str
    seconds: float
    touched: list[str]


# -- strategies --------------------------------------------------------------------------------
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


# -- running one case --------------------------------------------------------------------------
def _tree(root: Path) -> dict[str, bytes | None]:
    out: dict[str, bytes | None] = {}
    for p in root.rglob("*"):
        rel = str(p.relative_to(root))
        out[rel] = None if p.is_dir() else p.read_bytes()
    return out


def prepare(case: Case, root: Path) -> None:
    for d in case.dirs:
        (root / d).mkdir(parents=True, exist_ok=True)
    for rel, content in case.files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(content)


def _allowed(rel: str, outputs: list[str]) -> bool:
    for o in outputs:
        if not o:
            continue
        o = o.rstrip("/")
        if rel == o or rel.startswith(o + "/") or Path(o).is_relative_to(rel):
            return True
        # atomic writers' temporary files live beside the target
        if Path(rel).parent == Path(o).parent and Path(rel).name.startswith("."):
            return True
    return False


def run_in_process(case: Case, root: Path, env: dict[str, str] | None = None) -> Result:
    """``tethernet ARGV`` through ``main()`` in this process, cwd ``root``."""
    from tethernet_gym.cli import main

    before = _tree(root)
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    saved = dict(os.environ)
    tic = time.perf_counter()
    try:
        os.chdir(root)
        if env:
            os.environ.update(env)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(list(case.argv))
            except SystemExit as exc:  # main() must not raise this, but judge it if it does
                code = exc.code if isinstance(exc.code, int) else 1
                err.write("SystemExit escaped main()\n")
            except BaseException:  # noqa: BLE001 - a traceback is an outcome to count
                import traceback

                traceback.print_exc(file=err)
                code = 1
    finally:
        os.chdir(old)
        os.environ.clear()
        os.environ.update(saved)
    seconds = time.perf_counter() - tic
    return Result(code, out.getvalue(), err.getvalue(), seconds, _changed(before, _tree(root)))


def run_subprocess(case: Case, root: Path, timeout: float) -> Result:
    """``python -m tethernet_gym ARGV`` with a time limit (the campaign: hangs are caught)."""
    before = _tree(root)
    tic = time.perf_counter()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(Path(__file__).parents[1]), os.environ.get("PYTHONPATH", "")]
        ),
    }
    try:
        r = subprocess.run(
            [sys.executable, "-m", "tethernet_gym", *case.argv],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
        )
        code, out, err = r.returncode, r.stdout, r.stderr
    except subprocess.TimeoutExpired as exc:
        code, out, err = None, str(exc.stdout or ""), str(exc.stderr or "")
    seconds = time.perf_counter() - tic
    return Result(code, out, err, seconds, _changed(before, _tree(root)))


def _changed(before: dict[str, bytes | None], after: dict[str, bytes | None]) -> list[str]:
    keys = set(before) | set(after)
    return sorted(k for k in keys if before.get(k, b"<absent>") != after.get(k, b"<absent>"))


# -- judging -----------------------------------------------------------------------------------
def _names_a_field(line: str, case: Case) -> bool:
    """Whether the message (after ``PROG: error:``) names an option, key, path or value of
    the input."""
    message = line.split(": error: ", 1)[-1].replace("(see --help)", "")
    if "argument --" in message or "arguments are required" in message:
        return True
    for tok in case.argv[1:]:
        for part in tok.replace("=", " ").replace(",", " ").split():
            if len(part) >= 2 and part in message:
                return True
    return any(rel in message for rel in case.files)


def judge(case: Case, result: Result, time_limit: float) -> tuple[str, str]:
    """The outcome (one of ``OUTCOMES``) and a note saying why."""
    if result.code is None or result.seconds > time_limit:
        return "hang", f"{result.seconds:.1f} s"
    outside = [p for p in result.touched if not _allowed(p, case.outputs)]
    if outside:
        return "data_loss", f"touched {outside}"
    if "Traceback" in result.err:
        return "traceback", result.err.strip().splitlines()[-1]
    if result.code == 2:
        lines = [ln for ln in result.err.strip().splitlines() if ": warning: " not in ln]
        if len(lines) == 1 and ": error: " in lines[0] and _names_a_field(lines[0], case):
            return "clean_error", lines[0]
        return "unclear_error", " | ".join(lines)[:300]
    if result.code != 0:
        return "exit_1", result.err.strip()[-300:]
    wrong = silent_wrong(case, result)
    if wrong:
        return "silent_wrong", wrong
    return "ok", ""


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def silent_wrong(case: Case, result: Result) -> str:
    """Why an exit-0 result disagrees with the Python API for what the input meant ("" if it
    agrees, or when the input's meaning is not known)."""
    exp = case.expect
    if not exp:
        return ""
    try:
        payload = json.loads(result.out)
    except json.JSONDecodeError:
        return f"stdout is not one JSON object: {result.out[:80]!r}"
    import tethernet_gym as tg
    from tethernet_gym.tensile import TensileConfig, run_tensile

    try:
        if exp["kind"] == "simulate":
            metrics = tg.simulate(exp["design"], COARSE, **exp["overrides"]).metrics
            want = {
                "de": metrics["de"],
                "steps": metrics["steps"],
                "design": list(map(float, exp["design"])),
            }
        else:
            summary = run_tensile(TensileConfig().replace(**exp["overrides"])).summary
            want = {k: summary[k] for k in ("mean_force_N", "energy_J", "broken_stitches")}
    except ValueError as exc:
        return f"the API refuses what the CLI ran: {exc}"
    for k, v in want.items():
        got = payload.get(k)
        if got is None and isinstance(v, float) and not math.isfinite(v):
            continue
        if not _same(got, v):
            return f"{k}: CLI {got!r}, API {v!r}"
    return ""


@dataclass
class Tally:
    """Counts per outcome, with the first few notes of each bad one."""

    counts: dict[str, int] = field(default_factory=lambda: dict.fromkeys(OUTCOMES, 0))
    notes: dict[str, list[str]] = field(default_factory=dict)

    def add(self, outcome: str, note: str, case: Case) -> None:
        self.counts[outcome] += 1
        if outcome not in ("ok", "clean_error"):
            self.notes.setdefault(outcome, [])
            if len(self.notes[outcome]) < 5:
                self.notes[outcome].append(f"{' '.join(case.argv)[:160]} -> {note[:200]}")

    @property
    def total(self) -> int:
        return sum(self.counts.values())
