"""Smaller sections of the report: proposal diagnostics, timings, the sensitivity table."""

from __future__ import annotations

import math
from typing import Any

from studies.paper_figures import LABELS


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
