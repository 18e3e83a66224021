"""x*'s figures over the bands' two free parameters: the wall behind chen2019 v2's misses.

    python -m studies.chen2019_v2_tradeoff --out results/chen2019-v2/tradeoff

chen2019 v2 ties its stitches to the tested band (lag a and Cs / Ks, section III.B), so what
is left free is the unit of x (``stiffness_unit``, Ks per unit of the design) and the band
length at which the last stitch breaks (``band_end_ratio``, L_N_xi as a fraction of its
segment). On a grid of the two, every other field the preset's, this study measures the
paper's optimum x* on start-noise ensembles (mean +- sd, seeds 1..members): its gain
de(x*) / de(0), flight distance, pilot rebound speed, peak force against the uncontrolled
net's, the fraction of stitches broken, and (with ``--optimality-members`` > 0) the largest z
of the single-coordinate moves of ``studies.ensembles.local_optimality``. A cell meets the
reconstruction issue's x* targets when the gain is >= 2.5, the peak below the uncontrolled,
the flight within 30 % of 120 m, the rebound speed <= 2.06 m/s and the largest z <= 2.

x = 0 carries no stitch stiffness, so its ensemble is computed once. The JSON is rewritten
after every cell, and a rerun with the same preset and member counts keeps the cells already
measured (so a grid can be resumed or extended); the report lists the grid asked for.
Every cell that meets the gain and passes the local-optimality check, and the preset's, is
checked again on a disjoint and larger member set (``--recheck-seed``, ``--recheck-members``):
picked for its small z out of many cells, a cell is expected to do worse on fresh members. A
cell whose stitches are too stiff for the preset's time step runs at half (or a quarter of)
it, marked in the table. Writes ``tradeoff.md``,
``tradeoff.json`` and ``tradeoff.png`` under ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.chen2019_v2_targets import xstar_met
from studies.ensembles import ensemble, local_optimality, summary
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, float_list, nonnegative_int, positive_int
from tethernet_gym.config import ConfigError
from tethernet_gym.io import write_json_atomic, write_text_atomic

UNITS = (0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.54, 6.0, 8.0, 11.0, 15.0, 20.0)
END_RATIOS = (0.2, 0.3, 0.413, 0.5, 0.6, 0.75, 0.9, 0.97)
#: The x* targets of the reconstruction issue (``chen2019_v2_targets.xstar_met``) and the
#: local-optimality check, in the report's order: (key, label).
CHECKS = (
    ("ratio", "gain >= 2.5"),
    ("peak_ratio", "peak below x = 0's"),
    ("flight", "flight 120 m +-30 %"),
    ("rebound", "rebound <= 2.06 m/s"),
    ("largest_z", "largest z <= 2"),
)


def _positive_list(text: str) -> list[float]:
    values = float_list(text)
    if (values <= 0).any():
        raise argparse.ArgumentTypeError(f"expected numbers > 0, got {text!r}")
    return sorted(set(map(float, values)))


def cell(cfg: tg.NetConfig, uncontrolled: dict, members: int, optimality_members: int) -> dict:
    """x*'s ensemble on ``cfg`` against the uncontrolled net's summary, at ``cfg.dt`` or, if
    its stitches are too stiff for that step, the largest of dt / 2 and dt / 4 that runs."""
    tic = time.time()
    for dt in (cfg.dt, cfg.dt / 2, cfg.dt / 4):
        try:
            out = _cell(cfg.replace(dt=dt), uncontrolled, members, optimality_members)
            return {**out, "seconds": time.time() - tic}
        except ConfigError as err:
            if "stability bound" not in str(err):
                raise
            last = err
    raise last


def _cell(cfg: tg.NetConfig, uncontrolled: dict, members: int, optimality_members: int) -> dict:
    rows = ensemble(cfg, X_STAR, members)
    s = summary(rows)
    out = {
        "stiffness_unit": cfg.stiffness_unit,
        "band_end_ratio": cfg.band_end_ratio,
        "dt": cfg.dt,
        "de": s["de"],
        "ratio": s["de"]["mean"] / uncontrolled["de"]["mean"],
        "flight": s["flight_distance"],
        "rebound": s["rebound_pilot_vxy"],
        "peak_ratio": s["max_tension"]["mean"] / uncontrolled["max_tension"]["mean"],
        "broken": s["broken_fraction"]["mean"],
        "w_max": s["w_max"]["mean"],
    }
    if optimality_members:
        centre = rows if optimality_members == members else None
        opt = local_optimality(cfg, X_STAR, optimality_members, centre=centre)
        best = opt["best_move"]
        out["largest_z"] = opt["largest_z"]
        out["best_move"] = f"x[{best['coordinate']}] {best['step']:+.0f}"
    met = xstar_met(out["ratio"], out["peak_ratio"], out["flight"]["mean"], out["rebound"]["mean"])
    met["largest_z"] = out.get("largest_z", math.inf) <= 2.0
    out["met"] = [key for key, _ in CHECKS if met[key]]
    return out


def presets_on_grid(base: tg.NetConfig) -> dict[tuple[float, float], list[str]]:
    """The registered presets that differ from ``base`` in the unit and LN alone, by cell."""
    out: dict[tuple[float, float], list[str]] = {}
    for name in tg.PRESETS:
        p = tg.get_preset(name)
        key = (p.stiffness_unit, p.band_end_ratio)
        same = p.replace(
            name=base.name, stiffness_unit=base.stiffness_unit, band_end_ratio=base.band_end_ratio
        )
        if same == base:
            out.setdefault(key, []).append(name)
    return out


def _figure(cells: list[dict], units: list[float], ends: list[float], marked, path: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    panels = [  # key, title, value, text format, colour range (z capped: it reaches hundreds)
        ("ratio", "de(x*) / de(0)", lambda c: c["ratio"], "{:.2f}", (None, None)),
        (
            "flight",
            "x*'s flight distance (m)",
            lambda c: c["flight"]["mean"],
            "{:.0f}",
            (None, None),
        ),
        (
            "rebound",
            "x*'s rebound speed (m/s)",
            lambda c: c["rebound"]["mean"],
            "{:.1f}",
            (None, None),
        ),
        (
            "largest_z",
            "largest z of the moves (colour capped at 10)",
            lambda c: c.get("largest_z", math.nan),
            "{:.1f}",
            (-2.0, 10.0),
        ),
    ]
    index = {(c["stiffness_unit"], c["band_end_ratio"]): c for c in cells}
    fig, axes = plt.subplots(2, 2, figsize=(13, 9), constrained_layout=True)
    for ax, (key, title, get, fmt, (lo, hi)) in zip(axes.flat, panels, strict=True):
        grid = np.array(
            [[get(index[(u, e)]) if (u, e) in index else math.nan for u in units] for e in ends]
        )
        im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=lo, vmax=hi)
        fig.colorbar(im, ax=ax)
        for i, e in enumerate(ends):
            for j, u in enumerate(units):
                if (u, e) not in index:
                    continue
                mark = "*" if key in index[(u, e)]["met"] else ""
                ax.text(
                    j,
                    i,
                    fmt.format(grid[i, j]) + mark,
                    ha="center",
                    va="center",
                    fontsize=7,
                    bbox={"facecolor": "white", "alpha": 0.6, "lw": 0, "pad": 1},
                )
        ax.set_xticks(range(len(units)), [f"{u:g}" for u in units])
        ax.set_yticks(range(len(ends)), [f"{e:g}" for e in ends])
        ax.set_xlabel("stiffness_unit (N/m per unit of x)")
        ax.set_ylabel("band_end_ratio (LN / segment)")
        ax.set_title(f"{title}; * meets its target", fontsize=9)
        for (u, e), names in marked.items():
            if u in units and e in ends:
                j, i = units.index(u), ends.index(e)
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2))
                ax.annotate(
                    ", ".join(names),
                    (j, i + 0.5),
                    ha="center",
                    va="bottom",
                    fontsize=6,
                    color="red",
                )
    save_figure(fig, path)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019-v2", choices=sorted(tg.PRESETS))
    ap.add_argument(
        "--units",
        type=_positive_list,
        default=list(UNITS),
        help="stiffness_unit values (N/m per unit of x), comma-separated",
    )
    ap.add_argument(
        "--end-ratios",
        type=_positive_list,
        default=list(END_RATIOS),
        help="band_end_ratio values (of the segment), comma-separated",
    )
    ap.add_argument("--members", type=positive_int, default=16)
    ap.add_argument(
        "--optimality-members",
        type=nonnegative_int,
        default=16,
        help="members per move of the local-optimality check (0: skip it)",
    )
    ap.add_argument(
        "--recheck-seed",
        type=nonnegative_int,
        default=101,
        help="first seed of a second, disjoint member set on which every cell that meets the "
        "gain and passes the local-optimality check (and the preset's) is checked again "
        "(0: no recheck)",
    )
    ap.add_argument(
        "--recheck-members",
        type=positive_int,
        default=64,
        help="members per design of the recheck (default 64: its standard errors half those "
        "of 16 members)",
    )
    ap.add_argument("--out", type=Path, default=Path("results/chen2019-v2/tradeoff"))
    args = ap.parse_args(argv)
    if args.members < 2:
        ap.error(f"--members: a standard deviation needs two members at least, got {args.members}")
    if 0 < args.recheck_seed <= max(args.members, args.optimality_members):
        ap.error(
            f"--recheck-seed: {args.recheck_seed} overlaps the first member set (seeds 1.."
            f"{max(args.members, args.optimality_members)}); use a larger seed or 0"
        )
    if args.recheck_members < 2:
        ap.error(f"--recheck-members: a z needs two members at least, got {args.recheck_members}")
    if args.optimality_members == 1:
        ap.error("--optimality-members: a move's z needs two members at least (0 skips it), got 1")
    base = tg.get_preset(args.preset)
    for e in args.end_ratios:
        if e <= base.band_start_ratio:
            ap.error(
                f"--end-ratios: {e!r} is not above the preset's band_start_ratio "
                f"{base.band_start_ratio!r}"
            )
    tic = time.time()
    settings = {
        "preset": args.preset,
        "units": args.units,
        "end_ratios": args.end_ratios,
        "members": args.members,
        "optimality_members": args.optimality_members,
    }
    path = args.out / "tradeoff.json"
    done: dict = {}
    if path.exists():
        old = json.loads(path.read_text())
        same = ("preset", "members", "optimality_members")
        if all(old.get("settings", {}).get(k) == settings[k] for k in same):
            done = {(c["stiffness_unit"], c["band_end_ratio"]): c for c in old["cells"]}
    uncontrolled = summary(ensemble(base, np.zeros(base.design_length), args.members))

    def save():
        # every cell measured so far, the grid asked for or not, so none is lost
        payload = {"settings": settings, "uncontrolled": uncontrolled, "cells": [*done.values()]}
        write_json_atomic(path, payload)

    cells = []
    for e in args.end_ratios:
        for u in args.units:
            c = done.get((u, e))
            if c is None:
                cfg = base.replace(stiffness_unit=u, band_end_ratio=e)
                c = cell(cfg, uncontrolled, args.members, args.optimality_members)
                print(
                    f"unit {u:g} LN {e:g}: ratio {c['ratio']:.2f} flight "
                    f"{c['flight']['mean']:.1f} rebound {c['rebound']['mean']:.2f} "
                    f"z {c.get('largest_z', math.nan):.1f}",
                    file=sys.stderr,
                    flush=True,
                )
                done[(u, e)] = c
                save()
            cells.append(c)
    if args.optimality_members and args.recheck_seed:
        preset_cell = (base.stiffness_unit, base.band_end_ratio)
        for c in cells:
            key = (c["stiffness_unit"], c["band_end_ratio"])
            wanted = {"ratio", "largest_z"} <= set(c["met"]) or key == preset_cell
            asked = {"seed0": args.recheck_seed, "members": args.recheck_members}
            old_check = c.pop("recheck", {}) if not wanted else c.get("recheck", {})
            if wanted and {k: old_check.get(k) for k in asked} != asked:
                cfg = base.replace(stiffness_unit=key[0], band_end_ratio=key[1], dt=c["dt"])
                opt = local_optimality(cfg, X_STAR, args.recheck_members, args.recheck_seed)
                move = opt["best_move"]
                c["recheck"] = {
                    **asked,
                    "difference": move["difference"],
                    "de_mean": opt["de_mean"],
                    "de_sd": opt["de_sd"],
                    "largest_z": opt["largest_z"],
                    "best_move": f"x[{move['coordinate']}] {move['step']:+.0f}",
                }
                save()
        save()
    marked = presets_on_grid(base)
    lines = _report(args, base, marked, uncontrolled, cells, time.time() - tic)
    write_text_atomic(args.out / "tradeoff.md", "\n".join(lines) + "\n")
    _figure(cells, args.units, args.end_ratios, marked, args.out / "tradeoff.png")
    print("\n".join(lines))
    return 0


def _report(args, base, marked, uncontrolled, cells, seconds) -> list[str]:
    labels = [label for key, label in CHECKS if args.optimality_members or key != "largest_z"]
    checked = len(labels)
    best = max(cells, key=lambda c: (len(c["met"]), c["ratio"]))

    def f(stat):
        return f"{stat['mean']:.3g} +- {stat['sd']:.2g}"

    timed = [c["seconds"] for c in cells if "seconds" in c]
    if not timed:
        timing = "; every cell was measured by an earlier run, which kept no times"
    else:
        timing = f"; the cells, measured over one or more runs, took {sum(timed):.0f} s"
        if len(timed) < len(cells):
            timing += f" ({len(cells) - len(timed)} more measured before times were kept)"
    grid = ""
    if tuple(args.units) != UNITS or tuple(args.end_ratios) != END_RATIOS:
        grid = f" --units {','.join(map(str, args.units))} --end-ratios " + ",".join(
            map(str, args.end_ratios)
        )
    lines = [
        f"# x* over the bands' free parameters (`{args.preset}`)",
        "",
        f"Written by `python -m studies.chen2019_v2_tradeoff --preset {args.preset} --members "
        f"{args.members} --optimality-members {args.optimality_members} --recheck-seed "
        f"{args.recheck_seed} --recheck-members {args.recheck_members}{grid} --out {args.out}` in "
        f"{seconds:.0f} s{timing}. Ensembles of "
        f"{args.members} start-noise members (seeds 1..{args.members}), mean +- sd; every "
        f"field but `stiffness_unit` and `band_end_ratio` is the preset's (stitch lag "
        f"{base.stitch_lag:g}, Cs / Ks {base.band_damping_time:.3g} s, L0 "
        f"{base.band_start_ratio:g}). The uncontrolled net: de "
        f"{f(uncontrolled['de'])} m, peak {f(uncontrolled['max_tension'])} N.",
        "",
        "Targets (x*): " + "; ".join(labels) + ".",
        "",
        "| unit (N/m) | LN | de(x*) (m) | gain | flight (m) | rebound (m/s) | peak / x = 0 "
        "| broken | w_max | largest z (move) | met |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cells:
        z = f"{c['largest_z']:+.1f} ({c['best_move']})" if "largest_z" in c else ""
        names = marked.get((c["stiffness_unit"], c["band_end_ratio"]), [])
        mark = f" ({', '.join(names)})" if names else ""
        if c["dt"] != base.dt:
            mark += f" (dt {c['dt']:g} s)"
        lines.append(
            f"| {c['stiffness_unit']:g}{mark} | {c['band_end_ratio']:g} | {f(c['de'])} | "
            f"{c['ratio']:.2f} | {f(c['flight'])} | {f(c['rebound'])} | {c['peak_ratio']:.0%} "
            f"| {c['broken']:.2f} | {c['w_max']:.2f} | {z} | {len(c['met'])} of {checked} |"
        )
    both = [c for c in cells if {"ratio", "flight", "rebound"} <= set(c["met"])]
    longest = max(cells, key=lambda c: c["flight"]["mean"])
    slowest = min(cells, key=lambda c: c["rebound"]["mean"])

    def at(c):
        return f"unit {c['stiffness_unit']:g}, LN {c['band_end_ratio']:g}"

    lines += [
        "",
        f"Most targets met: {len(best['met'])} of {checked}, at {at(best)} "
        f"({', '.join(best['met'])}). Cells meeting the gain, the flight and the rebound at "
        f"once: {len(both)} of {len(cells)}. Longest flight: {f(longest['flight'])} m "
        f"({at(longest)}); slowest rebound: {f(slowest['rebound'])} m/s ({at(slowest)}).",
        "",
    ]
    rechecked = [c for c in cells if "recheck" in c]
    if rechecked:
        seed0, members = rechecked[0]["recheck"]["seed0"], rechecked[0]["recheck"]["members"]
        lines += [
            f"## The local-optimality check again: {members} members, seeds {seed0}.."
            f"{seed0 + members - 1}",
            "",
            "Every cell that meets the gain and passes the check on the first members, and the "
            "preset's: the same check on a disjoint and larger set of start-noise members. A cell "
            "picked for its small z out of many is expected to score higher on fresh members (the "
            "winner's curse), and a move that raises the mean a little shows at a larger z when "
            "the standard errors shrink.",
            "",
            "| unit (N/m) | LN | largest z, first members | de(x*), recheck (m) "
            "| largest z, recheck (move: its gain in m) |",
            "|---|---|---|---|---|",
        ]
        for c in rechecked:
            r = c["recheck"]
            lines.append(
                f"| {c['stiffness_unit']:g} | {c['band_end_ratio']:g} | {c['largest_z']:+.1f} | "
                f"{r['de_mean']:.3g} +- {r['de_sd']:.2g} | {r['largest_z']:+.1f} "
                f"({r['best_move']}: {r['difference']:+.2f}) |"
            )
        held = [c for c in rechecked if c["largest_z"] <= 2.0 and c["recheck"]["largest_z"] <= 2.0]
        lines += [
            "",
            f"Cells passing on both member sets: {len(held)}"
            + (f" ({'; '.join(at(c) for c in held)})" if held else "")
            + ".",
            "",
        ]
    lines += [
        "![x* over the grid](tradeoff.png)",
    ]
    return lines


if __name__ == "__main__":
    sys.exit(main())
