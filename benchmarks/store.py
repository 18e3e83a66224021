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
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks import consolidation, evaluation_cache
from benchmarks.journal import RunWriter, StoreError, check_seal, open_for_append, read_jsonl
from benchmarks.lock import directory_lock
from benchmarks.rows import (
    _DEFAULTS,
    EVALUATION_COLUMNS,
    FORMAT,
    RUN_COLUMNS,
    describe_difference,
    fingerprint,
    point_key,
    rows_frame,
    safe_name,
    span,
    verify_digest,
    with_list_points,
)
from tethernet_gym.io import (
    write_bytes_atomic,
    write_csv_atomic,
    write_json_atomic,
    write_text_atomic,
)

__all__ = [
    "EVALUATION_COLUMNS",
    "RUN_COLUMNS",
    "fingerprint",
    "point_key",
    "safe_name",
    "rows_frame",
    "describe_difference",
    "FORMAT",
    "EVALUATION_COLUMNS",
    "RUN_COLUMNS",
    "Store",
    "StoreError",
    "load_finished",
    "read_jsonl",
    "write_bytes_atomic",
    "write_csv_atomic",
    "write_json_atomic",
    "write_text_atomic",
]
_open_for_append = open_for_append  # the tests' name for it


class _Vanished(StoreError):
    """A finished run's journal is gone."""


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
            raise StoreError(
                f"{self.config_path}: corrupt ({exc}); nothing was changed; "
                "restore it or choose another --out"
            ) from None
        return config

    def write_config(self, payload: dict[str, Any], package_version: str, **info: Any) -> str:
        digest = fingerprint(payload)
        stored = self.read_config() or {}
        write_json_atomic(
            self.config_path,
            {
                "format": FORMAT,
                "fingerprint": digest,
                "config": payload,
                "package_version": package_version,
                **info,
                "created_at": stored.get("created_at", pd.Timestamp.now(tz="UTC").isoformat()),
            },
        )
        return digest

    def initialize(self, payload: dict[str, Any], package_version: str, **info: Any) -> str:
        """Create ``config.json`` for ``payload``, or check that the one there matches
        exactly (``StoreError`` naming the first difference). ``benchmarks.growth`` extends a
        stored configuration instead."""
        digest = fingerprint(payload)
        stored = self.read_config()
        if stored is None:
            if self.out.exists() and any(self._store_files()):
                raise StoreError(
                    f"out: {self.out} holds benchmark files but no config.json; "
                    "nothing was changed; choose another --out"
                )
            return self.write_config(payload, package_version, **info)
        if stored.get("fingerprint") != digest:
            raise StoreError(
                f"out: {self.out} holds results of a different configuration "
                f"({describe_difference(stored.get('config', {}), payload)}); "
                "nothing was changed; choose another --out"
            )
        return digest

    def _store_files(self) -> Iterator[Path]:
        for name in (
            "evaluations.parquet",
            "runs.csv",
            "runs",
            "segments",
            "cache",
            "summary.csv",
            "heldout",
        ):
            path = self.out / name
            if path.exists():
                yield path

    def lock(self) -> contextlib.AbstractContextManager[str]:
        """Hold ``DIR/.lock`` while running (``benchmarks.lock``); yields its text."""
        self.out.mkdir(parents=True, exist_ok=True)
        return directory_lock(self.out)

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
                raise StoreError(
                    f"{path}: corrupt run marker ({exc}); nothing was changed; "
                    "delete it to run that run again"
                ) from None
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
            raise StoreError(
                f"{self.runs_path}: corrupt ({exc}); nothing was changed; run "
                f"`tethernet-bench repair {self.out}` (or rerun the same `run` "
                "command) to rebuild it from the run markers"
            ) from None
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
        return RunWriter(
            self.segment_path(run_id), self.journal_path(problem, run_id), self.marker_path(run_id)
        )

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
    def read_parquet(self, columns: list[str] | None = None) -> pd.DataFrame:
        import pyarrow.parquet as pq

        if not self.parquet_path.exists():
            return pd.DataFrame(columns=list(EVALUATION_COLUMNS))
        try:
            verify_digest(self.parquet_path)
            table = pq.read_table(self.parquet_path, page_checksum_verification=True)
            frame = table.to_pandas()
        except Exception as exc:  # noqa: BLE001 - pyarrow raises many kinds for a bad file
            raise StoreError(
                f"{self.parquet_path}: damaged ({type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''}); it was left "
                f"untouched; {self._repair_advice()}"
            ) from None
        for column, default in _DEFAULTS.items():
            if column not in frame.columns:
                frame[column] = [default] * len(frame)
        return frame[columns] if columns else frame

    def _repair_advice(self) -> str:
        if self.legacy_only_runs():
            return (
                "this directory was written by the first store format, which kept no "
                "journal of consolidated runs: restore the file from a backup"
            )
        return (
            f"run `tethernet-bench repair {self.out}` (or rerun the same `run` command) "
            "to rebuild it from the run journals in segments/"
        )

    def legacy_only_runs(self) -> set[str]:
        """Finished runs with neither a marker nor a journal (first-format consolidation)."""
        legacy = set(self.legacy_runs()["run_id"].astype(str))
        return {r for r in legacy - set(self.markers()) if not self.segment_path(r).exists()}

    def segment_frame(self, run_id: str, marker: dict[str, Any]) -> pd.DataFrame:
        path = self.segment_path(run_id)
        try:
            rows = read_jsonl(path, torn_tail_ok=False)
        except FileNotFoundError:
            raise _Vanished(
                f"{path}: missing for the finished run {run_id}; nothing was "
                f"changed; delete {self.marker_path(run_id)} to run it "
                "again"
            ) from None
        indices = [r.get("eval_index") for r in rows]
        if indices != list(range(int(marker["n_evals"]))):
            raise StoreError(
                f"{path}: holds evaluations {span(indices)} but the run finished "
                f"with {marker['n_evals']}; nothing was changed; delete "
                f"{self.marker_path(run_id)} to run it again"
            )
        return rows_frame(rows)

    def evaluations(self) -> pd.DataFrame:
        """Every evaluation of every finished run, EVALUATION_COLUMNS, sorted by run and
        evaluation. ``StoreError`` naming a damaged file."""
        base = with_list_points(self.read_parquet())
        have = set(base["run_id"].astype(str)) if len(base) else set()
        frames = [base] if len(base) else []
        for run_id, marker in self.markers().items():
            if run_id not in have:
                frames.append(self.segment_frame(run_id, marker))
        if not frames:
            return rows_frame([])
        frame = pd.concat(frames, ignore_index=True)
        return frame.sort_values(["run_id", "eval_index"], ignore_index=True)

    def consolidate(self) -> int:
        """Fold finished runs into the parquet and runs.csv (``benchmarks.consolidation``)."""
        return consolidation.consolidate(self)

    def repair(self) -> str | None:
        """Rebuild a damaged parquet or runs.csv from the journals and markers."""
        return consolidation.repair(self)

    def cache_folders(self) -> list[Path]:
        cache = self.out / "cache"
        return [p for p in cache.iterdir() if p.is_dir()] if cache.is_dir() else []

    # -- cache --------------------------------------------------------------------------------
    def check_cache(self) -> int:
        """Read every cache journal once (``StoreError`` naming a corrupt one)."""
        return evaluation_cache.check_cache(self)

    def load_cache(self, problem: str) -> dict[bytes, dict[str, Any]]:
        """Every stored evaluation of ``problem`` by point (``benchmarks.evaluation_cache``)."""
        return evaluation_cache.load_cache(self, problem)
