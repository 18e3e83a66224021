"""The benchmark runner: every (problem, optimiser, seed) run, once, in parallel, resumable.

One run per (problem, optimiser, seed index) at the largest budget; the smaller budgets are
read off its best-so-far curve (the anytime, fixed-budget view of COCO and IOHprofiler: a run
that could have stopped at 50 evaluations is the first 50 evaluations of the run to 200, so an
optimiser that plans its whole budget, e.g. ``lhs``, is judged as planned for the largest).

Seeds. The optimiser seed of a run is drawn from ``numpy.random.SeedSequence(master_seed,
spawn_key=(h(problem), h(optimizer), seed_index))`` with ``h`` a fixed hash of the name, so it
depends on nothing but those four values: not on the other problems or optimisers asked for,
the number of workers, or the order the runs finish in.

Where runs execute: in this process (``workers=1``), on a local process pool (``workers=K``,
fresh ``spawn`` processes, each given ``cores // K`` threads for the simulator), or on a Dask
cluster (``dask_scheduler=ADDRESS``; the output directory must be on a filesystem the workers
share, which a run checks before it writes anything). A run that fails, or whose worker dies,
is retried (``retries`` times); the runs already finished are never lost, their markers are on
disk. Every evaluation goes to the store (``benchmarks.store``) as it happens.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import hashlib
import json
import os
import re
import socket
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks import problems as problem_registry
from benchmarks.store import Store, StoreError, point_key, safe_name, write_csv_atomic

_ROOT = Path(__file__).resolve().parents[1]


def package_version() -> str:
    """The tethernet-gym version, without importing the simulator (and numba)."""
    try:
        from importlib.metadata import version

        return version("tethernet-gym")
    except Exception:  # noqa: BLE001 - not installed: read it from the source tree
        text = (_ROOT / "tethernet_gym" / "__init__.py").read_text()
        match = re.search(r"__version__\s*=\s*[\"']([^\"']+)", text)
        return match.group(1) if match else "unknown"


_CODE_HASH: str | None = None


def code_hash() -> str:
    """A short hash of the source that determines evaluations (simulator, optimisers, test
    functions, problems, runner): stored with every run, so that runs made by different code
    are visible (``tethernet-bench report`` warns) even where the configuration is the same."""
    global _CODE_HASH
    if _CODE_HASH is None:
        digest = hashlib.sha256()
        files = sorted([*(_ROOT / "tethernet_gym").rglob("*.py"),
                        *(_ROOT / "optimizers").rglob("*.py"),
                        *(_ROOT / "benchmarks" / n for n in ("functions.py", "problems.py",
                                                              "runner.py"))])
        for path in files:
            digest.update(path.relative_to(_ROOT).as_posix().encode())
            digest.update(path.read_bytes())
        _CODE_HASH = digest.hexdigest()[:12]
    return _CODE_HASH


# -- configuration ---------------------------------------------------------------------------------
def parse_optimizers(value: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Optimiser names (comma-separated or a sequence), checked against
    ``optimizers.available()``; ``ValueError`` for none, an unknown name or a repeat."""
    import optimizers

    items = value.split(",") if isinstance(value, str) else list(value)
    names = [str(item).strip() for item in items if str(item).strip()]
    if not names:
        raise ValueError(f"optimizers: expected at least one optimizer name, got {value!r}")
    known = optimizers.available()
    for name in names:
        if name not in known:
            raise ValueError(f"optimizers: unknown optimizer {name!r}; available: "
                             f"{', '.join(known)}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"optimizers: {', '.join(repeated)} given more than once")
    return tuple(names)


def parse_budgets(value: str | list[Any] | tuple[Any, ...]) -> tuple[int, ...]:
    """Budgets (comma-separated or a sequence): positive integers in increasing order."""
    items = value.split(",") if isinstance(value, str) else list(value)
    items = [item.strip() if isinstance(item, str) else item for item in items]
    items = [item for item in items if item != ""]
    if not items:
        raise ValueError(f"budgets: expected a list of positive integers such as 50,100,200, "
                         f"got {value!r}")
    budgets = []
    for item in items:
        try:
            number = int(item)
            if isinstance(item, bool) or float(item) != number:
                raise ValueError
        except (TypeError, ValueError):
            raise ValueError(f"budgets: {item!r} is not an integer") from None
        if number < 1:
            raise ValueError(f"budgets: {number} is not positive")
        budgets.append(number)
    for a, b in zip(budgets, budgets[1:], strict=False):
        if b <= a:
            raise ValueError(f"budgets: must be strictly increasing, got {a} before {b} "
                             f"(in {','.join(map(str, budgets))})")
    return tuple(budgets)


def _positive_int(value: Any, field: str, minimum: int = 1) -> int:
    if isinstance(value, bool):
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}")
    try:
        number = int(value)
        if float(value) != number:
            raise ValueError
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}") from None
    if number < minimum:
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {number}")
    return number


