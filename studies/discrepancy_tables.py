"""The discrepancy evaluation's tables: the summary by group, README.md, the calibration."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

from studies.discrepancy_must_show import ambiguous_right as _ambiguous_right
from studies.discrepancy_must_show import must_show
from tethernet_gym.io import write_text_atomic

ROOT = Path(__file__).resolve().parent.parent


def markdown_table(df: pd.DataFrame) -> str:
    def cell(v):
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.3g}"
        return str(v)

    head = "| " + " | ".join(df.columns) + " |"
    rule = "|" + "---|" * len(df.columns)
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def _load_rows(out: Path) -> pd.DataFrame:
    rows = [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]
    return pd.DataFrame(rows)


def _median(g: pd.DataFrame, col: str) -> float:
    return float(g[col].median()) if col in g.columns else math.nan


def summarise(df: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    lines: list[str] = []
    groups = []
    df = df.copy()
    df["small_rms"] = df["rms_after"] <= 1.3 * df["noise_floor"]
    df["halved"] = df["rms_after"] <= 0.5 * df["rms_before"]
    gap_b = np.sqrt(np.clip(df["rms_before"] ** 2 - df["noise_floor"] ** 2, 0, None))
    gap_a = np.sqrt(np.clip(df["rms_after"] ** 2 - df["noise_floor"] ** 2, 0, None))
    df["gap_halved"] = gap_a <= 0.5 * gap_b
    lib = df[df.group == "library"]
    for eff, g in lib.groupby("hidden"):
        right = g.named_effect == eff
        ok_par = g.max_parameter_error <= 0.2
        groups.append(
            {
                "group": "library",
                "experiment": g.experiment.iloc[0],
                "hidden": eff,
                "cases": len(g),
                "named_right": right.mean(),
                "parameter_within_20pct": (right & ok_par).mean(),
                "rms_after_within_1.3_floor": g.small_rms.mean(),
                "gap_halved": g.gap_halved.mean(),
                "rms_halved": g.halved.mean(),
                "all_criteria": (right & ok_par & g.small_rms & g.gap_halved).mean(),
                "median_parameter_error": g.max_parameter_error.median(),
                "median_rms_before_over_floor": (g.rms_before / g.noise_floor).median(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    for exp, g in df[df.group == "null"].groupby("experiment"):
        groups.append(
            {
                "group": "null",
                "experiment": exp,
                "hidden": "none",
                "cases": len(g),
                "named_none": (g.named_effect == "none").mean(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    off = df[df.group == "off_tier"]
    for eff, g in off.groupby("hidden"):
        wrong = ~g.named_effect.isin(["unexplained", "none"])
        groups.append(
            {
                "group": "off_tier",
                "experiment": g.experiment.iloc[0],
                "hidden": eff,
                "cases": len(g),
                "named_unexplained": (g.named_effect == "unexplained").mean(),
                "named_none": (g.named_effect == "none").mean(),
                "wrong_name": wrong.mean(),
                "wrong_name_small_rms": (wrong & g.small_rms).sum(),
                "localised": g.localised.astype(bool).mean(),
                "median_rms_before_over_floor": (g.rms_before / g.noise_floor).median(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    for exp, g in off.groupby("experiment"):
        wrong = ~g.named_effect.isin(["unexplained", "none"])
        unexpl = g.named_effect == "unexplained"
        groups.append(
            {
                "group": "off_tier_all",
                "experiment": exp,
                "hidden": "(all)",
                "cases": len(g),
                "named_unexplained": unexpl.mean(),
                "wrong_name_small_rms": int((wrong & g.small_rms).sum()),
                "localised": (g.localised.astype(bool) & unexpl).sum() / max(unexpl.sum(), 1),
            }
        )
    par = df[df.group == "parameter"]
    for hidden, g in par.groupby("hidden"):
        named = g.parameter_named.astype(bool)
        ambiguous = named & _ambiguous_right(g)
        groups.append(
            {
                "group": "parameter",
                "experiment": g.experiment.iloc[0],
                "hidden": hidden,
                "cases": len(g),
                "named_right": (named & (g.named_effect != "unexplained")).mean(),
                "ambiguous_listing_it": ambiguous.mean(),
                "value_within_10pct": (named & (g.value_error <= 0.1)).mean(),
                "grouped": g.parameter_grouped.fillna(False).astype(bool).mean(),
                "median_value_error": g.value_error.median(),
                "median_change_error": g.change_error.median(),
                "named": ", ".join(sorted(set(g.named_effect))),
                "median_rms_before_over_floor": (g.rms_before / g.noise_floor).median(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    for exp, g in par.groupby("experiment"):
        named = g.parameter_named.astype(bool) & (g.named_effect != "unexplained")
        right = named | (g.parameter_named.astype(bool) & _ambiguous_right(g))
        groups.append(
            {
                "group": "parameter_all",
                "experiment": exp,
                "hidden": "(all)",
                "cases": len(g),
                "named_right": named.mean(),
                "value_within_10pct": (named & (g.value_error <= 0.1)).mean(),
                "right_or_ambiguous_listing_it": right.mean(),
                "value_within_10pct_incl_ambiguous": (right & (g.value_error <= 0.1)).mean(),
            }
        )
    for hidden, g in df[df.group == "parameter_pair"].groupby("hidden"):
        eff = hidden.split("+")[-1]
        both = g.parameter_named.astype(bool) & g.effects_found.str.contains(eff, regex=False)
        groups.append(
            {
                "group": "parameter_pair",
                "experiment": g.experiment.iloc[0],
                "hidden": hidden,
                "cases": len(g),
                "both_named": (both & (g.named_effect != "unexplained")).mean(),
                "value_within_10pct": (both & (g.value_error <= 0.1)).mean(),
                "median_value_error": g.value_error.median(),
                "median_parameter_error": g.max_parameter_error.median(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    for pair, g in df[df.group == "pair"].groupby("hidden"):
        a, b = pair.split("+")
        both = g.effects_found.apply(lambda s, want={a, b}: set(s.split("+")) >= want)
        groups.append(
            {
                "group": "pair",
                "experiment": g.experiment.iloc[0],
                "hidden": pair,
                "cases": len(g),
                "both_named": (both & (g.named_effect != "unexplained")).mean(),
                "median_parameter_error": g.max_parameter_error.median(),
                "median_wall_s": g.wall_time_s.median(),
                "median_cpu_s": _median(g, "cpu_time_s"),
            }
        )
    table = pd.DataFrame(groups)
    return table, lines


def write_tables(out: Path, meta: dict) -> pd.DataFrame:
    df = _load_rows(out)
    if "error" in df.columns:
        errors = df[df["error"].notna()] if df["error"].notna().any() else df.iloc[0:0]
    else:
        errors = df.iloc[0:0]
    ok = df.drop(index=errors.index)
    table, _ = summarise(ok)
    flat = ok.drop(
        columns=[
            c
            for c in (
                "truth_parameters",
                "fitted_parameters",
                "hidden_params",
                "parameter_errors",
                "params",
                "effects",
            )
            if c in ok.columns
        ]
    )
    from tethernet_gym.io import write_csv_atomic  # noqa: PLC0415

    write_csv_atomic(flat, out / "cases.csv")
    write_csv_atomic(table, out / "summary.csv")
    md = [
        "# Discrepancy workflow: evaluation on synthetic data with hidden effects",
        "",
        f"Written by {meta.get('command_md') or '`' + meta['command'] + '`'} on "
        f"{time.strftime('%Y-%m-%d %H:%M')}: "
        f"{len(ok)} cases in {meta.get('wall_time_s', float('nan')):.0f} s of wall time "
        f"({os.cpu_count()} cores, shared; 1-minute load average {_loads(meta)}), "
        f"{len(errors)} failed.",
        "",
        "Noise levels: tensile 0.05 and 0.2 N; deployment 5 and 20 mm. Odd seeds leave "
        "noise_std out of the sidecar (estimated from the data). Thresholds were calibrated "
        "on null data (calibration/calibration.json, seeds >= 10001) before this evaluation: "
        f"{meta.get('thresholds', '')}.",
        "",
        "RMS gap = sqrt(rms^2 - noise_floor^2), the disagreement beyond the noise; "
        "`gap_halved` asks gap_after <= gap_before / 2, `rms_halved` the plain "
        "rms_after <= rms_before / 2.",
        "",
    ]
    md += ["## Must show (issue 17)", "", "| criterion | value | pass |", "|---|---|---|"]
    md += [f"| {c} | {v} | {'pass' if p else 'FAIL'} |" for c, v, p in must_show(ok, meta)]
    md += [""]
    for grp, cols in (
        (
            "library",
            [
                "experiment",
                "hidden",
                "cases",
                "named_right",
                "parameter_within_20pct",
                "rms_after_within_1.3_floor",
                "gap_halved",
                "rms_halved",
                "all_criteria",
                "median_parameter_error",
                "median_rms_before_over_floor",
                "median_wall_s",
                "median_cpu_s",
            ],
        ),
        ("null", ["experiment", "cases", "named_none", "median_wall_s", "median_cpu_s"]),
        (
            "parameter",
            [
                "experiment",
                "hidden",
                "cases",
                "named_right",
                "value_within_10pct",
                "ambiguous_listing_it",
                "grouped",
                "median_value_error",
                "median_change_error",
                "named",
                "median_rms_before_over_floor",
                "median_wall_s",
                "median_cpu_s",
            ],
        ),
        (
            "parameter_all",
            [
                "experiment",
                "cases",
                "named_right",
                "value_within_10pct",
                "right_or_ambiguous_listing_it",
                "value_within_10pct_incl_ambiguous",
            ],
        ),
        (
            "parameter_pair",
            [
                "experiment",
                "hidden",
                "cases",
                "both_named",
                "value_within_10pct",
                "median_value_error",
                "median_parameter_error",
                "median_wall_s",
                "median_cpu_s",
            ],
        ),
        (
            "off_tier",
            [
                "experiment",
                "hidden",
                "cases",
                "named_unexplained",
                "named_none",
                "wrong_name",
                "wrong_name_small_rms",
                "localised",
                "median_rms_before_over_floor",
                "median_wall_s",
                "median_cpu_s",
            ],
        ),
        (
            "off_tier_all",
            ["experiment", "cases", "named_unexplained", "wrong_name_small_rms", "localised"],
        ),
        (
            "pair",
            [
                "experiment",
                "hidden",
                "cases",
                "both_named",
                "median_parameter_error",
                "median_wall_s",
                "median_cpu_s",
            ],
        ),
    ):
        sub = table[table.group == grp]
        if sub.empty:
            continue
        md += [f"## {grp}", "", markdown_table(sub[cols]), ""]
    for sc in meta.get("single_calls", []):
        md += [
            f"## One `tethernet discrepancy` call on a deployment ({sc['case']})",
            "",
            f"`{sc['command']}`: {sc['wall_time_s']:.1f} s (limit 60 s), named "
            f"{sc['named_effect']}.",
            "",
        ]
    if len(errors):
        md += ["## Failed cases", ""] + [f"- {r.id}: {r.error}" for r in errors.itertuples()]
    write_text_atomic(out / "README.md", "\n".join(md) + "\n")
    return table


def _loads(meta: dict) -> str:
    runs = meta.get("load_average", [])
    if not runs:
        return "not recorded"
    return "; ".join(
        f"{a.get('start', 0):.1f} at the start, {a.get('end', 0):.1f} at the end" for a in runs
    )
