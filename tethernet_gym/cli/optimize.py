"""``tethernet optimize``: optimise the EDB design of a preset (maximise de, paper eq. (14)).

    tethernet optimize --optimizer rbfbs --budget 60 --seed 0 --json
    tethernet optimize --optimizer cmaes --budget 100 --seed 1 --preset chen2019-coarse \\
        --set n_stitches=12 --option sigma0=0.3 --workers 2 --history runs/cmaes.csv

Progress (a tqdm bar) goes to stderr; ``--json`` prints one JSON object on stdout with at least
``optimizer``, ``best_design``, ``best_de``, ``n_evaluations``.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from tqdm import tqdm

import optimizers
from tethernet_gym.cli._common import (
    UsageError,
    add_allow_large,
    apply_allow_large,
    name,
    nonnegative_int,
    output_file,
    parse_assignments,
    positive_int,
    print_json,
)
from tethernet_gym.compile_notice import warm_up
from tethernet_gym.io import write_csv_atomic, write_parquet_atomic
from tethernet_gym.problem import tethernet_problem

PROG = "tethernet optimize"


def _described() -> dict[str, dict[str, Any]]:
    """``optimizers.describe()`` by name: each optimiser's extra and whether it is installed."""
    return {d["name"]: d for d in optimizers.describe()}


def listing() -> str:
    """The optimiser names, each optional one marked with its extra (and whether present)."""
    parts = []
    for opt, d in _described().items():
        if d["extra"]:
            state = "installed" if d["installed"] else "not installed"
            parts.append(f"{opt} (extra {d['extra']}, {state})")
        else:
            parts.append(opt)
    return ", ".join(parts)


def refuse_missing(optimizer: str) -> None:
    """``UsageError`` naming the extra to install when ``optimizer`` needs a missing one."""
    d = _described().get(optimizer)
    if d is not None and not d["installed"]:
        extra = d["extra"]
        raise UsageError(
            f"--optimizer {optimizer}: needs the optional dependencies of the {extra!r} extra; "
            f"install them with pip install 'tethernet-gym[{extra}]'"
        )


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "optimize",
        help="optimise the EDB stitch stiffnesses of a preset (maximise de)",
        description="Optimise the EDB design of a preset: minimise -de (paper eq. 14) with one "
        "of the optimisers of the optimizers package.",
    )
    p.add_argument("--optimizer", type=name, required=True, help=f"one of {listing()}")
    p.add_argument("--budget", required=True, type=positive_int, help="number of simulations")
    p.add_argument("--seed", required=True, type=nonnegative_int, help="random seed")
    p.add_argument("--preset", type=name, default="chen2019", help="net preset (default chen2019)")
    p.add_argument(
        "--batch-size",
        type=positive_int,
        default=None,
        help="points per batch (default: the optimiser's own; rbfbs 3)",
    )
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        dest="overrides",
        help="override a preset field (repeatable)",
    )
    p.add_argument(
        "--option",
        action="append",
        metavar="KEY=VALUE",
        dest="options",
        help="optimiser constructor argument (repeatable), e.g. n0=20",
    )
    p.add_argument(
        "--workers",
        type=nonnegative_int,
        default=0,
        help="evaluate each batch on a process pool of this size (default 0: in "
        "this process, simulate_batch spreads a batch over the cores)",
    )
    p.add_argument(
        "--history",
        type=output_file,
        default=None,
        help="write the evaluation history to this .csv or .parquet file",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_allow_large(p)
    p.set_defaults(func=run)


def run(args: Any) -> int:
    apply_allow_large(args)
    if args.optimizer not in optimizers.available():
        raise UsageError(
            f"--optimizer: unknown optimizer {args.optimizer!r}; available: {listing()}"
        )
    refuse_missing(args.optimizer)
    if args.history is not None and args.history.suffix not in (".csv", ".parquet"):
        raise UsageError(f"--history: expected a .csv or .parquet file, got {args.history}")
    overrides = parse_assignments(args.overrides, option="--set")
    options = parse_assignments(args.options, option="--option")

    problem = tethernet_problem(args.preset, **overrides)
    # fail on bad options and budgets before the first simulation (a missing optional
    # dependency raises optimizers.MissingDependencyError, a ValueError naming the extra)
    optimizers.get(
        args.optimizer,
        bounds=problem.bounds,
        seed=args.seed,
        batch_size=args.batch_size,
        budget=args.budget,
        **options,
    )
    warm_up(PROG, "batch")

    bar = tqdm(
        total=args.budget,
        file=sys.stderr,
        unit="sim",
        desc=args.optimizer,
        disable=args.no_progress,
        dynamic_ncols=True,
    )
    best = {"de": float("-inf")}

    def progress(rows: Any) -> None:
        ok = rows.loc[~rows["failed"], "f"]
        if len(ok):
            best["de"] = max(best["de"], -float(ok.min()))
        bar.update(len(rows))
        bar.set_postfix(best_de=f"{best['de']:.3f}")

    executor = None
    t0 = time.perf_counter()
    try:
        if args.workers:
            executor = ProcessPoolExecutor(args.workers)
        res = optimizers.minimize(
            problem,
            budget=args.budget,
            optimizer=args.optimizer,
            seed=args.seed,
            batch_size=args.batch_size,
            executor=executor,
            callback=progress,
            **options,
        )
    finally:
        bar.close()
        if executor is not None:
            executor.shutdown()
    wall = time.perf_counter() - t0

    if args.history is not None:
        write = write_csv_atomic if args.history.suffix == ".csv" else write_parquet_atomic
        write(res.history, args.history)

    rec = res.recommendation
    payload = {
        "optimizer": res.optimizer,
        "best_design": res.x,
        "best_de": -res.fun,
        "n_evaluations": res.nfev,
        "n_failed": int(res.history["failed"].sum()),
        "recommended_design": rec.x,
        "recommended_de": -rec.f,
        "preset": args.preset,
        "overrides": overrides,
        "seed": args.seed,
        "budget": args.budget,
        "batch_size": args.batch_size,
        "n_batches": res.nit,
        "message": res.message,
        "success": res.success,
        "wall_time_s": wall,
        "optimizer_seconds": res.optimizer_seconds,
        "eval_seconds": res.eval_seconds,
    }
    if args.json:
        print_json(payload)
    else:
        design = ", ".join(f"{v:.4g}" for v in res.x)
        print(
            f"{res.optimizer}: best de = {-res.fun:.4f} m at [{design}] after {res.nfev} "
            f"simulations ({payload['n_failed']} failed), {wall:.1f} s"
        )
    return 0 if res.success else 1
