"""The evaluation store of a benchmark directory: every paid-for evaluation kept, exactly once.

Layout of ``DIR``::

    config.json               what was asked for (problems with their configuration,
                              optimisers, budgets, seeds, ...) and its fingerprint
    evaluations.parquet       one row per evaluation of every consolidated run (EVALUATION_COLUMNS)
    runs.csv                  one row per consolidated run (RUN_COLUMNS)
    runs/RUN_ID.json          marker of a finished run not yet consolidated (written atomically)
    segments/RUN_ID.jsonl     the rows of a run in progress, one JSON line per evaluation,
                              appended and fsync'ed after every batch
    cache/PROBLEM/RUN_ID.jsonl  every evaluation of a run, appended and fsync'ed as soon as the
                              objective returns (the evaluation cache, see below)

Crash safety. Nothing is ever rewritten in place: lines are appended and fsync'ed, whole files
are written to a temporary file, fsync'ed and renamed over (``tethernet_gym.io``). A run is
finished only when its marker exists. A process killed mid-write leaves at most a torn last
line, which readers of a run in progress ignore and writers cut off before appending.

Resuming. A finished run (a marker or a row of ``runs.csv``) is never run again. An unfinished
run restarts from scratch: its segment is truncated and refilled; the optimisers are
deterministic given their seed, so it asks the same points again, and the cache answers the
points that were already paid for without calling the simulator. That is how a killed run
loses at most the evaluations in flight and still ends with each evaluation exactly once.

Cache. Keyed on (problem, configuration, point): the configuration is fixed per directory by
the fingerprint, a problem's evaluations live under its name, a point is the exact bytes of its
float64 coordinates. A repeated point, in any run of the directory, skips the objective.

Consolidation (``consolidate``) folds finished runs into ``evaluations.parquet`` and
``runs.csv`` (new file written first, then renamed over the old) and only then deletes their
segments, cache journals and markers; a crash at any point leaves either the old or the new
consolidated files plus the pieces they do not yet hold, never a loss or a duplicate.

Every problem with a file (unreadable config, parquet, marker or a corrupt line inside a
finished segment) raises ``StoreError`` (a ``ValueError``) naming the file; nothing is deleted or
overwritten when that happens.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.io import (
    fsync_dir,
    json_default,
    write_bytes_atomic,
    write_csv_atomic,
    write_json_atomic,
    write_parquet_atomic,
    write_text_atomic,
)

FORMAT = "tethernet-bench/1"

#: Columns of ``evaluations.parquet``, in order.
#: ``run_id`` problem__optimizer__seedNNN; ``seed`` the seed index 0..N-1 and ``optimizer_seed``
#: the seed passed to the optimiser (derived from the master seed); ``eval_index`` and
#: ``batch_index`` (the batch round: 0.. over the optimiser's ``ask`` calls) as in
#: ``optimizers.HISTORY_COLUMNS``; ``batch_size`` the points in that round; ``x`` the point;
#: ``f`` the value minimised; ``failed`` f not finite; ``eval_seconds`` the evaluation's wall
#: time where it ran (for a cache hit: the time it took when it was paid for);
#: ``optimizer_seconds`` the optimiser's time for the round split over its rows; ``origin`` as
#: in the history; ``cached`` True when the value came from the cache; ``started_at``,
#: ``finished_at`` (UTC) when the evaluation ran, ``written_at`` when its row was stored;
#: ``package_version`` the tethernet-gym version that wrote the row.
EVALUATION_COLUMNS: tuple[str, ...] = (
    "run_id", "problem", "optimizer", "seed", "optimizer_seed", "eval_index", "batch_index",
    "batch_size", "x", "f", "failed", "eval_seconds", "optimizer_seconds", "origin", "cached",
    "started_at", "finished_at", "written_at", "package_version",
)

#: Columns of ``runs.csv`` (and keys of a run's marker).
RUN_COLUMNS: tuple[str, ...] = (
    "run_id", "problem", "optimizer", "seed", "optimizer_seed", "budget", "n_evals", "n_failed",
    "best_f", "best_x", "recommended_x", "recommended_f", "cache_hits", "eval_seconds",
    "optimizer_seconds", "wall_seconds", "message", "finished_at", "host", "package_version",
    "code_hash",
)

_TIME_COLUMNS = ("started_at", "finished_at", "written_at")


class StoreError(ValueError):
    """A benchmark directory that cannot be used as asked: a different configuration, a file
    that cannot be read, or another run in progress. Nothing has been changed when it is
    raised."""


class _Vanished(StoreError):
    """A finished run's segment is gone: consolidated by another process meanwhile, or lost."""


