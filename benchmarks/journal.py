"""Append-only JSON-lines journals with a checksum on every line, and a run's writer.

A line is ``JSON<TAB>CRC32``: the CRC-32 (hex) of the JSON text. A reader recomputes it and
refuses a line whose bytes changed (``StoreError`` naming the file and line); lines written by
the first store format, without the checksum, are still read. A last line without its newline
is a write cut short by a crash: readers of a journal in progress drop it, writers cut it off
before appending. Every append is flushed and fsync'ed before the call returns.
"""

from __future__ import annotations

import json
import os
import zlib
from pathlib import Path
from typing import IO, Any

from tethernet_gym.io import fsync_dir, json_default, write_json_atomic


class StoreError(ValueError):
    """A benchmark directory that cannot be used as asked: a different configuration, a file
    that cannot be read or fails its checksum, or another run in progress. Nothing has been
    changed when it is raised."""


def _crc(data: bytes) -> str:
    return f"{zlib.crc32(data) & 0xFFFFFFFF:08x}"


def encode(records: list[dict[str, Any]]) -> bytes:
    out = []
    for record in records:
        text = json.dumps(record, default=json_default).encode()
        out.append(text + b"\t" + _crc(text).encode() + b"\n")
    return b"".join(out)


def read_jsonl(path: Path, *, torn_tail_ok: bool) -> list[dict[str, Any]]:
    """The records of a journal (module docstring); ``StoreError`` for a corrupt line, or a
    torn last line when not ``torn_tail_ok``."""
    data = Path(path).read_bytes()
    lines = data.split(b"\n")
    tail = lines.pop()  # b"" when the file ends with a newline
    if tail and not torn_tail_ok:
        raise StoreError(
            f"{path}: the last line is incomplete (file cut short); the file was left untouched"
        )
    records = []
    for number, line in enumerate(lines, start=1):
        text, tab, crc = line.rpartition(b"\t")
        if not tab:
            text = line
        elif _crc(text) != crc.decode(errors="replace"):
            raise StoreError(
                f"{path}: line {number} fails its checksum (the file is damaged); "
                "the file was left untouched"
            )
        try:
            record = json.loads(text)
            if not isinstance(record, dict):
                raise ValueError("not an object")
        except ValueError as exc:
            raise StoreError(
                f"{path}: line {number} is corrupt ({exc}); the file was left untouched"
            ) from None
        records.append(record)
    return records


def open_for_append(path: Path) -> IO[bytes]:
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


def append(fh: IO[bytes], records: list[dict[str, Any]]) -> None:
    fh.write(encode(records))
    fh.flush()
    os.fsync(fh.fileno())


def append_to(path: Path, records: list[dict[str, Any]]) -> None:
    """Open, append ``records`` and close."""
    if records:
        with open_for_append(path) as fh:
            append(fh, records)


def seal(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` with a ``checksum`` of its canonical JSON (markers are sealed)."""
    body = {k: v for k, v in record.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, default=json_default).encode()
    return {**body, "checksum": _crc(text)}


def check_seal(record: dict[str, Any], path: Path) -> dict[str, Any]:
    """``record`` if its checksum matches (or it has none: first format), else StoreError."""
    if "checksum" in record and seal(record)["checksum"] != record["checksum"]:
        raise StoreError(
            f"{path}: fails its checksum (the file is damaged); nothing was "
            f"changed; delete it to run that run again"
        )
    return record


class RunWriter:
    """Appends one run's paid-for evaluations (cache journal) and rows (the run's journal);
    ``finish`` writes its sealed marker.

    Opening it starts a fresh attempt: the run's journal is emptied (its rows will be written
    again, identical, by the deterministic re-run), the cache journal is kept and appended to.
    """

    def __init__(self, segment_path: Path, journal_path: Path, marker_path: Path) -> None:
        self.segment_path = segment_path
        self.marker_path = marker_path
        segment_path.parent.mkdir(parents=True, exist_ok=True)
        self._segment = open(segment_path, "wb")  # noqa: SIM115 - closed by finish/close
        fsync_dir(segment_path.parent)
        self._journal = open_for_append(journal_path)

    def record_evaluations(self, entries: list[dict[str, Any]]) -> None:
        """Append freshly paid-for evaluations (x, f, eval_seconds, started_at, finished_at)."""
        if entries:
            append(self._journal, entries)

    def record_rows(self, rows: list[dict[str, Any]]) -> None:
        """Append the store rows of one batch (EVALUATION_COLUMNS)."""
        if rows:
            append(self._segment, rows)

    def finish(self, marker: dict[str, Any]) -> None:
        self.close()
        write_json_atomic(self.marker_path, seal(marker))

    def close(self) -> None:
        for fh in (self._segment, self._journal):
            if not fh.closed:
                fh.close()
