"""``tethernet-bench``: run a benchmark, report on it, export it (``python -m benchmarks``).

    tethernet-bench run --problems P1,P2 --optimizers O1,O2 --budgets 50,100,200 --seeds N
                        --out DIR [--workers K | --dask-scheduler ADDRESS]
                        [--batch-sizes 1,4] [--plugin MODULE ...] [--json]
    tethernet-bench report DIR [--json]
    tethernet-bench export DIR [--format coco|iohprofiler|all] [--to PATH] [--json]
    tethernet-bench repair DIR [--json]
    tethernet-bench problems [--plugin MODULE ...] [--json]

Exit status: 0 success; 2 bad usage or bad input (one line naming the field or value, no
traceback); 1 any other failure (e.g. runs that still failed after their retries: the others
are kept, rerun the command to retry them). ``--json`` prints exactly one JSON object on stdout;
progress and messages go to stderr.
"""

from __future__ import annotations

import argparse

from benchmarks import commands
from tethernet_gym.cli._common import (
    EXIT_FAILURE,
    EXIT_OK,
    EXIT_USAGE,
    ArgumentParser,
    main_status,
)

__all__ = ["EXIT_FAILURE", "EXIT_OK", "EXIT_USAGE", "build_parser", "main"]
_Parser = ArgumentParser  # the project's one CLI kit (one-line errors, exit 2)


# -- parser ----------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="tethernet-bench",
        description=(
            "Benchmark optimisers on TetherNet-v0 and test functions: every evaluation stored, "
            "resumable, in parallel or on a Dask cluster; reports with the statistics of "
            "COCO, IOHprofiler and Bayesmark."
        ),
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser(
        "run",
        help="run (or resume) a benchmark",
        description=(
            "One run per (problem, optimizer, batch track, seed) at the largest budget; every "
            "budget is a checkpoint whose recommendation is scored on a held-out set. Rerunning "
            "resumes (finished runs are skipped, unfinished ones reuse their stored "
            "evaluations); a larger request on the same directory extends it."
        ),
    )
    run.add_argument(
        "--problems",
        required=True,
        help="comma-separated: tethernet-v0, tethernet-PRESET, NAME-dD "
        "(ellipsoid, rosenbrock, ackley, griewank, rastrigin, sphere)",
    )
    run.add_argument(
        "--optimizers",
        required=True,
        help="comma-separated optimizer names (tethernet-bench problems lists them)",
    )
    run.add_argument(
        "--budgets",
        required=True,
        help="comma-separated evaluation budgets, increasing, e.g. 50,100,200",
    )
    run.add_argument("--seeds", type=int, default=10, help="seeds per optimizer (default 10)")
    run.add_argument(
        "--out",
        required=True,
        help="benchmark directory (created if missing; an existing benchmark "
        "there is resumed or extended)",
    )
    run.add_argument(
        "--master-seed",
        type=int,
        default=0,
        help="the one seed all run seeds derive from (default 0)",
    )
    batch = run.add_mutually_exclusive_group()
    batch.add_argument(
        "--batch-size",
        type=int,
        default=None,
        help="points per ask for every optimizer (default: each optimizer's own)",
    )
    batch.add_argument(
        "--batch-sizes",
        default=None,
        metavar="Q1,Q2",
        help="batch tracks: every optimizer runs at each q (e.g. 1,4; 0 = each "
        "optimizer's own); results are keyed by batch_size",
    )
    run.add_argument(
        "--plugin",
        action="append",
        metavar="MODULE",
        help="module that registers optimizers/problems, imported here and in "
        "every worker (repeatable)",
    )
    run.add_argument(
        "--heldout-k",
        type=int,
        default=32,
        metavar="K",
        help="held-out scenarios scoring each recommendation (default 32)",
    )
    where = run.add_mutually_exclusive_group()
    where.add_argument(
        "--workers",
        type=int,
        default=1,
        help="local processes running runs in parallel (default 1: here)",
    )
    where.add_argument(
        "--dask-scheduler",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster (e.g. tcp://host:8786); DIR must be on a "
        "filesystem the workers share",
    )
    run.add_argument(
        "--option",
        action="append",
        metavar="OPTIMIZER.KEY=VALUE",
        help="optimizer constructor option, repeatable (e.g. rbfbs.n0=20)",
    )
    run.add_argument(
        "--retries",
        type=int,
        default=3,
        help="retries of a run that fails or whose worker dies (default 3)",
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    run.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    run.set_defaults(func=commands.run)

    rep = sub.add_parser(
        "report",
        help="tables, figures and DIR/index.html",
        description=(
            "Median and IQR of the held-out score per budget and batch track, fixed-target tables "
            "and ECDFs, normalised scores, pairwise Mann-Whitney U with Holm correction, A12 and "
            "the difference detectable at 80 % power, convergence plots, data profiles; written "
            "into DIR (tables/, figures/, report.md, index.html)."
        ),
    )
    rep.add_argument("dir", metavar="DIR", help="benchmark directory")
    rep.add_argument(
        "--alpha", type=float, default=0.05, help="significance level of the tests (default 0.05)"
    )
    rep.add_argument(
        "--baseline",
        default="random",
        help="optimizer the normalised score is relative to (default random)",
    )
    rep.add_argument("--no-figures", action="store_true", help="tables only")
    rep.add_argument(
        "--exports",
        action="store_true",
        help="also write the COCO and IOHprofiler exports (DIR/exports)",
    )
    rep.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    rep.set_defaults(func=commands.report)

    exp = sub.add_parser(
        "export",
        help="write COCO / IOHprofiler analyser files",
        description="Export every evaluation to the formats read by COCO's "
        "cocopp and by IOHanalyzer.",
    )
    exp.add_argument("dir", metavar="DIR", help="benchmark directory")
    exp.add_argument("--format", default="all", help="coco, iohprofiler or all (default)")
    exp.add_argument("--to", default=None, help="destination (default DIR/exports)")
    exp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    exp.set_defaults(func=commands.export)

    fix = sub.add_parser(
        "repair", help="rebuild a damaged evaluations.parquet from the run journals"
    )
    fix.add_argument("dir", metavar="DIR", help="benchmark directory")
    fix.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    fix.set_defaults(func=commands.repair)

    prob = sub.add_parser(
        "problems",
        help="list problems (dimension, cost of one evaluation, held-out score) and optimizers",
    )
    prob.add_argument(
        "--plugin",
        action="append",
        metavar="MODULE",
        help="also list what MODULE registers (repeatable)",
    )
    prob.add_argument(
        "--measure",
        action="store_true",
        help="time one evaluation of each problem (after the kernels compile; slow for "
        "TetherNet: minutes)",
    )
    prob.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    prob.set_defaults(func=commands.problems)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``tethernet-bench`` with ``argv``; the exit status (the kit's: 0, 1, 2; 130 when
    interrupted, what was stored is kept)."""
    return main_status(
        build_parser(),
        argv,
        lambda args: f"tethernet-bench {args.command}",
        interrupted="interrupted; what was stored is kept, rerun the same command to resume",
        interrupt_status=130,
    )


if __name__ == "__main__":
    raise SystemExit(main())
