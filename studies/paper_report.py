"""The paper study's report: the side-by-side table with the paper, the verdicts on issue 7's
questions, ``results/paper/README.md`` and the project README's section, all from
``summary.json``'s numbers."""

from __future__ import annotations

import math
from typing import Any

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


def side_by_side(summary: dict) -> tuple[list[str], list[str]]:
    """The table of every DESIGN.md section 2 number beside ours, and the notes on each that
    differs by more than 15 % (why, and which reconstructed assumption it rests on)."""
    refs = summary["references"]
    f0, fx, fb = (summary["figure_runs"]["facts"][n] for n in summary["figure_runs"]["names"])
    s0, sx, sb = refs["x0"]["single"], refs["xstar"]["single"], refs["best"]["single"]
    nb = refs["best"]["noise"]
    lever = _levers(summary)
    rows: list[tuple[str, float | None, float, float | None, float, float, str]] = [
        # label, paper x=0, ours x=0, paper x*, ours x*, ours best (single), best ens. mean
        (
            "de (m)",
            PAPER_X0["de"],
            s0["de"],
            PAPER_XSTAR["de"],
            sx["de"],
            sb["de"],
            nb["de"]["mean"],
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
            nb["flight_distance"]["mean"],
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
            nb["max_tension"]["mean"],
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
            nb["max_tension_distance"]["mean"],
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
            nb["rebound_pilot_vxy"]["mean"],
        ),
        (
            "final pilot speed along oz (m/s)",
            PAPER_X0["final_pilot_vz"],
            s0["final_pilot_vz"],
            PAPER_XSTAR["final_pilot_vz"],
            sx["final_pilot_vz"],
            sb["final_pilot_vz"],
            nb["final_pilot_vz"]["mean"],
        ),
        (
            "largest w (paper: smaller with control)",
            None,
            s0["w_max"],
            None,
            sx["w_max"],
            sb["w_max"],
            nb["w_max"]["mean"],
        ),
    ]
    lines = [
        "| quantity | paper, x = 0 | ours, x = 0 | diff. | paper, x* | ours, x* | diff. | "
        "our best, single run | our best, ensemble mean |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for label, p0, o0, px, ox, ob, ne in rows:
        d0 = _pct(o0, p0) if p0 else ("" if p0 is None else f"{o0:+.2g} m/s")
        dx = _pct(ox, px) if px else ("" if px is None else f"{ox:+.2g} m/s")
        lines.append(
            f"| {label} | {_f(p0) if p0 is not None else ''} | {_f(o0)} | {d0} | "
            f"{_f(px) if px is not None else ''} | {_f(ox)} | {dx} | {_f(ob)} | "
            f"{_f(ne)} |"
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
    "peak internal force (N)": (
        "A 566 N peak needs lines about ten times stiffer than the rest of the paper's "
        "numbers allow at a 1e-4 s step (docs/parameters.md): the calibration traded the peak "
        "force for de and the rebound. It rests on diagonal_EA and riser_EA (calibrated) and "
        "the 0.21 kg net mass (inferred); chen2019-stiff reaches the paper's peak with lines "
        "too heavy for the net. The ratio to the uncontrolled peak, the paper's own measure, "
        "agrees."
    ),
    "flight distance / that of x = 0": "Follows from the two flight distances.",
}


def _why(label: str, which: str, summary: dict) -> str:
    """Why a quantity misses the paper, from our own runs where the numbers can say it."""
    if label in WHY:
        return WHY[label]
    facts = summary["figure_runs"]["facts"]
    f0, fx = (facts[n] for n in summary["figure_runs"]["names"][:2])
    if label.startswith("flight distance") and which == "x = 0":
        left = PAPER_X0["flight_distance"] - (f0["open_distance"] + PAPER_X0["de"])
        return (
            "The paper gives no number here: 'about 20 m' is DESIGN.md's reading of 'about "
            "120 m ... almost 6 times of that without control', so anything from 20 to about "
            "22 m fits it. With our opening distance "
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
            "stitches are spent, which rests on the band geometry (band_end_ratio, stitch_lag, "
            "band_start_ratio) and band_damping_time, all calibrated."
        )
    if label.startswith("pilot rebound"):
        return (
            "A residual of under 2 m/s from 14.14 m/s: the paper's qualitative claim (rebound "
            "tamed) holds, the absolute number is small. It is the energy left in the net once "
            "the stitches are spent, the same discrepancy as the flight distance (see there); "
            "it rests on the calibrated band geometry and damping."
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


def _committed_benchmark_sentence(bench: dict | None) -> str:
    if bench is None:
        return (
            " The committed benchmark (`results/benchmark/`) has no TetherNet-v0 results at "
            "this budget to compare with."
        )
    opts = bench["optimizers"]
    rbm = opts["rbfbs"]["median_de"]
    n = bench["evaluations"]
    above = sorted(
        ((o, v) for o, v in opts.items() if o != "rbfbs" and v["median_de"] > rbm),
        key=lambda kv: -kv[1]["median_de"],
    )
    below = [LABELS.get(o, o) for o, v in opts.items() if o != "rbfbs" and v["median_de"] <= rbm]
    text = (
        f" In the committed benchmark (`{bench['path']}/`, {opts['rbfbs']['runs']} seeds) "
        f"RBFBS's median best de at {n} evaluations is {rbm:.1f} m"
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


def _verdicts(summary: dict) -> dict[str, str]:
    """The plain-language answers to issue 7's questions, from the numbers."""
    s = summary["settings"]
    at = summary["compare_at"]["optimizers"]
    ens = summary["compare_ensembles"]
    rb = summary["optimizers"]["rbfbs"]
    rbm = at["rbfbs"]["median"]
    bar = summary["factor_target"]
    out = {}
    out["factor"] = (
        f"Median over the {rb['n']} RBFBS seeds of the best design's de over the uncontrolled "
        f"net's: **{rb['median_factor_single']:.2f}x** judged the paper's way (single runs), "
        f"**{rb['median_factor_noise']:.2f}x** on ensemble means (issue 7 asks for at least "
        f"the factor the paper's x* reaches in our model, {bar:.2f}x in single runs: "
        f"{'met' if rb['median_factor_single'] >= bar else 'NOT met'} judged the paper's way, "
        f"{'met' if rb['median_factor_noise'] >= bar else 'not met'} on ensemble means)."
    )
    beaten = {o: v for o, v in at.items() if o != "rbfbs" and v["median"] > rbm}
    n = summary["compare_at"]["evaluations"]
    if beaten:
        parts = [
            f"{LABELS.get(o, o)} by {v['median'] - rbm:.1f} m ({v['median']:.1f} "
            f"against {rbm:.1f} m, Holm-corrected Mann-Whitney p = {v['p_holm']:.2g})"
            for o, v in sorted(beaten.items(), key=lambda kv: -kv[1]["median"])
        ]
        text = (
            f"At {n} evaluations RBFBS's median best de ({rbm:.1f} m) is beaten by "
            + "; ".join(parts)
            + "."
        )
    else:
        text = (
            f"At {n} evaluations RBFBS's median best de ({rbm:.1f} m) is at least as high "
            "as every baseline's."
        )
    ens_beaten = [o for o, v in ens.items() if o != "rbfbs" and v["rbfbs_minus"] < 0]
    text += (
        f" Judged on the ensemble mean of each run's final design (after {s['budget']} "
        "evaluations), RBFBS's median is "
        + (
            f"{ens['rbfbs']['median']:.1f} m, below "
            + ", ".join(
                f"{LABELS.get(o, o)} ({ens[o]['median']:.1f} m, p = {ens[o]['p_holm']:.2g})"
                for o in ens_beaten
            )
            if ens_beaten
            else f"{ens['rbfbs']['median']:.1f} m, the highest"
        )
        + "."
    )
    sig = ", ".join(LABELS.get(o, o) for o, v in at.items() if o != "rbfbs" and v["p_holm"] < 0.05)
    text += (
        f" Significant at 5 % after Holm's correction at {n} evaluations: {sig}."
        if sig
        else f" None of the differences at {n} evaluations is significant at 5 % after "
        "Holm's correction."
    )
    text += _committed_benchmark_sentence(summary.get("committed_benchmark"))
    out["baselines"] = text

    rob = summary["robust"]
    refs = summary["references"]
    nom, rbt = rob["nominal"], rob["robust"]
    l0 = refs["x0"]["launches"]["mean"]
    kept = (nom["median_launch_de_mean"] - l0) / (
        nom["median_single_de"] - refs["x0"]["single"]["de"]
    )
    text = (
        f"Under the launch scatter the nominal RBFBS optima keep {kept:.0%} of their "
        f"single-run gain over the uncontrolled net (median launch mean "
        f"{nom['median_launch_de_mean']:.1f} m against {nom['median_single_de']:.1f} m "
        f"single-run; uncontrolled {l0:.1f} m), with a spread of "
        f"{nom['median_launch_de_std']:.1f} m and a worst launch of "
        f"{nom['median_launch_de_min']:.1f} m (medians over seeds)."
    )
    if rbt["n"]:
        better = rbt["median_launch_de_mean"] > nom["median_launch_de_mean"]
        text += (
            f" The robust-objective optima reach a held-out launch mean of "
            f"{rbt['median_launch_de_mean']:.1f} m ("
            f"{'above' if better else 'not above'} the nominal optima's "
            f"{nom['median_launch_de_mean']:.1f} m), spread "
            f"{rbt['median_launch_de_std']:.1f} m, worst {rbt['median_launch_de_min']:.1f} "
            f"m; judged the paper's way (one nominal run) they give "
            f"{rbt['median_single_de']:.1f} m against the nominal optima's "
            f"{nom['median_single_de']:.1f} m."
        )
    out["robust"] = text

    lay = summary["layout"]
    b, a = lay["border"], lay["all"]
    if a["n"]:
        beats = a["median_noise_de_mean"] > b["median_noise_de_mean"]
        out["layout"] = (
            f"Bands on every thread ({a['n']} RBFBS runs, {a['budget']} evaluations in 25-D) "
            f"against the border layout ({b['n']} runs, {b['budget']} evaluations in 5-D), "
            f"medians: de {a['median_single_de']:.1f} against {b['median_single_de']:.1f} m "
            f"single-run and {a['median_noise_de_mean']:.1f} against "
            f"{b['median_noise_de_mean']:.1f} m on ensemble means "
            f"({'beats' if beats else 'does not beat'} the border layout on de); "
            f"peak force {a['median_max_tension']:.0f} against "
            f"{b['median_max_tension']:.0f} N "
            f"({'lower' if a['median_max_tension'] < b['median_max_tension'] else 'not lower'}); "
            f"largest w {a['median_w_max']:.2f} against {b['median_w_max']:.2f} "
            f"({'kept higher' if a['median_w_max'] > b['median_w_max'] else 'not kept higher'}"
            f"; uncontrolled {refs['x0']['noise']['w_max']['mean']:.2f})."
        )
    sens = summary["sensitivity"]
    moves = []
    for p, by in sens.items():
        ch = [v for v in by.get("best design", {}).get("de", {}).values() if math.isfinite(v)]
        if ch:
            moves.append((p, max(ch, key=abs)))
    moves.sort(key=lambda m: -abs(m[1]))
    floor = summary.get("sensitivity_noise_floor", math.nan)
    big = [f"`{p}` ({v:+.0%})" for p, v in moves if abs(v) >= 0.15]
    small = [f"`{p}`" for p, v in moves if abs(v) < floor]
    out["sensitivity"] = (
        "The best design's ensemble-mean de moves by 15 % or more with "
        + (", ".join(big) if big else "none of the values")
        + " (largest change over the levels)"
    )
    if math.isfinite(floor):
        out["sensitivity"] += (
            f"; within the start-noise scatter (under {floor:.0%}, twice the standard error "
            f"of a difference of two {s['sweep_members']}-run means) it stays with "
            + (", ".join(small) if small else "none of them")
        )
    out["sensitivity"] += "."
    return out


def render_report(summary: dict) -> str:
    s = summary["settings"]
    un = summary["uncontrolled"]
    at = summary["compare_at"]
    opts = summary["optimizers"]
    best = summary["best"]
    refs = summary["references"]
    rob = summary["robust"]
    lay = summary["layout"]
    tm = summary.get("timings", {})
    table, notes = side_by_side(summary)
    verdict = _verdicts(summary)
    ens = summary["compare_ensembles"]

    lines = [
        "# The paper's study, reproduced and extended (issue 7)",
        "",
        f"Written by `{summary['command']}` ({s['seeds']} seeds, {s['budget']} evaluations "
        f"per run on TetherNet-v0 with the `{s['preset']}` preset). Every number below comes "
        "from the files beside this one: `convergence.csv` (best de after every evaluation of "
        "every run), `optima.csv` (each run's best design judged three ways), "
        "`robustness.csv`, `sensitivity.csv`, `summary.json`, `figures/`.",
        "",
        "Three ways to judge a design, used throughout: **single run**, one deterministic "
        "deployment, what `TetherNet-v0` returns and what the paper reports; **ensemble "
        f"mean**, {s['members']} runs with {s['noise'] * 1e3:g} mm of start noise on the folded "
        "knots (the deployment is chaotic in the design: designs 1e-7 apart differ in de by "
        "tens of per cent, so an optimiser's single-run best is partly luck); **launch "
        f"scatter**, {s['heldout_launches']} held-out `TetherNetRobust-v0` launches (speed "
        "+-10 %, angle +-5 deg, stitch stiffness +-20 %, plus the start noise), the same "
        "launches for every design.",
        "",
        "## In short",
        "",
        f"- {verdict['factor']}",
        f"- {verdict['baselines']}",
        f"- {verdict['robust']}",
        *([f"- {verdict['layout']}"] if "layout" in verdict else []),
        f"- {verdict['sensitivity']}",
        "",
        "## 1. The study: RBFBS with the paper's settings (Fig. 18)",
        "",
        "RBFBS: n0 = 12 Latin-hypercube points, c = 0.8, NSGA-II and JADE with population "
        "100 x 100 generations, three points per iteration (docs/optimizers.md); "
        f"{s['seeds']} seeds x {s['budget']} evaluations. Baselines at the same budget and "
        "seeds, with their registry defaults (docs/optimizers.md).",
        "",
        "![Fig. 18](figures/fig18_convergence.png)",
        "",
        f"| optimiser | median best de at {at['evaluations']} evals (m) [quartiles] | "
        f"RBFBS minus it at {at['evaluations']} (m), Holm p | median best de at {s['budget']} "
        "| final best design, ensemble mean (median over seeds) | RBFBS minus it, ensemble "
        "(m), Holm p | share of the single-run gain over x = 0 kept on the ensemble |",
        "|---|---|---|---|---|---|---|",
    ]
    for opt, v in at["optimizers"].items():
        o = opts[opt]
        e = ens[opt]
        c1 = "" if opt == "rbfbs" else f"{v['rbfbs_minus']:+.1f}, p = {v['p_holm']:.2g}"
        c2 = "" if opt == "rbfbs" else f"{e['rbfbs_minus']:+.1f}, p = {e['p_holm']:.2g}"
        lines.append(
            f"| {LABELS.get(opt, opt)} | {v['median']:.1f} [{v['q1']:.1f}, {v['q3']:.1f}] | "
            f"{c1} | {summary['compare_at_budget']['optimizers'][opt]['median']:.1f} | "
            f"{o['median_best_de_noise_mean']:.1f} | {c2} | {o['median_gain_kept']:.0%} |"
        )
    lines += [
        "",
        f"Uncontrolled net: de = {un['single_de']:.2f} m single run, "
        f"{un['noise_de_mean']:.2f} m ensemble mean.",
        "",
        f"These are this study's own runs ({s['seeds']} seeds, the same seeds for every "
        "optimiser; the committed benchmark's are compared in the verdict above); the "
        f"best-so-far at {at['evaluations']} evaluations is read from runs "
        f"of {s['budget']}, which for NSGA-II means a population sized for the longer budget "
        "(`clip(budget // 10, 10, 40)`).",
        "",
        "What the single-run numbers hide: every optimiser's best design loses part of its "
        "lead when it is run again with 0.1 mm of start noise, because the best of many "
        "chaotic evaluations is an extreme value (selection on noise). The ensemble mean of "
        "the design each run ended with is the fairer ranking.",
        "",
        "![single run against ensemble](figures/optima_single_vs_ensemble.png)",
        "",
        *_proposal_lines(summary),
        "### Figs. 19-25: uncontrolled net, the paper's x*, our best design",
        "",
        "Our best design is the RBFBS optimum whose ensemble mean is highest "
        f"(`{best['run']}`; chosen on the ensemble, so judge it on the independent launch "
        f"scatter of section 3): x = [{', '.join(f'{v:.3f}' for v in best['design'])}]; "
        f"single run de = {best['single']['de']:.1f} m, ensemble mean "
        f"{best['noise']['de']['mean']:.1f} +- {best['noise']['de']['std']:.1f} m.",
        "",
        "![Fig. 19](figures/fig19_expanded_area.png)",
        "![Fig. 21](figures/fig21_pilot_trajectories.png)",
        "![Figs. 22-23](figures/fig22_23_pilot_speeds.png)",
        "![Figs. 24-25](figures/fig24_25_peak_tension.png)",
        "",
        "Net shapes (Fig. 20): `figures/fig20_net_shapes_*.png`.",
        "",
        "## 2. Side by side with the paper (DESIGN.md section 2)",
        "",
        "Single deterministic runs unless marked; differences relative to the paper's value "
        "(for a paper value of 0, the difference in m/s). The lowest xy speed is the pilots' "
        "mean speed at the 0.01 s sampling.",
        "",
        *table,
        "",
        "Differences above 15 %:",
        "",
        *notes,
        "- **our best design** is not the paper's design but an optimum of our reconstructed "
        "model over the same box: that RBFBS finds designs far better than x* in it (on "
        "ensembles too) says the paper's x* is not an optimum of our reconstruction; its "
        "column is there for scale, not as a reproduction target.",
        "",
        "Also reported by the paper:",
        "",
        "| quantity | paper | ours | note |",
        "|---|---|---|---|",
        f"| total mass (kg) | 1.85 | {summary['total_mass_kg']:.3f} | pilot and net masses "
        "inferred from it |",
        "| stitch mass (kg) | about 5e-5, negligible | 0 | stitches are massless in the model |",
        "| RBFBS settings | n0 = 12 LHS, c = 0.8, NSGA-II and JADE 100 x 100, DE F = 0.5, "
        "CR = 0.9, 3 points per iteration | the same (RBFBS defaults) | |",
        f"| EDB tensile test mean force (N) | 4.82 simulated, 4.69 measured | "
        f"{summary['tensile']['mean_force_N']:.2f} | "
        f"{summary['tensile']['mean_force_N'] / 4.82 - 1:+.0%}: eqs. (1)-(5) with the printed "
        f"values give {summary['tensile']['quasi_static_mean_force_N']:.2f} N "
        "quasi-statically, so they cannot give 4.8 N over the stroke (docs/model.md); a "
        "question of the printed test parameters, not of Table 1 |",
        "| tensile test Pearson correlation | 0.60 | n/a | needs the measured curve, which "
        "the paper does not publish |",
        "",
        "## 3. Robustness of the optimum",
        "",
        verdict["robust"],
        "",
        "| design | single run | ensemble mean | launch scatter: mean | std | worst |",
        "|---|---|---|---|---|---|",
    ]
    for key, label in (
        ("x0", "uncontrolled, x = 0"),
        ("xstar", "paper's x*"),
        ("best", "our best design"),
    ):
        r = refs[key]
        lines.append(
            f"| {label} | {r['single']['de']:.1f} | {r['noise']['de']['mean']:.1f} | "
            f"{r['launches']['mean']:.1f} | {r['launches']['std']:.1f} | "
            f"{r['launches']['min']:.1f} |"
        )
    nom, robv = rob["nominal"], rob["robust"]
    lines.append(
        f"| RBFBS nominal optima, median of {s['seeds']} | "
        f"{nom['median_single_de']:.1f} | {nom['median_noise_de_mean']:.1f} | "
        f"{nom['median_launch_de_mean']:.1f} | {nom['median_launch_de_std']:.1f} | "
        f"{nom['median_launch_de_min']:.1f} |"
    )
    if robv["n"]:
        lines.append(
            f"| RBFBS robust optima, median of {robv['n']} | "
            f"{robv['median_single_de']:.1f} | {robv['median_noise_de_mean']:.1f} | "
            f"{robv['median_launch_de_mean']:.1f} | "
            f"{robv['median_launch_de_std']:.1f} | {robv['median_launch_de_min']:.1f} |"
        )
        lines += [
            "",
            "The robust runs: RBFBS with its paper settings on TetherNetRobust-v0's reward, "
            f"the mean de over K = {s['robust_launches']} launches, {s['robust_budget']} "
            f"evaluations ({s['robust_budget'] * s['robust_launches']} deployments) per seed, "
            f"{robv['n']} seeds. Each run draws its K launches once (reset seed fixed: common "
            "random numbers, so the objective is deterministic and the surrogate can "
            "interpolate it) and its optimum is then judged on the held-out launches that "
            "judge every design here. Its in-sample objective at the optimum (median over "
            f"seeds) was {robv['median_objective']:.1f} m; the gap to the held-out mean is the "
            "overfit to K launches. Per-seed rows: `robustness.csv`.",
        ]
    lines += [
        "",
        "![robustness](figures/robustness.png)",
        "",
    ]
    if lay["all"]["n"]:
        lines += [
            "## 4. Bands on every thread (the paper's conclusion)",
            "",
            '`band_layout="all"`: a band beside every grid thread (180 bands), the design '
            "vector reduced by the square's 8 symmetries to 25 classes. RBFBS with the paper's "
            "settings; medians over seeds, peak force and largest w as ensemble means.",
            "",
            verdict["layout"],
            "",
            "| layout | runs x evaluations | de single run | de ensemble mean | "
            "de launch scatter mean | peak force (N) | largest w |",
            "|---|---|---|---|---|---|---|",
        ]
        for key, label in (("border", "border (paper), 5-D"), ("all", "every thread, 25-D")):
            v = lay[key]
            lines.append(
                f"| {label} | {v['n']} x {v['budget']} | {v['median_single_de']:.1f} "
                f"| {v['median_noise_de_mean']:.1f} | "
                f"{v['median_launch_de_mean']:.1f} | {v['median_max_tension']:.0f} | "
                f"{v['median_w_max']:.2f} |"
            )
        lines += [
            f"| uncontrolled | | {refs['x0']['single']['de']:.1f} | "
            f"{refs['x0']['noise']['de']['mean']:.1f} | {refs['x0']['launches']['mean']:.1f} | "
            f"{refs['x0']['noise']['max_tension']['mean']:.0f} | "
            f"{refs['x0']['noise']['w_max']['mean']:.2f} |",
            "",
            "In the 25-D vector the border bands are classes 0, 1, 3, 5, 7 (the orbits are "
            "ordered by their distance from the border, and the spokes that leave the border "
            "count as on it); the border layout is the subspace with every other class 0.",
            "",
            "![layout](figures/layout_all_threads.png)",
            "",
        ]
    lines += [
        "## 5. Sensitivity to the reconstructed Table 1 values",
        "",
        "One at a time, each value of the preset scaled by "
        f"{', '.join(f'{100 * v:+.0f} %' for v in s['sweep_levels'])}; "
        "`band_start_ratio` is 0 in the preset (the bands engage from the stowed state), so a "
        "relative change does nothing: it moves up by the positive levels times the band's "
        "stroke (band_end_ratio) instead. `thread_EA` (contour and inner mesh) and "
        "`diagonal_EA` (corner-to-corner lines) are swept separately. `stitch_lag` is capped "
        f"at 1. Each point is the mean of {s['sweep_members']} start-noise runs, for our best "
        "design, the paper's x* and the uncontrolled net (the designs stay fixed: an optimum "
        "re-tuned to the changed net would lose less).",
        "",
        verdict["sensitivity"],
        "",
        "![sensitivity](figures/sensitivity.png)",
        "",
        *_sensitivity_table(summary),
        "",
        "## Cost of this run",
        "",
        f"Wall time {tm.get('wall_s', math.nan) / 60:.1f} min with {tm.get('workers')} workers "
        f"on {tm.get('cpu_count')} cores (load average {_load(tm.get('load_average_start'))} "
        f"at the start, {_load(tm.get('load_average_end'))} at the end: a shared machine); "
        f"{tm.get('jobs_computed')} jobs computed, {tm.get('jobs_from_cache')} taken from "
        "the cache (`cache/`, not committed); the jobs' own wall times sum to "
        f"{tm.get('job_seconds', math.nan) / 60:.1f} min.",
        "",
        *_last_full(tm),
    ]
    return "\n".join(lines)


#: One line each for the project README: why a quantity misses the paper by over 15 %.
SHORT_WHY = {
    "flight distance when w falls to 0.05 (m)": "x = 0: the paper's 'about 20 m' is a reading "
    "of 'almost 6 times'; x*: after the de window our net closes at its rebound speed, faster "
    "than the paper's, so the flight shortfall and the rebound excess are one discrepancy "
    "(calibrated band geometry)",
    "flight distance / that of x = 0": "follows from the flight distances",
    "peak internal force (N)": "a 566 N peak needs lines about ten times stiffer than a net of "
    "0.21 kg allows (diagonal_EA, riser_EA calibrated; chen2019-stiff reaches it); the ratio "
    "to the uncontrolled peak agrees",
    "pilot rebound speed in the xy plane (m/s)": "x*: a residual of under 2 m/s from "
    "14.14 m/s, the same discrepancy as its flight distance",
}


def render_readme_section(summary: dict) -> str:
    """The text proposed for the project README: the side-by-side table and a summary."""
    table, _ = side_by_side(summary)
    verdict = _verdicts(summary)
    s = summary["settings"]
    misses = []
    for label, why in SHORT_WHY.items():
        if any(f"**{label}," in n for n in side_by_side(summary)[1]):
            misses.append(f"{label.split(' (')[0]}: {why}")
    lines = [
        "## The paper's study, reproduced",
        "",
        f"`{summary['command']}` ([results/paper/README.md](results/paper/README.md), "
        "[docs/paper_study.md](docs/paper_study.md)) reruns Chen et al.'s optimisation: RBFBS "
        f"with the paper's settings and five baselines, {s['seeds']} seeds x {s['budget']} "
        "evaluations on TetherNet-v0, every optimum judged on one deterministic run (the "
        "paper's way), on an ensemble of start-noise runs and under launch scatter; then RBFBS "
        "on the robust objective, bands on every thread (25-D) and a sensitivity sweep of the "
        "reconstructed Table 1. Single deterministic runs unless marked:",
        "",
        *table,
        "",
        "Over 15 % from the paper: " + "; ".join(misses) + "." if misses else "",
        "",
        f"- {verdict['factor']}",
        f"- {verdict['baselines']}",
        f"- {verdict['robust']}",
        *([f"- {verdict['layout']}"] if "layout" in verdict else []),
        f"- {verdict['sensitivity']}",
        "",
    ]
    return "\n".join(lines)


def _proposal_lines(summary: dict) -> list[str]:
    """Why RBFBS trails here: where its points go, beside the baselines'."""
    prop = summary.get("proposals", {})
    if "rbfbs" not in prop:
        return []
    rb = prop["rbfbs"]
    rnd = prop.get("random", {})
    lines = [
        "Why RBFBS trails on this objective, most likely: it interpolates every value "
        "exactly (eqs. 15-19 have no smoothing term), and the exact interpolant of a chaotic "
        "objective overshoots between and beyond the points, so its predicted minima lie away "
        "from the data. Consistent with that: after its 12 initial points, "
        f"{rb['share_on_boundary']:.0%} of RBFBS's points have a coordinate "
        "on the box's boundary and they lie a median "
        f"{rb['median_distance_to_best']:.2f} (unit box) from the best point evaluated so "
        "far"
        + (f", further than random search's {rnd['median_distance_to_best']:.2f}" if rnd else "")
        + ": it neither exploits its best region nor samples the box evenly. On the smooth "
        "test functions (results/optimizers/) the same code beats the published GPEME on "
        "three of four.",
        "",
        "| optimiser | median distance of a new point to the best so far (unit box) | "
        "points with a coordinate on the boundary |",
        "|---|---|---|",
    ]
    for opt, v in prop.items():
        lines.append(
            f"| {LABELS.get(opt, opt)} | {v['median_distance_to_best']:.2f} | "
            f"{v['share_on_boundary']:.0%} |"
        )
    return [*lines, ""]


def _last_full(tm: dict) -> list[str]:
    last = tm.get("last_full_computation")
    if (
        not last
        or last.get("jobs_computed") == tm.get("jobs_computed")
        and tm.get("jobs_from_cache") == 0
    ):
        return []
    return [
        f"The last invocation that computed every job (`{last.get('command')}`, finished "
        f"{last.get('finished')}) took {last.get('wall_s', math.nan) / 60:.1f} min "
        f"(load average {_load(last.get('load_average_start'))} at its start); "
        "`runs_log.json` lists every invocation.",
        "",
    ]


def _load(v: Any) -> str:
    return "n/a" if not v else f"{v[0]:.1f}"


def _sensitivity_table(summary: dict) -> list[str]:
    sens = summary["sensitivity"]
    lines = [
        "Relative change of the ensemble-mean de at the extreme levels:",
        "",
        "| parameter | best design | paper's x* | uncontrolled |",
        "|---|---|---|---|",
    ]
    for p, by in sens.items():
        cells = []
        for name in ("best design", "paper's x*", "uncontrolled"):
            ch = by.get(name, {}).get("de", {})
            cells.append(
                " / ".join(
                    f"{lv}: {v:+.0%}"
                    for lv, v in ch.items()
                    if abs(float(lv)) >= 0.2 - 1e-9 or p == "band_start_ratio"
                )
            )
        lines.append(f"| `{p}` | " + " | ".join(cells) + " |")
    return lines
