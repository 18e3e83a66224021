"""Analysis of a benchmark's evaluations and summary, as plain pandas functions.

Input: the store's evaluations (``Store(DIR).evaluations()`` or ``load(DIR)``, one row per
evaluation) and the summary (``summarize``: one row per problem, optimiser, batch track, budget
and seed). Everything here is a pure function of those frames. This module holds the
fixed-budget table, the normalised scores and the convergence curves, and gathers the names of
its neighbours: ``benchmarks.summary`` (the summary), ``benchmarks.statistics`` (tests, power,
verdicts) and ``benchmarks.fixed_target`` (targets, runtimes, ECDFs, data profiles).

- ``budget_table``: per problem, optimiser, batch track and budget, the median and interquartile
  range of the primary score (``heldout_f``; ``best_f`` for a summary without held-out
  scores), with the best-seen median beside it. For TetherNet problems (value -de) the table
  is in de, metres, larger is better, and its ``quantity`` column says so.
- ``normalized_scores``: Bayesmark's score, ``100 * (f_random - f) / (f_random - f_ref)``: 0 is
  the median of random search at that budget, 100 the reference value (the known optimum, or
  the best value any run reached).
- ``convergence``: best-so-far against evaluations or against batch rounds, median and
  quartiles over seeds.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from benchmarks.fixed_target import (  # noqa: F401 - the analysis namespace
    ECDF_LEVELS,
    TABLE_LEVELS,
    data_profile,
    fixed_target_table,
    runtime_ecdf,
    runtimes,
    targets,
)
from benchmarks.statistics import (  # noqa: F401 - the analysis namespace
    a12,
    detectable_difference,
    holm,
    min_p_value,
    pairwise_tests,
    seeds_needed,
    significance_warnings,
    winners,
)
from benchmarks.summary import (  # noqa: F401 - the analysis namespace
    CELL,
    SUMMARY_COLUMNS,
    best_so_far,
    f_opt,
    load,
    sense,
    summarize,
    value_column,
    with_track,
)

_f_opt = f_opt  # the first version's name (benchmarks.exports)


# -- fixed budget ------------------------------------------------------------------------------
def quantity(problem: str, value: str) -> str:
    """What a budget-table row of ``problem`` shows."""
    what = {"heldout_f": "held-out", "best_f": "best-seen"}.get(value, value)
    if sense(problem) == "-de":
        return f"{what} de (m), larger is better"
    return f"{what} f, minimised"


def budget_table(summary: pd.DataFrame, value: str | None = None) -> pd.DataFrame:
    """Per problem, optimiser, batch track and budget: runs, median, quartiles, IQR, mean, sd,
    min and max of the score, the best-seen median, the median evaluation and optimiser
    seconds, and the rank by median in the cell (1 = best). TetherNet rows are in de (m)."""
    summary = with_track(summary)
    value = value or value_column(summary)
    keys = ["problem", "optimizer", "batch_size", "budget"]
    rows = []
    for key, group in summary.groupby(keys, sort=True):
        flip = -1.0 if sense(key[0]) == "-de" else 1.0
        v = flip * group[value].to_numpy(dtype=float)
        seen = flip * group["best_f"].to_numpy(dtype=float)
        q25, q75 = np.quantile(v, [0.25, 0.75]) if len(v) else (np.nan, np.nan)
        rows.append(
            {
                **dict(zip(keys, key, strict=True)),
                "quantity": quantity(key[0], value),
                "runs": len(v),
                "median": float(np.median(v)),
                "q25": float(q25),
                "q75": float(q75),
                "iqr": float(q75 - q25),
                "mean": float(np.mean(v)),
                "sd": float(np.std(v, ddof=1)) if len(v) > 1 else float("nan"),
                "min": float(np.min(v)),
                "max": float(np.max(v)),
                "best_seen_median": float(np.median(seen)),
                "median_eval_seconds": float(group["eval_seconds"].median()),
                "median_optimizer_seconds": float(group["optimizer_seconds"].median()),
                "sign": flip,
            }
        )
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    # rank in the minimised sense: de tables rank the largest de first
    table["rank"] = (
        (table["median"] * table["sign"])
        .groupby([table["problem"], table["batch_size"], table["budget"]])
        .rank(method="min")
        .astype(int)
    )
    return table[
        [
            *keys,
            "quantity",
            "runs",
            "median",
            "q25",
            "q75",
            "iqr",
            "mean",
            "sd",
            "min",
            "max",
            "rank",
            "best_seen_median",
            "median_eval_seconds",
            "median_optimizer_seconds",
        ]
    ]


# -- normalised score ------------------------------------------------------------------------
def normalized_scores(
    summary: pd.DataFrame,
    baseline: str = "random",
    known_optima: dict[str, float | None] | None = None,
    value: str | None = None,
) -> pd.DataFrame:
    """Bayesmark-style score of every (problem, optimiser, batch track, budget, seed):
    ``100 * (f_base - f) / (f_base - f_ref)`` of the score ``value`` (held-out by default),
    ``f_base`` the median score of ``baseline`` in that cell, ``f_ref`` the known optimum or
    else the best score of any run on the problem. 0 = as good as the baseline's median,
    100 = the reference; negative = worse than the baseline. Empty without the baseline."""
    summary = with_track(summary)
    value = value or value_column(summary)
    columns = ["problem", "optimizer", "batch_size", "budget", "seed", value, "score"]
    if baseline not in set(summary["optimizer"]):
        return pd.DataFrame(columns=columns)
    base = (
        summary[summary["optimizer"] == baseline]
        .groupby(["problem", "batch_size", "budget"])[value]
        .median()
        .rename("f_base")
    )
    finite = summary[np.isfinite(summary[value])]
    ref = finite.groupby("problem")[value].min().rename("f_ref")
    frame = summary.join(base, on=["problem", "batch_size", "budget"]).join(ref, on="problem")
    for problem in frame["problem"].unique():
        known = (
            known_optima[problem] if known_optima and problem in known_optima else f_opt(problem)
        )
        if known is not None:
            frame.loc[frame["problem"] == problem, "f_ref"] = known
    gap = frame["f_base"] - frame["f_ref"]
    with np.errstate(divide="ignore", invalid="ignore"):
        score = 100.0 * (frame["f_base"] - frame[value]) / gap
    frame["score"] = np.where(gap > 0, score, np.nan)
    frame.loc[~np.isfinite(frame[value]), "score"] = -np.inf
    return frame[columns].reset_index(drop=True)


def score_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Mean and median normalised score per optimiser and budget, over problems and seeds
    (each problem weighted equally), and per problem."""
    if scores.empty:
        return pd.DataFrame(
            columns=[
                "problem",
                "optimizer",
                "batch_size",
                "budget",
                "mean_score",
                "median_score",
                "runs",
            ]
        )
    per_problem = (
        scores.groupby(["problem", "optimizer", "batch_size", "budget"])["score"]
        .agg(mean_score="mean", median_score="median", runs="size")
        .reset_index()
    )
    overall = (
        per_problem.groupby(["optimizer", "batch_size", "budget"])
        .agg(
            mean_score=("mean_score", "mean"),
            median_score=("median_score", "median"),
            runs=("runs", "sum"),
        )
        .reset_index()
    )
    overall.insert(0, "problem", "all problems")
    return pd.concat([overall, per_problem], ignore_index=True)


