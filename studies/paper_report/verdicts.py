"""The verdicts on issue 7's questions, one sentence each, from the summary's numbers."""

from __future__ import annotations

import math

from studies.paper_figures import LABELS
from studies.paper_report.comparison import _committed_benchmark_sentence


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
