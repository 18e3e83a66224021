"""The rows of a benchmark store: columns, typed frames, keys, the checked parquet file."""

from __future__ import annotations

import hashlib
import io
import json
import re
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.io import write_bytes_atomic, write_text_atomic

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
    "run_id",
    "problem",
    "optimizer",
    "seed",
    "optimizer_seed",
    "track_batch_size",
    "eval_index",
    "batch_index",
    "batch_size",
    "x",
    "f",
    "failed",
    "recommended_x",
    "eval_seconds",
    "optimizer_seconds",
    "origin",
    "cached",
    "started_at",
    "finished_at",
    "written_at",
    "package_version",
)

#: Columns of ``runs.csv`` (and keys of a run's marker).
RUN_COLUMNS: tuple[str, ...] = (
    "run_id",
    "problem",
    "optimizer",
    "seed",
    "optimizer_seed",
    "track_batch_size",
    "budget",
    "n_evals",
    "n_failed",
    "best_f",
    "best_x",
    "recommended_x",
    "recommended_f",
    "cache_hits",
    "eval_seconds",
    "optimizer_seconds",
    "recommend_seconds",
    "compile_seconds",
    "heldout_seconds",
    "wall_seconds",
    "message",
    "finished_at",
    "host",
    "package_version",
    "code_hash",
    "numpy_simd",
)

_TIME_COLUMNS = ("started_at", "finished_at", "written_at")
_DEFAULTS = {"track_batch_size": 0, "recommended_x": None}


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


def digest_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def write_parquet_checked(frame: pd.DataFrame, path: Path) -> Path:
    """``frame`` as parquet with page checksums, and the SHA-256 of the whole file in
    ``PATH.sha256`` (which covers the footer: column names, types, offsets). The digest file
    first accepts the old and the new file, then only the new one, so that a crash between
    the two renames leaves a pair that still verifies."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    buffer = io.BytesIO()
    pq.write_table(
        pa.Table.from_pandas(frame, preserve_index=False), buffer, write_page_checksum=True
    )
    data = buffer.getvalue()
    new = hashlib.sha256(data).hexdigest()
    old = hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else ""
    write_text_atomic(digest_path(path), f"{new}\n{old}\n" if old else f"{new}\n")
    write_bytes_atomic(path, data)
    return write_text_atomic(digest_path(path), f"{new}\n")


def verify_digest(path: Path) -> None:
    """``ValueError`` when ``path`` does not match its ``.sha256`` file (if it has one)."""
    digest = digest_path(path)
    if not digest.exists():
        return
    accepted = set(digest.read_text().split())
    if hashlib.sha256(path.read_bytes()).hexdigest() not in accepted:
        raise ValueError(f"its SHA-256 differs from {digest.name}")


def with_list_points(frame: pd.DataFrame) -> pd.DataFrame:
    """Parquet gives points back as arrays; the store's rows hold lists of floats."""
    if len(frame):
        frame = frame.copy()
        for column in ("x", "recommended_x"):
            if column in frame.columns:
                frame[column] = [None if x is None else list(map(float, x)) for x in frame[column]]
    return frame


def unix(value: Any) -> float:
    if isinstance(value, pd.Timestamp):
        return value.timestamp()
    return float(value)


def span(indices: list[Any]) -> str:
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
    return frame.astype(
        {
            "seed": "int64",
            "optimizer_seed": "int64",
            "track_batch_size": "int64",
            "eval_index": "int64",
            "batch_index": "int64",
            "batch_size": "int64",
            "f": "float64",
            "failed": "bool",
            "eval_seconds": "float64",
            "optimizer_seconds": "float64",
            "cached": "bool",
        }
    )


def describe_difference(stored: dict[str, Any], requested: dict[str, Any]) -> str:
    """The first fields in which two configurations differ, for the refusal message."""

    def same(a: Any, b: Any) -> bool:
        return json.dumps(a, sort_keys=True, default=str) == json.dumps(
            b, sort_keys=True, default=str
        )

    order = [
        "problems",
        "optimizers",
        "budgets",
        "seeds",
        "master_seed",
        "batch_sizes",
        "options",
        "heldout",
    ]
    keys = order + sorted((set(stored) | set(requested)) - set(order))
    parts = []
    for key in keys:
        a, b = stored.get(key), requested.get(key)
        if same(a, b):
            continue
        if key == "problem_configurations":
            a, b = a or {}, b or {}
            changed = sorted(n for n in set(a) & set(b) if not same(a[n], b[n]))
            if changed:
                parts.append(
                    "configuration of " + ", ".join(changed) + " changed (e.g. a "
                    "recalibrated preset)"
                )
        else:
            parts.append(f"{key}: stored {_short(a)}, requested {_short(b)}")
    return "; ".join(parts[:3]) or "fingerprints differ"


def _short(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."
