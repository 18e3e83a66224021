"""The large fuzz campaign of issue 16: many inputs, a time limit each, counts in docs/.

    python tests/fuzz_campaign.py --examples 60 --seed 0 --out docs/robustness.md

Inputs are drawn with hypothesis from the strategies of ``tests/fuzz_support.py`` (the
command line of ``simulate`` with the work-scaling fields too, ``tensile``, ``optimize``,
``synth``, mutated ``model.json`` files) plus damaged benchmark stores (``tethernet-bench
report`` over a store with a flipped byte, a truncated or a missing file; and the store's own
advice for a damaged file: move it away and rerun). Each input runs in a worker process that
the campaign kills when the input passes its time limit (a *hang*); a new worker takes over.
Every outcome is judged by ``fuzz_support.judge``; the counts per family go to ``--out``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import multiprocessing as mp
import os
import random
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent)]

import fuzz_strategies as S  # noqa: E402 - after the path set-up above
import fuzz_support as F  # noqa: E402
import pandas as pd  # noqa: E402
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import seed as hypothesis_seed  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from benchmarks.cli import main as bench_main  # noqa: E402

FAMILIES = {
    "simulate": lambda: S.simulate_case(work_keys=True),
    "tensile": S.tensile_case,
    "optimize": S.optimize_case,
    "synth": S.synth_case,
    "model.json": S.model_case,
}
STORE_ARGS = [
    "--problems",
    "sphere-2d",
    "--optimizers",
    "random",
    "--budgets",
    "4",
    "--seeds",
    "2",
    "--no-progress",
]


def draw_cases(strategy: st.SearchStrategy, n: int, seed: int) -> list[Any]:
    cases: list[Any] = []

    @hypothesis_seed(seed)
    @settings(
        max_examples=n,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(strategy)
    def collect(case):
        cases.append(case)

    collect()
    return cases[:n]


# -- damaged stores ----------------------------------------------------------------------------
def store_cases(n: int, seed: int) -> list[dict[str, Any]]:
    rng = random.Random(seed)
    out = [{"damage": "advice"}]  # the store's advice for a damaged parquet: move it, rerun
    for i in range(n - 1):
        out.append(
            {
                "damage": rng.choice(["flip", "flip", "truncate", "delete", "append"]),
                # half on the evaluations, half on any file of the store (journals, markers)
                "file": "evaluations.parquet" if i % 2 else rng.randrange(10**6),
                "where": rng.random(),
                "byte": rng.randrange(256),
            }
        )
    return out


def _bench(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = bench_main(argv)
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else 1
        except BaseException:  # noqa: BLE001 - counted as a traceback
            traceback.print_exc(file=err)
            code = 1
    return code, out.getvalue(), err.getvalue()


def _evaluations(path: Path) -> Any:
    try:
        frame = pd.read_parquet(path)
    except Exception:  # noqa: BLE001 - unreadable counts as "not the same data"
        return None
    return frame.sort_values(list(frame.columns[:4])).reset_index(drop=True)


def run_store_case(spec: dict[str, Any], base: Path, limit: float) -> tuple[str, str]:
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp) / "store"
        shutil.copytree(base, store)
        original = _evaluations(base / "evaluations.parquet")
        tic = time.perf_counter()
        if spec["damage"] == "advice":
            (store / "evaluations.parquet").rename(Path(tmp) / "moved.parquet")
            code, out, err = _bench(["run", *STORE_ARGS, "--out", str(store), "--json"])
            after = _evaluations(store / "evaluations.parquet")
            if after is None or len(after) < len(original):
                rows = 0 if after is None else len(after)
                return (
                    "data_loss",
                    f"rerun after moving the parquet away: {rows} of {len(original)} rows",
                )
            return ("ok", "") if code == 0 else ("exit_1", err.strip()[-200:])
        if not isinstance(spec["file"], str):  # an index into the store's files
            files = sorted(str(p.relative_to(store)) for p in store.rglob("*") if p.is_file())
            spec = {**spec, "file": files[spec["file"] % len(files)]}
        path = store / spec["file"]
        data = bytearray(path.read_bytes())
        at = int(spec["where"] * max(len(data) - 1, 0))
        if spec["damage"] == "flip" and data:
            data[at] ^= spec["byte"] or 1
            path.write_bytes(bytes(data))
        elif spec["damage"] == "truncate":
            path.write_bytes(bytes(data[:at]))
        elif spec["damage"] == "append":
            path.write_bytes(bytes(data) + b"\x00garbage")
        else:
            path.unlink()
        argv = ["report", str(store), "--no-figures", "--json"]
        code, out, err = _bench(argv)
        case = F.Case(["report", str(store), spec["file"]], files={spec["file"]: b""})
        result = F.Result(code, out, err, time.perf_counter() - tic, [])
        outcome, note = F.judge(case, result, limit)
        if outcome == "ok":
            # right only if the report counted every row and, where the parquet is still
            # there, it holds the original values (repaired or untouched)
            try:
                counted = json.loads(out).get("evaluations")
            except (json.JSONDecodeError, AttributeError):
                counted = None
            now = _evaluations(store / "evaluations.parquet")
            if counted != len(original):
                return "silent_wrong", f"{spec}: report counted {counted} of {len(original)} rows"
            if now is not None and not now.equals(original):
                return "silent_wrong", f"{spec}: report exit 0 on changed evaluations"
        return outcome, note


# -- the worker process ------------------------------------------------------------------------
def worker(conn: Any, base: str, limit: float) -> None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    while True:
        job = conn.recv()
        if job is None:
            return
        family, case = job
        try:
            if family == "store":
                outcome, note = run_store_case(case, Path(base), limit)
            else:
                with tempfile.TemporaryDirectory() as tmp:
                    root = Path(tmp)
                    F.prepare(case, root)
                    result = F.run_in_process(case, root)
                    outcome, note = F.judge(case, result, limit)
        except BaseException as exc:  # noqa: BLE001 - the campaign's own failure, counted
            outcome, note = "traceback", f"campaign: {type(exc).__name__}: {exc}"
        conn.send((outcome, note))


class Pool:
    """One worker process; restarted after a hang."""

    def __init__(self, base: Path, limit: float) -> None:
        self.base, self.limit = base, limit
        self.ctx = mp.get_context("spawn")
        self._start()

    def _start(self) -> None:
        self.conn, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=worker, args=(child, str(self.base), self.limit))
        self.proc.start()

    def run(self, family: str, case: Any) -> tuple[str, str, float]:
        tic = time.perf_counter()
        self.conn.send((family, case))
        if self.conn.poll(self.limit + 60):  # + worker start-up and import time
            outcome, note = self.conn.recv()
            return outcome, note, time.perf_counter() - tic
        self.proc.kill()
        self.proc.join()
        self._start()
        return "hang", f"killed after {self.limit + 60:.0f} s", time.perf_counter() - tic

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(None)
        self.proc.join(timeout=30)


def make_store(root: Path) -> Path:
    store = root / "base-store"
    code, _, err = _bench(["run", *STORE_ARGS, "--out", str(store)])
    if code != 0:
        raise SystemExit(f"could not build the base store: {err}")
    return store


def report(tallies: dict[str, F.Tally], args: argparse.Namespace, seconds: float) -> str:
    cols = ["inputs", *F.OUTCOMES]
    lines = [
        "# Robustness: the fuzz campaign",
        "",
        "Property-based fuzzing of the command line, the loaders and the benchmark store",
        "(issue 16). Produced by",
        "",
        "```",
        f"python tests/fuzz_campaign.py --examples {args.examples} --seed {args.seed} "
        f"--time-limit {args.time_limit:g} --out {args.out}",
        "```",
        "",
        f"on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {seconds / 60:.1f} min on "
        "this 2-core machine (shared). Every input runs in a worker process, killed at its time",
        "limit (a hang). The rules (`tests/fuzz_support.py`): exit 0 or 2; a 2 with exactly one",
        "`error:` line naming an option, key, path or value of the input; no traceback; no file",
        "touched outside the outputs the input names (data loss; for the store: rows lost by",
        "the store's own recovery advice); an exit 0 that agrees with the Python API for what",
        "the input meant (else a silent wrong result; for the store: `report` exit 0 on",
        "changed evaluations).",
        "",
        "| family | " + " | ".join(cols) + " |",
        "|---" * (len(cols) + 1) + "|",
    ]
    total = dict.fromkeys(cols, 0)
    for family, t in tallies.items():
        row = [t.total, *(t.counts[o] for o in F.OUTCOMES)]
        for c, v in zip(cols, row, strict=True):
            total[c] += v
        lines.append(f"| {family} | " + " | ".join(map(str, row)) + " |")
    lines.append("| **all** | " + " | ".join(f"**{total[c]}**" for c in cols) + " |")
    lines += [
        "",
        "Columns: `ok` exit 0 and right; `clean_error` exit 2 with one line naming the field;",
        "`unclear_error` exit 2 but the message breaks a rule; `exit_1` a failure status for",
        "an input; `traceback`; `hang`; `silent_wrong`; `data_loss`. The targets are 0 for every",
        "column but the first two (inputs tried and clean errors).",
        "",
        "The default test run (`pytest tests/test_fuzz_cli.py`) draws a few examples of the",
        "same strategies in-process; `pytest -m slow tests/test_fuzz_cli.py` a few hundred.",
        "",
    ]
    notes = [(f, o, n) for f, t in tallies.items() for o, ns in t.notes.items() for n in ns]
    if notes:
        lines += ["## What broke a rule (first examples of each)", ""]
        for family, outcome, note in notes:
            lines.append(f"- {family}, {outcome}: `{note.replace('`', '')}`")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--examples", type=int, default=60, help="inputs per family (default 60)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--time-limit", type=float, default=120.0, help="seconds per input")
    p.add_argument("--families", default=",".join([*FAMILIES, "store"]))
    p.add_argument("--out", type=Path, default=Path("docs/robustness.md"))
    args = p.parse_args(argv)
    tic = time.perf_counter()
    families = [f.strip() for f in args.families.split(",") if f.strip()]
    tallies: dict[str, F.Tally] = {}
    with tempfile.TemporaryDirectory() as tmp:
        base = make_store(Path(tmp)) if "store" in families else Path(tmp)
        pool = Pool(base, args.time_limit)
        try:
            for family in families:
                if family == "store":
                    cases: list[Any] = store_cases(args.examples, args.seed)
                else:
                    cases = draw_cases(FAMILIES[family](), args.examples, args.seed)
                tally = tallies[family] = F.Tally()
                for case in cases:
                    outcome, note, _ = pool.run(family, case)
                    shown = case if isinstance(case, F.Case) else F.Case([str(case)])
                    tally.add(outcome, note, shown)
                print(f"{family}: {tally.counts}", file=sys.stderr, flush=True)
        finally:
            pool.close()
    text = report(tallies, args, time.perf_counter() - tic)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = args.out.with_name(f".{args.out.name}.tmp")
    tmp_out.write_text(text)
    tmp_out.replace(args.out)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
