"""Analysis of a benchmark's evaluations, as plain pandas functions.

Input: the store's evaluations (``Store(DIR).evaluations()`` or ``load(DIR)``, one row per
evaluation) and the summary (``summarize``: one row per problem, optimiser, budget and seed).
Everything here is a pure function of those frames.

- ``budget_table``: per problem, optimiser and budget, the median and interquartile range of the
  best value found (fixed-budget view).
- ``targets`` / ``runtimes`` / ``fixed_target_table`` / ``runtime_ecdf``: the fixed-target view
  of COCO and IOHprofiler. A run's runtime for a target is the number of evaluations it needed
  to reach it; a run that never reached it is right-censored at its length and counted as
  unsolved (never as a number of evaluations it did not spend). The table reports the success
  rate and COCO's average runtime ``aRT = evaluations spent by all runs / successes``.
- ``normalized_scores``: Bayesmark's score, ``100 * (f_random - f) / (f_random - f_ref)``: 0 is
  the median of random search at that budget, 100 the reference value (the known optimum, or
  the best value any run found).
- ``pairwise_tests``: two-sided Mann-Whitney U for every pair of optimisers at every problem and
  budget, Holm-corrected within each (problem, budget), with the Vargha-Delaney A12 effect size.
  ``significance_warnings`` says when the number of seeds makes significance impossible.
- ``convergence``: best-so-far against evaluations or against batch rounds, median and
  quartiles over seeds.
- ``data_profile``: Moré and Wild's data profiles across problems.
- ``winners``: who has the lowest median at each budget, and how sure the tests are.

Targets. For each problem ``f_hi`` is the median over runs of the first value evaluated (a
random point, in effect) and ``f_ref`` the known optimum or else the best value found by any
run. A target at ``level`` in [0, 1] lies that fraction of the way from ``f_hi`` to ``f_ref``:
linearly when the optimum is unknown (TetherNet, where ``f = -de`` in metres), on a log scale of
``f - f_opt`` when it is known (the test functions; the hardest target is then the best value
found, or ``1e-8`` of the range, whichever is larger).
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

#: Columns of ``summary.csv``.
SUMMARY_COLUMNS: tuple[str, ...] = (
    "problem", "optimizer", "budget", "seed", "best_f", "best_eval_index", "best_x", "n_evals",
    "n_failed", "batches", "eval_seconds", "optimizer_seconds", "cache_hits", "run_id",
)
#: Target levels of the fixed-target table (fractions of the way from f_hi to f_ref).
TABLE_LEVELS: tuple[float, ...] = (0.25, 0.5, 0.75, 0.9, 1.0)
#: Target levels of the runtime ECDFs.
ECDF_LEVELS: tuple[float, ...] = tuple(np.round(np.linspace(0.02, 1.0, 50), 4))


def load(out: str | os.PathLike) -> pd.DataFrame:
    """The evaluations of every finished run in benchmark directory ``out``."""
    from benchmarks.store import Store

    return Store(out).evaluations()


def _finite_f(f: Any) -> np.ndarray:
    f = np.asarray(f, dtype=float)
    return np.where(np.isfinite(f), f, np.inf)


def best_so_far(evaluations: pd.DataFrame) -> pd.DataFrame:
    """``evaluations`` sorted by run and eval_index, with column ``best_so_far`` (failed
    evaluations count as +inf)."""
    frame = evaluations.sort_values(["run_id", "eval_index"], ignore_index=True).copy()
    frame["best_so_far"] = _finite_f(frame["f"])
    frame["best_so_far"] = frame.groupby("run_id", sort=False)["best_so_far"].cummin()
    return frame


def summarize(evaluations: pd.DataFrame, budgets: Sequence[int]) -> pd.DataFrame:
    """One row per (problem, optimiser, budget, seed): the best value within the first
    ``budget`` evaluations of the run, where it was found, and what the budget cost."""
    rows = []
    for run_id, run in evaluations.groupby("run_id", sort=True):
        run = run.sort_values("eval_index")
        f = _finite_f(run["f"])
        head = run.iloc[0]
        for budget in budgets:
            n = min(int(budget), len(run))
            part = f[:n]
            i = int(np.argmin(part)) if n else 0
            best = float(part[i]) if n else float("inf")
            rows.append({
                "problem": head["problem"], "optimizer": head["optimizer"],
                "budget": int(budget), "seed": int(head["seed"]), "best_f": best,
                "best_eval_index": i if np.isfinite(best) else -1,
                "best_x": (_json_list(run["x"].iloc[i]) if np.isfinite(best) else "[]"),
                "n_evals": n, "n_failed": int(run["failed"].iloc[:n].sum()),
                "batches": int(run["batch_index"].iloc[:n].nunique()),
                "eval_seconds": float(run["eval_seconds"].iloc[:n].sum()),
                "optimizer_seconds": float(run["optimizer_seconds"].iloc[:n].sum()),
                "cache_hits": int(run["cached"].iloc[:n].sum()), "run_id": run_id,
            })
    frame = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    return frame.sort_values(["problem", "optimizer", "budget", "seed"], ignore_index=True)


def _json_list(x: Any) -> str:
    return "[" + ", ".join(repr(float(v)) for v in x) + "]"


# -- fixed budget ------------------------------------------------------------------------------
def budget_table(summary: pd.DataFrame) -> pd.DataFrame:
    """Per problem, optimiser and budget: runs, median, quartiles, IQR, mean, min and max of
    the best value, the median evaluation and optimiser seconds, and the optimiser's rank by
    median among the optimisers at that problem and budget (1 = lowest median)."""
    def q(p: float):
        return lambda s: float(np.quantile(s, p))

    table = (summary.groupby(["problem", "optimizer", "budget"], sort=True)["best_f"]
             .agg(runs="size", median="median", q25=q(0.25), q75=q(0.75), mean="mean",
                  min="min", max="max").reset_index())
    table["iqr"] = table["q75"] - table["q25"]
    cost = (summary.groupby(["problem", "optimizer", "budget"], sort=True)
            [["eval_seconds", "optimizer_seconds"]].median().reset_index()
            .rename(columns={"eval_seconds": "median_eval_seconds",
                             "optimizer_seconds": "median_optimizer_seconds"}))
    table = table.merge(cost, on=["problem", "optimizer", "budget"])
    table["rank"] = (table.groupby(["problem", "budget"])["median"]
                     .rank(method="min").astype(int))
    return table[["problem", "optimizer", "budget", "runs", "median", "q25", "q75", "iqr",
                  "mean", "min", "max", "rank", "median_eval_seconds",
                  "median_optimizer_seconds"]]


# -- fixed target ------------------------------------------------------------------------------
def _f_opt(problem: str) -> float | None:
    from benchmarks.problems import describe

    try:
        return describe(problem).f_opt
    except ValueError:  # a problem registered by the user: treat its optimum as unknown
        return None


def targets(evaluations: pd.DataFrame, levels: Iterable[float] = TABLE_LEVELS,
            f_opt: dict[str, float | None] | None = None) -> pd.DataFrame:
    """Target values per problem and level (see the module docstring): columns problem,
    level, target, f_hi, f_ref, scale (``linear`` or ``log``)."""
    levels = [float(v) for v in levels]
    rows = []
    for problem, group in evaluations.groupby("problem", sort=True):
        first = group[group["eval_index"] == 0]["f"]
        first = first[np.isfinite(first)]
        finite = group["f"][np.isfinite(group["f"])]
        if finite.empty:
            continue
        f_hi = float(first.median()) if len(first) else float(finite.max())
        best = float(finite.min())
        known = f_opt[problem] if f_opt and problem in f_opt else _f_opt(problem)
        if known is not None and f_hi > known:
            hi = f_hi - known
            lo = max(best - known, 1e-8 * hi, 1e-300)
            lo = min(lo, hi)
            for level in levels:
                rows.append({"problem": problem, "level": level,
                             "target": known + hi * (lo / hi) ** level, "f_hi": f_hi,
                             "f_ref": known, "scale": "log"})
        else:
            ref = best if known is None else min(best, known)
            for level in levels:
                rows.append({"problem": problem, "level": level,
                             "target": f_hi + level * (ref - f_hi), "f_hi": f_hi,
                             "f_ref": ref, "scale": "linear"})
    return pd.DataFrame(rows, columns=["problem", "level", "target", "f_hi", "f_ref", "scale"])


def runtimes(evaluations: pd.DataFrame, target_table: pd.DataFrame) -> pd.DataFrame:
    """For every run and target: the evaluations it needed (``runtime``, NaN when not reached),
    ``solved``, and the run's length ``budget`` (where an unsolved run is censored)."""
    frame = best_so_far(evaluations)
    by_problem = {p: g for p, g in target_table.groupby("problem")}
    rows = []
    for run_id, run in frame.groupby("run_id", sort=True):
        head = run.iloc[0]
        table = by_problem.get(head["problem"])
        if table is None:
            continue
        b = run["best_so_far"].to_numpy()
        n = len(b)
        idx = np.searchsorted(-b, -table["target"].to_numpy(), side="left")
        for (level, target), i in zip(table[["level", "target"]].itertuples(index=False),
                                      idx, strict=True):
            solved = bool(i < n)
            rows.append({"problem": head["problem"], "optimizer": head["optimizer"],
                         "seed": int(head["seed"]), "run_id": run_id, "level": float(level),
                         "target": float(target),
                         "runtime": float(i + 1) if solved else float("nan"),
                         "solved": solved, "budget": n})
    return pd.DataFrame(rows, columns=["problem", "optimizer", "seed", "run_id", "level",
                                       "target", "runtime", "solved", "budget"])