def _name_hash(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")


def derive_seed(master_seed: int, problem: str, optimizer: str, seed_index: int) -> int:
    """The optimiser seed of run (problem, optimizer, seed_index) under ``master_seed``."""
    sequence = np.random.SeedSequence(
        int(master_seed), spawn_key=(_name_hash(problem), _name_hash(optimizer), int(seed_index)))
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def run_id(problem: str, optimizer: str, seed_index: int) -> str:
    return f"{safe_name(problem)}__{safe_name(optimizer)}__seed{int(seed_index):03d}"


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: ``optimizer`` on ``problem`` for ``budget`` evaluations with ``optimizer_seed``."""

    run_id: str
    problem: str
    optimizer: str
    seed: int
    optimizer_seed: int
    budget: int
    batch_size: int | None
    options: Mapping[str, Any]
    fingerprint: str = ""


@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    """What a benchmark runs. Build it with ``BenchmarkConfig.create`` (which checks it).

    ``options`` maps an optimiser name to constructor options (``{"rbfbs": {"n0": 20}}``).
    """

    problems: tuple[str, ...]
    optimizers: tuple[str, ...]
    budgets: tuple[int, ...]
    seeds: int
    master_seed: int = 0
    batch_size: int | None = None
    options: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)

    @classmethod
    def create(cls, problems: Any, optimizers: Any, budgets: Any, seeds: Any,
               master_seed: Any = 0, batch_size: Any = None,
               options: Mapping[str, Mapping[str, Any]] | None = None,
               check: bool = True) -> BenchmarkConfig:
        """A checked configuration; ``ValueError`` naming the field for any bad value.

        With ``check`` every optimiser is also built once for every problem at the largest
        budget, which catches unknown options and budgets below an initial design.
        """
        names = problem_registry.parse_problems(problems)
        opt_names = parse_optimizers(optimizers)
        budget_list = parse_budgets(budgets)
        n_seeds = _positive_int(seeds, "seeds")
        master = _positive_int(master_seed, "master_seed", minimum=0)
        batch = None if batch_size is None else _positive_int(batch_size, "batch_size")
        opts = {str(k): dict(v) for k, v in (options or {}).items()}
        for name in opts:
            if name not in opt_names:
                raise ValueError(f"options: options given for {name!r}, which is not among the "
                                 f"optimizers ({', '.join(opt_names)})")
        config = cls(names, opt_names, budget_list, n_seeds, master, batch, opts)
        if check:
            config.check_optimizers()
        return config

    @property
    def max_budget(self) -> int:
        return self.budgets[-1]

    def check_optimizers(self) -> None:
        import optimizers

        seen: set[tuple[str, tuple[float, ...]]] = set()
        for problem in self.problems:
            info = problem_registry.describe(problem)
            bounds = tuple(map(tuple, info.configuration["bounds"]))
            for name in self.optimizers:
                key = (name, bounds)
                if key in seen:
                    continue
                seen.add(key)
                try:
                    optimizers.get(name, bounds=bounds, seed=0, batch_size=self.batch_size,
                                   budget=self.max_budget, **self.options.get(name, {}))
                except ValueError as exc:
                    raise ValueError(f"{exc} (optimizer {name} on {problem})") from None

    def payload(self) -> dict[str, Any]:
        """Everything that determines the runs' evaluations: the fingerprint's input."""
        return {
            "problems": list(self.problems),
            "optimizers": list(self.optimizers),
            "budgets": list(self.budgets),
            "seeds": self.seeds,
            "master_seed": self.master_seed,
            "batch_size": self.batch_size,
            "options": {k: dict(v) for k, v in sorted(self.options.items())},
            "problem_configurations": {
                p: problem_registry.describe(p).configuration for p in self.problems},
        }

    def runs(self, fingerprint: str = "") -> list[RunSpec]:
        return [RunSpec(run_id(p, o, s), p, o, s, derive_seed(self.master_seed, p, o, s),
                        self.max_budget, self.batch_size, dict(self.options.get(o, {})),
                        fingerprint)
                for p in self.problems for o in self.optimizers for s in range(self.seeds)]


# -- one run -------------------------------------------------------------------------------------
class _CachedObjective:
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
            entries = [{"x": X[i].tolist(), "f": float(v), "eval_seconds": seconds,
                        "started_at": started, "finished_at": finished}
                       for i, v in zip(rows, values, strict=True)]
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


def execute_run(spec: RunSpec, out: str | os.PathLike,
                progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Run ``spec``, writing every evaluation to the store in ``out``; return its marker.

    Module-level so that it pickles to process pools and Dask workers. ``progress(n)`` is
    called after every batch with the number of evaluations it added.
    """
    import optimizers

    store = Store(out)
    stored = store.read_config()
    if stored is None or (spec.fingerprint and stored["fingerprint"] != spec.fingerprint):
        raise RuntimeError(f"out: {out} has no matching config.json where this run executes "
                           f"(host {socket.gethostname()}); the output directory must be on a "
                           "filesystem shared with every worker")
    problem = problem_registry.get_problem(spec.problem)
    version = package_version()
    writer = store.begin_run(spec.run_id, spec.problem)
    objective = _CachedObjective(problem, store.load_cache(spec.problem), writer)
    eval_seconds = 0.0

    def callback(rows: pd.DataFrame) -> None:
        nonlocal eval_seconds
        q = len(rows)
        info, objective.pending[:q] = objective.pending[:q], []
        now = time.time()
        records = []
        for row, (cached, entry) in zip(rows.to_dict("records"), info, strict=True):
            eval_seconds += entry["eval_seconds"]
            records.append({
                "run_id": spec.run_id, "problem": spec.problem, "optimizer": spec.optimizer,
                "seed": spec.seed, "optimizer_seed": spec.optimizer_seed,
                "eval_index": int(row["eval_index"]), "batch_index": int(row["batch_index"]),
                "batch_size": q, "x": [float(v) for v in row["x"]], "f": float(row["f"]),
                "failed": bool(row["failed"]), "eval_seconds": float(entry["eval_seconds"]),
                "optimizer_seconds": float(row["optimizer_seconds"]),
                "origin": str(row["origin"]), "cached": bool(cached),
                "started_at": float(entry["started_at"]),
                "finished_at": float(entry["finished_at"]), "written_at": now,
                "package_version": version,
            })
        writer.record_rows(records)
        if progress is not None:
            progress(q)

    try:
        result = optimizers.minimize(objective, problem.bounds, spec.budget,
                                     optimizer=spec.optimizer, seed=spec.optimizer_seed,
                                     batch_size=spec.batch_size, callback=callback,
                                     **dict(spec.options))
    except BaseException:
        writer.close()
        raise
    history = result.history
    recommended = result.recommendation
    marker = {
        "run_id": spec.run_id, "problem": spec.problem, "optimizer": spec.optimizer,
        "seed": spec.seed, "optimizer_seed": spec.optimizer_seed, "budget": spec.budget,
        "n_evals": int(result.nfev), "n_failed": int(history["failed"].sum()),
        "best_f": float(result.fun), "best_x": json.dumps([float(v) for v in result.x]),
        "recommended_x": json.dumps([float(v) for v in np.asarray(recommended.x, float)]),
        "recommended_f": float(recommended.f), "cache_hits": int(objective.hits),
        "eval_seconds": float(eval_seconds),
        "optimizer_seconds": float(result.optimizer_seconds),
        "wall_seconds": float(result.wall_seconds), "message": str(result.message),
        "finished_at": pd.Timestamp.now(tz="UTC").isoformat(), "host": socket.gethostname(),
        "package_version": version, "code_hash": code_hash(),
    }
    if marker["n_evals"] != spec.budget:
        writer.close()
        raise RuntimeError(f"run {spec.run_id}: ended after {marker['n_evals']} of "
                           f"{spec.budget} evaluations ({result.message})")
    writer.finish(marker)
    return marker


# -- the benchmark ---------------------------------------------------------------------------------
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

    @property
    def ok(self) -> bool:
        return not self.failures


def _worker_init(threads: int) -> None:
    # Runs before anything imports numba or a BLAS in the worker, so the limits take effect.
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                "MKL_NUM_THREADS"):
        os.environ[var] = str(threads)