def fingerprint(payload: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON of ``payload`` (the configuration of a benchmark)."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def safe_name(text: str) -> str:
    """``text`` as a file-name component (letters, digits, ``.``, ``_``, ``-``)."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", str(text))


def point_key(x: Any) -> bytes:
    """The cache key of a point: the bytes of its float64 coordinates."""
    return np.asarray(x, dtype=np.float64).tobytes()


# -- files ----------------------------------------------------------------------------------------
# The atomic writers are the project's own (tethernet_gym.io); re-exported for the runner's
# modules, which import them from here.
__all__ = ["write_bytes_atomic", "write_csv_atomic", "write_json_atomic", "write_parquet_atomic",
           "write_text_atomic"]


def load_finished(out: str | os.PathLike) -> tuple[Store, dict, pd.DataFrame]:
    """The store, configuration and evaluations of the benchmark in ``out``: a ValueError
    naming ``out`` when it holds no benchmark or no finished run yet."""
    store = Store(Path(out))
    config = store.read_config()
    if config is None:
        raise ValueError(f"out: {out} holds no benchmark (no config.json)")
    evaluations = store.evaluations()
    if evaluations.empty:
        raise ValueError(f"out: {out} holds no finished run yet")
    return store, config, evaluations


def read_jsonl(path: Path, *, torn_tail_ok: bool) -> list[dict[str, Any]]:
    """The records of a JSON-lines file. A last line without its newline is a write cut short
    by a crash: dropped when ``torn_tail_ok``, an error otherwise; any other bad line is an
    error (``StoreError`` naming the file and line)."""
    data = path.read_bytes()
    lines = data.split(b"\n")
    tail = lines.pop()  # b"" when the file ends with a newline
    if tail and not torn_tail_ok:
        raise StoreError(f"{path}: the last line is incomplete (file cut short); "
                         "the file was left untouched")
    records = []
    for number, line in enumerate(lines, start=1):
        try:
            record = json.loads(line)
            if not isinstance(record, dict):
                raise ValueError("not an object")
        except ValueError as exc:
            raise StoreError(f"{path}: line {number} is corrupt ({exc}); "
                             "the file was left untouched") from None
        records.append(record)
    return records


def _open_for_append(path: Path):
    """Open ``path`` for appending, first cutting off a torn last line left by a crash."""
    path.parent.mkdir(parents=True, exist_ok=True)
    created = not path.exists()
    fh = open(path, "a+b")  # noqa: SIM115 - kept open for the run's duration
    fh.seek(0, os.SEEK_END)
    size = fh.tell()
    if size:
        fh.seek(max(0, size - 1))
        if fh.read(1) != b"\n":
            fh.seek(0)
            data = fh.read()
            fh.truncate(data.rfind(b"\n") + 1)
            fh.flush()
            os.fsync(fh.fileno())
    fh.seek(0, os.SEEK_END)
    if created:
        fsync_dir(path.parent)
    return fh


def _append(fh, records: list[dict[str, Any]]) -> None:
    data = "".join(json.dumps(r, default=json_default) + "\n" for r in records).encode()
    fh.write(data)
    fh.flush()
    os.fsync(fh.fileno())


# -- the store ------------------------------------------------------------------------------------
class RunWriter:
    """Appends one run's evaluations (cache journal) and rows (segment); ``finish`` marks it.

    Opening it starts a fresh attempt: the segment is emptied (its rows will be written again,
    identical, by the deterministic re-run), the cache journal is kept and appended to.
    """

    def __init__(self, store: Store, run_id: str, problem: str) -> None:
        self.store = store
        self.run_id = run_id
        self.segment_path = store.segment_path(run_id)
        self.journal_path = store.journal_path(problem, run_id)
        self.segment_path.parent.mkdir(parents=True, exist_ok=True)
        self._segment = open(self.segment_path, "wb")  # noqa: SIM115 - closed by finish/close
        fsync_dir(self.segment_path.parent)
        self._journal = _open_for_append(self.journal_path)

    def record_evaluations(self, entries: list[dict[str, Any]]) -> None:
        """Append freshly paid-for evaluations (x, f, eval_seconds, started_at, finished_at)."""
        if entries:
            _append(self._journal, entries)

    def record_rows(self, rows: list[dict[str, Any]]) -> None:
        """Append the store rows of one batch (EVALUATION_COLUMNS)."""
        if rows:
            _append(self._segment, rows)

    def finish(self, marker: dict[str, Any]) -> None:
        self.close()
        write_json_atomic(self.store.marker_path(self.run_id), marker)

    def close(self) -> None:
        for fh in (self._segment, self._journal):
            if not fh.closed:
                fh.close()


class Store:
    """The files of one benchmark directory (see the module docstring)."""

    def __init__(self, out: str | os.PathLike) -> None:
        self.out = Path(out)

    # -- paths --------------------------------------------------------------------------------
    @property
    def config_path(self) -> Path:
        return self.out / "config.json"

    @property
    def parquet_path(self) -> Path:
        return self.out / "evaluations.parquet"

    @property
    def runs_path(self) -> Path:
        return self.out / "runs.csv"

    def marker_path(self, run_id: str) -> Path:
        return self.out / "runs" / f"{run_id}.json"

    def segment_path(self, run_id: str) -> Path:
        return self.out / "segments" / f"{run_id}.jsonl"

    def journal_path(self, problem: str, run_id: str) -> Path:
        return self.out / "cache" / safe_name(problem) / f"{run_id}.jsonl"

    # -- configuration ------------------------------------------------------------------------
    def read_config(self) -> dict[str, Any] | None:
        if not self.config_path.exists():
            return None
        try:
            config = json.loads(self.config_path.read_text())
            if not isinstance(config, dict) or "fingerprint" not in config:
                raise ValueError("no fingerprint")
        except (ValueError, UnicodeDecodeError) as exc:
            raise StoreError(f"{self.config_path}: corrupt ({exc}); nothing was changed; "
                             "restore it or choose another --out") from None
        return config

    def initialize(self, payload: dict[str, Any], package_version: str, **info: Any) -> str:
        """Create ``config.json`` for ``payload``, or check that the one there matches.

        A directory that holds results of another configuration, or any files without a
        ``config.json``, is refused (``StoreError`` naming the first difference).
        """
        digest = fingerprint(payload)
        stored = self.read_config()
        if stored is None:
            if self.out.exists() and any(self._store_files()):
                raise StoreError(f"out: {self.out} holds benchmark files but no config.json; "
                                 "nothing was changed; choose another --out")
            write_json_atomic(self.config_path, {
                "format": FORMAT, "fingerprint": digest, "config": payload,
                "package_version": package_version, **info,
                "created_at": pd.Timestamp.now(tz="UTC").isoformat()})
            return digest
        if stored.get("fingerprint") != digest:
            raise StoreError(f"out: {self.out} holds results of a different configuration "
                             f"({describe_difference(stored.get('config', {}), payload)}); "
                             "nothing was changed; choose another --out")
        return digest

    def _store_files(self):
        for name in ("evaluations.parquet", "runs.csv", "runs", "segments", "cache",
                     "summary.csv"):
            path = self.out / name
            if path.exists():
                yield path

    @contextlib.contextmanager
    def lock(self):
        """Hold ``DIR/.lock`` while running: a second ``run`` on the same directory is refused
        (the lock goes with the process, also when it is killed)."""
        import fcntl

        self.out.mkdir(parents=True, exist_ok=True)
        fh = open(self.out / ".lock", "a+")  # noqa: SIM115 - held for the context
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                owner = fh.read().strip() or "another process"
                raise StoreError(f"out: {self.out} is in use by another tethernet-bench run "
                                 f"({owner}); wait for it or choose another --out") from None
            fh.seek(0)
            fh.truncate()
            fh.write(f"pid {os.getpid()}")
            fh.flush()
            yield
        finally:
            fh.close()

    # -- runs ---------------------------------------------------------------------------------
    def markers(self) -> dict[str, dict[str, Any]]:
        """Markers of finished runs not yet consolidated, by run id."""
        out: dict[str, dict[str, Any]] = {}
        folder = self.out / "runs"
        if not folder.is_dir():
            return out
        for path in sorted(folder.glob("*.json")):
            try:
                marker = json.loads(path.read_text())
                if not isinstance(marker, dict) or marker.get("run_id") != path.stem:
                    raise ValueError("not the marker of this run")
            except FileNotFoundError:
                continue  # consolidated meanwhile
            except (ValueError, UnicodeDecodeError) as exc:
                raise StoreError(f"{path}: corrupt run marker ({exc}); nothing was changed; "
                                 "delete it to run that run again") from None
            out[path.stem] = marker
        return out

    def consolidated_runs(self) -> pd.DataFrame:
        if not self.runs_path.exists():
            return pd.DataFrame(columns=list(RUN_COLUMNS))
        try:
            frame = pd.read_csv(self.runs_path)
            missing = [c for c in ("run_id", "n_evals") if c not in frame.columns]
            if missing:
                raise ValueError(f"missing columns {missing}")
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise StoreError(f"{self.runs_path}: corrupt ({exc}); nothing was changed") from None
        return frame

    def finished_run_ids(self) -> set[str]:
        return set(self.consolidated_runs()["run_id"].astype(str)) | set(self.markers())

    def runs(self) -> pd.DataFrame:
        """One row per finished run (consolidated or not), RUN_COLUMNS."""
        frames = [self.consolidated_runs()]
        pending = [m for run_id, m in self.markers().items()
                   if run_id not in set(frames[0]["run_id"].astype(str))]
        if pending:
            frames.append(pd.DataFrame(pending))
        frame = pd.concat([f for f in frames if len(f)], ignore_index=True) if any(
            len(f) for f in frames) else frames[0]
        return frame.reindex(columns=list(RUN_COLUMNS)).sort_values("run_id",
                                                                     ignore_index=True)

    def begin_run(self, run_id: str, problem: str) -> RunWriter:
        return RunWriter(self, run_id, problem)

    def running_rows(self, run_ids: list[str], since: float = 0.0) -> int:
        """Rows written so far by the segments of ``run_ids`` modified after ``since`` (unix
        time; older segments are leftovers of a killed run, about to be rewritten)."""
        total = 0
        for run_id in run_ids:
            path = self.segment_path(run_id)
            with contextlib.suppress(OSError):
                if path.stat().st_mtime >= since:
                    total += path.read_bytes().count(b"\n")
        return total

    # -- evaluations --------------------------------------------------------------------------
    def _read_parquet(self, **kwargs: Any) -> pd.DataFrame:
        if not self.parquet_path.exists():
            return pd.DataFrame(columns=list(EVALUATION_COLUMNS))
        try:
            return pd.read_parquet(self.parquet_path, **kwargs)
        except Exception as exc:  # noqa: BLE001 - pyarrow raises many kinds for a bad file
            raise StoreError(f"{self.parquet_path}: cannot be read ({type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else ''}); it was left "
                             "untouched; move it away and rerun to recompute the runs it "
                             "held") from None

    def _segment_frame(self, run_id: str, marker: dict[str, Any]) -> pd.DataFrame:
        path = self.segment_path(run_id)
        try:
            rows = read_jsonl(path, torn_tail_ok=False)
        except FileNotFoundError:
            raise _Vanished(f"{path}: missing for the finished run {run_id}; nothing was "
                            f"changed; delete {self.marker_path(run_id)} to run it "
                            "again") from None
        indices = [r.get("eval_index") for r in rows]
        if indices != list(range(int(marker["n_evals"]))):
            raise StoreError(f"{path}: holds evaluations {_span(indices)} but the run finished "
                             f"with {marker['n_evals']}; nothing was changed; delete "
                             f"{self.marker_path(run_id)} to run it again")
        return rows_frame(rows)

    def evaluations(self) -> pd.DataFrame:
        """Every evaluation of every finished run (consolidated or not), EVALUATION_COLUMNS.

        Safe to call while a benchmark runs in the directory: a segment consolidated away
        between reading the parquet and reading the segment is read again from the parquet.
        """
        for _ in range(5):
            stamp = self._parquet_stamp()
            try:
                return self._evaluations_once()
            except _Vanished:
                if self._parquet_stamp() == stamp:
                    raise
        return self._evaluations_once()

    def _parquet_stamp(self) -> tuple[int, int] | None:
        try:
            stat = self.parquet_path.stat()
        except FileNotFoundError:
            return None
        return stat.st_ino, stat.st_mtime_ns

    def _evaluations_once(self) -> pd.DataFrame:
        base = _with_list_points(self._read_parquet())
        have = set(base["run_id"].astype(str)) if len(base) else set()
        frames = [base] if len(base) else []
        for run_id, marker in self.markers().items():
            if run_id not in have:
                frames.append(self._segment_frame(run_id, marker))
        if not frames:
            return rows_frame([])
        frame = pd.concat(frames, ignore_index=True)
        return frame.sort_values(["run_id", "eval_index"], ignore_index=True)

    def consolidate(self) -> int:
        """Fold finished runs into ``evaluations.parquet`` and ``runs.csv``; then delete their
        pieces. Returns the number of runs folded in. Safe to interrupt at any point."""
        base = _with_list_points(self._read_parquet())
        runs = self.consolidated_runs()
        markers = self.markers()
        have = set(base["run_id"].astype(str)) if len(base) else set()
        new = [self._segment_frame(run_id, m) for run_id, m in markers.items()
               if run_id not in have]
        if new:
            frame = pd.concat(([base] if len(base) else []) + new, ignore_index=True)
            frame = frame.sort_values(["run_id", "eval_index"], ignore_index=True)
            write_parquet_atomic(frame.reindex(columns=list(EVALUATION_COLUMNS)),
                                 self.parquet_path)
            have |= set(frame["run_id"].astype(str))
        listed = set(runs["run_id"].astype(str))
        pending = [m for run_id, m in markers.items() if run_id not in listed]
        if pending:
            runs = pd.concat(([runs] if len(runs) else []) + [pd.DataFrame(pending)],
                             ignore_index=True)
            runs = runs.reindex(columns=list(RUN_COLUMNS)).sort_values("run_id",
                                                                       ignore_index=True)
            write_csv_atomic(runs, self.runs_path)
            listed |= {m["run_id"] for m in pending}
        # Only pieces now held by both consolidated files go.
        for run_id, marker in markers.items():
            if run_id in have and run_id in listed:
                for path in (self.segment_path(run_id),
                             self.journal_path(marker["problem"], run_id),
                             self.marker_path(run_id)):
                    with contextlib.suppress(FileNotFoundError):
                        path.unlink()
        for folder in (self.out / "segments", self.out / "runs", *self._cache_folders(),
                       self.out / "cache"):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only when empty
        return len(new)

    def _cache_folders(self) -> list[Path]:
        cache = self.out / "cache"
        return [p for p in cache.iterdir() if p.is_dir()] if cache.is_dir() else []

    # -- cache --------------------------------------------------------------------------------
    def check_cache(self) -> int:
        """Read every cache journal once (``StoreError`` naming a corrupt one); the number of
        cached evaluations not yet consolidated."""
        total = 0
        for folder in self._cache_folders():
            for path in sorted(folder.glob("*.jsonl")):
                entries = read_jsonl(path, torn_tail_ok=True)
                for number, entry in enumerate(entries, start=1):
                    if not isinstance(entry.get("x"), list) or "f" not in entry:
                        raise StoreError(f"{path}: line {number} is not a cache entry; the file "
                                         "was left untouched")
                total += len(entries)
        return total

    def load_cache(self, problem: str) -> dict[bytes, dict[str, Any]]:
        """Every stored evaluation of ``problem`` by point: {key: {f, eval_seconds, ...}}."""
        cache: dict[bytes, dict[str, Any]] = {}
        base = self._read_parquet(columns=["problem", "x", "f", "eval_seconds", "started_at",
                                           "finished_at"])
        if len(base):
            base = base[base["problem"] == problem]
            for x, f, sec, t0, t1 in zip(base["x"], base["f"], base["eval_seconds"],
                                         base["started_at"], base["finished_at"], strict=True):
                cache[point_key(x)] = {"f": float(f), "eval_seconds": float(sec),
                                       "started_at": _unix(t0), "finished_at": _unix(t1)}
        folder = self.out / "cache" / safe_name(problem)
        if folder.is_dir():
            for path in sorted(folder.glob("*.jsonl")):
                try:
                    entries = read_jsonl(path, torn_tail_ok=True)
                except FileNotFoundError:
                    continue  # consolidated meanwhile: its entries are in the parquet
                for e in entries:
                    cache[point_key(e["x"])] = e
        return cache


def _with_list_points(frame: pd.DataFrame) -> pd.DataFrame:
    """Parquet gives points back as arrays; the store's rows hold lists of floats."""
    if len(frame):
        frame = frame.copy()
        frame["x"] = [list(map(float, x)) for x in frame["x"]]
    return frame


def _unix(value: Any) -> float:
    if isinstance(value, pd.Timestamp):
        return value.timestamp()
    return float(value)


def _span(indices: list[Any]) -> str:
    if not indices:
        return "none"
    return f"{indices[0]}..{indices[-1]} ({len(indices)} rows)"


def rows_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Store rows (dicts with EVALUATION_COLUMNS) as a typed DataFrame."""
    frame = pd.DataFrame(rows).reindex(columns=list(EVALUATION_COLUMNS))
    for column in _TIME_COLUMNS:
        frame[column] = pd.to_datetime(frame[column].astype(float), unit="s", utc=True)
    return frame.astype({
        "seed": "int64", "optimizer_seed": "int64", "eval_index": "int64",
        "batch_index": "int64", "batch_size": "int64", "f": "float64", "failed": "bool",
        "eval_seconds": "float64", "optimizer_seconds": "float64", "cached": "bool",
    })


def describe_difference(stored: dict[str, Any], requested: dict[str, Any]) -> str:
    """The first fields in which two configurations differ, for the refusal message."""
    def same(a: Any, b: Any) -> bool:
        return json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True,
                                                                        default=str)

    order = ["problems", "optimizers", "budgets", "seeds", "master_seed", "batch_size",
             "options"]
    keys = order + sorted((set(stored) | set(requested)) - set(order))
    parts = []
    for key in keys:
        a, b = stored.get(key), requested.get(key)
        if same(a, b):
            continue
        if key == "problem_configurations":
            changed = sorted(n for n in set(a or {}) & set(b or {}) if not same(a[n], b[n]))
            if changed:
                parts.append("configuration of " + ", ".join(changed) + " changed (e.g. a "
                             "recalibrated preset)")
        else:
            parts.append(f"{key}: stored {_short(a)}, requested {_short(b)}")
    return "; ".join(parts[:3]) or "fingerprints differ"


def _short(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."
