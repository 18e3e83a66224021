"""Simulator speed: one deployment, a fresh process's first call, and batch throughput.

    python -m benchmarks.sim_speed [--repeats 7] [--out results/sim_speed.md]

Measured in one run, after a warm-up, as medians (this machine is shared and noisy):
- wall time of the uncontrolled (x = 0) and of the x* chen2019 deployment, and microseconds
  per time step;
- the first ``simulate`` call in a fresh Python process with the numba cache warm (import of
  the package included), median of several fresh processes;
- 64 designs through one ``simulate_batch`` call against 64 ``simulate`` calls, alternated
  in the same run, as a ratio.
Writes a Markdown table and, beside it, the same numbers as JSON.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.paper_values import X_STAR
from tethernet_gym.io import write_json_atomic, write_text_atomic

FIRST_CALL = """
import time
t0 = time.perf_counter()
import tethernet_gym
t1 = time.perf_counter()
tethernet_gym.simulate([0, 0, 0, 0, 0], {preset!r})
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def _time(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        tic = time.perf_counter()
        fn()
        out.append(time.perf_counter() - tic)
    return out


def first_call_times(preset: str, repeats: int) -> tuple[float, float]:
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(Path(__file__).resolve().parents[1]), os.environ.get("PYTHONPATH", "")]
        ),
    }
    code = FIRST_CALL.format(preset=preset)
    subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True)
    imports, calls = [], []
    for _ in range(repeats):
        out = subprocess.run(
            [sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True
        ).stdout.split()
        imports.append(float(out[0]))
        calls.append(float(out[1]))
    return float(np.median(imports)), float(np.median(calls))


def measure(preset: str, repeats: int, batch: int, seed: int) -> dict:
    cfg = tg.get_preset(preset).replace(snapshot_interval=0.0)
    zeros = np.zeros(cfg.design_length)
    tg.simulate(zeros, cfg)  # warm-up: compile or load the numba cache
    tg.simulate_batch([zeros, zeros], cfg)
    res = {}
    for name, x in (("uncontrolled", zeros), ("x_star", X_STAR[: cfg.design_length])):
        run = tg.simulate(x, cfg)
        times = _time(lambda x=x: tg.simulate(x, cfg), repeats)
        res[name] = {
            "median_s": float(np.median(times)),
            "steps": run.metrics["steps"],
            "us_per_step": float(np.median(times)) / run.metrics["steps"] * 1e6,
            "de": run.metrics["de"],
            "simulated_s": run.metrics["t_end"],
        }
    lo, hi = tg.design_bounds(cfg)
    designs = np.random.default_rng(seed).uniform(lo, hi, size=(batch, cfg.design_length))
    single, batched = [], []
    for _ in range(max(3, repeats // 2)):
        batched += _time(lambda: tg.simulate_batch(designs, cfg), 1)
        single += _time(lambda: [tg.simulate(x, cfg) for x in designs], 1)
    res["batch"] = {
        "designs": batch,
        "single_median_s": float(np.median(single)),
        "batch_median_s": float(np.median(batched)),
        "speedup": float(np.median(single) / np.median(batched)),
    }
    imp, call = first_call_times(preset, max(3, repeats // 2))
    res["fresh_process"] = {"import_s": imp, "first_call_s": call, "total_s": imp + call}
    return res


def markdown(res: dict, preset: str, command: str) -> str:
    u, s, b, f = res["uncontrolled"], res["x_star"], res["batch"], res["fresh_process"]
    paper_s = 300.0
    machine = platform.processor() or platform.machine()
    rows = [
        ("uncontrolled deployment, x = 0 "
         f"(de = {u['de']:.2f} m, {u['simulated_s']:.2f} s simulated)",
         f"{u['median_s'] * 1e3:.1f} ms ({u['us_per_step']:.2f} us/step, {u['steps']} steps)",
         "<= 30 ms"),
        (f"x* deployment (de = {s['de']:.2f} m, {s['simulated_s']:.2f} s simulated)",
         f"{s['median_s'] * 1e3:.1f} ms ({s['us_per_step']:.2f} us/step, {s['steps']} steps)",
         "<= 150 ms"),
        ("first call in a fresh process, numba cache warm",
         f"{f['first_call_s']:.3f} s (plus {f['import_s']:.3f} s to import the package)",
         "<= 1 s"),
        (f"{b['designs']} designs: one `simulate_batch` against {b['designs']} `simulate` calls",
         f"{b['batch_median_s']:.2f} s against {b['single_median_s']:.2f} s: "
         f"**{b['speedup']:.2f} times faster**", ">= 1.6"),
        ("against the paper's 5 minutes per deployment",
         f"{paper_s / s['median_s']:,.0f} times faster (x*), "
         f"{paper_s / u['median_s']:,.0f} times (x = 0)", ""),
    ]
    return "\n".join([
        "# Simulator speed",
        "",
        f"Written by `{command}` on {time.strftime('%Y-%m-%d')} ({machine}, "
        f"{os.cpu_count()} cores, shared and noisy: medians after a warm-up; 1-minute load "
        f"average {res['load_average']['before']:.1f} before, "
        f"{res['load_average']['after']:.1f} after).",
        f"Preset `{preset}`, dt = {tg.get_preset(preset).dt} s.",
        "",
        "| quantity | value | target (issue 2) |",
        "|---|---|---|",
        *(f"| {a} | {v} | {t} |" for a, v, t in rows),
        "",
    ])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("results/sim_speed.md"))
    args = ap.parse_args(argv)
    load_before = os.getloadavg()[0]
    res = measure(args.preset, args.repeats, args.batch, args.seed)
    res["load_average"] = {"before": load_before, "after": os.getloadavg()[0]}
    command = "python -m benchmarks.sim_speed " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    write_text_atomic(args.out, markdown(res, args.preset, command.strip()))
    write_json_atomic(args.out.with_suffix(".json"), {"command": command.strip(), **res})
    print(markdown(res, args.preset, command.strip()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
