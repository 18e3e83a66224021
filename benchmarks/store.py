"""The evaluation store of a benchmark directory: every paid-for evaluation kept, exactly once.

Layout of ``DIR``::

    config.json                 what was asked for (problems with their configuration,
                                optimisers, budgets, seeds, batch sizes, ...) and its
                                fingerprint; extended when the benchmark grows
    runs/RUN_ID.json            marker of a finished run (sealed with a checksum); kept
    segments/RUN_ID.jsonl       the run's journal: one line per evaluation, appended and
                                fsync'ed after every batch; kept once the run is finished, it
                                is what ``evaluations.parquet`` is rebuilt from
    cache/PROBLEM/RUN_ID.jsonl  every evaluation of a run in progress, appended and fsync'ed
                                as soon as the objective returns (the evaluation cache)
    heldout/*.jsonl             held-out scores of points (``benchmarks.heldout``)
    evaluations.parquet         every row of every consolidated run (EVALUATION_COLUMNS), with
                                parquet page checksums verified on every read: a fast index,
                                rebuilt from the journals whenever it is missing or damaged
    evaluations.parquet.sha256  the SHA-256 of the whole parquet file (footer included)
    runs.csv                    one row per finished run (RUN_COLUMNS), an export of the markers

Crash safety. Nothing is rewritten in place: lines are appended and fsync'ed
(``benchmarks.journal``, a CRC-32 on every line), whole files are written to a temporary file,
fsync'ed and renamed over (``tethernet_gym.io``). A run is finished only when its marker exists.

Resuming. A finished run is never run again. An unfinished run restarts from scratch: its
journal is emptied and refilled; the optimisers are deterministic given their seed, so it asks
the same points again, and the cache answers those already paid for without calling the
objective. A killed run loses at most the evaluations in flight.

Cache. Keyed on (problem, configuration, point): the configuration is fixed per problem name by
the fingerprint, a problem's evaluations live under its name, a point is the exact bytes of its
float64 coordinates.

Damage. Every file is checked as it is read (JSON, the journals' line checksums, the markers'
seals, the parquet's page checksums); a damaged file raises ``StoreError`` naming it and
nothing is deleted. A damaged ``evaluations.parquet`` is recovered by ``repair`` (which
``tethernet-bench run`` calls itself and ``tethernet-bench repair DIR`` runs): the damaged file
is kept as ``evaluations.parquet.damaged`` and a new one built from the journals.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.journal import (
    RunWriter,
    StoreError,
    check_seal,
    open_for_append,
    read_jsonl,
)
from tethernet_gym.io import (
    write_bytes_atomic,
    write_csv_atomic,
    write_json_atomic,
    write_text_atomic,
)

FORMAT = "tethernet-bench/2"

#: Columns of ``evaluations.parquet``, in order.
#: ``run_id`` problem__optimizer[__qQ]__seedNNN; ``seed`` the seed index 0..N-1 and
#: ``optimizer_seed`` the seed passed to the optimiser (derived from the master seed);
#: ``track_batch_size`` the batch track (points per ask asked of every optimiser; 0 = each
#: optimiser's own default); ``eval_index`` and ``batch_index`` (the ask/tell round) as in
#: ``optimizers.HISTORY_COLUMNS``; ``batch_size`` the points in that round; ``x`` the point;
#: ``f`` the value minimised; ``failed`` f not finite; ``recommended_x`` the optimiser's
#: ``recommend()`` after the row's round was told; ``eval_seconds`` the evaluation's wall time
#: where it ran (a cache hit: the time it took when it was paid for); ``optimizer_seconds`` the
#: optimiser's time for the round split over its rows; ``origin`` as in the history; ``cached``
#: True when the value came from the cache; ``started_at``, ``finished_at`` (UTC) when the
#: evaluation ran, ``written_at`` when its row was stored; ``package_version`` of the writer.
EVALUATION_COLUMNS: tuple[str, ...] = (
    "run_id", "problem", "optimizer", "seed", "optimizer_seed", "track_batch_size",
    "eval_index", "batch_index", "batch_size", "x", "f", "failed", "recommended_x",
    "eval_seconds", "optimizer_seconds", "origin", "cached", "started_at", "finished_at",
    "written_at", "package_version",
)

#: Columns of ``runs.csv`` (and keys of a run's marker).
RUN_COLUMNS: tuple[str, ...] = (
    "run_id", "problem", "optimizer", "seed", "optimizer_seed", "track_batch_size", "budget",
    "n_evals", "n_failed", "best_f", "best_x", "recommended_x", "recommended_f", "cache_hits",
    "eval_seconds", "optimizer_seconds", "compile_seconds", "heldout_seconds", "wall_seconds",
    "message", "finished_at", "host", "package_version", "code_hash",
)

_TIME_COLUMNS = ("started_at", "finished_at", "written_at")
_DEFAULTS = {"track_batch_size": 0, "recommended_x": None}


class _Vanished(StoreError):
    """A finished run's journal is gone."""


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


