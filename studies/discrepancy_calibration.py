"""The discrepancy evaluation's calibration: thresholds from null data, and whether the code
uses them."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from studies.discrepancy_tables import ROOT, _load_rows
from tethernet_gym.io import write_json_atomic


def calibration_table(out: Path) -> dict:
    df = _load_rows(out)
    info: dict[str, Any] = {"cases": len(df)}
    for exp, g in df.groupby("experiment"):
        info[exp] = {
            "cases": len(g),
            "named_none": float((g.named_effect == "none").mean()),
            "min_delta_bic": {
                "min": float(g.min_delta_bic.min()),
                "q01": float(g.min_delta_bic.quantile(0.01)),
                "median": float(g.min_delta_bic.median()),
            },
            "z_after": {
                "max": float(g.z_after.max()),
                "q99": float(g.z_after.quantile(0.99)),
                "mean": float(g.z_after.mean()),
                "sd": float(g.z_after.std()),
            },
            "windows_after_nonzero": float((g.windows_after > 0).mean()),
            "min_delta_bic_parameter": float(g.min_delta_bic_parameter.min()),
            "z_holdout_max": float(g.z_holdout.max()) if g.z_holdout.notna().any() else None,
            "windows_holdout_nonzero": float((g.windows_holdout > 0).mean()),
            "sigma_ratio_estimated": float(
                (
                    g.sigma[g.sigma_source == "estimated"] / g.noise[g.sigma_source == "estimated"]
                ).mean()
            ),
        }
    # the rule, fixed before any case with a hidden effect was run (docs/discrepancy.md)
    info["thresholds"] = {
        "rule": "ADD_THRESHOLD = max(10, ceil(-(most negative null delta_bic) + 5)), and "
        "PARAMETER_THRESHOLD the same over the parameter candidates fitted at the nominal "
        "model; FIT_ALPHA = 0.001 while the largest null z stays below 3.09",
        "add_threshold": {
            exp: float(max(10, math.ceil(-info[exp]["min_delta_bic"]["min"] + 5)))
            for exp in ("tensile", "deployment")
            if exp in info
        },
        "parameter_threshold": {
            exp: float(max(10, math.ceil(-info[exp]["min_delta_bic_parameter"] + 5)))
            for exp in ("tensile", "deployment")
            if exp in info
        },
        "fit_alpha_ok": all(
            info[e]["z_after"]["max"] < 3.09 and (info[e]["z_holdout_max"] or 0.0) < 3.09
            for e in ("tensile", "deployment")
            if e in info
        ),
    }
    write_json_atomic(out / "calibration.json", info)
    return info


def check_thresholds(root: Path, size: str = "full") -> str:
    """Whether the thresholds in the code are those the calibration's rule gives."""
    from tethernet_gym.discrepancy import selection  # noqa: PLC0415

    path = root / "calibration" / ("" if size == "full" else size) / "calibration.json"
    if not path.exists():
        return "no calibration.json: run --calibrate first"
    rec = json.loads(path.read_text())["thresholds"]
    want = {"effects": rec["add_threshold"], "parameters": rec.get("parameter_threshold", {})}
    have = {"effects": selection.ADD_THRESHOLD, "parameters": selection.PARAMETER_THRESHOLD}
    for tier, table in want.items():
        if not table or any(abs(have[tier][k] - v) > 1e-9 for k, v in table.items()):
            return f"thresholds in the code {have} differ from the calibration's {want}"
    try:
        shown = path.relative_to(ROOT)
    except ValueError:
        shown = path
    return f"thresholds {have} = the calibration's rule applied to {shown}"
