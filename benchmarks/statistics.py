"""Pairwise tests, their power, and the verdict per problem, batch track and budget.

- ``pairwise_tests``: two-sided Mann-Whitney U for every pair of optimisers in each cell
  (problem, batch_size, budget), Holm-corrected within the cell (statsmodels'
  ``multipletests(method="holm")``), with the Vargha-Delaney A12 effect size. A12 is stated in
  one direction everywhere: each pair is ordered so that ``optimizer_a`` has the better median
  (the lower value minimised: the larger de), and ``a12`` is the probability that a run of
  ``optimizer_a`` ends better than a run of ``optimizer_b`` (>= 0.5 up to ties of the medians).
  The verdict quotes the same number.
- Power (``detectable_difference``): the smallest difference of the value the seeds could
  detect at 80 % power, by the normal approximation of the Mann-Whitney test: a shift
  ``delta = (z(1 - alpha'/2) + z(0.8)) s sqrt(1/n_a + 1/n_b) / sqrt(3/pi)``, ``s`` the pooled
  standard deviation of the two samples, ``3/pi`` the test's asymptotic relative efficiency
  against the t test for normal data, ``alpha' = alpha/m`` the strictest threshold Holm's
  procedure may hold a pair of a cell with m pairs to. Also as A12, ``Phi(delta / (s sqrt 2))``.
  Where even a perfect separation cannot reach alpha' (too few seeds), it is infinite.
- ``winners``: who has the best median in each cell, the optimisers it beats significantly and
  those it does not, and a sentence saying so.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats
from statsmodels.stats.multitest import multipletests

from benchmarks.summary import CELL, value_column, with_track

POWER = 0.8


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (statsmodels' ``multipletests``)."""

    p = np.asarray(p_values, dtype=float)
    if p.size == 0:
        return p
    return multipletests(p, method="holm")[1]


def a12(a: Sequence[float], b: Sequence[float]) -> float:
    """Vargha-Delaney A12 for minimisation: P(a run of A ends lower than a run of B), ties
    counting half. 0.5 = no effect; > 0.5 = A better. (0.56 / 0.64 / 0.71: small / medium /
    large, Vargha and Delaney 2000.)"""
    x = np.asarray(a, dtype=float)[:, None]
    y = np.asarray(b, dtype=float)[None, :]
    return float(((x < y).sum() + 0.5 * (x == y).sum()) / (x.size * y.size))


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


def detectable_difference(
    a: Sequence[float], b: Sequence[float], alpha: float, m: int = 1, power: float = POWER
) -> tuple[float, float]:
    """(delta, A12): the smallest shift of the value the samples' sizes and spread could
    detect with probability ``power`` at ``alpha / m`` (module docstring)."""
    x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    x, y = x[np.isfinite(x)], y[np.isfinite(y)]
    if len(x) < 2 or len(y) < 2 or m * min_p_value(len(x), len(y)) >= alpha:
        return float("inf"), 1.0
    pooled = math.sqrt(
        ((len(x) - 1) * x.var(ddof=1) + (len(y) - 1) * y.var(ddof=1)) / (len(x) + len(y) - 2)
    )
    z = stats.norm.ppf(1 - alpha / m / 2) + stats.norm.ppf(power)
    effect = z * math.sqrt(1 / len(x) + 1 / len(y)) / math.sqrt(3 / math.pi)
    return float(effect * pooled), float(stats.norm.cdf(effect / math.sqrt(2)))


def ranked(group: pd.DataFrame, value: str) -> list[str]:
    """The optimisers of one cell, best median first (then mean, then name)."""
    table = group.groupby("optimizer")[value].agg(["median", "mean"])
    table = table.reset_index().sort_values(["median", "mean", "optimizer"])
    return list(table["optimizer"])


def pairwise_tests(
    summary: pd.DataFrame, alpha: float = 0.05, value: str | None = None
) -> pd.DataFrame:
    """Mann-Whitney U, Holm and A12 for every pair of optimisers in every cell (module
    docstring); ``detectable_difference`` and ``detectable_a12`` the power line."""
    summary = with_track(summary)
    value = value or value_column(summary)
    columns = [
        *CELL,
        "optimizer_a",
        "optimizer_b",
        "n_a",
        "n_b",
        "median_a",
        "median_b",
        "u_statistic",
        "p_value",
        "p_holm",
        "significant",
        "a12",
        "better",
        "min_p_holm",
        "detectable_difference",
        "detectable_a12",
        "value",
    ]
    rows = []
    for cell, group in summary.groupby(CELL, sort=True):
        samples = {
            o: g[value].to_numpy(dtype=float) for o, g in group.groupby("optimizer", sort=True)
        }
        names = ranked(group, value)
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]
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
            delta, a12_min = detectable_difference(x, y, alpha, len(pairs))
            block.append(
                {
                    **dict(zip(CELL, cell, strict=True)),
                    "optimizer_a": a,
                    "optimizer_b": b,
                    "n_a": len(x),
                    "n_b": len(y),
                    "median_a": float(np.median(x)),
                    "median_b": float(np.median(y)),
                    "u_statistic": u,
                    "p_value": p,
                    "a12": a12(x, y),
                    "min_p_holm": min(1.0, len(pairs) * min_p_value(len(x), len(y))),
                    "detectable_difference": delta,
                    "detectable_a12": a12_min,
                    "value": value,
                }
            )
        adjusted = holm([r["p_value"] for r in block])
        for row, p_adj in zip(block, adjusted, strict=True):
            row["p_holm"] = float(p_adj)
            row["significant"] = bool(p_adj < alpha)
            row["better"] = (
                (row["optimizer_a"] if row["a12"] > 0.5 else row["optimizer_b"])
                if row["significant"]
                else ""
            )
            rows.append(row)
    frame = pd.DataFrame(rows, columns=columns)
    return frame.astype({"budget": int, "batch_size": int}) if len(frame) else frame