__all__ = ["EVALUATION_COLUMNS", "RUN_COLUMNS", "Store", "StoreError", "load_finished",
           "read_jsonl", "write_bytes_atomic", "write_csv_atomic", "write_json_atomic",
           "write_text_atomic"]
_open_for_append = open_for_append  # the tests' name for it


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


def _digest_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def write_parquet_checked(frame: pd.DataFrame, path: Path) -> Path:
    """``frame`` as parquet with page checksums, and the SHA-256 of the whole file in
    ``PATH.sha256`` (which covers the footer: column names, types, offsets). The digest file
    first accepts the old and the new file, then only the new one, so that a crash between
    the two renames leaves a pair that still verifies."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    buffer = io.BytesIO()
    pq.write_table(pa.Table.from_pandas(frame, preserve_index=False), buffer,
                   write_page_checksum=True)
    data = buffer.getvalue()
    new = hashlib.sha256(data).hexdigest()
    old = hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else ""
    write_text_atomic(_digest_path(path), f"{new}\n{old}\n" if old else f"{new}\n")
    write_bytes_atomic(path, data)
    return write_text_atomic(_digest_path(path), f"{new}\n")


def verify_digest(path: Path) -> None:
    """``ValueError`` when ``path`` does not match its ``.sha256`` file (if it has one)."""
    digest = _digest_path(path)
    if not digest.exists():
        return
    accepted = set(digest.read_text().split())
    if hashlib.sha256(path.read_bytes()).hexdigest() not in accepted:
        raise ValueError(f"its SHA-256 differs from {digest.name}")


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

    def write_config(self, payload: dict[str, Any], package_version: str,
                     **info: Any) -> str:
        digest = fingerprint(payload)
        stored = self.read_config() or {}
        write_json_atomic(self.config_path, {
            "format": FORMAT, "fingerprint": digest, "config": payload,
            "package_version": package_version, **info,
            "created_at": stored.get("created_at", pd.Timestamp.now(tz="UTC").isoformat())})
        return digest

    def initialize(self, payload: dict[str, Any], package_version: str, **info: Any) -> str:
        """Create ``config.json`` for ``payload``, or check that the one there matches
        exactly (``StoreError`` naming the first difference). ``benchmarks.growth`` extends a
        stored configuration instead."""
        digest = fingerprint(payload)
        stored = self.read_config()
        if stored is None:
            if self.out.exists() and any(self._store_files()):
                raise StoreError(f"out: {self.out} holds benchmark files but no config.json; "
                                 "nothing was changed; choose another --out")
            return self.write_config(payload, package_version, **info)
        if stored.get("fingerprint") != digest:
            raise StoreError(f"out: {self.out} holds results of a different configuration "
                             f"({describe_difference(stored.get('config', {}), payload)}); "
                             "nothing was changed; choose another --out")
        return digest

    def _store_files(self) -> Iterator[Path]:
        for name in ("evaluations.parquet", "runs.csv", "runs", "segments", "cache",
                     "summary.csv", "heldout"):
            path = self.out / name
            if path.exists():
                yield path

    @contextlib.contextmanager
    def lock(self) -> Iterator[str]:
        """Hold ``DIR/.lock`` while running: a second ``run`` on the same directory is refused
        (the lock goes with the process, also when it is killed; a clean exit removes the
        file). Yields the text written into it, which names this runner uniquely."""
        import fcntl

        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / ".lock"
        fh = open(path, "a+")  # noqa: SIM115 - held for the context
        held = False
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                owner = fh.read().strip() or "another process"
                raise StoreError(f"out: {self.out} is in use by another tethernet-bench run "
                                 f"({owner}); wait for it or choose another --out") from None
            held = True
            token = f"pid {os.getpid()} since {time.time():.6f}"
            fh.seek(0)
            fh.truncate()
            fh.write(token)
            fh.flush()
            os.fsync(fh.fileno())
            yield token
        finally:
            if held:  # removed while still held: no other process can be holding it
                with contextlib.suppress(FileNotFoundError):
                    path.unlink()
            fh.close()

    # -- runs ---------------------------------------------------------------------------------
    def markers(self) -> dict[str, dict[str, Any]]:
        """Markers of every finished run, by run id (each checked against its seal)."""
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
                continue
            except (ValueError, UnicodeDecodeError) as exc:
                raise StoreError(f"{path}: corrupt run marker ({exc}); nothing was changed; "
                                 "delete it to run that run again") from None
            out[path.stem] = check_seal(marker, path)
        return out

    def legacy_runs(self) -> pd.DataFrame:
        """Rows of ``runs.csv`` (the only record of runs consolidated by the first format)."""
        if not self.runs_path.exists():
            return pd.DataFrame(columns=list(RUN_COLUMNS))
        try:
            frame = pd.read_csv(self.runs_path)
            missing = [c for c in ("run_id", "n_evals") if c not in frame.columns]
            if missing:
                raise ValueError(f"missing columns {missing}")
        except (ValueError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise StoreError(f"{self.runs_path}: corrupt ({exc}); nothing was changed; run "
                             f"`tethernet-bench repair {self.out}` (or rerun the same `run` "
                             "command) to rebuild it from the run markers") from None
        return frame

    def finished_run_ids(self) -> set[str]:
        return set(self.legacy_runs()["run_id"].astype(str)) | set(self.markers())

    def runs(self) -> pd.DataFrame:
        """One row per finished run, RUN_COLUMNS."""
        markers = self.markers()
        legacy = self.legacy_runs()
        legacy = legacy[~legacy["run_id"].astype(str).isin(set(markers))]
        frames = [f for f in (legacy, pd.DataFrame(list(markers.values()))) if len(f)]
        frame = pd.concat(frames, ignore_index=True) if frames else legacy
        frame = frame.reindex(columns=list(RUN_COLUMNS))
        return frame.sort_values("run_id", ignore_index=True)

    def begin_run(self, run_id: str, problem: str) -> RunWriter:
        return RunWriter(self.segment_path(run_id), self.journal_path(problem, run_id),
                         self.marker_path(run_id))

    def running_rows(self, run_ids: list[str], since: float = 0.0) -> int:
        """Rows written so far by the journals of ``run_ids`` modified after ``since``."""
        total = 0
        for run_id in run_ids:
            path = self.segment_path(run_id)
            with contextlib.suppress(OSError):
                if path.stat().st_mtime >= since:
                    total += path.read_bytes().count(b"\n")
        return total

    # -- evaluations --------------------------------------------------------------------------
    def _read_parquet(self, columns: list[str] | None = None) -> pd.DataFrame:
        import pyarrow.parquet as pq

        if not self.parquet_path.exists():
            return pd.DataFrame(columns=list(EVALUATION_COLUMNS))
        try:
            verify_digest(self.parquet_path)
            table = pq.read_table(self.parquet_path, page_checksum_verification=True)
            frame = table.to_pandas()
        except Exception as exc:  # noqa: BLE001 - pyarrow raises many kinds for a bad file
            raise StoreError(f"{self.parquet_path}: damaged ({type(exc).__name__}: "
                             f"{str(exc).splitlines()[0] if str(exc) else ''}); it was left "
                             f"untouched; {self._repair_advice()}") from None
        for column, default in _DEFAULTS.items():
            if column not in frame.columns:
                frame[column] = [default] * len(frame)
        return frame[columns] if columns else frame

    def _repair_advice(self) -> str:
        if self.legacy_only_runs():
            return ("this directory was written by the first store format, which kept no "
                    "journal of consolidated runs: restore the file from a backup")
        return (f"run `tethernet-bench repair {self.out}` (or rerun the same `run` command) "
                "to rebuild it from the run journals in segments/")

    def legacy_only_runs(self) -> set[str]:
        """Finished runs with neither a marker nor a journal (first-format consolidation)."""
        legacy = set(self.legacy_runs()["run_id"].astype(str))
        return {r for r in legacy - set(self.markers()) if not self.segment_path(r).exists()}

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
        """Every evaluation of every finished run, EVALUATION_COLUMNS, sorted by run and
        evaluation. ``StoreError`` naming a damaged file."""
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
        """Fold finished runs into ``evaluations.parquet`` and ``runs.csv``; delete their
        cache journals (their rows are in the run journals, which stay). Returns the number
        of runs folded in. Safe to interrupt at any point."""
        base = _with_list_points(self._read_parquet())
        markers = self.markers()
        have = set(base["run_id"].astype(str)) if len(base) else set()
        new = [self._segment_frame(run_id, m) for run_id, m in markers.items()
               if run_id not in have]
        if new:
            frame = pd.concat(([base] if len(base) else []) + new, ignore_index=True)
            frame = frame.sort_values(["run_id", "eval_index"], ignore_index=True)
            write_parquet_checked(frame.reindex(columns=list(EVALUATION_COLUMNS)),
                                  self.parquet_path)
            have |= set(frame["run_id"].astype(str))
        runs = self.runs()
        listed = set(self.legacy_runs()["run_id"].astype(str))
        if set(markers) - listed:
            write_csv_atomic(runs, self.runs_path)
        for run_id, marker in markers.items():
            if run_id in have:
                with contextlib.suppress(FileNotFoundError):
                    self.journal_path(marker["problem"], run_id).unlink()
        for folder in (*self._cache_folders(), self.out / "cache"):
            with contextlib.suppress(OSError):
                folder.rmdir()  # only when empty
        return len(new)

    def repair(self) -> str | None:
        """Rebuild a damaged ``runs.csv`` from the markers and a missing or damaged
        ``evaluations.parquet`` from the run journals (each damaged file is kept with the
        suffix ``.damaged``). Returns what was done, or None when the files were sound.
        ``StoreError`` when the journals cannot rebuild them (first-format runs)."""
        notes = []
        try:
            self.legacy_runs()
        except StoreError:
            markers = self.markers()
            try:
                held = set(self._read_parquet(["run_id"])["run_id"].astype(str))
            except StoreError:
                held = set()
            if held - set(markers) or not markers:
                raise StoreError(f"{self.runs_path}: damaged, and runs it lists have no marker "
                                 "(first store format); restore the file from a backup; "
                                 "nothing was changed") from None
            os.replace(self.runs_path, self._damaged(self.runs_path))
            notes.append(f"{self.runs_path.name} was damaged (kept as "
                         f"{self.runs_path.name}.damaged); rebuilt from the run markers")
        try:
            self._read_parquet(["run_id"])
        except StoreError:
            lost = self.legacy_only_runs()
            if lost:
                raise StoreError(f"{self.parquet_path}: damaged, and {len(lost)} of its runs "
                                 "have no journal (first store format); restore the file from "
                                 "a backup; nothing was changed") from None
            os.replace(self.parquet_path, self._damaged(self.parquet_path))
            with contextlib.suppress(FileNotFoundError):
                _digest_path(self.parquet_path).unlink()
            notes.append(f"{self.parquet_path.name} was damaged (kept as "
                         f"{self.parquet_path.name}.damaged); rebuilt from the run journals")
        if not notes:
            return None
        self.consolidate()
        return "; ".join(notes)

    @staticmethod
    def _damaged(path: Path) -> Path:
        return path.with_name(path.name + ".damaged")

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
        base = self._read_parquet(["problem", "x", "f", "eval_seconds", "started_at",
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
        for column in ("x", "recommended_x"):
            if column in frame.columns:
                frame[column] = [None if x is None else list(map(float, x))
                                 for x in frame[column]]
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
    for column, default in _DEFAULTS.items():
        if rows and frame[column].isna().all():
            frame[column] = [default] * len(frame)
    for column in _TIME_COLUMNS:
        frame[column] = pd.to_datetime(frame[column].astype(float), unit="s", utc=True)
    return frame.astype({
        "seed": "int64", "optimizer_seed": "int64", "track_batch_size": "int64",
        "eval_index": "int64", "batch_index": "int64", "batch_size": "int64", "f": "float64",
        "failed": "bool", "eval_seconds": "float64", "optimizer_seconds": "float64",
        "cached": "bool",
    })


def describe_difference(stored: dict[str, Any], requested: dict[str, Any]) -> str:
    """The first fields in which two configurations differ, for the refusal message."""
    def same(a: Any, b: Any) -> bool:
        return json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True,
                                                                        default=str)

    order = ["problems", "optimizers", "budgets", "seeds", "master_seed", "batch_sizes",
             "options", "heldout"]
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
