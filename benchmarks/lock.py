"""The lock of a benchmark directory: one runner at a time."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from pathlib import Path

from benchmarks.journal import StoreError


@contextlib.contextmanager
def directory_lock(out: Path) -> Iterator[str]:
    """Hold ``DIR/.lock`` while running: a second ``run`` on the same directory is refused
    (the lock goes with the process, also when it is killed; a clean exit removes the
    file). Yields the text written into it, which names this runner uniquely."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    path = out / ".lock"
    fh = open(path, "a+")  # noqa: SIM115 - held for the context
    held = False
    try:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            owner = fh.read().strip() or "another process"
            raise StoreError(
                f"out: {out} is in use by another tethernet-bench run "
                f"({owner}); wait for it or choose another --out"
            ) from None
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
