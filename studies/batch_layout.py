"""Would a batch gain from advancing several runs of one net together? Measured on the bare loop.

    python -m studies.batch_layout [--repeats 7] [--runs 1 2 4 8 16 32] [--out FILE.md]

Issue 12's item 5 asks for a layout that lets one kernel advance several designs of one net
together, the loop over designs innermost so that it vectorises, *if it beats one design per
thread*. Before the whole deployment kernel is rewritten that way, this measures the most
such a layout can give, on the bare reference loop (:mod:`tethernet_gym.kernels_reference`,
springs only, velocity Verlet on the default preset's net from launch): R runs of one net
(start-noise seeds 1..R) advanced by ``spring_steps_runs`` in one call, against the same R
runs by R calls of ``spring_steps``, one after another, alternated in the same process, CPU
time of this thread (both are single-threaded: the question is the work per run and step on
one core; ``prange`` would hand either out over cores the same way). The steps are those of
the uncontrolled deployment. Median and minimum over ``--repeats`` after a warm-up; the
ratio of the medians is what the layout gains, before anything the real kernel adds (damping,
bands, metrics, runs that end at different steps).
"""

from __future__ import annotations

import os
import platform
import time
from datetime import date
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.sim_speed import bare_loop_arguments
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.kernel_inputs import launch_state
from tethernet_gym.kernels_reference import spring_steps, spring_steps_runs
from tethernet_gym.topology import net_topology


def stacked_runs(starts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """(pos, vel) of each run stacked into the (n, 3, R) arrays ``spring_steps_runs`` takes."""
    pos = np.ascontiguousarray(np.stack([p for p, _ in starts], axis=-1))
    vel = np.ascontiguousarray(np.stack([v for _, v in starts], axis=-1))
    return pos, vel


def _cpu(fn) -> float:
    tic = time.thread_time()
    fn()
    return time.thread_time() - tic


def measure(preset: str, runs: list[int], repeats: int) -> dict:
    cfg = tg.get_preset(preset).replace(snapshot_interval=0.0)
    topo = net_topology(cfg)
    steps = int(tg.simulate(np.zeros(cfg.design_length), cfg).metrics["steps"])
    args = bare_loop_arguments(cfg, topo, steps)
    rows = []
    for n_runs in runs:
        starts = [launch_state(cfg.replace(seed=s), topo) for s in range(1, n_runs + 1)]
        pos_runs, vel_runs = stacked_runs(starts)

        def one_at_a_time(starts=starts) -> None:
            for p, v in starts:
                spring_steps(p.copy(), v.copy(), *args)

        def together(pos_runs=pos_runs, vel_runs=vel_runs) -> None:
            spring_steps_runs(pos_runs.copy(), vel_runs.copy(), *args)

        one_at_a_time()  # warm-up: compile or load the cache
        together()
        single, joint = [], []
        for _ in range(repeats):
            single.append(_cpu(one_at_a_time))
            joint.append(_cpu(together))
        per = 1e9 / (n_runs * steps)  # ns per run and step
        rows.append(
            {
                "runs": n_runs,
                "one_at_a_time_ns": float(np.median(single)) * per,
                "together_ns": float(np.median(joint)) * per,
                "one_at_a_time_min_ns": float(np.min(single)) * per,
                "together_min_ns": float(np.min(joint)) * per,
                "gain": float(np.median(single) / np.median(joint)),
            }
        )
        print(rows[-1], flush=True)
    return {
        "preset": preset,
        "steps": steps,
        "repeats": repeats,
        "date": date.today().isoformat(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
        "load_average": list(os.getloadavg()),
        "rows": rows,
    }


def render(res: dict, command: str) -> str:
    lines = [
        "# Several runs of one net advanced together: what the layout gains on the bare loop",
        "",
        f"Written by `{command}` on {res['date']} ({res['machine']}, load average at the end "
        f"{res['load_average'][0]:.1f}). Preset `{res['preset']}`'s net, {res['steps']} "
        f"velocity-Verlet steps (those of its uncontrolled deployment) of the bare spring loop, "
        f"R runs (start-noise seeds 1..R) by one `spring_steps_runs` call (the run index "
        "innermost) against R `spring_steps` calls; CPU time of one thread per run and step, "
        f"median (minimum) of {res['repeats']} after a warm-up; gain = ratio of the medians.",
        "",
        "| runs R | one at a time (ns) | together (ns) | gain |",
        "|---|---|---|---|",
    ]
    for r in res["rows"]:
        lines.append(
            f"| {r['runs']} | {r['one_at_a_time_ns']:.0f} ({r['one_at_a_time_min_ns']:.0f}) "
            f"| {r['together_ns']:.0f} ({r['together_min_ns']:.0f}) | {r['gain']:.2f} |"
        )
    lines += [
        "",
        "The bare loop is an upper bound on what the layout gives the deployment kernel: the "
        "kernel adds per-run work that does not share a segment's index loads (bands with "
        "their own break state, dampers, the per-step metrics, runs that end at different "
        "steps), so its gain would be smaller. docs/engine_profile.md reads the table.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m studies.batch_layout", description=__doc__)
    parser.add_argument("--preset", default="chen2019", choices=sorted(tg.PRESETS))
    parser.add_argument("--repeats", type=positive_int, default=7)
    parser.add_argument(
        "--runs", type=positive_int, nargs="+", default=[1, 2, 4, 8, 16, 32], metavar="R"
    )
    parser.add_argument("--out", type=Path, default=Path("results") / "batch_layout.md")
    args = parser.parse_args(argv)
    res = measure(args.preset, args.runs, args.repeats)
    command = "python -m studies.batch_layout" + (
        "" if args.repeats == 7 else f" --repeats {args.repeats}"
    )
    res["command"] = command
    text = render(res, command)
    write_json_atomic(args.out.with_suffix(".json"), res)
    write_text_atomic(args.out, text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
