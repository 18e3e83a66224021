"""Consolidation and repair of a benchmark store: the parquet index and runs.csv are derived
from the run journals and markers, which are never deleted, so both can always be rebuilt."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks.journal import StoreError
from benchmarks.rows import EVALUATION_COLUMNS, digest_path, with_list_points, write_parquet_checked
from tethernet_gym.io import write_csv_atomic

#: A ``benchmarks.store.Store`` (not imported: the store calls this module).
Store = Any


def consolidate(store: Store) -> int:
    """Fold finished runs into ``evaluations.parquet`` and ``runs.csv``; delete their
    cache journals (their rows are in the run journals, which stay). Returns the number
    of runs folded in. Safe to interrupt at any point."""
    base = with_list_points(store.read_parquet())
    markers = store.markers()
    have = set(base["run_id"].astype(str)) if len(base) else set()
    new = [store.segment_frame(run_id, m) for run_id, m in markers.items() if run_id not in have]
    if new:
        frame = pd.concat(([base] if len(base) else []) + new, ignore_index=True)
        frame = frame.sort_values(["run_id", "eval_index"], ignore_index=True)
        write_parquet_checked(frame.reindex(columns=list(EVALUATION_COLUMNS)), store.parquet_path)
        have |= set(frame["run_id"].astype(str))
    runs = store.runs()
    listed = set(store.legacy_runs()["run_id"].astype(str))
    if set(markers) - listed:
        write_csv_atomic(runs, store.runs_path)
    for run_id, marker in markers.items():
        if run_id in have:
            with contextlib.suppress(FileNotFoundError):
                store.journal_path(marker["problem"], run_id).unlink()
    for folder in (*store.cache_folders(), store.out / "cache"):
        with contextlib.suppress(OSError):
            folder.rmdir()  # only when empty
    return len(new)


def repair(store: Store) -> str | None:
    """Rebuild a damaged ``runs.csv`` from the markers and a missing or damaged
    ``evaluations.parquet`` from the run journals (each damaged file is kept with the
    suffix ``.damaged``). Returns what was done, or None when the files were sound.
    ``StoreError`` when the journals cannot rebuild them (first-format runs)."""
    notes = []
    try:
        store.legacy_runs()
    except StoreError:
        markers = store.markers()
        try:
            held = set(store.read_parquet(["run_id"])["run_id"].astype(str))
        except StoreError:
            held = set()
        if held - set(markers) or not markers:
            raise StoreError(
                f"{store.runs_path}: damaged, and runs it lists have no marker "
                "(first store format); restore the file from a backup; "
                "nothing was changed"
            ) from None
        os.replace(store.runs_path, _damaged(store.runs_path))
        notes.append(
            f"{store.runs_path.name} was damaged (kept as "
            f"{store.runs_path.name}.damaged); rebuilt from the run markers"
        )
    try:
        store.read_parquet(["run_id"])
    except StoreError:
        lost = store.legacy_only_runs()
        if lost:
            raise StoreError(
                f"{store.parquet_path}: damaged, and {len(lost)} of its runs "
                "have no journal (first store format); restore the file from "
                "a backup; nothing was changed"
            ) from None
        os.replace(store.parquet_path, _damaged(store.parquet_path))
        with contextlib.suppress(FileNotFoundError):
            digest_path(store.parquet_path).unlink()
        notes.append(
            f"{store.parquet_path.name} was damaged (kept as "
            f"{store.parquet_path.name}.damaged); rebuilt from the run journals"
        )
    if not notes:
        return None
    store.consolidate()
    return "; ".join(notes)


def _damaged(path: Path) -> Path:
    return path.with_name(path.name + ".damaged")
