"""Layout of what the kernels exchange with Python: the groups of arrays, and the index of
each entry of the parameter, sample and summary arrays.

Plain Python, no numba: :mod:`tethernet_gym.simulation` builds the groups and fills the
parameter vector by these names, and :mod:`tethernet_gym.metrics` reads the samples and the
summary by them. The groups are named tuples, which numba passes to a compiled entry point as
one argument each, so that no caller spells out twenty-six arrays; the kernel takes them apart
once per run (reading a field costs numba a reference count, too dear inside the time loop).
``run_deployment`` unpacks them by position: keep the fields' order, or change it there too.
"""

from typing import NamedTuple

import numpy as np


class Net(NamedTuple):
    """The net, shared by every run of a batch. Elements are ordered slow first (the plan's
    ``P_N_SLOW`` of them); ``fast_nodes`` are the nodes of the fast elements, ``slow_nodes``
    all others."""

    mass: np.ndarray  # (n_nodes,) kg
    e_nodes: np.ndarray  # (n_elements, 2) node pair of each thread segment
    e_rest: np.ndarray  # rest length (m)
    e_k: np.ndarray  # stiffness (N/m)
    e_c: np.ndarray  # damping (N s/m)
    fast_nodes: np.ndarray
    slow_nodes: np.ndarray
    b_nodes: np.ndarray  # (n_bands, 2) node pair of each band
    pilots: np.ndarray  # the pilots' nodes, in order round the net
    corners: np.ndarray  # the net's corner knots, in order
    dist_weight: np.ndarray  # m_i / their total mass over the nodes the distance follows


class Launch(NamedTuple):
    """One run: its state (integrated in place) and what may differ between the runs of a
    batch. Stitch arrays are (n_bands, N_xi), each band's rest lengths ascending."""

    pos: np.ndarray  # (n_nodes, 3)
    vel: np.ndarray  # (n_nodes, 3)
    drag_factor: np.ndarray  # (n_nodes,) rho Cd A / 2
    s_rest: np.ndarray
    s_break: np.ndarray
    s_k: np.ndarray
    s_c: np.ndarray
    params: np.ndarray  # (N_PARAMS,)
    field_matrix: np.ndarray  # (3, 3) the tidal matrix T of eq. (8)
    field_accel: np.ndarray  # (3,) the uniform acceleration g of eq. (8)


class Record(NamedTuple):
    """What one run writes: ``samples`` (room for ``P_MAX_STEPS / P_SAMPLE_EVERY + 2`` rows of
    ``N_COLUMNS``), the snapshots (may have zero rows) and the summary (``N_SUMMARY``)."""

    samples: np.ndarray
    snap_pos: np.ndarray  # (S, n_nodes, 3)
    snap_tension: np.ndarray  # (S, n_elements)
    snap_broken: np.ndarray  # (S, n_bands) int64
    summary: np.ndarray


def run_of(group, r):
    """Run ``r`` of a batch's group (``Launch`` or ``Record`` of arrays with runs on axis 0)."""
    return type(group)(*(a[r] for a in group))


# --- the scalar parameter vector ----------------------------------------------------------
P_DT = 0  # the outer time step (s)
P_MAX_STEPS = 1
P_SAMPLE_EVERY = 2
P_SNAPSHOT_EVERY = 3
P_NET_AREA = 4
P_W_OPEN = 5
P_W_END = 6
P_W_ARM = 7
P_SPEED_LIMIT = 8
P_HAS_DRAG = 9
P_HAS_FIELD = 10
P_FIELD_EVERY = 11  # outer steps over which the external field is held
P_SUBSTEPS = 12  # inner steps per outer step for the fast elements
P_N_SLOW = 13  # elements [0, n_slow) are stepped at dt, the rest at dt / substeps
P_PREDICTOR = 14  # 1: damping sees the predicted v(n + 1); 0: the half-step velocity
P_LOCATE_ONSETS = 15  # 1: a damper's onset inside the step is weighted (kernels_forces)
N_PARAMS = 16

# --- columns of the sampled time series ---------------------------------------------------
C_T = 0
C_DISTANCE = 1
C_W = 2
C_MAX_TENSION = 3  # peak thread tension since the previous sample
C_PILOT_VXY = 4
C_PILOT_VZ = 5
C_PILOT_VR = 6  # radial (outwards) component of the pilots' xy velocity
C_KINETIC = 7
C_ELASTIC = 8
C_DISSIPATED = 9
C_RELEASED = 10  # elastic energy of stitches at the moment they broke
C_EXTERNAL_WORK = 11
C_BROKEN = 12  # fraction of stitches broken
C_CORNER_W = 13  # area ratio of the polygon through the net's four corner knots
N_COLUMNS = 14

# --- summary of one run -------------------------------------------------------------------
S_OPEN_DISTANCE = 0  # d_a
S_CLOSE_DISTANCE = 1  # d_b
S_OPEN_TIME = 2
S_CLOSE_TIME = 3
S_OPENED = 4
S_CLOSED = 5
S_W_MAX = 6
S_W_MAX_DISTANCE = 7
S_MAX_TENSION = 8
S_MAX_TENSION_DISTANCE = 9
S_MAX_TENSION_TIME = 10
S_T_END = 11
S_STEPS = 12
S_END_CODE = 13
S_N_SAMPLES = 14
S_N_SNAPSHOTS = 15
S_DISTANCE_END = 16
S_CORNER_W_MAX = 17
S_REBOUND_START_TIME = 18  # pilots' mean radial speed first below half its launch value
S_INWARD_TIME = 19  # pilots' mean radial velocity first negative
S_REBOUND_VXY = 20  # largest mean pilot xy speed from S_INWARD_TIME on
S_INITIAL_VXY = 21
S_FINAL_VZ = 22
N_SUMMARY = 23

END_RUNNING = 0
END_W_BELOW = 1
END_T_MAX = 2
END_DIVERGED = 3
