"""The optimisers' own time per batch (not the objective's), written to results/optimizers/.

RBFBS targets (issue 4): at most 0.5 s per iteration (three points) with 200 evaluated points
in 5-D, at most 2 s with 500 points in 20-D, on this machine. The state is real: RBFBS is run
on the Ellipsoid up to the number of points, then ``ask()`` (one full iteration of Algorithm 1:
RBF fit, NSGA-II 100 x 100, JADE 100 x 100, batch assembly) is timed ``--repeats`` times after
one warm-up call, on the same state, and the median is reported, with a breakdown by stage.
A second table gives every optimiser's median time per batch on a 5-D problem.

    python -m benchmarks.optimizer_overhead            # writes results/optimizers/overhead.md
    python -m benchmarks.optimizer_overhead --quick    # fewer repeats, no peer table

The machine is shared (2 cores); the table records the load average at the start and end.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = ((5, 200, 0.5), (20, 500, 2.0))  # dimension, evaluated points, target seconds


def _median_time(fn, repeats: int) -> tuple[float, list[float]]:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), times


def rbfbs_case(dim: int, n_points: int, repeats: int, seed: int = 0) -> dict:
    from scipy.spatial.distance import cdist

    import optimizers
    from benchmarks.functions import get_function
    from optimizers.jade import jade
    from optimizers.nsde import nsde
    from optimizers.rbf import RBFSurrogate

    fun = get_function(f"ellipsoid-{dim}d")
    opt = optimizers.get("rbfbs", bounds=fun.bounds, seed=seed)
    while len(opt.y) < n_points:  # a real run's state
        X = opt.ask()[: n_points - len(opt.y)]
        opt.tell(X, fun(X))
    ask, ask_times = _median_time(opt.ask, repeats)

    D = opt.to_unit(opt.X)
    rng = np.random.default_rng(seed)
    fit, _ = _median_time(lambda: RBFSurrogate(D, opt.y, c=opt.c), repeats)
    model = RBFSurrogate(D, opt.y, c=opt.c)
    lo, hi = np.zeros(dim), np.ones(dim)

    def bi(U):
        return np.column_stack([model(U), -cdist(U, D).min(axis=1)])

    nsga, _ = _median_time(lambda: nsde(bi, lo, hi, rng), repeats)
    jd, _ = _median_time(lambda: jade(model, (lo, hi), seed=rng), repeats)
    return {"dim": dim, "n_points": n_points, "ask_median_s": ask, "ask_times_s": ask_times,
            "rbf_fit_s": fit, "nsga2_s": nsga, "jade_s": jd, "smoothing": model.smoothing}


def peers_table(dim: int, budget: int, seed: int = 0) -> list[dict]:
    import optimizers
    from benchmarks.functions import get_function

    fun = get_function(f"ellipsoid-{dim}d")
    rows = []
    for name in optimizers.available():
        try:
            res = optimizers.minimize(fun, budget=budget, optimizer=name, seed=seed)
        except ImportError as exc:  # an optional dependency missing
            rows.append({"optimizer": name, "error": str(exc)})
            continue
        per_batch = res.history.groupby("batch_index")["optimizer_seconds"].sum()
        sizes = res.history.groupby("batch_index").size()
        rows.append({
            "optimizer": name, "batches": int(res.nit),
            "median_batch_size": float(sizes.median()),
            "median_batch_s": float(per_batch.median()),
            "max_batch_s": float(per_batch.max()),
            "total_s": float(res.optimizer_seconds),
            "median_s_per_point": float((per_batch / sizes).median()),
        })
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "optimizers")
    args = parser.parse_args(argv)
    repeats = 3 if args.quick else args.repeats
    load0 = os.getloadavg()

    cases = []
    for dim, n, target in CASES:
        print(f"rbfbs {dim}-D with {n} points ...", file=sys.stderr, flush=True)
        row = rbfbs_case(dim, n, repeats)
        row["target_s"] = target
        row["meets_target"] = bool(row["ask_median_s"] <= target)
        cases.append(row)
    peers = [] if args.quick else peers_table(5, 100)
    load1 = os.getloadavg()

    lines = [
        "# Optimiser overhead",
        "",
        "Written by `benchmarks/optimizer_overhead.py`" + (" --quick" if args.quick else "")
        + f". Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"shared; load average {load0[0]:.1f} at the start, {load1[0]:.1f} at the end.",
        "",
        "## RBFBS, one iteration (three points)",
        "",
        "State: RBFBS run on the Ellipsoid up to the given number of evaluated points; then "
        f"`ask()` timed {repeats} times after a warm-up (median), and its stages alone.",
        "",
        "| d | evaluated points | ask (median s) | target s | met | RBF fit s | NSGA-II s |"
        " JADE s | all ask times s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in cases:
        times = ", ".join(f"{t:.3f}" for t in r["ask_times_s"])
        lines.append(
            f"| {r['dim']} | {r['n_points']} | {r['ask_median_s']:.3f} | {r['target_s']} | "
            f"{'yes' if r['meets_target'] else '**no**'} | {r['rbf_fit_s']:.4f} | "
            f"{r['nsga2_s']:.3f} | {r['jade_s']:.3f} | {times} |")
    if peers:
        lines += [
            "", "## Every optimiser, 5-D Ellipsoid, 100 evaluations (seed 0)", "",
            "Time per batch = the optimiser's `ask` plus the `tell` of that batch "
            "(history column `optimizer_seconds` summed over the batch).", "",
            "| optimizer | batches | median batch size | median s/batch | max s/batch |"
            " median s/point | total s |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in peers:
            if "error" in r:
                lines.append(f"| {r['optimizer']} | not run: {r['error']} | | | | | |")
                continue
            lines.append(
                f"| {r['optimizer']} | {r['batches']} | {r['median_batch_size']:.0f} | "
                f"{r['median_batch_s']:.4f} | {r['max_batch_s']:.4f} | "
                f"{r['median_s_per_point']:.4f} | {r['total_s']:.2f} |")
    text = "\n".join(lines) + "\n"
    args.out.mkdir(parents=True, exist_ok=True)
    name = "overhead_quick" if args.quick else "overhead"
    (args.out / f"{name}.md").write_text(text)
    (args.out / f"{name}.json").write_text(json.dumps({"rbfbs": cases, "peers": peers,
                                                       "load": [load0, load1]}, indent=1))
    print(text)
    return 0 if all(r["meets_target"] for r in cases) else 1


if __name__ == "__main__":
    sys.exit(main())