def fixed_target_table(runtime_frame: pd.DataFrame) -> pd.DataFrame:
    """Per problem, optimiser and target: runs, solved, success rate, aRT (COCO's average
    runtime: evaluations of all runs, censored ones at their length, over successes; inf when
    none succeeded) and the median runtime of the runs that succeeded."""
    def agg(group: pd.DataFrame) -> pd.Series:
        solved = group["solved"].to_numpy()
        spent = np.where(solved, group["runtime"].to_numpy(), group["budget"].to_numpy())
        n_solved = int(solved.sum())
        return pd.Series({
            "target": float(group["target"].iloc[0]), "runs": len(group), "solved": n_solved,
            "success_rate": n_solved / len(group),
            "aRT": float(spent.sum() / n_solved) if n_solved else float("inf"),
            "median_runtime_solved": (float(np.median(group["runtime"][solved]))
                                      if n_solved else float("nan")),
        })

    if runtime_frame.empty:
        return pd.DataFrame(columns=["problem", "optimizer", "level", "target", "runs",
                                     "solved", "success_rate", "aRT", "median_runtime_solved"])
    table = (runtime_frame.groupby(["problem", "optimizer", "level"], sort=True)
             [["target", "runtime", "solved", "budget"]].apply(agg).reset_index())
    return table.astype({"runs": int, "solved": int})


