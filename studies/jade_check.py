"""JADE on its own against the JADE paper's published means (Zhang and Sanderson 2009, Table).

30-D Sphere (f1, [-100, 100]^30, 1500 generations, published mean 1.3e-54) and Ackley (f10,
[-32, 32]^30, 2000 generations, published mean 4.4e-15), population 100, c = 0.1, p = 0.05,
with archive; the paper averages 50 runs. Target (issue 4): our mean at or below 10 times the
published mean.

    python -m studies.jade_check --out results/optimizers   # 50 runs each: OUT/jade_check.md
    python -m studies.jade_check --quick --out DIR   # 5 runs each: OUT/jade_check_quick.md
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import functions
from optimizers.jade import jade
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic

#: name -> (function name in benchmarks.functions, half-width, generations, published mean)
CASES = {
    "sphere-30d": ("sphere", 100.0, 1500, 1.3e-54),
    "ackley-30d": ("ackley", 32.0, 2000, 4.4e-15),
}


def run_case(name: str, runs: int) -> dict:
    fname, half, gens, published = CASES[name]
    fun = getattr(functions, fname)
    bounds = (np.full(30, -half), np.full(30, half))
    values: list[float] = []
    seconds: list[float] = []
    for seed in range(runs):
        t0 = time.perf_counter()
        res = jade(fun, bounds, pop_size=100, generations=gens, seed=seed)
        seconds.append(time.perf_counter() - t0)
        values.append(res.fun)
    best = np.array(values)
    return {
        "case": name,
        "generations": gens,
        "runs": runs,
        "mean": float(best.mean()),
        "std": float(best.std()),
        "median": float(np.median(best)),
        "max": float(best.max()),
        "published_mean": published,
        "ratio_to_published": float(best.mean() / published),
        "meets_target": bool(best.mean() <= 10 * published),
        "median_seconds": float(np.median(seconds)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=positive_int, default=50)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("results/optimizers"))
    args = parser.parse_args(argv)
    runs = 5 if args.quick else args.runs
    rows = [run_case(name, runs) for name in CASES]
    lines = [
        "# JADE alone against the JADE paper",
        "",
        "Written by `python -m studies.jade_check`"
        + (" --quick" if args.quick else "")
        + ". `optimizers.jade.jade`, population 100, c = 0.1, p = 0.05, with archive, seeds "
        f"0..{runs - 1}. Published: Zhang and Sanderson (2009), JADE with archive, mean of 50 "
        "runs. Target: mean <= 10 x published.",
        "",
        "| problem | generations | runs | mean | std | median | max | published mean |"
        " mean / published | target met | s/run |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['case']} | {r['generations']} | {r['runs']} | {r['mean']:.3g} | "
            f"{r['std']:.3g} | {r['median']:.3g} | {r['max']:.3g} | {r['published_mean']:.3g} | "
            f"{r['ratio_to_published']:.3g} | {'yes' if r['meets_target'] else '**no**'} | "
            f"{r['median_seconds']:.2f} |"
        )
    lines += [
        "",
        "Ackley in double precision: f(0) evaluates to 4.44e-16 (one unit in the last "
        "place of 20 + e, not 0); values of a few 1e-15 are rounding noise around the "
        "optimum, which is where the published 4.4e-15 also sits.",
    ]
    text = "\n".join(lines) + "\n"
    stem = "jade_check_quick" if args.quick else "jade_check"
    write_text_atomic(args.out / f"{stem}.md", text)
    write_json_atomic(args.out / f"{stem}.json", rows)
    print(text)
    return 0 if all(r["meets_target"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
