"""Many deployments of one net in parallel, each by the single-run kernel (same bits)."""

from __future__ import annotations

from numba import njit, prange

from tethernet_gym.kernels_deploy import run_deployment


@njit(cache=True, parallel=True)
def run_batch(
    pos,
    vel,
    mass,
    drag_factor,
    e_nodes,
    e_rest,
    e_k,
    e_c,
    fast_nodes,
    slow_nodes,
    b_nodes,
    s_rest,
    s_break,
    s_k,
    s_c,
    pilots,
    corners,
    dist_weight,
    params,
    field_matrix,
    field_accel,
    samples,
    snap_pos,
    snap_tension,
    snap_broken,
    summary,
):
    """``run_deployment`` for every run r of a batch; arrays indexed by run on axis 0.

    Runs share the net (masses, threads, bands' node pairs, the split into slow and fast
    elements) and differ in their initial state, stitch properties, drag, external field and
    parameters.
    """
    for r in prange(pos.shape[0]):
        run_deployment(
            pos[r],
            vel[r],
            mass,
            drag_factor[r],
            e_nodes,
            e_rest,
            e_k,
            e_c,
            fast_nodes,
            slow_nodes,
            b_nodes,
            s_rest[r],
            s_break[r],
            s_k[r],
            s_c[r],
            pilots,
            corners,
            dist_weight,
            params[r],
            field_matrix[r],
            field_accel[r],
            samples[r],
            snap_pos[r],
            snap_tension[r],
            snap_broken[r],
            summary[r],
        )
