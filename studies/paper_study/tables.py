"""The study's numbers: convergence, comparisons (Mann-Whitney U, Holm), optima, the sweep."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from studies.paper_study.assessment import sweep_values
from studies.paper_study.settings import Settings
from studies.run_committed import SUITES


def _stats(values: Iterable[float]) -> dict[str, float]:
    v = np.asarray(list(values), dtype=float)
    ok = v[np.isfinite(v)]
    if ok.size == 0:
        return {"mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {
        "mean": float(ok.mean()),
        "std": float(ok.std()),
        "min": float(ok.min()),
        "max": float(ok.max()),
        "n": int(v.size),
    }


def convergence_table(runs: dict[str, dict]) -> pd.DataFrame:
    """Best de so far at every evaluation of every run (de = -f; failures count as 0 m)."""
    frames = []
    for name, run in runs.items():
        part, opt, seed = name.split("_")
        f = np.array([r["f"] for r in run["rows"]], dtype=float)
        de = np.where(np.isfinite(f), -f, 0.0)
        frames.append(
            pd.DataFrame(
                {
                    "part": part,
                    "optimizer": opt,
                    "seed": int(seed.removeprefix("seed")),
                    "eval_index": np.arange(f.size),
                    "de": de.round(4),
                    "best_de": np.maximum.accumulate(de).round(4),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def _holm(pvalues: dict[str, float]) -> dict[str, float]:
    """Holm-adjusted p-values by name: statsmodels' ``multipletests``, the one correction."""
    if not pvalues:
        return {}
    from statsmodels.stats.multitest import multipletests

    adjusted = multipletests(list(pvalues.values()), method="holm")[1]
    return dict(zip(pvalues, map(float, adjusted), strict=True))


def compare_at(conv: pd.DataFrame, n_eval: int) -> dict[str, Any]:
    """Median best de of each optimiser after ``n_eval`` evaluations, and RBFBS against each
    baseline (two-sided Mann-Whitney U over the seeds, Holm-corrected)."""
    from scipy.stats import mannwhitneyu

    at = conv[(conv.part == "study") & (conv.eval_index == n_eval - 1)]
    by = {
        opt: g.sort_values("seed")["best_de"].to_numpy()
        for opt, g in at.groupby("optimizer", sort=False)
    }
    table = {
        opt: {
            "median": float(np.median(v)),
            "q1": float(np.quantile(v, 0.25)),
            "q3": float(np.quantile(v, 0.75)),
            "n": int(v.size),
        }
        for opt, v in by.items()
    }
    raw = {}
    for opt, v in by.items():
        if opt != "rbfbs":
            raw[opt] = float(mannwhitneyu(by["rbfbs"], v, alternative="two-sided").pvalue)
    holm = _holm(raw)
    for opt in raw:
        table[opt]["p_vs_rbfbs"] = raw[opt]
        table[opt]["p_holm"] = holm[opt]
        table[opt]["rbfbs_minus"] = table["rbfbs"]["median"] - table[opt]["median"]
    return {"evaluations": n_eval, "optimizers": table}


def proposal_diagnostics(runs: dict[str, dict], preset: str) -> dict[str, dict[str, float]]:
    """Where each optimiser of the study puts its points after the first 12 (RBFBS's initial
    design): the median distance, in the unit box, to the best point evaluated so far, and the
    share of points with a coordinate on the box's boundary (within 1e-3)."""
    import tethernet_gym as tg

    lower, upper = tg.design_bounds(preset)
    dist: dict[str, list[float]] = {}
    edge: dict[str, list[bool]] = {}
    for name, run in runs.items():
        part, opt, _ = name.split("_")
        if part != "study":
            continue
        X = (np.array([r["x"] for r in run["rows"]]) - lower) / (upper - lower)
        f = np.array([r["f"] for r in run["rows"]], dtype=float)
        f = np.where(np.isfinite(f), f, np.inf)
        for i in range(12, len(X)):
            dist.setdefault(opt, []).append(float(np.linalg.norm(X[i] - X[np.argmin(f[:i])])))
            edge.setdefault(opt, []).append(bool(np.any((X[i] < 1e-3) | (X[i] > 1 - 1e-3))))
    return {
        o: {
            "median_distance_to_best": float(np.median(dist[o])),
            "share_on_boundary": float(np.mean(edge[o])),
        }
        for o in dist
    }


def compare_ensembles(study_optima: pd.DataFrame) -> dict[str, Any]:
    """RBFBS against each baseline on the ensemble mean de of each run's final best design
    (two-sided Mann-Whitney U over the seeds, Holm-corrected)."""
    from scipy.stats import mannwhitneyu

    by = {
        opt: g.sort_values("seed")["noise_de_mean"].to_numpy()
        for opt, g in study_optima.groupby("optimizer", sort=False)
    }
    raw = {
        o: float(mannwhitneyu(by["rbfbs"], v, alternative="two-sided").pvalue)
        for o, v in by.items()
        if o != "rbfbs"
    }
    holm = _holm(raw)
    return {
        o: {
            "median": float(np.median(v)),
            "rbfbs_minus": float(np.median(by["rbfbs"]) - np.median(v)),
            "p_holm": holm.get(o, math.nan),
        }
        for o, v in by.items()
    }


def _item(assessed: dict) -> dict:
    return assessed["designs"][0]


