"""What the deployment kernel records besides the time series: a stored net shape."""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def store_snapshot(k, pos, tension, s_broken, snap_pos, snap_tension, snap_broken):
    """Store the positions, tensions and broken-stitch counts per band as snapshot k."""
    snap_pos[k] = pos
    snap_tension[k] = tension
    for b in range(s_broken.shape[0]):
        count = 0
        for j in range(s_broken.shape[1]):
            if s_broken[b, j]:
                count += 1
        snap_broken[k, b] = count