class _Progress:
    """tqdm bar on stderr over evaluations; runs done and evaluations/s in its postfix."""

    def __init__(self, total_runs: int, skipped: int, budget: int, enabled: bool) -> None:
        from tqdm.auto import tqdm

        self.budget = budget
        self.total_runs = total_runs
        self.done_runs = skipped
        self.base = skipped * budget
        self.started = time.perf_counter()
        self.bar = tqdm(total=total_runs * budget, initial=self.base, unit="eval",
                        file=sys.stderr, disable=not enabled, dynamic_ncols=True,
                        desc="tethernet-bench", smoothing=0.05, mininterval=0.5)
        self._postfix()

    def _postfix(self) -> None:
        self.bar.set_postfix_str(f"runs {self.done_runs}/{self.total_runs}", refresh=False)

    def set_running(self, evaluations_in_running_runs: int) -> None:
        value = min(self.base + evaluations_in_running_runs, self.bar.total)
        if value > self.bar.n:
            self.bar.update(value - self.bar.n)  # update() keeps tqdm's refresh throttling

    def run_done(self) -> None:
        self.done_runs += 1
        self.base += self.budget
        self._postfix()
        self.set_running(0)

    def write(self, message: str) -> None:
        self.bar.write(message, file=sys.stderr)

    def close(self) -> None:
        self.bar.close()


