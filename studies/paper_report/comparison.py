"""The side-by-side table of the paper's numbers and ours, with why each differs."""

from __future__ import annotations

import math

from studies.paper_figures import LABELS
from studies.paper_values import OPTIMUM as PAPER_XSTAR
from studies.paper_values import RATIOS as PAPER_RATIOS
from studies.paper_values import UNCONTROLLED as PAPER_X0


def _pct(ours: float, paper: float) -> str:
    if not (math.isfinite(ours) and paper):
        return ""
    return f"{ours / paper - 1:+.0%}"


def _f(v: float, nd: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:.{nd}g}"


def _ens(stats: dict) -> str:
    """An ensemble as mean +- sd (the design is chaotic: one run is one draw)."""
    mean, sd = stats["mean"], stats.get("std", math.nan)
    return f"{_f(mean)} +- {_f(sd, 2)}" if math.isfinite(sd) else _f(mean)


def side_by_side(summary: dict) -> tuple[list[str], list[str]]:
    """The table of every number of docs/reconstruction.md section 2 beside ours, and the notes
    on each that differs by more than 15 % (why, and which reconstructed assumption it rests on)."""
    refs = summary["references"]
    f0, fx, fb = (summary["figure_runs"]["facts"][n] for n in summary["figure_runs"]["names"])
    s0, sx, sb = refs["x0"]["single"], refs["xstar"]["single"], refs["best"]["single"]
    nb = refs["best"]["noise"]
    lever = _levers(summary)
    rows: list[tuple[str, float | None, float, float | None, float, float, float | str]] = [
        # label, paper x=0, ours x=0, paper x*, ours x*, ours best (single), best ens. mean
        (
            "de (m)",
            PAPER_X0["de"],
            s0["de"],
            PAPER_XSTAR["de"],
            sx["de"],
            sb["de"],
            _ens(nb["de"]),
        ),
        (
            "de / de(x = 0)",
            None,
            1.0,
            PAPER_RATIOS["de"],
            sx["de"] / s0["de"],
            sb["de"] / s0["de"],
            nb["de"]["mean"] / refs["x0"]["noise"]["de"]["mean"],
        ),
        (
            "flight distance when w falls to 0.05 (m)",
            PAPER_X0["flight_distance"],
            s0["flight_distance"],
            PAPER_XSTAR["flight_distance"],
            sx["flight_distance"],
            sb["flight_distance"],
            _ens(nb["flight_distance"]),
        ),
        (
            "flight distance / that of x = 0",
            None,
            1.0,
            PAPER_RATIOS["flight_distance"],
            sx["flight_distance"] / s0["flight_distance"],
            sb["flight_distance"] / s0["flight_distance"],
            math.nan,
        ),
        (
            "peak internal force (N)",
            PAPER_X0["max_tension"],
            s0["max_tension"],
            PAPER_XSTAR["max_tension"],
            sx["max_tension"],
            sb["max_tension"],
            _ens(nb["max_tension"]),
        ),
        (
            "peak force / that of x = 0",
            None,
            1.0,
            PAPER_RATIOS["max_tension"],
            sx["max_tension"] / s0["max_tension"],
            sb["max_tension"] / s0["max_tension"],
            math.nan,
        ),
        (
            "distance of the peak force (m)",
            PAPER_X0["max_tension_distance"],
            s0["max_tension_distance"],
            None,
            sx["max_tension_distance"],
            sb["max_tension_distance"],
            _ens(nb["max_tension_distance"]),
        ),
        (
            "pilot speed in the xy plane at launch (m/s)",
            PAPER_X0["initial_pilot_vxy"],
            f0["initial_pilot_vxy"],
            PAPER_X0["initial_pilot_vxy"],
            fx["initial_pilot_vxy"],
            fb["initial_pilot_vxy"],
            math.nan,
        ),
        (
            "lowest pilot speed in the xy plane (m/s)",
            0.0,
            f0["min_pilot_vxy"],
            0.0,
            fx["min_pilot_vxy"],
            fb["min_pilot_vxy"],
            math.nan,
        ),
        (
            "pilot rebound speed in the xy plane (m/s)",
            PAPER_X0["rebound_pilot_vxy"],
            s0["rebound_pilot_vxy"],
            PAPER_XSTAR["rebound_pilot_vxy"],
            sx["rebound_pilot_vxy"],
            sb["rebound_pilot_vxy"],
            _ens(nb["rebound_pilot_vxy"]),
        ),
        (
            "final pilot speed along oz (m/s)",
            PAPER_X0["final_pilot_vz"],
            s0["final_pilot_vz"],
            PAPER_XSTAR["final_pilot_vz"],
            sx["final_pilot_vz"],
            sb["final_pilot_vz"],
            _ens(nb["final_pilot_vz"]),
        ),
        (
            "largest w (paper: smaller with control)",
            None,
            s0["w_max"],
            None,
            sx["w_max"],
            sb["w_max"],
            _ens(nb["w_max"]),
        ),
    ]
    lines = [
        "| quantity | paper, x = 0 | ours, x = 0 | diff. | paper, x* | ours, x* | diff. | "
        f"our best, single run | our best, ensemble mean +- sd ({nb['de'].get('n', '')} runs) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for label, p0, o0, px, ox, ob, ne in rows:
        d0 = _pct(o0, p0) if p0 else ("" if p0 is None else f"{o0:+.2g} m/s")
        dx = _pct(ox, px) if px else ("" if px is None else f"{ox:+.2g} m/s")
        lines.append(
            f"| {label} | {_f(p0) if p0 is not None else ''} | {_f(o0)} | {d0} | "
            f"{_f(px) if px is not None else ''} | {_f(ox)} | {dx} | {_f(ob)} | "
            f"{ne if isinstance(ne, str) else _f(ne)} |"
        )
        for which, paper, ours in (("x = 0", p0, o0), ("x*", px, ox)):
            if paper and math.isfinite(ours) and abs(ours / paper - 1) > 0.15:
                notes.append(_note(label, which, paper, ours, lever, summary))
    w0, wx = s0["w_max"], sx["w_max"]
    notes.append(
        f"- **largest w**: the paper reports only that it is smaller with control; "
        f"ours falls from {w0:.2f} (x = 0) to {wx:.2f} (x*) and {sb['w_max']:.2f} "
        f"(our best design): {'the same direction' if wx < w0 else 'NOT the same'}."
    )
    return lines, notes


#: Why each quantity that misses the paper by more than 15 % misses it, and which
#: reconstructed value it rests on (the sweep names the strongest lever).
WHY = {
    "flight distance / that of x = 0": "Follows from the two flight distances.",
}


def peak_force_why(summary: dict, which: str) -> str:
    """Why a design's peak force misses the paper's, from where the peak comes in our run."""
    facts = summary["figure_runs"]["facts"]
    f0, fx = (facts[n] for n in summary["figure_runs"]["names"][:2])
    f = f0 if which == "x = 0" else fx
    phase = f.get("max_tension_phase")
    if phase is None:  # a summary written before the phase was recorded
        return ""
    where = f"{f['max_tension']:.0f} N at {f['max_tension_distance']:.1f} m"
    if phase == "rebound":
        like_paper = " as the paper's does" if which == "x = 0" else ""
        return (
            f"Ours comes in the rebound{like_paper} ({where}): the pulse of the "
            "diagonal lines and risers snapping straight when the net flattens, which grows "
            "with their stiffness and with the pilots' approach speed (diagonal_EA and "
            "riser_EA, calibrated; docs/parameters.md) and is resolved by a few time steps."
        )
    parts = [f"Our largest force is not the rebound's but the {phase} peak ({where})"]
    if which == "x*" and f"{phase}_peak" in f0:
        parts.append(
            f"; the uncontrolled net's {phase} peak is {f0[phase + '_peak']:.0f} N and its "
            f"rebound pulse {f0['rebound_window_peak']:.0f} N, which the bands take down to "
            f"{fx['rebound_window_peak']:.0f} N"
        )
    parts.append(
        ". That peak rests on the lines' stiffness and mass (diagonal_EA, calibrated)"
        + (
            " and on the stitches that act from the stowed state (band_start_ratio; "
            "docs/parameters.md). The paper does not say where its x*'s peak comes."
            if which == "x*"
            else "; docs/parameters.md."
        )
    )
    return "".join(parts)


def _why(label: str, which: str, summary: dict) -> str:
    """Why a quantity misses the paper, from our own runs where the numbers can say it."""
    if label in WHY:
        return WHY[label]
    if label.startswith("peak internal force"):
        return peak_force_why(summary, which)
    facts = summary["figure_runs"]["facts"]
    f0, fx = (facts[n] for n in summary["figure_runs"]["names"][:2])
    if label.startswith("flight distance") and which == "x = 0":
        left = PAPER_X0["flight_distance"] - (f0["open_distance"] + PAPER_X0["de"])
        return (
            "The paper gives no number here: 'about 20 m' is docs/reconstruction.md's reading "
            "of 'about 120 m ... almost 6 times of that without control', so anything from 20 "
            "to about 22 m fits it. With our opening distance "
            f"({f0['open_distance']:.1f} m) the paper's {PAPER_X0['de']} m window would end at "
            f"{f0['open_distance'] + PAPER_X0['de']:.1f} m and leave {left:.1f} m for w to fall "
            f"from 0.6 to 0.05; our net, rebounding at about the paper's speed, takes "
            f"{f0['flight_distance'] - f0['close_distance']:.1f} m. Our distance follows the "
            "centre of mass of the whole 1.85 kg system (distance_reference='system', "
            "inferred), which moves at a constant 12.5 m/s, so flight distance is a time."
        )
    if label.startswith("flight distance"):
        closing = fx["flight_distance"] - fx["close_distance"]
        paper_closing = PAPER_XSTAR["flight_distance"] - (fx["open_distance"] + PAPER_XSTAR["de"])
        ratio = fx["rebound_pilot_vxy"] / 1.03
        return (
            f"Our x*'s window matches the paper's, but after it our net falls from w = 0.6 to "
            f"0.05 within {closing:.1f} m of flight, the paper's within about "
            f"{paper_closing:.0f} m (120 m less its window and our opening distance). The net "
            f"closes at the speed it rebounds with, {fx['rebound_pilot_vxy']:.2f} against "
            f"1.03 m/s: closing {ratio:.2f} times slower would take {closing * ratio:.0f} m, a "
            f"flight of {fx['close_distance'] + closing * ratio:.0f} m. The flight shortfall "
            "and the rebound excess are one discrepancy: the energy left in the net once the "
            "stitches are spent, which rests on the band geometry and the unit of x "
            "(band_end_ratio, band_start_ratio, stiffness_unit: calibrated in the default; "
            "its stitch_lag and band_damping_time are the tested band's, docs/parameters.md)."
        )
    if label.startswith("pilot rebound") and which == "x = 0":
        return (
            f"The uncontrolled pilots come back at {f0['rebound_pilot_vxy']:.2f} m/s of the "
            "14.14 m/s they were launched with, the paper's at 11.2: the reconstructed net "
            "gives back more of the launch energy in its rebound. It lies within the +-25 % "
            "that the reconstruction targets for it (docs/parameters.md), a target fitted "
            "together with the rebound's peak force and its distance."
        )
    if label.startswith("pilot rebound"):
        return (
            f"A residual of {fx['rebound_pilot_vxy']:.2f} m/s from the 14.14 m/s of the launch: "
            "the paper's qualitative claim (rebound tamed) holds, the absolute number is small "
            "beside the launch speed. It is the energy left in the net once "
            "the stitches are spent, the same discrepancy as the flight distance (see there); "
            "it rests on the calibrated band geometry and unit of x."
        )
    return ""


def _levers(summary: dict) -> dict[tuple[str, str], list[tuple[str, float, list[float]]]]:
    """For each metric and design, the sweep parameters by how much they move its ensemble
    mean: (parameter, its largest relative change, the changes at every level)."""
    keymap = {
        "de (m)": "de",
        "flight distance when w falls to 0.05 (m)": "flight_distance",
        "peak internal force (N)": "max_tension",
        "pilot rebound speed in the xy plane (m/s)": "rebound_pilot_vxy",
    }
    out = {}
    for label, key in keymap.items():
        for design, which in (("uncontrolled", "x = 0"), ("paper's x*", "x*")):
            moves = []
            for p, by_design in summary["sensitivity"].items():
                changes = [
                    v for v in by_design.get(design, {}).get(key, {}).values() if math.isfinite(v)
                ]
                if changes:
                    moves.append((p, max(changes, key=abs), changes))
            out[(label, which)] = sorted(moves, key=lambda m: -abs(m[1]))
    return out


def _note(label: str, which: str, paper: float, ours: float, lever: dict, summary: dict) -> str:
    why = _why(label, which, summary)
    moves = lever.get((label, which), [])
    sweep = ""
    if moves:
        listed = ", ".join(f"`{p}` ({v:+.0%})" for p, v, _ in moves[:3])
        need = paper / ours - 1
        sweep = (
            f" In the sweep (section 5) it moves most with {listed}, the largest change "
            "of its ensemble mean over the levels"
        )
        if not any(v * need > 0 and abs(v) >= abs(need) for _, _, levels in moves for v in levels):
            sweep += (
                f"; matching the paper needs {need:+.0%}, more than any one "
                "reconstructed value moves it within the sweep"
            )
        sweep += "."
    return (
        f"- **{label}, {which}**: ours {ours:.3g} against {paper:g} "
        f"({ours / paper - 1:+.0%}). {why}{sweep}"
    )


def _committed_benchmark_sentence(tracks: list[dict] | dict | None) -> str:
    """RBFBS in the committed benchmark, one sentence per store and batch track
    (``studies.paper_study.committed_benchmark``; a summary written before the tracks were
    told apart holds one dict, or ``None``)."""
    if isinstance(tracks, dict):
        tracks = [tracks]
    if not tracks:
        return (
            " The committed benchmark stores have no TetherNet-v0 results with RBFBS at "
            "this budget to compare with."
        )
    return "".join(_committed_track_sentence(bench) for bench in tracks)


def _committed_track_sentence(bench: dict) -> str:
    opts = bench["optimizers"]
    rbm = opts["rbfbs"]["median_de"]
    n = bench["evaluations"]
    track = bench.get("batch_size")
    where = f"`{bench['path']}/`"
    if track:
        where += f", batch size q = {track}"
    above = sorted(
        ((o, v) for o, v in opts.items() if o != "rbfbs" and v["median_de"] > rbm),
        key=lambda kv: -kv[1]["median_de"],
    )
    below = [LABELS.get(o, o) for o, v in opts.items() if o != "rbfbs" and v["median_de"] <= rbm]
    text = (
        f" In the committed benchmark ({where}, {opts['rbfbs']['runs']} seeds) "
        f"RBFBS's median {bench.get('quantity', 'best de')} at {n} evaluations is {rbm:.1f} m"
    )
    if above:
        text += ", beaten by " + "; ".join(
            f"{LABELS.get(o, o)} by {v['median_de'] - rbm:.1f} m ({v['median_de']:.1f} m, "
            f"Holm p = {v['p_holm']:.2g})"
            for o, v in above
        )
    else:
        text += ", at least as high as every baseline's"
    if below:
        text += "; it is at least as high as " + ", ".join(below)
    return text + "."
