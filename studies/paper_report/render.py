"""The paper study's report (``results/paper/README.md``) and the project README's section."""

from __future__ import annotations

import math

from studies.paper_figures import LABELS
from studies.paper_report.comparison import side_by_side
from studies.paper_report.sections import _last_full, _load, _proposal_lines, _sensitivity_table
from studies.paper_report.verdicts import _verdicts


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
        *_verdict_lines(verdict),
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
        "## 2. Side by side with the paper (docs/reconstruction.md, section 2)",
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
            f"{robv['n']} seeds: the benchmark's `tethernetrobust-v0`, whose K launches are drawn "
            "once (reset seed fixed: common random numbers, so the objective is deterministic "
            "and the surrogate can interpolate it); each optimum is then judged on the held-out "
            "launches that "
            "judge every design here. Its in-sample objective at the optimum (median over "
            f"seeds) was {robv['median_objective']:.1f} m; the gap to the held-out mean is the "
            "overfit to K launches. Per-seed rows: `robustness.csv`.",
        ]
    lines += [
        "",
        "![robustness](figures/robustness.png)",
        "",
    ]
    if not lay["all"]["n"] and s["layout_seeds"]:
        lines += [
            "## 4. Bands on every thread (the paper's conclusion)",
            "",
            "Not run: the installed benchmark suite has no `tethernet25-v0` problem.",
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
    "pilot rebound speed in the xy plane (m/s)": "x = 0, where over 15 %: within the "
    "reconstruction's +-25 % target for it; x*: a small residual of the 14.14 m/s "
    "launch speed (rebound tamed, as the paper says), the same discrepancy as its flight "
    "distance",
}


PEAK = "peak internal force (N)"


def _short_peak_why(summary: dict, notes: list[str]) -> str:
    """The README's line on the peak force: where ours comes, for each design that misses."""
    facts = summary["figure_runs"]["facts"]
    parts = []
    joined = " ".join(notes)
    for which, name in zip(("x = 0", "x*"), summary["figure_runs"]["names"][:2], strict=False):
        f = facts[name]
        if f"**{PEAK}, {which}**" not in joined or "max_tension_phase" not in f:
            continue
        text = f"{which}: in the {f['max_tension_phase']} at {f['max_tension_distance']:.1f} m"
        if (
            which == "x*"
            and f["max_tension_phase"] != "rebound"
            and math.isfinite(f["rebound_window_peak"])
        ):
            text += (
                f" (the bands take the rebound pulse down to {f['rebound_window_peak']:.0f} N, "
                f"below that {f['max_tension_phase']} peak)"
            )
        parts.append(text)
    return "; ".join(parts)


def render_readme_section(summary: dict) -> str:
    """The text proposed for the project README: the side-by-side table and a summary."""
    table, notes = side_by_side(summary)
    verdict = _verdicts(summary)
    s = summary["settings"]
    misses = []
    for label, why in {**SHORT_WHY, PEAK: _short_peak_why(summary, notes)}.items():
        if why and any(f"**{label}," in n for n in notes):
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
        *_verdict_lines(verdict),
        "",
    ]
    return "\n".join(lines)


def _verdict_lines(verdict: dict[str, str]) -> list[str]:
    """The verdicts as bullet points, in the report's order (the layout's when it ran)."""
    keys = ("factor", "baselines", "robust", "layout", "sensitivity")
    return [f"- {verdict[k]}" for k in keys if k in verdict]