def significance_warnings(summary: pd.DataFrame, alpha: float = 0.05) -> list[str]:
    """One sentence per problem where too few seeds make every pairwise test unable to reach
    ``alpha`` after Holm's correction, however the runs come out."""
    messages = []
    seen = set()
    for (problem, _q, _budget), group in with_track(summary).groupby(CELL, sort=True):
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
                f"results; use at least {seeds_needed(k, alpha)} seeds."
            )
    return messages


#: Columns of ``winners``: one row per problem, batch size and budget.
WINNER_COLUMNS = (
    "problem",
    "batch_size",
    "budget",
    "best",
    "median",
    "runs",
    "beats",
    "not_beaten",
    "significant_vs_all",
    "detectable_difference",
    "sentence",
)


def winners(
    summary: pd.DataFrame,
    tests: pd.DataFrame | None = None,
    alpha: float = 0.05,
    value: str | None = None,
) -> pd.DataFrame:
    """Per cell: the optimiser with the best median, the optimisers it beats significantly
    (Holm-corrected), those it does not, the power line and a sentence saying so."""
    from benchmarks.summary import sense

    summary = with_track(summary)
    value = value or value_column(summary)
    if tests is None:
        tests = pairwise_tests(summary, alpha, value)
    rows = []
    for cell, group in summary.groupby(CELL, sort=True):
        problem, q, budget = cell
        names = ranked(group, value)
        best = names[0]
        t = tests[
            (tests["problem"] == problem)
            & (tests["batch_size"] == q)
            & (tests["budget"] == budget)
            & (tests["optimizer_a"] == best)
        ]
        beaten: list[tuple[str, float, float]] = []
        tied: list[tuple[str, float, float]] = []
        for row in t.itertuples(index=False):
            entry = (row.optimizer_b, float(row.p_holm), float(row.a12))
            (beaten if row.better == best else tied).append(entry)
        impossible = bool(len(t)) and bool((t["min_p_holm"] >= alpha).all())
        median = float(group[group["optimizer"] == best][value].median())
        runs = int((group["optimizer"] == best).sum())
        detectable = float(t["detectable_difference"].median()) if len(t) else float("nan")
        rows.append(
            {
                "problem": problem,
                "batch_size": int(q),
                "budget": int(budget),
                "best": best,
                "median": median,
                "runs": runs,
                "beats": ", ".join(o for o, _, _ in beaten),
                "not_beaten": ", ".join(o for o, _, _ in tied),
                "significant_vs_all": bool(len(names) > 1) and not tied,
                "detectable_difference": detectable,
                "sentence": _verdict(
                    problem,
                    int(q),
                    int(budget),
                    best,
                    median,
                    runs,
                    beaten,
                    tied,
                    impossible,
                    alpha,
                    detectable,
                    sense(problem),
                    value,
                ),
            }
        )
    return pd.DataFrame(rows, columns=list(WINNER_COLUMNS))


def _verdict(
    problem: str,
    q: int,
    budget: int,
    best: str,
    median: float,
    runs: int,
    beaten: list,
    tied: list,
    impossible: bool,
    alpha: float,
    detectable: float,
    sense: str,
    value: str,
) -> str:
    track = f"batch size {q}" if q else "each optimiser's own batch size"
    what = "held-out" if value == "heldout_f" else "best-seen"
    shown = f"{what} de {-median:.4g} m" if sense == "-de" else f"{what} value {median:.4g}"
    head = (
        f"At {budget} evaluations on {problem} ({track}), {best} has the best median "
        f"{shown} ({runs} seeds)"
    )
    if not beaten and not tied:
        return head + "; it was the only optimiser run."
    if impossible:
        return head + (
            "; with this few seeds no difference can be significant, so the "
            "ranking is not evidence."
        )
    unit = " m" if sense == "-de" else ""
    power = (
        f" The seeds could detect differences of about {detectable:.3g}{unit} at 80 % power."
        if math.isfinite(detectable)
        else ""
    )
    test = "Holm-corrected two-sided Mann-Whitney U; A12 = P(" + best + " ends better)"
    beaten_text = ", ".join(f"{o} (p = {p:.2g}, A12 = {a:.2f})" for o, p, a in beaten)
    tied_text = ", ".join(f"{o} (p = {p:.2g}, A12 = {a:.2f})" for o, p, a in tied)
    if not tied:
        return (
            head + f" and is significantly better than every other optimiser at "
            f"alpha = {alpha:g} ({test}): {beaten_text}." + power
        )
    if not beaten:
        return head + (
            f", but it is not significantly better than any other at alpha = "
            f"{alpha:g} ({test}): {tied_text}." + power
        )
    return (
        head + f"; it is significantly better than {beaten_text} but not than {tied_text} "
        f"({test}, alpha = {alpha:g})." + power
    )
