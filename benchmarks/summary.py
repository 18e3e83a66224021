"""``summary.csv``: one row per (problem, optimizer, batch_size, seed, budget).

Columns (SUMMARY_COLUMNS): ``best_seen_f`` the best value seen in the first ``budget``
evaluations (the value minimised; ``best_f`` is the same number, the first format's name);
``heldout_f`` the held-out score of the run's recommendation at that budget and
``best_seen_heldout_f`` that of the best point seen (``benchmarks.heldout``; for TetherNet the
mean -de over the held-out scenarios, so -de again: the value minimised); ``recommended_x`` and
``best_x`` the two points; ``batch_size`` the batch track (0 = each optimiser's own default);
costs within the budget (``eval_seconds``, ``optimizer_seconds``; compile time is not in them,
see runs.csv ``compile_seconds``).

Primary tables and verdicts use ``heldout_f`` (``value_column``); ``best_seen_f`` is shown
beside it.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

SUMMARY_COLUMNS: tuple[str, ...] = (
    "problem",
    "optimizer",
    "batch_size",
    "budget",
    "seed",
    "best_f",
    "best_seen_f",
    "heldout_f",
    "best_seen_heldout_f",
    "best_eval_index",
    "best_x",
    "recommended_x",
    "n_evals",
    "n_failed",
    "batches",
    "eval_seconds",
    "optimizer_seconds",
    "cache_hits",
    "run_id",
)
#: What identifies a cell of the comparison (one sample of seeds).
CELL = ["problem", "batch_size", "budget"]


def load(out: str | os.PathLike) -> pd.DataFrame:
    """The evaluations of every finished run in benchmark directory ``out``."""
    from benchmarks.store import Store

    return Store(out).evaluations()


def finite_f(f: Any) -> np.ndarray:
    f = np.asarray(f, dtype=float)
    return np.where(np.isfinite(f), f, np.inf)


def best_so_far(evaluations: pd.DataFrame) -> pd.DataFrame:
    """``evaluations`` sorted by run and eval_index, with column ``best_so_far`` (failed
    evaluations count as +inf)."""
    frame = evaluations.sort_values(["run_id", "eval_index"], ignore_index=True).copy()
    frame["best_so_far"] = finite_f(frame["f"])
    frame["best_so_far"] = frame.groupby("run_id", sort=False)["best_so_far"].cummin()
    return frame


def _json_list(x: Any) -> str:
    return "[]" if x is None else "[" + ", ".join(repr(float(v)) for v in x) + "]"


def summarize(
    evaluations: pd.DataFrame,
    budgets: Sequence[int],
    *,
    store: Any = None,
    specs: dict[str, Any] | None = None,
    k: int = 32,
    seed: int = 0,
) -> pd.DataFrame:
    """The summary rows of ``evaluations`` at ``budgets``; held-out scores from ``store``'s
    cache (NaN without a store or a cached score)."""
    from benchmarks.heldout import HeldoutCache, checkpoints

    cache = HeldoutCache(store) if store is not None else None
    rows = []
    for run_id, run in evaluations.groupby("run_id", sort=True):
        run = run.sort_values("eval_index")
        head = run.iloc[0]
        spec = (specs or {}).get(head["problem"])
        track = int(head["track_batch_size"]) if "track_batch_size" in run else 0
        for c in checkpoints(run, budgets):
            n = min(c["budget"], len(run))

            rows.append(
                {
                    "problem": head["problem"],
                    "optimizer": head["optimizer"],
                    "batch_size": track,
                    "budget": c["budget"],
                    "seed": int(head["seed"]),
                    "best_f": c["best_seen_f"],
                    "best_seen_f": c["best_seen_f"],
                    "heldout_f": _score(cache, spec, k, seed, c["recommended_x"]),
                    "best_seen_heldout_f": _score(cache, spec, k, seed, c["best_seen_x"]),
                    "best_eval_index": c["best_eval_index"],
                    "best_x": _json_list(c["best_seen_x"]),
                    "recommended_x": _json_list(c["recommended_x"]),
                    "n_evals": n,
                    "n_failed": int(run["failed"].iloc[:n].sum()),
                    "batches": int(run["batch_index"].iloc[:n].nunique()),
                    "eval_seconds": float(run["eval_seconds"].iloc[:n].sum()),
                    "optimizer_seconds": float(run["optimizer_seconds"].iloc[:n].sum()),
                    "cache_hits": int(run["cached"].iloc[:n].sum()),
                    "run_id": run_id,
                }
            )
    frame = pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))
    return frame.sort_values(
        ["problem", "optimizer", "batch_size", "budget", "seed"], ignore_index=True
    )


def _score(cache: Any, spec: Any, k: int, seed: int, x: Any) -> float:
    value = cache.get(spec, k, seed, x) if cache is not None and spec is not None else None
    return float("nan") if value is None else float(value)


def value_column(summary: pd.DataFrame) -> str:
    """``heldout_f`` when the summary has held-out scores, else ``best_f``."""
    if "heldout_f" in summary and np.isfinite(summary["heldout_f"].to_numpy(float)).any():
        return "heldout_f"
    return "best_f"


def with_track(summary: pd.DataFrame) -> pd.DataFrame:
    """``summary`` with a ``batch_size`` column (0 when it predates the batch tracks)."""
    if "batch_size" in summary.columns:
        return summary
    return summary.assign(batch_size=0)


def sense(problem: str) -> str:
    """``"-de"`` when ``problem``'s value is minus a distance in metres, else ``"f"``."""
    from benchmarks.problems import describe

    try:
        return describe(problem).sense
    except ValueError:  # a plugin's problem not registered here
        return "-de" if problem.startswith("tethernet") else "f"


def f_opt(problem: str) -> float | None:
    from benchmarks.problems import describe

    try:
        return describe(problem).f_opt
    except ValueError:  # a problem registered by the user: treat its optimum as unknown
        return None
