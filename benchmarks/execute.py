"""One run, wherever it executes: plugins, warm-up, the optimiser loop, its store rows and its
held-out scores.

``execute_run`` is module-level so that it pickles to process pools and Dask workers. Before
the first timed evaluation of a problem in a process it evaluates the problem once at the
centre of the box, unstored and untimed (``warm_up``): numba compiles (or loads) the kernels
then, and the run reports that time as ``compile_seconds`` instead of charging it to its first
evaluations. After every ask/tell round it records ``recommend()`` with the round's rows (the
recommendation at any budget can be scored later), and at the end it scores its checkpoints on
the held-out set (``benchmarks.heldout``).
"""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from benchmarks import heldout, plugins
from benchmarks.config import RunSpec
from benchmarks.provenance import code_hash, machine_numerics, package_version
from benchmarks.store import Store, point_key

_WARM: dict[str, float] = {}


class RunnerGone(RuntimeError):
    """The directory's lock no longer names the runner that started this run."""


def warm_up(key: str, problem: Any) -> float:
    """Evaluate ``problem`` once at the centre of its box (first time in this process only);
    the seconds it took, 0 when already warm."""
    if key in _WARM:
        return 0.0
    tic = time.perf_counter()
    problem(((problem.lower + problem.upper) / 2.0)[None, :])
    _WARM[key] = time.perf_counter() - tic
    return _WARM[key]


class CachedObjective:
    """The problem, behind the store's cache: points already paid for are not evaluated again,
    fresh evaluations go to the cache journal (fsync'ed) the moment the objective returns."""

    def __init__(self, problem: Any, cache: dict[bytes, dict[str, Any]], writer: Any) -> None:
        self.problem = problem
        self.cache = cache
        self.writer = writer
        self.pending: list[tuple[bool, dict[str, Any]]] = []
        self.hits = 0

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        keys = [point_key(x) for x in X]
        fresh: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in self.cache and key not in fresh:
                fresh[key] = i
        if fresh:
            rows = list(fresh.values())
            started = time.time()
            tic = time.perf_counter()
            values = np.asarray(self.problem(X[rows]), dtype=float).reshape(-1)
            seconds = (time.perf_counter() - tic) / len(rows)
            finished = time.time()
            if values.shape != (len(rows),):
                raise ValueError(f"fun: returned {values.size} values for {len(rows)} points")
            entries = [
                {
                    "x": X[i].tolist(),
                    "f": float(v),
                    "eval_seconds": seconds,
                    "started_at": started,
                    "finished_at": finished,
                }
                for i, v in zip(rows, values, strict=True)
            ]
            self.writer.record_evaluations(entries)
            for key, entry in zip(fresh, entries, strict=True):
                self.cache[key] = entry
        out = np.empty(len(X))
        for i, key in enumerate(keys):
            entry = self.cache[key]
            was_cached = fresh.get(key) != i
            self.hits += was_cached
            self.pending.append((was_cached, entry))
            out[i] = entry["f"]
        return out


def _check_lock(store: Store, token: str) -> None:
    if not token:
        return
    try:
        holder = (store.out / ".lock").read_text().strip()
    except OSError:
        holder = ""
    if holder != token:
        raise RunnerGone(
            f"the runner that started this run is gone (lock {holder or 'none'}); "
            "stopping without writing more"
        )