def runtime_ecdf(runtime_frame: pd.DataFrame, grid: Sequence[int] | None = None,
                 by: Sequence[str] = ("problem", "optimizer")) -> pd.DataFrame:
    """Empirical CDF of runtimes over all (run, target) pairs: the fraction of pairs solved
    within ``evaluations`` evaluations (unsolved pairs never count). Columns ``by`` +
    evaluations, fraction."""
    if runtime_frame.empty:
        return pd.DataFrame(columns=[*by, "evaluations", "fraction"])
    if grid is None:
        grid = np.arange(1, int(runtime_frame["budget"].max()) + 1)
    grid = np.asarray(grid)
    rows = []
    for key, group in runtime_frame.groupby(list(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        rt = np.sort(group["runtime"].to_numpy()[group["solved"].to_numpy()])
        fraction = np.searchsorted(rt, grid, side="right") / len(group)
        rows.append(pd.DataFrame({**dict(zip(by, key, strict=True)), "evaluations": grid,
                                  "fraction": fraction}))
    return pd.concat(rows, ignore_index=True)


def data_profile(evaluations: pd.DataFrame, taus: Sequence[float] = (1e-1, 1e-3),
                 dims: dict[str, int] | None = None) -> pd.DataFrame:
    """Moré and Wild's data profiles across problems.

    A run passes the convergence test once its best value is within ``tau (f_hi - f_L)`` of
    ``f_L``, the best value any run found on the problem (``f_hi`` as for the targets). The
    profile ``d(kappa)`` of an optimiser is the fraction of its runs, each problem weighted
    equally, that passed within ``kappa (d + 1)`` evaluations (d the problem's dimension:
    ``kappa`` is in simplex gradients). Columns tau, optimizer, kappa, fraction.
    """
    frame = best_so_far(evaluations)
    dims = dict(dims or {})
    rows = []
    lengths = {}
    for problem, group in frame.groupby("problem", sort=True):
        if problem not in dims:
            dims[problem] = len(group["x"].iloc[0])
        finite = group["f"][np.isfinite(group["f"])]
        if finite.empty:
            continue
        first = group[group["eval_index"] == 0]["f"]
        first = first[np.isfinite(first)]
        f_hi = float(first.median()) if len(first) else float(finite.max())
        f_low = float(finite.min())
        n_runs = group.groupby("optimizer")["run_id"].nunique()
        for _, run in group.groupby("run_id", sort=True):
            optimizer = run["optimizer"].iloc[0]
            b = run["best_so_far"].to_numpy()
            lengths[problem] = max(lengths.get(problem, 0), len(b))
            for tau in taus:
                threshold = f_low + tau * max(f_hi - f_low, 0.0)
                i = int(np.searchsorted(-b, -threshold, side="left"))
                rows.append({"tau": float(tau), "optimizer": optimizer, "problem": problem,
                             "kappa": (i + 1) / (dims[problem] + 1) if i < len(b) else np.inf,
                             "weight": 1.0 / n_runs[optimizer]})
    if not rows:
        return pd.DataFrame(columns=["tau", "optimizer", "kappa", "fraction"])
    runs = pd.DataFrame(rows)
    n_problems = runs.groupby("optimizer")["problem"].nunique()
    kappa_max = max(lengths[p] / (dims[p] + 1) for p in lengths)
    grid = np.unique(np.concatenate([np.linspace(0, kappa_max, 201),
                                     runs["kappa"][np.isfinite(runs["kappa"])]]))
    out = []
    for (tau, optimizer), group in runs.groupby(["tau", "optimizer"], sort=True):
        order = np.argsort(group["kappa"].to_numpy())
        k = group["kappa"].to_numpy()[order]
        w = np.cumsum(group["weight"].to_numpy()[order]) / n_problems[optimizer]
        idx = np.searchsorted(k, grid, side="right")
        fraction = np.where(idx > 0, w[np.maximum(idx - 1, 0)], 0.0)
        out.append(pd.DataFrame({"tau": tau, "optimizer": optimizer, "kappa": grid,
                                 "fraction": fraction}))
    return pd.concat(out, ignore_index=True)


# -- normalised score ------------------------------------------------------------------------
def normalized_scores(summary: pd.DataFrame, baseline: str = "random",
                      f_opt: dict[str, float | None] | None = None) -> pd.DataFrame:
    """Bayesmark-style score of every (problem, optimiser, budget, seed):
    ``100 * (f_base - best_f) / (f_base - f_ref)``, ``f_base`` the median best value of
    ``baseline`` at that problem and budget, ``f_ref`` the known optimum or else the best value
    found by any run on the problem. 0 = as good as the baseline's median, 100 = the reference;
    negative = worse than the baseline. Empty when ``baseline`` was not run."""
    columns = ["problem", "optimizer", "budget", "seed", "best_f", "score"]
    if baseline not in set(summary["optimizer"]):
        return pd.DataFrame(columns=columns)
    base = (summary[summary["optimizer"] == baseline].groupby(["problem", "budget"])["best_f"]
            .median().rename("f_base"))
    finite = summary[np.isfinite(summary["best_f"])]
    ref = finite.groupby("problem")["best_f"].min().rename("f_ref")
    frame = summary.join(base, on=["problem", "budget"]).join(ref, on="problem")
    for problem in frame["problem"].unique():
        known = f_opt[problem] if f_opt and problem in f_opt else _f_opt(problem)
        if known is not None:
            frame.loc[frame["problem"] == problem, "f_ref"] = known
    gap = frame["f_base"] - frame["f_ref"]
    with np.errstate(divide="ignore", invalid="ignore"):
        score = 100.0 * (frame["f_base"] - frame["best_f"]) / gap
    frame["score"] = np.where(gap > 0, score, np.nan)
    frame.loc[~np.isfinite(frame["best_f"]), "score"] = -np.inf
    return frame[columns].reset_index(drop=True)


def score_table(scores: pd.DataFrame) -> pd.DataFrame:
    """Mean and median normalised score per optimiser and budget, over problems and seeds
    (each problem weighted equally), and per problem."""
    if scores.empty:
        return pd.DataFrame(columns=["problem", "optimizer", "budget", "mean_score",
                                     "median_score", "runs"])
    per_problem = (scores.groupby(["problem", "optimizer", "budget"])["score"]
                   .agg(mean_score="mean", median_score="median", runs="size").reset_index())
    overall = (per_problem.groupby(["optimizer", "budget"])
               .agg(mean_score=("mean_score", "mean"), median_score=("median_score", "median"),
                    runs=("runs", "sum")).reset_index())
    overall.insert(0, "problem", "all problems")
    return pd.concat([overall, per_problem], ignore_index=True)


# -- statistics ---------------------------------------------------------------------------------
def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error control)."""
    p = np.asarray(p_values, dtype=float)
    m = len(p)
    if m == 0:
        return p
    order = np.argsort(p)
    adjusted = np.maximum.accumulate((m - np.arange(m)) * p[order])
    out = np.empty(m)
    out[order] = np.minimum(adjusted, 1.0)
    return out


def a12(a: Sequence[float], b: Sequence[float]) -> float:
    """Vargha-Delaney A12 for minimisation: P(a run of A ends lower than a run of B), ties
    counting half. 0.5 = no effect; > 0.5 = A better. (0.56 / 0.64 / 0.71: small / medium /
    large, Vargha and Delaney 2000.)"""
    a = np.asarray(a, dtype=float)[:, None]
    b = np.asarray(b, dtype=float)[None, :]
    return float(((a < b).sum() + 0.5 * (a == b).sum()) / (a.size * b.size))


def min_p_value(n_a: int, n_b: int) -> float:
    """The smallest two-sided p-value an exact Mann-Whitney U test can give: 2 / C(n_a+n_b, n_a)
    (every run of one sample better than every run of the other)."""
    if n_a < 1 or n_b < 1:
        return 1.0
    return min(1.0, 2.0 / math.comb(n_a + n_b, n_a))


def seeds_needed(n_optimizers: int, alpha: float = 0.05) -> int:
    """The fewest seeds per optimiser with which a pairwise difference can be significant at
    ``alpha`` after Holm's correction over all pairs of ``n_optimizers``."""
    m = max(1, n_optimizers * (n_optimizers - 1) // 2)
    n = 1
    while m * min_p_value(n, n) > alpha:
        n += 1
    return n


def pairwise_tests(summary: pd.DataFrame, alpha: float = 0.05) -> pd.DataFrame:
    """Two-sided Mann-Whitney U for every pair of optimisers at every problem and budget, on
    the best values of their seeds; ``p_holm`` Holm-adjusted within each (problem, budget);
    ``a12`` the probability that a run of ``optimizer_a`` ends lower than one of
    ``optimizer_b``; ``better`` names the significantly better one (empty if none)."""
    columns = ["problem", "budget", "optimizer_a", "optimizer_b", "n_a", "n_b", "median_a",
               "median_b", "u_statistic", "p_value", "p_holm", "significant", "a12", "better",
               "min_p_holm"]
    rows = []
    for (problem, budget), group in summary.groupby(["problem", "budget"], sort=True):
        samples = {o: g["best_f"].to_numpy(dtype=float)
                   for o, g in group.groupby("optimizer", sort=True)}
        names = sorted(samples)
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
        block = []
        for a, b in pairs:
            x, y = samples[a], samples[b]
            if np.array_equal(np.sort(x), np.sort(y)) or (np.ptp(np.r_[x, y]) == 0):
                u, p = len(x) * len(y) / 2.0, 1.0  # identical samples: no evidence at all
            else:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)
                    res = stats.mannwhitneyu(x, y, alternative="two-sided", method="auto")
                u, p = float(res.statistic), float(res.pvalue)
            block.append({"problem": problem, "budget": int(budget), "optimizer_a": a,
                          "optimizer_b": b, "n_a": len(x), "n_b": len(y),
                          "median_a": float(np.median(x)), "median_b": float(np.median(y)),
                          "u_statistic": u, "p_value": p, "a12": a12(x, y),
                          "min_p_holm": min(1.0, len(pairs) * min_p_value(len(x), len(y)))})
        adjusted = holm([r["p_value"] for r in block])
        for row, p_adj in zip(block, adjusted, strict=True):
            row["p_holm"] = float(p_adj)
            row["significant"] = bool(p_adj < alpha)
            row["better"] = ((row["optimizer_a"] if row["a12"] > 0.5 else row["optimizer_b"])
                             if row["significant"] else "")
            rows.append(row)
    return pd.DataFrame(rows, columns=columns)


def significance_warnings(summary: pd.DataFrame, alpha: float = 0.05) -> list[str]:
    """One sentence per (problem, budget) where too few seeds make every pairwise test
    unable to reach ``alpha`` after Holm's correction, however the runs come out."""
    messages = []
    seen = set()
    for (problem, _budget), group in summary.groupby(["problem", "budget"], sort=True):
        counts = group.groupby("optimizer")["seed"].nunique()
        k = len(counts)
        if k < 2 or problem in seen:
            continue
        m = k * (k - 1) // 2
        n = int(counts.min())
        if m * min_p_value(n, int(counts.max())) >= alpha:
            seen.add(problem)
            messages.append(
                f"{problem}: with {n} seeds per optimiser and {k} optimisers ({m} pairs, Holm "
                f"correction) no pairwise difference can reach p < {alpha:g}, whatever the "
                f"results; use at least {seeds_needed(k, alpha)} seeds.")
    return messages


def winners(summary: pd.DataFrame, tests: pd.DataFrame | None = None,
            alpha: float = 0.05) -> pd.DataFrame:
    """Per problem and budget: the optimiser with the lowest median best value, the optimisers
    it beats significantly (Holm-corrected), those it does not, and a sentence saying so."""
    if tests is None:
        tests = pairwise_tests(summary, alpha)
    table = budget_table(summary)
    rows = []
    for (problem, budget), group in table.groupby(["problem", "budget"], sort=True):
        group = group.sort_values(["median", "mean"])
        best = group.iloc[0]
        others = list(group["optimizer"].iloc[1:])
        t = tests[(tests["problem"] == problem) & (tests["budget"] == budget)]
        beaten, tied = [], []
        for other in others:
            row = t[((t["optimizer_a"] == best["optimizer"]) & (t["optimizer_b"] == other))
                    | ((t["optimizer_b"] == best["optimizer"]) & (t["optimizer_a"] == other))]
            row = row.iloc[0]
            a12_best = row["a12"] if row["optimizer_a"] == best["optimizer"] else 1 - row["a12"]
            entry = (other, float(row["p_holm"]), float(a12_best))
            (beaten if row["better"] == best["optimizer"] else tied).append(entry)
        impossible = bool(len(t)) and bool((t["min_p_holm"] >= alpha).all())
        rows.append({
            "problem": problem, "budget": int(budget), "best": best["optimizer"],
            "median": float(best["median"]), "runs": int(best["runs"]),
            "beats": ", ".join(o for o, _, _ in beaten),
            "not_beaten": ", ".join(o for o, _, _ in tied),
            "significant_vs_all": bool(others) and not tied,
            "sentence": _verdict(problem, int(budget), best, beaten, tied, impossible, alpha),
        })
    return pd.DataFrame(rows, columns=["problem", "budget", "best", "median", "runs", "beats",
                                       "not_beaten", "significant_vs_all", "sentence"])


def _verdict(problem: str, budget: int, best: pd.Series, beaten: list, tied: list,
             impossible: bool, alpha: float) -> str:
    head = (f"At {budget} evaluations on {problem}, {best['optimizer']} has the lowest median "
            f"best value ({best['median']:.4g}, {int(best['runs'])} seeds)")
    if not beaten and not tied:
        return head + "; it was the only optimiser run."
    if impossible:
        return head + ("; with this few seeds no difference can be significant, so the "
                       "ranking is not evidence.")
    test = "Holm-corrected two-sided Mann-Whitney U"
    beaten_text = ", ".join(f"{o} (p = {p:.2g}, A12 = {a:.2f})" for o, p, a in beaten)
    tied_text = ", ".join(f"{o} (p = {p:.2g}, A12 = {a:.2f})" for o, p, a in tied)
    if not tied:
        return (head + f" and is significantly better than every other optimiser at "
                f"alpha = {alpha:g} ({test}): {beaten_text}.")
    if not beaten:
        return head + (f", but it is not significantly better than any other at alpha = "
                       f"{alpha:g} ({test}): {tied_text}.")
    return (head + f"; it is significantly better than {beaten_text} but not than {tied_text} "
            f"({test}, alpha = {alpha:g}).")


# -- convergence ---------------------------------------------------------------------------------
def convergence(evaluations: pd.DataFrame, by: str = "evaluations") -> pd.DataFrame:
    """Best-so-far over seeds, median and quartiles, per problem and optimiser, against
    ``evaluations`` (1, 2, ...) or batch ``rounds`` (1, 2, ...: after each ask/tell round,
    the parallel-time view). Columns problem, optimizer, step, median, q25, q75, runs."""
    if by not in ("evaluations", "rounds"):
        raise ValueError(f"by: expected 'evaluations' or 'rounds', got {by!r}")
    frame = best_so_far(evaluations)
    if by == "evaluations":
        frame["step"] = frame["eval_index"] + 1
    else:
        frame = (frame.groupby(["problem", "optimizer", "run_id", "batch_index"], sort=True)
                 ["best_so_far"].min().reset_index())
        frame["step"] = frame["batch_index"] + 1
    wide = frame.pivot_table(index=["problem", "optimizer", "step"], columns="run_id",
                             values="best_so_far", aggfunc="min")
    out = []
    for (problem, optimizer), block in wide.groupby(level=[0, 1], sort=True):
        block = block.droplevel([0, 1]).dropna(axis=1, how="all").ffill()
        values = block.to_numpy(dtype=float)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            out.append(pd.DataFrame({
                "problem": problem, "optimizer": optimizer, "step": block.index.to_numpy(),
                "median": np.nanmedian(values, axis=1),
                "q25": np.nanquantile(values, 0.25, axis=1),
                "q75": np.nanquantile(values, 0.75, axis=1),
                "runs": np.isfinite(values).sum(axis=1)}))
    if not out:
        return pd.DataFrame(columns=["problem", "optimizer", "step", "median", "q25", "q75",
                                     "runs"])
    return pd.concat(out, ignore_index=True)