# -- convergence ---------------------------------------------------------------------------------
def convergence(evaluations: pd.DataFrame, by: str = "evaluations") -> pd.DataFrame:
    """Best-so-far over seeds, median and quartiles, per problem and optimiser, against
    ``evaluations`` (1, 2, ...) or batch ``rounds`` (1, 2, ...: after each ask/tell round,
    the parallel-time view). Columns problem, optimizer, step, median, q25, q75, runs."""
    if by not in ("evaluations", "rounds"):
        raise ValueError(f"by: expected 'evaluations' or 'rounds', got {by!r}")
    frame = best_so_far(evaluations)
    if "track_batch_size" in frame and frame["track_batch_size"].nunique() > 1:
        raise ValueError("evaluations: more than one batch track; select one track first")
    if by == "evaluations":
        frame["step"] = frame["eval_index"] + 1
    else:
        frame = (
            frame.groupby(["problem", "optimizer", "run_id", "batch_index"], sort=True)[
                "best_so_far"
            ]
            .min()
            .reset_index()
        )
        frame["step"] = frame["batch_index"] + 1
    wide = frame.pivot_table(
        index=["problem", "optimizer", "step"],
        columns="run_id",
        values="best_so_far",
        aggfunc="min",
    )
    out = []
    for (problem, optimizer), block in wide.groupby(level=[0, 1], sort=True):
        block = block.droplevel([0, 1]).dropna(axis=1, how="all").ffill()
        values = block.to_numpy(dtype=float)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            out.append(
                pd.DataFrame(
                    {
                        "problem": problem,
                        "optimizer": optimizer,
                        "step": block.index.to_numpy(),
                        "median": np.nanmedian(values, axis=1),
                        "q25": np.nanquantile(values, 0.25, axis=1),
                        "q75": np.nanquantile(values, 0.75, axis=1),
                        "runs": np.isfinite(values).sum(axis=1),
                    }
                )
            )
    if not out:
        return pd.DataFrame(
            columns=["problem", "optimizer", "step", "median", "q25", "q75", "runs"]
        )
    return pd.concat(out, ignore_index=True)
