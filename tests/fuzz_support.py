"""Machinery of the fuzz suite (issue 16): the cases (inputs; their strategies are in
``tests/fuzz_strategies.py``), one runner, and the judgement of each outcome. Used by
``tests/test_fuzz_cli.py`` (few examples, in-process) and by ``tests/fuzz_campaign.py``
(many, in a worker process killed at each input's time limit).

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
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tethernet_gym as tg
from tethernet_gym.cli import main
from tethernet_gym.tensile import TensileConfig, run_tensile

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
