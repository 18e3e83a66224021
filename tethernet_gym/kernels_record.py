"""What the deployment kernel records: a row of the time series and a stored net shape."""

from __future__ import annotations

from numba import njit

from tethernet_gym import kernels_layout as L
from tethernet_gym.kernels_geometry import forward_distance, pilot_velocities


@njit(cache=True, inline="always")
def write_sample(
    row,
    pos,
    v_now,
    pilots,
    dist_weight,
    t,
    w,
    corner_w,
    interval_tension,
    ke,
    elastic,
    dissipated,
    released,
    external,
    broken,
):
    """Fill one row of the time series (columns of :mod:`.kernels_layout`)."""
    vxy, vz, vr = pilot_velocities(pos, v_now, pilots)
    row[L.C_T] = t
    row[L.C_DISTANCE] = forward_distance(pos, dist_weight)
    row[L.C_W] = w
    row[L.C_MAX_TENSION] = interval_tension
    row[L.C_PILOT_VXY] = vxy
    row[L.C_PILOT_VZ] = vz
    row[L.C_PILOT_VR] = vr
    row[L.C_KINETIC] = ke
    row[L.C_ELASTIC] = elastic
    row[L.C_DISSIPATED] = dissipated
    row[L.C_RELEASED] = released
    row[L.C_EXTERNAL_WORK] = external
    row[L.C_BROKEN] = broken
    row[L.C_CORNER_W] = corner_w


@njit(cache=True, inline="always")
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
