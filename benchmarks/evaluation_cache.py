"""The evaluation cache of a benchmark directory: every stored evaluation of a problem by point.

Keyed on (problem, configuration, point): the configuration is fixed per problem name by the
directory's fingerprint, a problem's evaluations live under its name, a point is the exact
bytes of its float64 coordinates. A repeated point, in any run of the directory, skips the
objective.
"""

from __future__ import annotations

from typing import Any

from benchmarks.journal import StoreError, read_jsonl
from benchmarks.rows import point_key, safe_name, unix

#: A ``benchmarks.store.Store`` (not imported: the store calls this module).
Store = Any


def check_cache(store: Store) -> int:
    """Read every cache journal once (``StoreError`` naming a corrupt one); the number of
    cached evaluations not yet consolidated."""
    total = 0
    for folder in store.cache_folders():
        for path in sorted(folder.glob("*.jsonl")):
            entries = read_jsonl(path, torn_tail_ok=True)
            for number, entry in enumerate(entries, start=1):
                if not isinstance(entry.get("x"), list) or "f" not in entry:
                    raise StoreError(
                        f"{path}: line {number} is not a cache entry; the file was left untouched"
                    )
            total += len(entries)
    return total


def load_cache(store: Store, problem: str) -> dict[bytes, dict[str, Any]]:
    """Every stored evaluation of ``problem`` by point: {key: {f, eval_seconds, ...}}."""
    cache: dict[bytes, dict[str, Any]] = {}
    base = store.read_parquet(["problem", "x", "f", "eval_seconds", "started_at", "finished_at"])
    if len(base):
        base = base[base["problem"] == problem]
        for x, f, sec, t0, t1 in zip(
            base["x"],
            base["f"],
            base["eval_seconds"],
            base["started_at"],
            base["finished_at"],
            strict=True,
        ):
            cache[point_key(x)] = {
                "f": float(f),
                "eval_seconds": float(sec),
                "started_at": unix(t0),
                "finished_at": unix(t1),
            }
    folder = store.out / "cache" / safe_name(problem)
    if folder.is_dir():
        for path in sorted(folder.glob("*.jsonl")):
            try:
                entries = read_jsonl(path, torn_tail_ok=True)
            except FileNotFoundError:
                continue  # consolidated meanwhile: its entries are in the parquet
            for e in entries:
                cache[point_key(e["x"])] = e
    return cache
