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
from pathlib import Path
from typing import Any

from tethernet_gym.cli._common import UsageError, parse_assignments, print_json


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "optimize",
        help="optimise the EDB stitch stiffnesses of a preset (maximise de)",
        description="Optimise the EDB design of a preset: minimise -de (paper eq. 14) with one "
                    "of the optimisers of the optimizers package.",
    )
    p.add_argument("--optimizer", required=True,
                   help="optimiser name (rbfbs, nsga2, cmaes, ppo, random, lhs, optuna-tpe, "
                        "optuna-gp, jade)")
    p.add_argument("--budget", required=True, type=int, help="number of simulations")
    p.add_argument("--seed", required=True, type=int, help="random seed")
    p.add_argument("--preset", default="chen2019", help="net preset (default chen2019)")
    p.add_argument("--batch-size", type=int, default=None,
                   help="points per batch (default: the optimiser's own; rbfbs 3)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", dest="overrides",
                   help="override a preset field (repeatable)")
    p.add_argument("--option", action="append", metavar="KEY=VALUE", dest="options",
                   help="optimiser constructor argument (repeatable), e.g. n0=20")
    p.add_argument("--workers", type=int, default=0,
                   help="evaluate each batch on a process pool of this size (default 0: in "
                        "this process, simulate_batch spreads a batch over the cores)")
    p.add_argument("--history", type=Path, default=None,
                   help="write the evaluation history to this .csv or .parquet file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def run(args: Any) -> int:
    import optimizers
    from tethernet_gym.problem import tethernet_problem

    if args.optimizer not in optimizers.available():
        raise UsageError(f"--optimizer: unknown optimizer {args.optimizer!r}; available: "
                         f"{', '.join(optimizers.available())}")
    if args.budget < 1:
        raise UsageError(f"--budget: expected a positive integer, got {args.budget}")
    if args.batch_size is not None and args.batch_size < 1:
        raise UsageError(f"--batch-size: expected a positive integer, got {args.batch_size}")
    if args.workers < 0:
        raise UsageError(f"--workers: expected an integer >= 0, got {args.workers}")
    if args.history is not None and args.history.suffix not in (".csv", ".parquet"):
        raise UsageError(f"--history: expected a .csv or .parquet file, got {args.history}")
    overrides = parse_assignments(args.overrides, option="--set")
    options = parse_assignments(args.options, option="--option")

    problem = tethernet_problem(args.preset, **overrides)
    # fail on bad options and budgets before the first simulation
    optimizers.get(args.optimizer, bounds=problem.bounds, seed=args.seed,
                   batch_size=args.batch_size, budget=args.budget, **options)

    from tqdm import tqdm

    bar = tqdm(total=args.budget, file=sys.stderr, unit="sim", desc=args.optimizer,
               disable=args.no_progress, dynamic_ncols=True)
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
            from concurrent.futures import ProcessPoolExecutor

            executor = ProcessPoolExecutor(args.workers)
        res = optimizers.minimize(problem, budget=args.budget, optimizer=args.optimizer,
                                  seed=args.seed, batch_size=args.batch_size,
                                  executor=executor, callback=progress, **options)
    finally:
        bar.close()
        if executor is not None:
            executor.shutdown()
    wall = time.perf_counter() - t0

    if args.history is not None:
        args.history.parent.mkdir(parents=True, exist_ok=True)
        if args.history.suffix == ".csv":
            res.history.to_csv(args.history, index=False)
        else:
            res.history.to_parquet(args.history, index=False)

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
        print(f"{res.optimizer}: best de = {-res.fun:.4f} m at [{design}] after {res.nfev} "
              f"simulations ({payload['n_failed']} failed), {wall:.1f} s")
    return 0 if res.success else 1
