"""The benchmark runner: every run of the grid, once, in parallel, resumable, growable.

One run per (problem, optimiser, batch track, seed index) at the largest budget; the smaller
budgets are read off it (the anytime, fixed-budget view of COCO and IOHprofiler: a run that
could have stopped at 50 evaluations is the first 50 evaluations of the run to 200, so an
optimiser that plans its whole budget, e.g. ``lhs``, is judged as planned for the largest).
Each budget is scored on the held-out set (``benchmarks.heldout``).

Runs execute in this process (``workers=1``), on a local process pool (``workers=K``) or on a
Dask cluster (``dask_scheduler=ADDRESS``; the output directory must be on a filesystem the
workers share, which a run checks before it writes anything): ``benchmarks.pool``. A run that
fails, or whose worker dies, is retried (``retries`` times); finished runs are never lost,
their markers and journals are on disk. The directory may already hold a benchmark: the
request then extends it (``benchmarks.growth``).
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks import growth, heldout, problems
from benchmarks.config import BenchmarkConfig, RunSpec, derive_seed, positive_int
from benchmarks.execute import execute_run
from benchmarks.pool import DaskExecutor, dask_client, process_pool
from benchmarks.progress import Progress
from benchmarks.provenance import code_hash, package_version
from benchmarks.store import Store, StoreError, write_csv_atomic

__all__ = [
    "BenchmarkConfig",
    "BenchmarkOutcome",
    "RunSpec",
    "check_out",
    "code_hash",
    "derive_seed",
    "execute_run",
    "package_version",
    "run_benchmark",
]


@dataclasses.dataclass
class BenchmarkOutcome:
    """What ``run_benchmark`` did: counts, failures, the summary and where things are."""

    out: Path
    fingerprint: str
    runs_total: int
    runs_skipped: int
    runs_done: int
    failures: dict[str, str]
    evaluations: int
    cache_hits: int
    wall_seconds: float
    summary: pd.DataFrame
    notes: list[str] = dataclasses.field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures


def check_out(out: Any) -> Path:
    """``out`` as an absolute directory path; ``ValueError`` for an empty name or a path that
    exists and is not a directory."""
    if out is None or not str(out).strip():
        raise ValueError(f"out: expected a directory name, got {str(out)!r}")
    path = Path(out).absolute()
    if path.exists() and not path.is_dir():
        raise ValueError(f"out: {path} exists and is not a directory")
    return path


def run_benchmark(
    config: BenchmarkConfig,
    out: str | os.PathLike,
    *,
    workers: int = 1,
    dask_scheduler: str | None = None,
    retries: int = 3,
    progress: bool = True,
    consolidate_every: float = 30.0,
    log: Callable[[str], None] | None = None,
) -> BenchmarkOutcome:
    """Run every run of ``config`` (grown by what ``out`` holds) not yet finished in ``out``;
    write the store and the summary.

    Raises ``StoreError`` (a ``ValueError``) when ``out`` cannot be extended by ``config`` or
    holds a damaged file that cannot be rebuilt; runs that still fail after ``retries``
    retries are listed in ``outcome.failures`` (the others are kept).
    """
    workers = positive_int(workers, "workers")
    retries = positive_int(retries, "retries", minimum=0)
    if dask_scheduler is not None and workers != 1:
        raise ValueError("workers: give either --workers or --dask-scheduler, not both")
    tic = time.perf_counter()
    path = check_out(out)
    client = dask_client(dask_scheduler) if dask_scheduler is not None else None
    try:
        with Store(path).lock() as token:
            return _run_benchmark(
                config, path, workers, client, retries, progress, consolidate_every, tic, token, log
            )
    finally:
        if client is not None:
            client.close()


def _prepare(config: BenchmarkConfig, store: Store) -> tuple[BenchmarkConfig, str]:
    stored = store.read_config()
    if stored is None:
        return config, store.initialize(config.payload(), package_version(), code_hash=code_hash())
    merged = growth.merge(stored.get("config", {}), config, store.out)
    payload = merged.payload()
    if payload == stored.get("config"):
        return merged, str(stored["fingerprint"])
    return merged, store.write_config(payload, package_version(), code_hash=code_hash())


def _run_benchmark(
    config: BenchmarkConfig,
    out: Path,
    workers: int,
    client: Any,
    retries: int,
    progress: bool,
    consolidate_every: float,
    tic: float,
    token: str,
    log: Callable[[str], None] | None,
) -> BenchmarkOutcome:
    from benchmarks.summary import summarize

    store = Store(out)
    notes: list[str] = []
    repaired = store.repair() if store.read_config() is not None else None
    if repaired:
        notes.append(repaired)
    config, digest = _prepare(config, store)
    store.consolidate()  # fold in what a killed earlier invocation finished; checks the files
    store.check_cache()  # a corrupt journal is bad input here, not a failure in every run
    finished = store.finished_run_ids()
    all_specs = config.runs(digest)
    todo = [s for s in all_specs if s.run_id not in finished]
    if todo:
        _announce_compile(config.problems)
    bar = Progress(len(all_specs), len(all_specs) - len(todo), config.max_budget, progress)
    for note in notes:
        bar.write(f"tethernet-bench: {note}")
    failures: dict[str, str] = {}
    last = [time.perf_counter()]

    def on_done(spec: RunSpec) -> None:
        bar.run_done()
        if time.perf_counter() - last[0] > consolidate_every:
            store.consolidate()
            last[0] = time.perf_counter()

    try:
        if client is not None or workers > 1:
            # On Dask the scheduler already moves a task off a worker that dies; the retries
            # on top cover runs that raise, and KilledWorker.
            _run_on_executors(
                todo,
                out,
                lambda: DaskExecutor(client) if client is not None else process_pool(workers),
                retries,
                store,
                bar,
                on_done,
                failures,
                token,
            )
        else:
            _run_here(todo, out, retries, bar, on_done, failures)
    finally:
        bar.close()
    store.consolidate()
    evaluations = store.evaluations()
    specs = {p: problems.describe(p) for p in config.problems}
    heldout.fill_missing(
        store, evaluations, specs, config.budgets, config.heldout_k, config.heldout_seed
    )
    summary = summarize(
        evaluations,
        config.budgets,
        store=store,
        specs=specs,
        k=config.heldout_k,
        seed=config.heldout_seed,
    )
    write_csv_atomic(summary, out / "summary.csv")
    return BenchmarkOutcome(
        out=out,
        fingerprint=digest,
        runs_total=len(all_specs),
        runs_skipped=len(all_specs) - len(todo),
        runs_done=len(todo) - len(failures),
        failures=failures,
        evaluations=int(len(evaluations)),
        cache_hits=int(evaluations["cached"].sum()) if len(evaluations) else 0,
        wall_seconds=time.perf_counter() - tic,
        summary=summary,
        notes=notes,
    )


def _announce_compile(names: Any) -> None:
    """Compile the simulator's kernels here, once, with a line saying so, before any worker
    starts: on a fresh install workers would otherwise sit silent at 0 % while numba compiles
    (each then loads the kernels from numba's on-disk cache)."""
    if not any(str(name).startswith("tethernet") for name in names):
        return
    from tethernet_gym.compile_notice import warm_up

    for use in ("simulate", "batch"):
        warm_up("tethernet-bench", use)


def _describe(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _run_here(
    specs: list[RunSpec],
    out: Path,
    retries: int,
    bar: Progress,
    on_done: Callable[[RunSpec], None],
    failures: dict[str, str],
) -> None:
    for spec in specs:
        for attempt in range(retries + 1):
            written = [0]

            def progress(n: int) -> None:
                written[0] += n  # noqa: B023 - used within this iteration only
                bar.set_running(written[0])  # noqa: B023

            try:
                execute_run(spec, out, progress)
            except (StoreError, KeyboardInterrupt):
                raise
            except Exception as exc:  # noqa: BLE001 - a failing run must not stop the others
                message = _describe(exc)
                if attempt < retries:
                    bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); retrying")
                    continue
                failures[spec.run_id] = message
                bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); giving up")
                break
            on_done(spec)
            break


