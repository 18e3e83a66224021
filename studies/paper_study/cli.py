"""``python -m studies.paper_study``: the command line of the paper study."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import replace
from pathlib import Path

from benchmarks.store import StoreError
from studies.paper_study.settings import FULL, QUICK
from studies.paper_study.study import _clean, _log, run_study
from studies.paper_study.tables import COMMITTED_BENCHMARKS
from tethernet_gym.cli._common import ArgumentParser

PROG = "python -m studies.paper_study"


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog=PROG, description="The paper's study end to end (issue 7).")
    ap.add_argument(
        "--quick",
        action="store_true",
        help="the same pipeline with small settings (a few minutes); default --out "
        "results/paper/quick",
    )
    ap.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default results/paper, relative to the current directory)",
    )
    ap.add_argument(
        "--benchmark",
        type=Path,
        action="append",
        default=None,
        metavar="DIR",
        help="a committed benchmark store to compare RBFBS with, read only; repeat for "
        "several (default: "
        + ", ".join(p.as_posix() for p in COMMITTED_BENCHMARKS)
        + ", those with RBFBS at the comparison budget)",
    )
    ap.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="processes running the optimisation runs (default: the cores)",
    )
    ap.add_argument("--seeds", type=int, default=None, help="seeds of the study (override)")
    ap.add_argument("--budget", type=int, default=None, help="evaluations per run (override)")
    ap.add_argument("--fresh", action="store_true", help="delete the caches first")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers={args.workers}: expected an integer >= 1")
    settings = QUICK if args.quick else FULL
    try:
        if args.seeds is not None:
            settings = replace(settings, seeds=args.seeds)
        if args.budget is not None:
            settings = replace(
                settings, budget=args.budget, compare_at=min(settings.compare_at, args.budget)
            )
    except ValueError as exc:
        ap.error(f"--{str(exc).split('=')[0]}: {exc}")
    out = args.out or Path("results") / "paper" / ("quick" if args.quick else "")
    command = " ".join([PROG, *(argv if argv is not None else sys.argv[1:])])
    try:
        summary = run_study(
            settings,
            out,
            workers=args.workers,
            fresh=args.fresh,
            command=command,
            benchmarks=tuple(args.benchmark or COMMITTED_BENCHMARKS),
        )
    except StoreError as exc:  # a corrupt or foreign store under OUT/cache: bad input
        ap.error(str(exc))
    if args.json:
        print(json.dumps(_clean(summary)))
    else:
        _log(f"wrote {out}/README.md ({summary['timings']['wall_s'] / 60:.1f} min)")
    return 0
