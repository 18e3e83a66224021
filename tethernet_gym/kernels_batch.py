"""Many deployments of one net in parallel, each by the single-run kernel (same bits).

The runs of a batch differ in length (a design that stays open flies two or three times as
long as one that closes early), so they are handed out one at a time to a pool of threads,
each calling ``run_deployment``, which releases the GIL (``nogil=True``). A ``prange`` over
the runs gives each thread an equal block of them instead: the batch then waits for the
slowest block (64 designs on 2 cores: 1.58 times faster than 64 single calls, against 2 at
best). Numba's own remedy, a chunk size of one, either launches numba's thread pool from
Python (too early for a benchmark worker's ``NUMBA_NUM_THREADS``) or, set inside the
kernel, keeps it out of numba's on-disk cache. Threads also leave one compiled entry point
fewer for a clean clone.
"""

from __future__ import annotations

import concurrent.futures as cf

import numba

from tethernet_gym.kernels_deploy import run_deployment
from tethernet_gym.kernels_layout import Launch, Record, run_of


def batch_threads() -> int:
    """Threads for a batch: numba's thread count (``NUMBA_NUM_THREADS``, else the cores),
    read from numba's configuration, so that asking does not launch numba's own pool."""
    return max(1, int(numba.config.NUMBA_NUM_THREADS))


def run_batch(net, launches: Launch, records: Record, threads: int | None = None) -> None:
    """``run_deployment`` for every run r of a batch: ``launches`` and ``records`` hold the
    runs' arrays stacked on axis 0 (a ``Launch`` and a ``Record`` of (R, ...) arrays).

    Runs share the net (masses, threads, bands' node pairs, the split into slow and fast
    elements) and differ in their initial state, stitch properties, drag, external field and
    parameters. Each run writes only its own rows, so the order in which threads take them
    changes nothing.
    """
    runs = launches.pos.shape[0]
    workers = min(runs, batch_threads() if threads is None else threads)

    def one(r: int) -> None:
        run_deployment(net, run_of(launches, r), run_of(records, r))

    if workers <= 1:
        for r in range(runs):
            one(r)
        return
    with cf.ThreadPoolExecutor(max_workers=workers, thread_name_prefix="tethernet-batch") as pool:
        # list() re-raises the first exception of any run
        list(pool.map(one, range(runs)))
