"""Where a time step's cost goes: each piece of the deployment step timed alone.

    python -m studies.step_profile [--repeats 9] [--calls 20000] [--out results/step_profile.md]

The default preset's deployment is run to a time of interest (x = 0 at 0.5 s, just open, and
1.0 s, open with its lines taut; x* at 0.5 s and 1.5 s), its state frozen, and each piece of
the step that ``run_deployment`` takes (:mod:`tethernet_gym.kernels_deploy`) called
``--calls`` times on that state by the package's own inlined kernels: the thread segments
(``element_forces``, with the force zeroing), the bands (``band_forces``; their stitch state
copied before each call, the copy timed alone and taken off), the kick with the damping
predictor (``kick_predict``), the drift, and the per-step metrics (the two shoelace areas
and the pilots' velocities). Beside them: the whole step (a full deployment's CPU time over
its steps), and a *floor*, the least any force loop over this layout does (each segment's
two nodes read and l^2 compared with l0^2, nothing applied). CPU time of this thread
(``time.thread_time``), median and minimum over ``--repeats`` after a warm-up: the machine
is shared, so the pieces are compared with each other and with the whole step measured in
the same run, not with other days' numbers."""

from __future__ import annotations

import os
import platform
import time
from datetime import date
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

import tethernet_gym as tg
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.kernel_inputs import kernel_net, prepare
from tethernet_gym.kernels_forces import band_forces, element_forces
from tethernet_gym.kernels_geometry import expanded_area, pilot_velocities
from tethernet_gym.kernels_kick import drift, kick_predict
from tethernet_gym.topology import net_topology

#: (label, design, time of the frozen state in s)
STATES = (
    ("x = 0", np.zeros(5), 0.5),
    ("x = 0", np.zeros(5), 1.0),
    ("x*", X_STAR, 0.5),
    ("x*", X_STAR, 1.5),
)


@njit(cache=True, error_model="numpy")
def _segments(calls, pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, onset_dt):
    acc = 0.0
    for _ in range(calls):
        for i in range(pos.shape[0]):
            force[i, 0] = 0.0
            force[i, 1] = 0.0
            force[i, 2] = 0.0
        acc += element_forces(
            pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, 0, e_rest.shape[0], onset_dt
        )[0]
    return acc


@njit(cache=True, error_model="numpy")
def _bands(calls, pos, vel, force, b_nodes, first0, s_rest, s_break, s_k, s_c, broken0, dt):
    acc = 0.0
    for _ in range(calls):
        first = first0.copy()
        broken = broken0.copy()
        acc += band_forces(pos, vel, force, b_nodes, first, s_rest, s_break, s_k, s_c, broken, dt)[
            0
        ]
    return acc


@njit(cache=True, error_model="numpy")
def _copies(calls, first0, broken0):
    acc = 0
    for _ in range(calls):
        first = first0.copy()
        broken = broken0.copy()
        acc += first[0] + broken.shape[0]
    return acc


@njit(cache=True, error_model="numpy")
def _kick(calls, vel, v_pred, force, a_field, inv_mass3, hp):
    for _ in range(calls):
        kick_predict(vel, v_pred, force, a_field, inv_mass3, 0.0, hp)  # dt = 0: state kept
    return v_pred[0, 0]


@njit(cache=True, error_model="numpy")
def _drift(calls, pos, vel):
    for _ in range(calls):
        drift(pos, vel, 0.0)
    return pos[0, 0]


@njit(cache=True, error_model="numpy")
def _metrics(calls, pos, vel, pilots, corners):
    acc = 0.0
    for _ in range(calls):
        acc += expanded_area(pos, pilots) + expanded_area(pos, corners)
        acc += pilot_velocities(pos, vel, pilots)[0]
    return acc


@njit(cache=True, error_model="numpy")
def _floor(calls, pos, e_nodes, e_rest):
    taut = 0
    for _ in range(calls):
        for e in range(e_rest.shape[0]):
            a, b = e_nodes[e, 0], e_nodes[e, 1]
            l2 = 0.0
            for c in range(3):  # unrolled by LLVM: the same loads and flops as the kernel's
                d = pos[b, c] - pos[a, c]
                l2 += d * d
            taut += l2 > e_rest[e] * e_rest[e]
    return taut


def _cpu_ns(fn, calls: int) -> float:
    tic = time.thread_time()
    fn()
    return (time.thread_time() - tic) / calls * 1e9


