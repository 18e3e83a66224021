"""The optimisers' own time per batch (not the objective's), written under ``--out``.

RBFBS targets (issue 4): at most 0.5 s per iteration (three points) with 200 evaluated points
in 5-D, at most 2 s with 500 points in 20-D, on this machine. The state is real: RBFBS is run
on the Ellipsoid up to the number of points, then ``ask()`` (one full iteration of Algorithm 1:
RBF fit, NSGA-II 100 x 100, JADE 100 x 100, batch assembly) is timed ``--repeats`` times after
one warm-up call, on the same state, and the median is reported, with a breakdown by stage.
A second table gives every optimiser's median time per batch on a 5-D problem.

    python -m studies.optimizer_overhead --out results/optimizers   # OUT/overhead.md
    python -m studies.optimizer_overhead --quick --out DIR   # fewer repeats, no peer table
    python -m studies.optimizer_overhead --iterations --out DIR   # every optimiser, below

``--iterations`` times one iteration (``ask`` plus the ``tell`` of its q = 4 points) of every
installed optimiser at 200 evaluated points in 5-D and 500 in 20-D (``ITERATION_CASES``; issue
15's bar: ``rbfbs-plus`` <= 1 s at 200 points in 5-D). The state: optimisers that accept told
points they did not ask for (``WARM``) are told that many uniform random points of the
Ellipsoid; the others run on the Ellipsoid up to that many points (skipped when that takes
longer than ``--state-seconds``). Median of ``--repeats`` iterations after one warm-up.
PPO updates its policy once a rollout (``n_steps`` asks), so its median is a policy forward
pass; the update is the outlier in the row's "all s".

The machine is shared (2 cores); the table records the load average at the start and end.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist

import optimizers
from benchmarks.functions import get_function
from optimizers.jade import jade
from optimizers.nsde import nsde
from optimizers.rbf import RBFSurrogate
from tethernet_gym.cli._common import ArgumentParser, positive_float, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic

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

    fun = get_function(f"ellipsoid-{dim}d")
    opt: Any = optimizers.get("rbfbs", bounds=fun.bounds, seed=seed)  # an RBFBS: .c, .to_unit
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
    return {
        "dim": dim,
        "n_points": n_points,
        "ask_median_s": ask,
        "ask_times_s": ask_times,
        "rbf_fit_s": fit,
        "nsga2_s": nsga,
        "jade_s": jd,
        "smoothing": model.smoothing,
    }


def peers_table(dim: int, budget: int, seed: int = 0) -> list[dict]:

    fun = get_function(f"ellipsoid-{dim}d")
    rows: list[dict] = []
    for name in optimizers.available():
        try:
            res = optimizers.minimize(fun, budget=budget, optimizer=name, seed=seed)
        except ImportError as exc:  # an optional dependency missing
            rows.append({"optimizer": name, "error": str(exc)})
            continue
        per_batch = res.history.groupby("batch_index")["optimizer_seconds"].sum()
        sizes = res.history.groupby("batch_index").size()
        rows.append(
            {
                "optimizer": name,
                "batches": int(res.nit),
                "median_batch_size": float(sizes.median()),
                "median_batch_s": float(per_batch.median()),
                "max_batch_s": float(per_batch.max()),
                "total_s": float(res.optimizer_seconds),
                "median_s_per_point": float((per_batch / sizes).median()),
            }
        )
    return rows


ITERATION_CASES = ((5, 200), (20, 500))
#: optimisers whose state is the told points alone (a warm start is a real state)
WARM = ("rbfbs", "rbfbs-plus", "botorch-qlognei", "turbo", "random", "lhs")


def iteration_time(
    name: str,
    dim: int,
    n_points: int,
    repeats: int,
    q: int = 4,
    state_seconds: float = 300.0,
    seed: int = 0,
) -> dict:
    """Median seconds of one ``ask`` + ``tell`` of ``name`` with ``n_points`` told (5 repeats)."""

    fun = get_function(f"ellipsoid-{dim}d")
    row: dict = {"optimizer": name, "dim": dim, "n_points": n_points, "q": q}
    try:
        opt = optimizers.get(
            name, bounds=fun.bounds, seed=seed, batch_size=q, budget=n_points + q * (repeats + 2)
        )
    except ValueError as exc:  # a missing optional library, or a budget the optimiser refuses
        return {**row, "error": str(exc)}
    t_state = time.perf_counter()
    if name in WARM:
        X = opt.from_unit(np.random.default_rng(seed).random((n_points, dim)))
        opt.n_asks = max(opt.n_asks, 1)  # past the initial design
        opt.tell(X, fun(X))
        row["state"] = "told"
    else:
        while len(opt.y) < n_points:
            if time.perf_counter() - t_state > state_seconds:
                return {**row, "error": f"state not reached in {state_seconds:.0f} s"}
            X = opt.ask()[: n_points - len(opt.y)]
            opt.tell(X, fun(X))
        row["state"] = "run"

    def step() -> None:
        X = opt.ask()
        opt.tell(X, fun(X))

    med, times = _median_time(step, repeats)
    return {**row, "median_s": med, "times_s": times}


def iterations_main(args: argparse.Namespace) -> int:

    names = [r["name"] for r in optimizers.describe() if r["installed"]]
    if args.optimizers:
        names = [n for n in names if n in args.optimizers]
    load0 = os.getloadavg()
    rows = []
    for dim, n in ITERATION_CASES:
        for name in names:
            print(f"{name} {dim}-D with {n} points ...", file=sys.stderr, flush=True)
            rows.append(
                iteration_time(name, dim, n, args.repeats, state_seconds=args.state_seconds)
            )
    load1 = os.getloadavg()
    lines = [
        "# Time per iteration of every optimiser (q = 4)",
        "",
        f"`python -m studies.optimizer_overhead --iterations --repeats {args.repeats}"
        + (f" --optimizers {' '.join(args.optimizers)}" if args.optimizers else "")
        + "`. "
        f"{os.cpu_count()} cores, shared; load average {load0[0]:.1f} at the start, "
        f"{load1[0]:.1f} at the end. Median of {args.repeats} iterations (ask + tell of "
        "4 points) after a warm-up.",
        "",
        "| optimizer | d | evaluated points | state | median s/iteration | all s |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        if "error" in r:
            lines.append(
                f"| {r['optimizer']} | {r['dim']} | {r['n_points']} | not measured: "
                f"{r['error']} | | |"
            )
            continue
        lines.append(
            f"| {r['optimizer']} | {r['dim']} | {r['n_points']} | {r['state']} | "
            f"{r['median_s']:.3f} | {', '.join(f'{t:.2f}' for t in r['times_s'])} |"
        )
    text = "\n".join(lines) + "\n"
    write_text_atomic(args.out / "iteration.md", text)
    write_json_atomic(args.out / "iteration.json", {"rows": rows, "load": [load0, load1]})
    print(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=positive_int, default=7)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("results/optimizers"))
    parser.add_argument(
        "--iterations",
        action="store_true",
        help="time one iteration of every optimiser (see the module docstring)",
    )
    parser.add_argument("--optimizers", nargs="*", help="with --iterations: only these")
    parser.add_argument("--state-seconds", type=positive_float, default=300.0)
    args = parser.parse_args(argv)
    if args.iterations:
        return iterations_main(args)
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
        "Written by `python -m studies.optimizer_overhead`"
        + (" --quick" if args.quick else "")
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
            f"{r['nsga2_s']:.3f} | {r['jade_s']:.3f} | {times} |"
        )
    if peers:
        lines += [
            "",
            "## Every optimiser, 5-D Ellipsoid, 100 evaluations (seed 0)",
            "",
            "Time per batch = the optimiser's `ask` plus the `tell` of that batch "
            "(history column `optimizer_seconds` summed over the batch).",
            "",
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
                f"{r['median_s_per_point']:.4f} | {r['total_s']:.2f} |"
            )
    text = "\n".join(lines) + "\n"
    name = "overhead_quick" if args.quick else "overhead"
    write_text_atomic(args.out / f"{name}.md", text)
    write_json_atomic(
        args.out / f"{name}.json", {"rbfbs": cases, "peers": peers, "load": [load0, load1]}
    )
    print(text)
    return 0 if all(r["meets_target"] for r in cases) else 1


if __name__ == "__main__":
    sys.exit(main())
