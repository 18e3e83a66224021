"""The fixed-target view of COCO and IOHprofiler, and Moré and Wild's data profiles.

A run's runtime for a target is the number of evaluations it needed to reach it; a run that
never reached it is right-censored at its length and counted as unsolved (never as a number of
evaluations it did not spend). The table reports the success rate and COCO's average runtime
``aRT = evaluations spent by all runs / successes``. These are anytime views of the values the
optimisers saw (best so far), not of the held-out score.

Targets. For each problem ``f_hi`` is the median over runs of the first value evaluated (a
random point, in effect) and ``f_ref`` the known optimum or else the best value found by any
run. A target at ``level`` in [0, 1] lies that fraction of the way from ``f_hi`` to ``f_ref``:
linearly when the optimum is unknown (TetherNet, where ``f = -de`` in metres), on a log scale of
``f - f_opt`` when it is known (the test functions; the hardest target is then the best value
found, or ``1e-8`` of the range, whichever is larger).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pandas as pd

from benchmarks.summary import best_so_far, f_opt

#: Target levels of the fixed-target table (fractions of the way from f_hi to f_ref).
TABLE_LEVELS: tuple[float, ...] = (0.25, 0.5, 0.75, 0.9, 1.0)
#: Target levels of the runtime ECDFs.
ECDF_LEVELS: tuple[float, ...] = tuple(np.round(np.linspace(0.02, 1.0, 50), 4))


# -- fixed target ------------------------------------------------------------------------------
def targets(
    evaluations: pd.DataFrame,
    levels: Iterable[float] = TABLE_LEVELS,
    known_optima: dict[str, float | None] | None = None,
) -> pd.DataFrame:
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
        known = (
            known_optima[problem] if known_optima and problem in known_optima else f_opt(problem)
        )
        if known is not None and f_hi > known:
            hi = f_hi - known
            lo = max(best - known, 1e-8 * hi, 1e-300)
            lo = min(lo, hi)
            for level in levels:
                rows.append(
                    {
                        "problem": problem,
                        "level": level,
                        "target": known + hi * (lo / hi) ** level,
                        "f_hi": f_hi,
                        "f_ref": known,
                        "scale": "log",
                    }
                )
        else:
            ref = best if known is None else min(best, known)
            for level in levels:
                rows.append(
                    {
                        "problem": problem,
                        "level": level,
                        "target": f_hi + level * (ref - f_hi),
                        "f_hi": f_hi,
                        "f_ref": ref,
                        "scale": "linear",
                    }
                )
    return pd.DataFrame(rows, columns=["problem", "level", "target", "f_hi", "f_ref", "scale"])


#: Columns of ``runtimes``: one row per run and target.
RUNTIME_COLUMNS = (
    "problem",
    "optimizer",
    "seed",
    "run_id",
    "level",
    "target",
    "runtime",
    "solved",
    "budget",
)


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
        for (level, target), i in zip(
            table[["level", "target"]].itertuples(index=False), idx, strict=True
        ):
            solved = bool(i < n)
            rows.append(
                {
                    "problem": head["problem"],
                    "optimizer": head["optimizer"],
                    "seed": int(head["seed"]),
                    "run_id": run_id,
                    "level": float(level),
                    "target": float(target),
                    "runtime": float(i + 1) if solved else float("nan"),
                    "solved": solved,
                    "budget": n,
                }
            )
    return pd.DataFrame(rows, columns=list(RUNTIME_COLUMNS))


def fixed_target_table(runtime_frame: pd.DataFrame) -> pd.DataFrame:
    """Per problem, optimiser and target: runs, solved, success rate, aRT (COCO's average
    runtime: evaluations of all runs, censored ones at their length, over successes; inf when
    none succeeded) and the median runtime of the runs that succeeded."""

    def agg(group: pd.DataFrame) -> pd.Series:
        solved = group["solved"].to_numpy()
        spent = np.where(solved, group["runtime"].to_numpy(), group["budget"].to_numpy())
        n_solved = int(solved.sum())
        return pd.Series(
            {
                "target": float(group["target"].iloc[0]),
                "runs": len(group),
                "solved": n_solved,
                "success_rate": n_solved / len(group),
                "aRT": float(spent.sum() / n_solved) if n_solved else float("inf"),
                "median_runtime_solved": (
                    float(np.median(group["runtime"][solved])) if n_solved else float("nan")
                ),
            }
        )

    if runtime_frame.empty:
        return pd.DataFrame(
            columns=[
                "problem",
                "optimizer",
                "level",
                "target",
                "runs",
                "solved",
                "success_rate",
                "aRT",
                "median_runtime_solved",
            ]
        )
    table = (
        runtime_frame.groupby(["problem", "optimizer", "level"], sort=True)[
            ["target", "runtime", "solved", "budget"]
        ]
        .apply(agg)
        .reset_index()
    )
    return table.astype({"runs": int, "solved": int})


def runtime_ecdf(
    runtime_frame: pd.DataFrame,
    grid: Sequence[int] | None = None,
    by: Sequence[str] = ("problem", "optimizer"),
) -> pd.DataFrame:
    """Empirical CDF of runtimes over all (run, target) pairs: the fraction of pairs solved
    within ``evaluations`` evaluations (unsolved pairs never count). Columns ``by`` +
    evaluations, fraction."""
    if runtime_frame.empty:
        return pd.DataFrame(columns=[*by, "evaluations", "fraction"])
    steps = (
        np.arange(1, int(runtime_frame["budget"].max()) + 1) if grid is None else np.asarray(grid)
    )
    rows = []
    for key, group in runtime_frame.groupby(list(by), sort=True):
        key = key if isinstance(key, tuple) else (key,)
        rt = np.sort(group["runtime"].to_numpy()[group["solved"].to_numpy()])
        fraction = np.searchsorted(rt, steps, side="right") / len(group)
        rows.append(
            pd.DataFrame(
                {**dict(zip(by, key, strict=True)), "evaluations": steps, "fraction": fraction}
            )
        )
    return pd.concat(rows, ignore_index=True)


def data_profile(
    evaluations: pd.DataFrame,
    taus: Sequence[float] = (1e-1, 1e-3),
    dims: dict[str, int] | None = None,
) -> pd.DataFrame:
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
    lengths: dict[str, int] = {}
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
                rows.append(
                    {
                        "tau": float(tau),
                        "optimizer": optimizer,
                        "problem": problem,
                        "kappa": (i + 1) / (dims[problem] + 1) if i < len(b) else np.inf,
                        "weight": 1.0 / n_runs[optimizer],
                    }
                )
    if not rows:
        return pd.DataFrame(columns=["tau", "optimizer", "kappa", "fraction"])
    runs = pd.DataFrame(rows)
    n_problems = runs.groupby("optimizer")["problem"].nunique()
    kappa_max = max(lengths[p] / (dims[p] + 1) for p in lengths)
    grid = np.unique(
        np.concatenate([np.linspace(0, kappa_max, 201), runs["kappa"][np.isfinite(runs["kappa"])]])
    )
    out = []
    for (tau, optimizer), group in runs.groupby(["tau", "optimizer"], sort=True):
        order = np.argsort(group["kappa"].to_numpy())
        k = group["kappa"].to_numpy()[order]
        w = np.cumsum(group["weight"].to_numpy()[order]) / n_problems[optimizer]
        idx = np.searchsorted(k, grid, side="right")
        fraction = np.where(idx > 0, w[np.maximum(idx - 1, 0)], 0.0)
        out.append(
            pd.DataFrame({"tau": tau, "optimizer": optimizer, "kappa": grid, "fraction": fraction})
        )
    return pd.concat(out, ignore_index=True)