def _run_on_executors(
    specs: list[RunSpec],
    out: Path,
    factory: Callable[[], cf.Executor],
    retries: int,
    store: Store,
    bar: Progress,
    on_done: Callable[[RunSpec], None],
    failures: dict[str, str],
    token: str,
) -> None:
    """Runs as tasks of an executor. A run that fails is submitted again (up to ``retries``
    times); a broken executor (a process pool whose worker died) is replaced and every run it
    was holding is submitted again to the new one."""
    attempts: dict[str, int] = {}
    queue = list(specs)
    started = time.time()
    while queue:
        executor = factory()
        futures: dict[cf.Future, RunSpec] = {}

        def submit(spec: RunSpec) -> None:
            attempts[spec.run_id] = attempts.get(spec.run_id, 0) + 1
            future = executor.submit(execute_run, spec, out, None, token)  # noqa: B023
            futures[future] = spec  # noqa: B023 - the same loop

        for spec in queue:
            submit(spec)
        queue = []
        broken = False
        try:
            while futures and not broken:
                done, _ = cf.wait(futures, timeout=0.5, return_when=cf.FIRST_COMPLETED)
                for future in done:
                    spec = futures.pop(future)
                    try:
                        future.result()
                    except Exception as exc:  # noqa: BLE001 - retried below
                        if spec.run_id in store.finished_run_ids():
                            on_done(spec)  # it finished; only its reply was lost
                            continue
                        broken |= isinstance(exc, cf.process.BrokenProcessPool)
                        message = _describe(exc)
                        if attempts[spec.run_id] > retries:
                            failures[spec.run_id] = message
                            bar.write(
                                f"tethernet-bench: run {spec.run_id} failed ({message}); giving up"
                            )
                        else:
                            bar.write(
                                f"tethernet-bench: run {spec.run_id} failed ({message}); retrying"
                            )
                            if broken:
                                queue.append(spec)
                            else:
                                submit(spec)
                        continue
                    on_done(spec)
                running = [s.run_id for s in futures.values()]
                bar.set_running(store.running_rows(running, since=started))
        except BaseException:  # interrupted: leave the running runs, they resume next time
            executor.shutdown(wait=False, cancel_futures=True)
            raise
        if broken:  # the other futures of a broken pool fail too: run them again
            queue.extend(futures.values())
        executor.shutdown(wait=not broken, cancel_futures=True)
