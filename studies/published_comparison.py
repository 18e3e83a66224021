"""RBFBS on the 20-D test functions at the GPEME protocol, beside the published numbers.

Protocol of the published table (Liu, Zhang and Gielen, "A Gaussian process surrogate model
assisted evolutionary algorithm for medium scale expensive optimization problems" (GPEME),
IEEE TEVC 18(2), 2014): 20-D Ellipsoid, Rosenbrock, Ackley, Griewank, 500 evaluations, median
best value over the runs (30 runs there). We run ``rbfbs`` with its paper defaults,
``rbfbs-plus`` (the project's variant) beside it, and our own ``cmaes`` baseline as a sanity
check of the protocol, over ``--seeds`` seeds (10 by default).

Every run is written on its own, atomically (temporary file, then ``os.replace``), to
``OUT/runs/OPTIMIZER_PROBLEM_seedS.json`` with its best-so-far trace; a run whose file exists is
not repeated, so the script resumes after being killed. The tables are rebuilt from the run
files at the end (``--report-only`` rebuilds them without running anything).

    python -m studies.published_comparison --out results/optimizers   # full: 2 workers
    python -m studies.published_comparison --quick --out DIR   # 5-D, 80 evaluations, 2 seeds

Writes ``OUT/published_comparison.md`` and ``.csv`` (``OUT`` = ``--out``, default
results/optimizers relative to the current directory, or ``OUT/quick`` with ``--quick``).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

import optimizers
from benchmarks.functions import get_function
from tethernet_gym.cli._common import ArgumentParser, nonnegative_int, positive_int
from tethernet_gym.io import write_csv_atomic, write_text_atomic

#: Published medians at 20-D, 500 evaluations (GPEME paper, Table of its comparison).
PUBLISHED = {
    "ellipsoid": {"GPEME": 0.32, "CMA-ES": 150.0},
    "rosenbrock": {"GPEME": 127.0, "CMA-ES": 303.0},
    "ackley": {"GPEME": 3.77, "CMA-ES": 15.9},
    "griewank": {"GPEME": 1.17, "CMA-ES": 50.9},
}
FAMILIES = tuple(PUBLISHED)


def _run_one(optimizer: str, problem: str, seed: int, budget: int, path: str) -> str:
    """One run, written atomically to ``path``; module-level so that it pickles."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    fun = get_function(problem)
    t0 = time.perf_counter()
    res = optimizers.minimize(fun, budget=budget, optimizer=optimizer, seed=seed)
    wall = time.perf_counter() - t0
    f = res.history["f"].to_numpy(dtype=float)
    trace = np.minimum.accumulate(np.where(np.isfinite(f), f, np.inf))
    per_batch = res.history.groupby("batch_index")["optimizer_seconds"].sum()
    record = {
        "optimizer": optimizer,
        "problem": problem,
        "seed": seed,
        "budget": budget,
        "best_f": float(res.fun),
        "nfev": int(res.nfev),
        "wall_seconds": wall,
        "optimizer_seconds": float(res.optimizer_seconds),
        "max_batch_optimizer_seconds": float(per_batch.max()),
        "best_so_far": trace.tolist(),
    }
    write_text_atomic(Path(path), json.dumps(record))
    return path


def _load_runs(out: Path) -> list[dict]:
    runs = []
    for p in sorted((out / "runs").glob("*.json")):
        try:
            runs.append(json.loads(p.read_text()))
        except json.JSONDecodeError:  # a torn file cannot exist (atomic), but be safe
            continue
    return runs


def _verdict(table: Any, label: str, opt_name: str) -> list[str]:
    """The verdict lines of one optimiser against the published medians and our pycma."""
    lines: list[str] = []
    rb = table[table["optimizer"] == opt_name]
    if "beats_GPEME" in rb and len(rb):
        short = rb[~rb["beats_GPEME"].astype(bool)]
        lines += ["", f"## Verdict: {label}", ""]
        lost_c = rb[~rb["beats_CMA-ES"].astype(bool)]
        lines.append(
            f"{label} beats the published CMA-ES median on "
            f"{len(rb) - len(lost_c)} of {len(rb)} functions"
            + (f" (not on: {', '.join(lost_c['problem'])})." if len(lost_c) else ".")
        )
        if len(short):
            lines.append(
                f"{label} falls short of GPEME on: "
                + ", ".join(
                    f"{r['problem']} (median {r['median']:.3g} vs {r['published_GPEME']:.3g})"
                    for r in short.to_dict("records")
                )
                + "."
            )
        else:
            lines.append(f"{label}'s median is at or below GPEME's on every function.")
        ours = table[table["optimizer"] == "cmaes"].set_index("problem")["median"]
        if len(ours):
            mine = rb.set_index("problem")["median"]
            common = [p for p in mine.index if p in ours.index]
            wins = sum(bool(mine[p] < ours[p]) for p in common)
            lines.append(
                f"Against our own pycma baseline at the same protocol, {label}'s median is lower "
                f"on {wins} of {len(common)} functions."
            )
            below = [
                p
                for p in ours.index
                if p.split("-")[0] in PUBLISHED and ours[p] < PUBLISHED[p.split("-")[0]]["CMA-ES"]
            ]
            if below:
                lines.append(
                    f"Our pycma medians are below the published CMA-ES numbers on {len(below)} "
                    f"of {len(ours)} functions (the published run's settings, e.g. its initial "
                    "step size and start point, are not known to us), so 'beats the published "
                    "CMA-ES' is a weaker bar than it sounds; GPEME is the demanding comparison."
                )
    return lines