def profile_state(design: np.ndarray, t_state: float, repeats: int, calls: int) -> dict:
    """Nanoseconds per call of each piece (median, min) on the state at ``t_state``."""
    cfg = tg.get_preset("chen2019")
    # a snapshot at the end gives each band's count of broken stitches (they break in the
    # order of their rest lengths), so the bands are timed in the state the kernel has then
    frozen = tg.simulate(design, cfg.replace(t_max=t_state, snapshot_interval=t_state))
    topo = net_topology(cfg)
    inp = prepare(cfg, np.asarray([design], float))
    net = kernel_net(cfg, topo, inp.plan)
    pos, vel = frozen.final_positions.copy(), frozen.final_velocities.copy()
    n = pos.shape[0]
    force, tension = np.zeros((n, 3)), np.zeros(net.e_rest.shape[0])
    s_rest, s_break, s_k, s_c = inp.s_rest[0], inp.s_break[0], inp.s_k[0], inp.s_c[0]
    n_st = s_rest.shape[1]
    assert frozen.snapshots is not None
    n_broken = frozen.snapshots.broken_stitches[-1]
    broken = np.arange(n_st)[None, :] < n_broken[:, None]
    # a band that exerts nothing counts as spent, as in the kernel
    acts = np.any((s_k != 0.0) | (s_c != 0.0), axis=1)
    first = np.where(acts, n_broken, n_st).astype(np.int64)
    inv_mass3, a_field, v_pred = np.repeat(1.0 / net.mass, 3), np.zeros((n, 3)), vel.copy()
    dt = cfg.dt
    args_seg = (pos, vel, force, net.e_nodes, net.e_rest, net.e_k, net.e_c, tension, dt)
    args_band = (pos, vel, force, net.b_nodes, first, s_rest, s_break, s_k, s_c, broken, dt)
    pieces = {
        "thread segments (force zeroing included)": lambda: _segments(calls, *args_seg),
        "bands, less the copy of their state": lambda: _bands(calls, *args_band),
        "copy of the bands' state (taken off)": lambda: _copies(calls, first, broken),
        "kick with the damping predictor": lambda: _kick(
            calls, vel, v_pred, force, a_field, inv_mass3, 0.5 * dt
        ),
        "drift": lambda: _drift(calls, pos, vel),
        "per-step metrics (two areas, pilots)": lambda: _metrics(
            calls, pos, vel, net.pilots, net.corners
        ),
        "floor: segments read and l^2 compared only": lambda: _floor(
            calls, pos, net.e_nodes, net.e_rest
        ),
    }
    times: dict[str, list[float]] = {k: [] for k in pieces}
    times["whole step (a full deployment / its steps)"] = []
    for _ in range(repeats + 1):
        for name, fn in pieces.items():
            times[name].append(_cpu_ns(fn, calls))
        tic = time.thread_time()
        run = tg.simulate(design, cfg.replace(snapshot_interval=0.0))
        steps = run.metrics["steps"]
        times["whole step (a full deployment / its steps)"].append(
            (time.thread_time() - tic) / steps * 1e9
        )
    out = {
        k: {"median_ns": float(np.median(v[1:])), "min_ns": float(np.min(v[1:]))}
        for k, v in times.items()
    }
    copy = out.pop("copy of the bands' state (taken off)")
    for key in ("median_ns", "min_ns"):
        out["bands, less the copy of their state"][key] -= copy[key]
    d = pos[net.e_nodes[:, 1]] - pos[net.e_nodes[:, 0]]
    return {
        "pieces": out,
        "taut_segments": int(np.sum(np.linalg.norm(d, axis=1) > net.e_rest)),
        "segments": int(net.e_rest.shape[0]),
        "active_bands": int(np.sum(first < n_st)),  # with a stitch left that acts
        "bands": int(s_rest.shape[0]),
        "nodes": int(n),
        "steps": int(steps),
    }


def render(rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    lines = [
        "# Where a time step's cost goes",
        "",
        f"Written by `{meta['command']}` on {meta['date']} ({meta['machine']}; 1-minute load "
        f"average {meta['load_before']:.1f} before, {meta['load_after']:.1f} after). CPU "
        "nanoseconds per call on a frozen state of the default preset, median (minimum) of "
        f"{meta['repeats']} repeats of {meta['calls']} calls after a warm-up "
        "(studies/step_profile.py says what each piece is).",
        "",
    ]
    head = "| piece | " + " | ".join(r["label"] for r in rows) + " |"
    lines += [head, "|---|" + "---|" * len(rows)]
    lines.append(
        "| state | "
        + " | ".join(
            f"{r['taut_segments']} of {r['segments']} segments taut, "
            f"{r['active_bands']} of {r['bands']} bands acting"
            for r in rows
        )
        + " |"
    )
    for name in rows[0]["pieces"]:
        cells = [
            f"{r['pieces'][name]['median_ns']:.0f} ({r['pieces'][name]['min_ns']:.0f})"
            for r in rows
        ]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    sums = []
    for r in rows:
        parts = [
            v["median_ns"] for k, v in r["pieces"].items() if not k.startswith(("whole", "floor"))
        ]
        sums.append(f"{sum(parts):.0f}")
    lines.append("| sum of the pieces above the floor | " + " | ".join(sums) + " |")
    lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=positive_int, default=9)
    ap.add_argument("--calls", type=positive_int, default=20000)
    ap.add_argument("--out", type=Path, default=Path("results/step_profile.md"))
    args = ap.parse_args(argv)
    load_before = os.getloadavg()[0]
    rows = []
    for label, design, t_state in STATES:
        row = profile_state(design, t_state, args.repeats, args.calls)
        row["label"] = f"{label} at {t_state:g} s"
        rows.append(row)
    meta = {
        "command": "python -m studies.step_profile"
        + (f" --repeats {args.repeats}" if args.repeats != 9 else "")
        + (f" --calls {args.calls}" if args.calls != 20000 else "")
        + (f" --out {args.out}" if args.out != Path("results/step_profile.md") else ""),
        "date": date.today().isoformat(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, shared",
        "load_before": load_before,
        "load_after": os.getloadavg()[0],
        "repeats": args.repeats,
        "calls": args.calls,
    }
    text = render(rows, meta)
    write_text_atomic(args.out, text)
    write_json_atomic(args.out.with_suffix(".json"), {"meta": meta, "states": rows})
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
