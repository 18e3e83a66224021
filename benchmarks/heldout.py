"""Held-out scores: what a run's recommendation is worth on scenarios it never saw.

At every budget checkpoint ``b`` a run has two points (``checkpoints``): the best point seen in
its first ``b`` evaluations, and its *recommendation*, the optimiser's ``recommend()`` after the
last ask/tell round that ended within ``b`` evaluations (a batch optimiser can only be stopped
between rounds; when even the first round is larger than ``b``, the best point seen stands in).
Both are scored by the problem's held-out scorer (``ProblemSpec.heldout``: for TetherNet the
mean -de over K held-out start-noise seeds or launches, for the noisy test functions the
noise-free value), the same K scenarios for every optimiser and seed (common random numbers).
The optimiser never sees these values and they do not count against the budget.

Scores are cached in the store, keyed by (problem configuration, K, seed, point): a point two
runs share (a CMA-ES start, a recommendation that is also the best point seen) is scored once.
Each run appends what it paid for to ``heldout/RUN_ID.jsonl``; scores the runner adds later
(budgets added to a grown benchmark) go to ``heldout/runner.jsonl``.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.journal import append_to, read_jsonl
from benchmarks.problems import ProblemSpec
from benchmarks.store import Store, point_key

_SCORERS: dict[tuple[str, int, int], Any] = {}


def checkpoints(rows: pd.DataFrame, budgets: Any) -> list[dict[str, Any]]:
    """Per budget: ``best_seen_f``, ``best_seen_x``, ``best_eval_index`` and
    ``recommended_x`` of one run's rows (sorted by eval_index; columns f, x, batch_index,
    recommended_x)."""
    f = np.asarray(rows["f"], dtype=float)
    f = np.where(np.isfinite(f), f, np.inf)
    batch = np.asarray(rows["batch_index"])
    recommended = list(rows["recommended_x"]) if "recommended_x" in rows else [None] * len(f)
    xs = list(rows["x"])
    out = []
    for budget in budgets:
        n = min(int(budget), len(f))
        i = int(np.argmin(f[:n])) if n else -1
        best = float(f[i]) if n else float("inf")
        best_x = list(map(float, xs[i])) if n and np.isfinite(best) else None
        end = _round_end(batch, n)
        rec = recommended[end] if end >= 0 else None
        out.append(
            {
                "budget": int(budget),
                "best_seen_f": best,
                "best_eval_index": i if best_x is not None else -1,
                "best_seen_x": best_x,
                "recommended_x": list(map(float, rec)) if rec is not None else best_x,
            }
        )
    return out


def _round_end(batch: np.ndarray, n: int) -> int:
    """Index of the last row of the last round that ended within the first ``n`` rows."""
    if n == 0:
        return -1
    if n == len(batch) or batch[n] != batch[n - 1]:
        return n - 1
    earlier = np.flatnonzero(batch[:n] != batch[n - 1])
    return int(earlier[-1]) if len(earlier) else -1


def _scorer(spec: ProblemSpec, k: int, seed: int) -> Any:
    key = (spec.key, k, seed)
    if key not in _SCORERS:
        _SCORERS[key] = spec.heldout(k, seed)
    return _SCORERS[key]


class HeldoutCache:
    """The stored held-out scores of one directory, by (problem key, k, seed, point)."""

    def __init__(self, store: Store) -> None:
        self.folder = store.out / "heldout"
        self.scores: dict[tuple[str, int, int, bytes], float] = {}
        if self.folder.is_dir():
            for path in sorted(self.folder.glob("*.jsonl")):
                for e in read_jsonl(path, torn_tail_ok=True):
                    self.scores[(e["key"], int(e["k"]), int(e["seed"]), point_key(e["x"]))] = float(
                        e["f"]
                    )

    def get(self, spec: ProblemSpec, k: int, seed: int, x: Any) -> float | None:
        if x is None:
            return None
        return self.scores.get((spec.key, k, seed, point_key(x)))

    def score(self, spec: ProblemSpec, k: int, seed: int, points: list[Any], path: Path) -> float:
        """Score every point not yet cached (one call of the scorer), append them to
        ``path``; returns the seconds spent."""
        fresh: dict[bytes, list[float]] = {}
        for x in points:
            if x is not None and self.get(spec, k, seed, x) is None:
                fresh.setdefault(point_key(x), list(map(float, x)))
        if not fresh:
            return 0.0
        tic = time.perf_counter()
        X = np.array(list(fresh.values()), dtype=float)
        values = np.asarray(_scorer(spec, k, seed)(X), dtype=float).reshape(-1)
        seconds = time.perf_counter() - tic
        entries = [
            {
                "problem": spec.name,
                "key": spec.key,
                "k": k,
                "seed": seed,
                "x": x,
                "f": float(v),
                "seconds": seconds / len(X),
            }
            for x, v in zip(fresh.values(), values, strict=True)
        ]
        append_to(path, entries)
        for key, entry in zip(fresh, entries, strict=True):
            self.scores[(spec.key, k, seed, key)] = float(entry["f"])  # type: ignore[arg-type]
        return seconds


def fill_missing(
    store: Store,
    evaluations: pd.DataFrame,
    specs: dict[str, ProblemSpec],
    budgets: Any,
    k: int,
    seed: int,
) -> float:
    """Score, in this process, every checkpoint point of ``evaluations`` that has no cached
    score (budgets added to a grown benchmark); returns the seconds spent."""
    cache = HeldoutCache(store)
    seconds = 0.0
    for problem, part in evaluations.groupby("problem", sort=True):
        spec = specs.get(problem)
        if spec is None:
            continue
        points = []
        for _, run in part.groupby("run_id", sort=True):
            for c in checkpoints(run, budgets):
                points += [c["recommended_x"], c["best_seen_x"]]
        seconds += cache.score(spec, k, seed, points, cache.folder / "runner.jsonl")
    return seconds