def write_report(out: Path, dim: int, budget: int) -> str:
    runs = [r for r in _load_runs(out) if r["budget"] == budget]
    if not runs:
        return "no runs yet"
    df = pd.DataFrame(runs)
    rows = []
    for (opt, problem), g in df.groupby(["optimizer", "problem"]):
        family = problem.split("-")[0]
        best = g["best_f"].to_numpy()
        row = {
            "problem": problem,
            "optimizer": opt,
            "runs": len(g),
            "median": float(np.median(best)),
            "q25": float(np.quantile(best, 0.25)),
            "q75": float(np.quantile(best, 0.75)),
            "min": float(best.min()),
            "max": float(best.max()),
            "median_wall_s": float(g["wall_seconds"].median()),
            "median_optimizer_s": float(g["optimizer_seconds"].median()),
        }
        if family in PUBLISHED and dim == 20 and budget == 500:
            row["published_GPEME"] = PUBLISHED[family]["GPEME"]
            row["published_CMA-ES"] = PUBLISHED[family]["CMA-ES"]
            row["beats_CMA-ES"] = bool(row["median"] < PUBLISHED[family]["CMA-ES"])
            row["beats_GPEME"] = bool(row["median"] < PUBLISHED[family]["GPEME"])
        rows.append(row)
    table = pd.DataFrame(rows).sort_values(["optimizer", "problem"])
    write_csv_atomic(table, out / "published_comparison.csv")

    lines = [
        "# RBFBS at the GPEME protocol",
        "",
        f"{dim}-D, {budget} evaluations per run, best value found (median over seeds). "
        "Written by `python -m studies.published_comparison`"
        + (" --quick (not the published protocol)." if dim != 20 or budget != 500 else "."),
        "Published numbers: median of 30 runs, from the GPEME paper (Liu et al., IEEE TEVC "
        "2014). `cmaes` is our pycma baseline (sigma0 = 1/4 of the box, random x0), run as a "
        "check of the protocol.",
        "",
        "| problem | optimizer | runs | median | q25 | q75 | min | max | GPEME | CMA-ES (pub.) |"
        " beats CMA-ES | beats GPEME | median s/run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.to_dict("records"):
        pub_g = f"{r['published_GPEME']:.4g}" if "published_GPEME" in r else "-"
        pub_c = f"{r['published_CMA-ES']:.4g}" if "published_CMA-ES" in r else "-"
        bc = {True: "yes", False: "**no**"}.get(r.get("beats_CMA-ES"), "")
        bg = {True: "yes", False: "no"}.get(r.get("beats_GPEME"), "")
        lines.append(
            f"| {r['problem']} | {r['optimizer']} | {r['runs']} | {r['median']:.4g} | "
            f"{r['q25']:.4g} | {r['q75']:.4g} | {r['min']:.4g} | {r['max']:.4g} | "
            f"{pub_g} | {pub_c} | {bc} | {bg} | {r['median_wall_s']:.1f} |"
        )
    for label, opt_name in (("RBFBS", "rbfbs"), ("RBFBS-plus", "rbfbs-plus")):
        lines += _verdict(table, label, opt_name)
    text = "\n".join(lines) + "\n"
    write_text_atomic(out / "published_comparison.md", text)
    return text


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=positive_int, default=10, help="seeds 0..N-1 (default 10)")
    parser.add_argument("--optimizers", default="rbfbs,rbfbs-plus,cmaes")
    parser.add_argument(
        "--workers", type=positive_int, default=2, help="process pool size (default 2)"
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="5-D, 80 evaluations, 2 seeds, into OUT/quick: a smoke test",
    )
    parser.add_argument("--out", type=Path, default=Path("results/optimizers"))
    parser.add_argument("--report-only", action="store_true")
    parser.add_argument("--nice", type=nonnegative_int, default=10, help="niceness of the workers")
    args = parser.parse_args(argv)

    dim, budget, seeds, out = 20, 500, args.seeds, args.out
    if args.quick:
        dim, budget, seeds, out = 5, 80, min(args.seeds, 2), args.out / "quick"
    if not args.report_only:
        todo = []
        for opt in args.optimizers.split(","):
            for family in FAMILIES:
                for seed in range(seeds):
                    problem = f"{family}-{dim}d"
                    path = out / "runs" / f"{opt}_{problem}_seed{seed}.json"
                    if not path.exists():
                        todo.append((opt, problem, seed, budget, str(path)))
        print(f"{len(todo)} runs to do into {out}", file=sys.stderr)
        os.environ["OMP_NUM_THREADS"] = "1"
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        os.environ["MKL_NUM_THREADS"] = "1"
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(
            args.workers, mp_context=ctx, initializer=os.nice, initargs=(args.nice,)
        ) as pool:
            futures = [pool.submit(_run_one, *t) for t in todo]
            for i, fut in enumerate(as_completed(futures), 1):
                print(f"[{i}/{len(todo)}] {Path(fut.result()).name}", file=sys.stderr, flush=True)
    print(write_report(out, dim, budget))
    return 0


if __name__ == "__main__":
    sys.exit(main())
