"""Many deployments of one net in parallel, each by the single-run kernel (same bits)."""

from __future__ import annotations

from numba import njit, prange

from tethernet_gym.kernels_deploy import run_deployment
from tethernet_gym.kernels_layout import Launch, Record


@njit(cache=True, error_model="numpy", parallel=True)
def run_batch(net, launches, records):
    """``run_deployment`` for every run r of a batch: ``launches`` and ``records`` hold the
    runs' arrays stacked on axis 0 (a ``Launch`` and a ``Record`` of (R, ...) arrays).

    Runs share the net (masses, threads, bands' node pairs, the split into slow and fast
    elements) and differ in their initial state, stitch properties, drag, external field and
    parameters.
    """
    for r in prange(launches.pos.shape[0]):
        run_deployment(net, _launch_of(launches, r), _record_of(records, r))


@njit(cache=True, error_model="numpy", inline="always")
def _launch_of(g, r):
    # numba cannot iterate over a tuple of mixed arrays (Python's ``run_of`` does)
    return Launch(
        g.pos[r],
        g.vel[r],
        g.drag_factor[r],
        g.s_rest[r],
        g.s_break[r],
        g.s_k[r],
        g.s_c[r],
        g.params[r],
        g.field_matrix[r],
        g.field_accel[r],
    )


@njit(cache=True, error_model="numpy", inline="always")
def _record_of(g, r):
    return Record(g.samples[r], g.snap_pos[r], g.snap_tension[r], g.snap_broken[r], g.summary[r])
