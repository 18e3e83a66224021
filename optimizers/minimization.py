"""``minimize``: drive an ask/tell optimiser against an objective for a budget of evaluations."""

from __future__ import annotations

import time
from collections.abc import Callable
from concurrent.futures import Executor
from typing import Any

import numpy as np
import pandas as pd

from optimizers.base import AskTellOptimizer, positive_int
from optimizers.evaluation import evaluate_batch
from optimizers.problems import Problem
from optimizers.registry import get
from optimizers.result import OptimizeResult, history_frame, make_result


def minimize(
    fun: Callable[[np.ndarray], Any] | Problem,
    bounds: Any = None,
    budget: int | None = None,
    optimizer: str | AskTellOptimizer = "rbfbs",
    seed: int = 0,
    batch_size: int | None = None,
    executor: Executor | None = None,
    callback: Callable[[pd.DataFrame], Any] | None = None,
    **options: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over the box ``bounds`` with at most ``budget`` evaluations.

    Parameters
    ----------
    fun : callable or Problem
        ``fun(X)`` maps an ``(n, d)`` array to ``n`` values; NaN or inf marks a failed
        evaluation (recorded with ``failed=True``, never fed to a model as a number). Or a
        ``Problem``, which brings its own bounds: ``minimize(problem, budget=100)`` (also
        ``minimize(problem, 100)``). Must pickle when an ``executor`` is used.
    bounds : (lower, upper)
        Finite arrays of length d, lower < upper.
    budget : int
        Evaluations to spend; at least the optimiser's initial design (``min_budget``). The
        last batch is cut to the budget (the optimiser is told only the points evaluated).
    optimizer : str or AskTellOptimizer
        A name from ``optimizers.available()`` or a ready optimiser (then ``seed``,
        ``batch_size`` and ``options`` are not used).
    seed : int
        Seeds every random choice of the optimiser: same seed, same history.
    batch_size : int or None
        Points per ``ask``; None = the optimiser's default (rbfbs 3, cmaes its population, ...).
    executor : concurrent.futures.Executor or None
        Evaluate each batch one task per point on this executor (results kept in order, so
        histories do not depend on the number of workers). None: one call of ``fun`` per batch
        in this process, each point charged batch time / q in ``eval_seconds``.
    callback : callable or None
        ``callback(rows)`` after every batch is told, with that batch's history rows (a
        DataFrame with ``HISTORY_COLUMNS``); a return value of True stops the run.
    **options
        Passed to the optimiser's constructor (see its class).

    Returns
    -------
    OptimizeResult
        ``x``, ``fun`` (best evaluated), ``nfev``, ``nit``, ``success``, ``message``,
        ``history``, ``recommendation`` and run totals.

    An exception raised by ``fun`` stops the run and propagates (the rows of the batches told
    before it have already gone to ``callback``).
    """
    if isinstance(fun, Problem):
        problem_bounds = fun.bounds
        if budget is None and bounds is not None and np.ndim(bounds) == 0:
            bounds, budget = None, bounds  # minimize(problem, 100)
        if bounds is not None:
            raise ValueError("bounds: a Problem brings its own bounds; do not pass bounds")
        bounds = problem_bounds
    elif not callable(fun):
        raise ValueError(f"fun: expected a callable or a Problem, got {fun!r}")
    if bounds is None:
        raise ValueError("bounds: required (lower, upper) unless fun is a Problem")
    budget = positive_int(budget, "budget")

    if isinstance(optimizer, AskTellOptimizer):
        opt = optimizer
        opt.check_budget(budget)
    else:
        opt = get(
            optimizer, bounds=bounds, seed=seed, batch_size=batch_size, budget=budget, **options
        )

    rows: dict[str, list[Any]] = {c: [] for c in history_frame().columns}
    nfev = nit = 0
    message = "budget exhausted"
    stopped_ok = True
    t_start = time.perf_counter()
    while nfev < budget:
        t0 = time.perf_counter()
        X = opt.ask()[: budget - nfev]
        origins = opt.last_origins[: len(X)]
        t_ask = time.perf_counter() - t0

        values, eval_seconds = evaluate_batch(fun, X, executor)

        t0 = time.perf_counter()
        opt.tell(X, values)
        opt_seconds = t_ask + time.perf_counter() - t0

        q = len(X)
        batch = {
            "eval_index": list(range(nfev, nfev + q)),
            "batch_index": [nit] * q,
            "x": [list(map(float, x)) for x in X],
            "f": values.tolist(),
            "failed": (~np.isfinite(values)).tolist(),
            "eval_seconds": eval_seconds.tolist(),
            "optimizer_seconds": [opt_seconds / q] * q,
            "origin": origins,
        }
        for key, column in batch.items():
            rows[key].extend(column)
        nfev += q
        nit += 1
        if callback is not None and callback(history_frame(batch)) is True:
            message = "stopped by callback"
            break

    return make_result(
        optimizer=opt.name,
        seed=opt.seed,
        budget=budget,
        history=history_frame(rows),
        nit=nit,
        message=message,
        stopped_ok=stopped_ok,
        recommendation=opt.recommend(),
        wall_seconds=time.perf_counter() - t_start,
    )
