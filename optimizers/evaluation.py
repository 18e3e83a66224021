"""Evaluating a batch of points: in the calling process, or one task per point on an executor.

``executor`` is any ``concurrent.futures.Executor`` (``ProcessPoolExecutor``, a Dask
``Client.get_executor()``, ...). A batch of q points becomes q tasks; their results are put
back in the order asked, so a run's points and values do not depend on the number of workers.
Each task times its own evaluation where it runs (``timed_evaluation``), which keeps queueing
and data transfer out of ``eval_seconds``.

Without an executor the objective is called once on the whole ``(q, d)`` batch (a vectorised
test function, or ``simulate_batch``, which spreads the batch over the cores itself), and each
point is charged ``batch seconds / q``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Any

import numpy as np


def _as_values(out: Any, n: int) -> np.ndarray:
    try:
        values = np.asarray(out, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"fun: returned {type(out).__name__}, expected {n} numbers") from None
    if values.shape != (n,):
        raise ValueError(
            f"fun: returned {values.size} values for {n} points, expected an array of shape ({n},)"
        )
    return values


def timed_evaluation(fun: Callable[[np.ndarray], Any], x: np.ndarray) -> tuple[float, float]:
    """``(fun(x[None]), seconds)`` for one point; module-level so that it pickles."""
    t0 = time.perf_counter()
    out = fun(np.asarray(x, dtype=float)[None, :])
    seconds = time.perf_counter() - t0
    return float(_as_values(out, 1)[0]), seconds


def evaluate_batch(
    fun: Callable[[np.ndarray], Any], X: np.ndarray, executor: Executor | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Values and per-point evaluation seconds of the rows of ``X`` (order kept)."""
    X = np.asarray(X, dtype=float)
    n = len(X)
    if executor is None:
        t0 = time.perf_counter()
        values = _as_values(fun(X), n)
        seconds = np.full(n, (time.perf_counter() - t0) / max(n, 1))
        return values, seconds
    futures = [executor.submit(timed_evaluation, fun, x) for x in X]
    try:
        results = [f.result() for f in futures]
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return (
        np.array([r[0] for r in results], dtype=float),
        np.array([r[1] for r in results], dtype=float),
    )