def run_benchmark(config: BenchmarkConfig, out: str | os.PathLike, *, workers: int = 1,
                  dask_scheduler: str | None = None, retries: int = 3, progress: bool = True,
                  consolidate_every: float = 30.0) -> BenchmarkOutcome:
    """Run every run of ``config`` not yet finished in ``out``; write the store and summary.

    Raises ``StoreError`` (a ``ValueError``) when ``out`` holds another configuration or a
    corrupt file; runs that still fail after ``retries`` retries are listed in
    ``outcome.failures`` (the others are kept).
    """
    workers = _positive_int(workers, "workers")
    retries = _positive_int(retries, "retries", minimum=0)
    if dask_scheduler is not None and workers != 1:
        raise ValueError("workers: give either --workers or --dask-scheduler, not both")
    tic = time.perf_counter()
    out = Path(out).absolute()
    if out.exists() and not out.is_dir():
        raise ValueError(f"out: {out} exists and is not a directory")
    client = _dask_client(dask_scheduler) if dask_scheduler is not None else None
    try:
        with Store(out).lock():
            return _run_benchmark(config, out, workers, client, retries, progress,
                                  consolidate_every, tic)
    finally:
        if client is not None:
            client.close()


def _run_benchmark(config: BenchmarkConfig, out: Path, workers: int, client: Any,
                   retries: int, progress: bool, consolidate_every: float,
                   tic: float) -> BenchmarkOutcome:
    from benchmarks import analysis

    store = Store(out)
    digest = store.initialize(config.payload(), package_version(), code_hash=code_hash())
    store.consolidate()  # fold in what a killed earlier invocation finished; checks the files
    store.check_cache()  # a corrupt journal is bad input here, not a failure in every run
    finished = store.finished_run_ids()
    all_specs = config.runs(digest)
    todo = [s for s in all_specs if s.run_id not in finished]
    bar = _Progress(len(all_specs), len(all_specs) - len(todo), config.max_budget, progress)
    failures: dict[str, str] = {}
    last_consolidation = time.perf_counter()

    def on_done(spec: RunSpec) -> None:
        nonlocal last_consolidation
        bar.run_done()
        if time.perf_counter() - last_consolidation > consolidate_every:
            store.consolidate()
            last_consolidation = time.perf_counter()

    try:
        if client is not None:
            # The scheduler already moves a task off a worker that dies; the retries on top
            # cover runs that raise, and KilledWorker.
            _run_on_executors(todo, out, lambda: _DaskExecutor(client), retries, store, bar,
                              on_done, failures)
        elif workers > 1:
            threads = max(1, (os.cpu_count() or 1) // workers)
            import multiprocessing

            def factory() -> cf.Executor:
                return cf.ProcessPoolExecutor(
                    max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                    initializer=_worker_init, initargs=(threads,))

            _run_on_executors(todo, out, factory, retries, store, bar, on_done, failures)
        else:
            _run_here(todo, out, retries, bar, on_done, failures)
    finally:
        bar.close()
    store.consolidate()
    evaluations = store.evaluations()
    summary = analysis.summarize(evaluations, config.budgets)
    write_csv_atomic(summary, out / "summary.csv")
    return BenchmarkOutcome(
        out=out, fingerprint=digest, runs_total=len(all_specs),
        runs_skipped=len(all_specs) - len(todo), runs_done=len(todo) - len(failures),
        failures=failures, evaluations=int(len(evaluations)),
        cache_hits=int(evaluations["cached"].sum()) if len(evaluations) else 0,
        wall_seconds=time.perf_counter() - tic, summary=summary)


def _describe(exc: BaseException) -> str:
    text = str(exc).splitlines()[0] if str(exc) else ""
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _run_here(specs: list[RunSpec], out: Path, retries: int, bar: _Progress,
              on_done: Callable[[RunSpec], None], failures: dict[str, str]) -> None:
    for spec in specs:
        for attempt in range(retries + 1):
            written = 0

            def progress(n: int) -> None:
                nonlocal written
                written += n
                bar.set_running(written)

            try:
                execute_run(spec, out, progress)
            except (StoreError, KeyboardInterrupt):
                raise
            except Exception as exc:  # noqa: BLE001 - a failing run must not stop the others
                message = _describe(exc)
                if attempt < retries:
                    bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); "
                              "retrying")
                    continue
                failures[spec.run_id] = message
                bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); giving up")
                break
            on_done(spec)
            break


def _run_on_executors(specs: list[RunSpec], out: Path, factory: Callable[[], cf.Executor],
                      retries: int, store: Store, bar: _Progress,
                      on_done: Callable[[RunSpec], None], failures: dict[str, str]) -> None:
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
            futures[executor.submit(execute_run, spec, out)] = spec  # noqa: B023 - same loop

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
                            bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); "
                                      "giving up")
                        else:
                            bar.write(f"tethernet-bench: run {spec.run_id} failed ({message}); "
                                      "retrying")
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


def _dask_client(address: str) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("dask-scheduler: dask.distributed is not installed "
                         "(pip install 'tethernet-gym[dask]')") from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise ValueError(f"dask-scheduler: cannot connect to {address!r} "
                         f"({_describe(exc)})") from None


class _DaskExecutor(cf.Executor):
    """``client.get_executor()`` with a shutdown that leaves the client to its owner."""

    def __init__(self, client: Any) -> None:
        self._inner = client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs):  # noqa: ANN001 - Executor's signature
        return self._inner.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._inner.shutdown(wait=False)