def optima_table(runs: dict[str, dict], assessed: dict[str, dict]) -> pd.DataFrame:
    rows = []
    for name, run in runs.items():
        part, opt, seed = name.split("_")
        it = _item(assessed[name])
        noise = _stats(it["noise"]["de"])
        row = {
            "part": part,
            "optimizer": opt,
            "seed": int(seed.removeprefix("seed")),
            "budget": run["key"]["budget"],
            "design": " ".join(f"{v:.4f}" for v in it["design"]),
            "objective_best": -run["best_f"],
            "single_de": it["single"]["de"],
            "noise_de_mean": noise["mean"],
            "noise_de_std": noise["std"],
            "noise_de_min": noise["min"],
            "noise_max_tension_mean": _stats(it["noise"]["max_tension"])["mean"],
            "noise_w_max_mean": _stats(it["noise"]["w_max"])["mean"],
            "single_max_tension": it["single"]["max_tension"],
            "single_w_max": it["single"]["w_max"],
            "single_rebound": it["single"]["rebound_pilot_vxy"],
        }
        if "launches" in it:
            la = _stats(it["launches"]["de"])
            row.update(
                {
                    "launch_de_mean": la["mean"],
                    "launch_de_std": la["std"],
                    "launch_de_min": la["min"],
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def sweep_table(s: Settings, names: list[str], results: dict[str, dict]) -> pd.DataFrame:
    rows = []
    for p, lv, value in sweep_values(s):
        res = results[f"{p}_{lv:+.2f}"]
        for name, it in zip(names, res["designs"], strict=True):
            row = {"parameter": p, "level": lv, "value": value, "design": name}
            for k in (
                "de",
                "flight_distance",
                "max_tension",
                "rebound_pilot_vxy",
                "w_max",
                "final_pilot_vz",
            ):
                st = _stats(it["noise"][k])
                row[f"{k}_mean"] = st["mean"]
                row[f"{k}_std"] = st["std"]
            rows.append(row)
    return pd.DataFrame(rows)


def _noise_floor(sweep: pd.DataFrame, members: int) -> float:
    """Twice the standard error of the difference of two ``members``-run ensemble means of
    the best design's de, relative to its nominal mean: sweep changes below it are within the
    start-noise scatter, not an effect of the parameter."""
    nominal = sweep[(sweep.parameter == "nominal") & (sweep.design == "best design")]
    if nominal.empty or not members:
        return math.nan
    row = nominal.iloc[0]
    return float(2 * math.sqrt(2 / members) * row.de_std / row.de_mean)


#: The committed TetherNet-v0 benchmark suites (``python -m studies.run_committed --suite S``)
#: the report looks in for RBFBS at the study's comparison budget; read off the suites' own
#: table, so a new TetherNet-v0 suite is quoted without being listed twice.
COMMITTED_BENCHMARKS: tuple[Path, ...] = tuple(
    suite.out for suite in SUITES.values() if "tethernet-v0" in suite.problems
)


def committed_benchmark(
    evaluations: int,
    roots: Iterable[Path] = COMMITTED_BENCHMARKS,
    problem: str = "tethernet-v0",
) -> list[dict[str, Any]]:
    """RBFBS against the other optimisers at ``evaluations`` in the committed benchmark
    stores ``roots``, one entry per store and batch-size track (the tracks are separate
    experiments, so their medians are never pooled). A store is skipped when it is missing,
    has no RBFBS run of ``problem`` at that budget, or was run on a configuration of
    ``problem`` other than today's (a preset recalibrated since: its numbers are another
    problem's). Values are read as de; ``quantity`` says whether the medians are held-out
    scores or the best values seen."""
    from benchmarks.report import changed_configurations

    out = []
    for root in roots:
        tables = Path(root) / "tables"
        try:
            budget = pd.read_csv(tables / "budget_table.csv")
            tests = pd.read_csv(tables / "pairwise_tests.csv")
        except FileNotFoundError:
            continue
        config = Path(root) / "config.json"
        if config.exists() and problem in changed_configurations(json.loads(config.read_text())):
            continue
        # a store from before the batch tracks ran each optimiser's own batch: track 0
        budget = budget.assign(batch_size=budget.get("batch_size", 0))
        tests = tests.assign(batch_size=tests.get("batch_size", 0))
        rows = budget[(budget.problem == problem) & (budget.budget == evaluations)]
        tests = tests[(tests.problem == problem) & (tests.budget == evaluations)]
        for track, track_rows in rows.groupby("batch_size", sort=True):
            if "rbfbs" not in set(track_rows.optimizer):
                continue
            track_tests = tests[tests.batch_size == track]
            # tables with a quantity column are in de for TetherNet problems; before it, -de
            quantity = str(track_rows["quantity"].iloc[0]) if "quantity" in track_rows else ""
            sign = 1.0 if "de (m)" in quantity else -1.0
            entry = {
                "path": Path(root).as_posix(),
                "evaluations": int(evaluations),
                "batch_size": int(track),
                "quantity": "held-out de" if quantity.startswith("held-out") else "best de",
                "optimizers": {},
            }
            for r in track_rows.itertuples():
                a, b = track_tests.optimizer_a, track_tests.optimizer_b
                pair = track_tests[
                    ((a == r.optimizer) & (b == "rbfbs")) | ((a == "rbfbs") & (b == r.optimizer))
                ]
                entry["optimizers"][r.optimizer] = {
                    "median_de": float(sign * r.median),
                    "runs": int(r.runs),
                    "p_holm": float(pair.p_holm.iloc[0]) if len(pair) else math.nan,
                }
            out.append(entry)
    return out