def execute_run(
    spec: RunSpec,
    out: str | os.PathLike,
    progress: Callable[[int], None] | None = None,
    lock_token: str = "",
) -> dict[str, Any]:
    """Run ``spec``, writing every evaluation to the store in ``out``; return its marker.

    ``progress(n)`` is called after every batch with the number of evaluations it added;
    ``lock_token`` (the runner's lock text) is checked after every batch.
    """
    plugins.load(spec.plugins)
    import optimizers

    store = Store(out)
    stored = store.read_config()
    if stored is None or (spec.fingerprint and stored["fingerprint"] != spec.fingerprint):
        raise RuntimeError(
            f"out: {out} has no matching config.json where this run executes "
            f"(host {socket.gethostname()}); the output directory must be on a "
            "filesystem shared with every worker"
        )
    problem = spec.problem.build()
    compile_seconds = warm_up(spec.problem.key, problem)
    version = package_version()
    writer = store.begin_run(spec.run_id, spec.problem.name)
    objective = CachedObjective(problem, store.load_cache(spec.problem.name), writer)
    opt = optimizers.get(
        spec.optimizer,
        bounds=problem.bounds,
        seed=spec.optimizer_seed,
        batch_size=spec.batch_size or None,
        budget=spec.budget,
        **dict(spec.options),
    )
    eval_seconds = recommend_seconds = 0.0
    records: list[dict[str, Any]] = []
    # the run's identity, the first columns of every evaluation row and of the run's marker
    identity = {
        "run_id": spec.run_id,
        "problem": spec.problem.name,
        "optimizer": spec.optimizer,
        "seed": spec.seed,
        "optimizer_seed": spec.optimizer_seed,
        "track_batch_size": spec.batch_size,
    }

    def callback(rows: pd.DataFrame) -> None:
        nonlocal eval_seconds, recommend_seconds
        _check_lock(store, lock_token)
        q = len(rows)
        info, objective.pending[:q] = objective.pending[:q], []
        tic = time.perf_counter()
        recommended = [float(v) for v in np.asarray(opt.recommend().x, dtype=float)]
        recommend_seconds += time.perf_counter() - tic
        now = time.time()
        batch = []
        for row, (cached, entry) in zip(rows.to_dict("records"), info, strict=True):
            eval_seconds += entry["eval_seconds"]
            batch.append(
                {
                    **identity,
                    "eval_index": int(row["eval_index"]),
                    "batch_index": int(row["batch_index"]),
                    "batch_size": q,
                    "x": [float(v) for v in row["x"]],
                    "f": float(row["f"]),
                    "failed": bool(row["failed"]),
                    "recommended_x": recommended,
                    "eval_seconds": float(entry["eval_seconds"]),
                    "optimizer_seconds": float(row["optimizer_seconds"]),
                    "origin": str(row["origin"]),
                    "cached": bool(cached),
                    "started_at": float(entry["started_at"]),
                    "finished_at": float(entry["finished_at"]),
                    "written_at": now,
                    "package_version": version,
                }
            )
        writer.record_rows(batch)
        records.extend(batch)
        if progress is not None:
            progress(q)

    try:
        result = optimizers.minimize(
            objective, problem.bounds, spec.budget, optimizer=opt, callback=callback
        )
        if int(result.nfev) != spec.budget:
            raise RuntimeError(
                f"run {spec.run_id}: ended after {result.nfev} of "
                f"{spec.budget} evaluations ({result.message})"
            )
        cache = heldout.HeldoutCache(store)
        points = [
            p
            for c in heldout.checkpoints(pd.DataFrame(records), spec.budgets)
            for p in (c["recommended_x"], c["best_seen_x"])
        ]
        heldout_seconds = cache.score(
            spec.problem,
            spec.heldout_k,
            spec.heldout_seed,
            points,
            cache.folder / f"{spec.run_id}.jsonl",
        )
    except BaseException:
        writer.close()
        raise
    history = result.history
    recommended = result.recommendation
    marker = {
        **identity,
        "budget": spec.budget,
        "n_evals": int(result.nfev),
        "n_failed": int(history["failed"].sum()),
        "best_f": float(result.fun),
        "best_x": json.dumps([float(v) for v in result.x]),
        "recommended_x": json.dumps([float(v) for v in np.asarray(recommended.x, float)]),
        "recommended_f": float(recommended.f),
        "cache_hits": int(objective.hits),
        "eval_seconds": float(eval_seconds),
        "optimizer_seconds": float(result.optimizer_seconds),
        "recommend_seconds": float(recommend_seconds),
        "compile_seconds": float(compile_seconds),
        "heldout_seconds": float(heldout_seconds),
        "wall_seconds": float(result.wall_seconds),
        "message": str(result.message),
        "finished_at": pd.Timestamp.now(tz="UTC").isoformat(),
        "host": socket.gethostname(),
        "package_version": version,
        "code_hash": code_hash(),
        # the worker's own dispatch: on a mixed cluster two runs of one seed may differ
        "numpy_simd": machine_numerics()["numpy_simd"],
    }
    writer.finish(marker)
    return marker
