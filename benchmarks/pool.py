"""Where runs execute: the one worker-pool set-up (local processes or a Dask cluster).

Local workers are fresh ``spawn`` processes, each given ``cores // K`` threads for the
simulator, and each watching its runner: when the runner dies (even by SIGKILL, which runs no
clean-up) the worker's parent changes, and the worker exits within half a second instead of
writing on into a directory whose lock is gone. Dask workers belong to their cluster, not to
the runner; a run there stops at its next batch when the directory's lock no longer names the
runner that started it (``benchmarks.execute``).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import threading
import time
from typing import Any

_THREAD_VARS = ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _watch_parent(parent: int) -> None:
    while True:
        if os.getppid() != parent:
            os._exit(1)  # the runner is gone: stop at once, write nothing more
        time.sleep(0.5)


def worker_init(threads: int, parent: int) -> None:
    """Initializer of a local worker: thread limits (set before numba or a BLAS is imported,
    so they take effect) and the watch on the runner process ``parent``."""
    for var in _THREAD_VARS:
        os.environ[var] = str(threads)
    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(
        target=_watch_parent, args=(parent,), daemon=True, name="tethernet-bench-parent-watch"
    ).start()


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes set up as ``worker_init`` says."""
    import multiprocessing

    threads = max(1, (os.cpu_count() or 1) // workers)
    return cf.ProcessPoolExecutor(
        max_workers=workers,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=worker_init,
        initargs=(threads, os.getpid()),
    )


def dask_client(address: str) -> Any:
    try:
        from distributed import Client
    except ImportError:
        raise ValueError(
            "dask-scheduler: dask.distributed is not installed (pip install 'tethernet-gym[dask]')"
        ) from None
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        text = str(exc).splitlines()[0] if str(exc) else ""
        raise ValueError(
            f"dask-scheduler: cannot connect to {address!r} ({type(exc).__name__}: {text})"
        ) from None


class DaskExecutor(cf.Executor):
    """``client.get_executor()`` with a shutdown that leaves the client to its owner."""

    def __init__(self, client: Any) -> None:
        self._inner = client.get_executor(pure=False)

    def submit(self, fn, /, *args, **kwargs):  # noqa: ANN001 - Executor's signature
        return self._inner.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._inner.shutdown(wait=False)
