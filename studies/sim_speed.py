"""Simulator speed: one deployment, a fresh process's first call, and batch throughput.

    python -m studies.sim_speed [--repeats 7] [--out results/sim_speed.md]

Measured in one run, after a warm-up, as medians (this machine is shared and noisy):
- wall time of the uncontrolled (x = 0) and of the x* chen2019 deployment, and microseconds
  per time step;
- the first ``simulate`` call in a fresh Python process with the numba cache warm (import of
  the package included), median of several fresh processes;
- 64 designs through one ``simulate_batch`` call against 64 ``simulate`` calls, alternated
  in the same run, as a ratio;
- ``chen2019-stiff`` with its stiff lines sub-cycled at the outer step ``--stiff-dt``
  (1e-4 s) against the default, as a ratio for the same design;
- a bare reference loop (:mod:`tethernet_gym.kernels_reference`: springs only, velocity
  Verlet, same net, same number of steps) timed alternately with the kernel, so that the
  kernel's cost per step is also quoted as a multiple of the machine's own speed.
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
from tethernet_gym.cli._common import nonnegative_int, positive_float, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.kernel_inputs import launch_state
from tethernet_gym.kernels_reference import spring_steps
from tethernet_gym.topology import net_topology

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


def bare_loop_arguments(cfg: tg.NetConfig, topo, steps: int) -> tuple:
    """The bare loops' arguments after (pos, vel): the net's springs, its step and ``steps``;
    node indices unsigned, as the kernel takes them (``kernel_inputs.kernel_net``)."""
    return (
        1.0 / topo.masses,
        np.ascontiguousarray(topo.element_nodes, dtype=np.uintp),
        topo.element_rest,
        topo.element_stiffness,
        cfg.dt,
        steps,
    )


def reference_ratio(cfg: tg.NetConfig, repeats: int) -> dict:
    """Kernel and bare loop alternated on the same net and step count: medians and ratio."""
    topo = net_topology(cfg)
    zeros = np.zeros(cfg.design_length)
    steps = tg.simulate(zeros, cfg).metrics["steps"]
    pos0, vel0 = launch_state(cfg, topo)
    args = bare_loop_arguments(cfg, topo, steps)
    spring_steps(pos0.copy(), vel0.copy(), *args)  # compile or load
    kernel, bare = [], []
    for _ in range(repeats):
        kernel += _time(lambda: tg.simulate(zeros, cfg), 1)
        bare += _time(lambda: spring_steps(pos0.copy(), vel0.copy(), *args), 1)
    return {
        "steps": steps,
        "kernel_median_s": float(np.median(kernel)),
        "bare_median_s": float(np.median(bare)),
        "ratio": float(np.median(kernel) / np.median(bare)),
    }


def stiff_ratio(cfg: tg.NetConfig, stiff_dt: float, repeats: int) -> dict:
    """chen2019-stiff sub-cycled at ``stiff_dt`` against ``cfg``, alternated, per design."""
    stiff = tg.get_preset("chen2019-stiff").replace(snapshot_interval=0.0, dt=stiff_dt)
    out = {"stiff_dt": stiff_dt}
    for name, x in (
        ("uncontrolled", np.zeros(cfg.design_length)),
        ("x_star", X_STAR[: cfg.design_length]),
    ):
        tg.simulate(x, stiff)
        a, b = [], []
        for _ in range(repeats):
            a += _time(lambda x=x: tg.simulate(x, stiff), 1)
            b += _time(lambda x=x: tg.simulate(x, cfg), 1)
        out[name] = {
            "stiff_median_s": float(np.median(a)),
            "default_median_s": float(np.median(b)),
            "ratio": float(np.median(a) / np.median(b)),
        }
    return out


def measure(preset: str, repeats: int, batch: int, seed: int, stiff_dt: float = 1e-4) -> dict:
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
    res["reference"] = reference_ratio(cfg, repeats)
    res["stiff"] = stiff_ratio(cfg, stiff_dt, max(3, repeats // 2))
    imp, call = first_call_times(preset, max(3, repeats // 2))
    res["fresh_process"] = {"import_s": imp, "first_call_s": call, "total_s": imp + call}
    return res


def markdown(res: dict, preset: str, command: str) -> str:
    u, s, b, f = res["uncontrolled"], res["x_star"], res["batch"], res["fresh_process"]
    ref, st = res["reference"], res["stiff"]
    paper_s = 300.0
    machine = platform.processor() or platform.machine()
    rows = [
        (
            "uncontrolled deployment, x = 0 "
            f"(de = {u['de']:.2f} m, {u['simulated_s']:.2f} s simulated)",
            f"{u['median_s'] * 1e3:.1f} ms ({u['us_per_step']:.2f} us/step, {u['steps']} steps)",
            "<= 16 ms",
        ),
        (
            f"x* deployment (de = {s['de']:.2f} m, {s['simulated_s']:.2f} s simulated)",
            f"{s['median_s'] * 1e3:.1f} ms ({s['us_per_step']:.2f} us/step, {s['steps']} steps)",
            "<= 58 ms",
        ),
        (
            "x = 0 kernel against a bare spring loop on the same net and steps, alternated",
            f"{ref['kernel_median_s'] * 1e3:.1f} ms against {ref['bare_median_s'] * 1e3:.1f} ms:"
            f" **{ref['ratio']:.2f} x** the bare loop",
            "(1.8 x before issue 12)",
        ),
        (
            f"chen2019-stiff sub-cycled at dt = {st['stiff_dt']:g} s against the default, x = 0",
            f"{st['uncontrolled']['stiff_median_s'] * 1e3:.1f} ms against "
            f"{st['uncontrolled']['default_median_s'] * 1e3:.1f} ms: "
            f"**{st['uncontrolled']['ratio']:.2f} x**",
            "<= 1.5 x",
        ),
        (
            "chen2019-stiff sub-cycled against the default, x*",
            f"{st['x_star']['stiff_median_s'] * 1e3:.1f} ms against "
            f"{st['x_star']['default_median_s'] * 1e3:.1f} ms: "
            f"**{st['x_star']['ratio']:.2f} x**",
            "<= 1.5 x",
        ),
        (
            "first call in a fresh process, numba cache warm",
            f"{f['first_call_s']:.3f} s (plus {f['import_s']:.3f} s to import the package)",
            "<= 1 s",
        ),
        (
            f"{b['designs']} designs: one `simulate_batch` against {b['designs']} `simulate` calls",
            f"{b['batch_median_s']:.2f} s against {b['single_median_s']:.2f} s: "
            f"**{b['speedup']:.2f} times faster**",
            ">= 1.9",
        ),
        (
            "against the paper's 5 minutes per deployment",
            f"{paper_s / s['median_s']:,.0f} times faster (x*), "
            f"{paper_s / u['median_s']:,.0f} times (x = 0)",
            "",
        ),
    ]
    return "\n".join(
        [
            "# Simulator speed",
            "",
            f"Written by `{command}` on {time.strftime('%Y-%m-%d')} ({machine}, "
            f"{os.cpu_count()} cores, shared and noisy: medians after a warm-up; 1-minute load "
            f"average {res['load_average']['before']:.1f} before, "
            f"{res['load_average']['after']:.1f} after).",
            f"Preset `{preset}`, dt = {tg.get_preset(preset).dt} s.",
            "",
            "| quantity | value | target (issue 12) |",
            "|---|---|---|",
            *(f"| {a} | {v} | {t} |" for a, v, t in rows),
            "",
        ]
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019", choices=sorted(tg.PRESETS))
    ap.add_argument("--repeats", type=positive_int, default=7)
    ap.add_argument("--batch", type=positive_int, default=64)
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--stiff-dt", type=positive_float, default=1e-4)
    ap.add_argument("--out", type=Path, default=Path("results/sim_speed.md"))
    args = ap.parse_args(argv)
    load_before = os.getloadavg()[0]
    res = measure(args.preset, args.repeats, args.batch, args.seed, args.stiff_dt)
    res["load_average"] = {"before": load_before, "after": os.getloadavg()[0]}
    command = "python -m studies.sim_speed " + " ".join(argv if argv is not None else sys.argv[1:])
    write_text_atomic(args.out, markdown(res, args.preset, command.strip()))
    write_json_atomic(args.out.with_suffix(".json"), {"command": command.strip(), **res})
    print(markdown(res, args.preset, command.strip()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
