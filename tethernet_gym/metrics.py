"""Performance indices of a deployment, paper section V.A.

Expanded area ratio, eq. (12):  w = St / S0, with St the area of the polygon through the four
    pilot masses (neighbour to neighbour, projected on the xy plane, normal to the deployment
    axis oz) and S0 = side_length**2 the net's own area. Evaluated every time step in the
    kernel.
Effective working distance:  de = db - da, where da is the forward distance at which w first
    rises above ``w_open`` (0.6, the paper's "industrial requirement") and db the distance at
    which it next falls below it; both are interpolated linearly within the time step. The
    forward distance is the z coordinate of the centre of mass of the tethered-net: knots,
    threads and pilot masses, the 1.85 kg "tethered-net" of the paper
    (``distance_reference="system"``). Without external forces it moves at the constant speed
    the launch gives it, so flight distance is time times that speed, as on the distance axes
    of Figs. 19-25. ``"net"`` follows the knots and threads alone, ``"pilots"`` the pilots.
    A net still open when the run stops at ``t_max`` gets de = distance at the end - da, a
    lower bound, flagged by ``de_censored``. A diverged run has de = NaN and says so.

This module turns the kernel's summary vector and time series into the metrics dict that
``Deployment.metrics`` holds.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from tethernet_gym import kernels as K

if TYPE_CHECKING:  # pandas costs 0.4 s to import; only the time-series frame needs it
    import pandas as pd

END_REASONS = {
    K.END_W_BELOW: "w_below_end",
    K.END_T_MAX: "t_max",
    K.END_DIVERGED: "diverged",
}

TIMESERIES_COLUMNS = {
    K.C_T: "t",
    K.C_DISTANCE: "distance",
    K.C_W: "w",
    K.C_MAX_TENSION: "max_tension",
    K.C_PILOT_VXY: "pilot_vxy",
    K.C_PILOT_VZ: "pilot_vz",
    K.C_PILOT_VR: "pilot_vr",
    K.C_KINETIC: "kinetic_energy",
    K.C_ELASTIC: "elastic_energy",
    K.C_DISSIPATED: "dissipated_energy",
    K.C_RELEASED: "released_energy",
    K.C_EXTERNAL_WORK: "external_work",
    K.C_BROKEN: "broken_fraction",
    K.C_CORNER_W: "corner_w",
}

#: The phases of a deployment that ``max_tension_phase`` names (see :func:`tension_phase`).
PHASES = ("launch", "opening", "rebound")


def timeseries_frame(samples: np.ndarray) -> pd.DataFrame:
    """The sampled kernel output as a DataFrame with named columns."""
    import pandas as pd  # noqa: PLC0415

    return pd.DataFrame({name: samples[:, col] for col, name in TIMESERIES_COLUMNS.items()})


def tension_phase(summary: np.ndarray) -> str:
    """The phase of the deployment in which the largest thread tension came.

    From the run's own events: ``"rebound"`` from the first time the pilots' mean radial
    (outward) speed falls below half its launch value on, the pulse that stops the pilots
    and throws them back (the mesh alone slows them gradually: about 14.1 -> 10.5 m/s over
    the first 0.85 s of chen2019, the stopping pulse takes the rest within 0.1 s);
    ``"opening"`` before that, once w has first reached ``w_open``; ``"launch"`` before
    both: the lines coming taut out of the stowed state (the launch snap).
    """
    t = summary[K.S_MAX_TENSION_TIME]
    t_rebound = summary[K.S_REBOUND_START_TIME]
    if not math.isnan(t_rebound) and t >= t_rebound:
        return "rebound"
    if summary[K.S_OPENED] > 0 and t >= summary[K.S_OPEN_TIME]:
        return "opening"
    return "launch"


def deployment_metrics(summary: np.ndarray, samples: np.ndarray) -> dict:
    """The metrics dict of docs/interfaces.md (SI units) from one run's summary and samples."""
    end_code = int(summary[K.S_END_CODE])
    diverged = end_code == K.END_DIVERGED
    opened = summary[K.S_OPENED] > 0
    closed = summary[K.S_CLOSED] > 0
    distance_end = float(summary[K.S_DISTANCE_END])
    if diverged:
        de = math.nan
    elif not opened:
        de = 0.0
    elif closed:
        de = float(summary[K.S_CLOSE_DISTANCE] - summary[K.S_OPEN_DISTANCE])
    else:
        de = distance_end - float(summary[K.S_OPEN_DISTANCE])
    return {
        "de": de,
        "w_max": float(summary[K.S_W_MAX]),
        "flight_distance": distance_end,
        "max_tension": float(summary[K.S_MAX_TENSION]),
        "max_tension_distance": float(summary[K.S_MAX_TENSION_DISTANCE]),
        "t_end": float(summary[K.S_T_END]),
        "steps": int(summary[K.S_STEPS]),
        "end_reason": END_REASONS.get(end_code, "t_max"),
        "diverged": bool(diverged),
        "de_censored": bool(opened and not closed and not diverged),
        "open_distance": float(summary[K.S_OPEN_DISTANCE]) if opened else math.nan,
        "close_distance": float(summary[K.S_CLOSE_DISTANCE]) if closed else math.nan,
        "open_time": float(summary[K.S_OPEN_TIME]) if opened else math.nan,
        "close_time": float(summary[K.S_CLOSE_TIME]) if closed else math.nan,
        "w_max_distance": float(summary[K.S_W_MAX_DISTANCE]),
        "max_tension_time": float(summary[K.S_MAX_TENSION_TIME]),
        "max_tension_phase": tension_phase(summary),
        "corner_w_max": float(summary[K.S_CORNER_W_MAX]),
        "rebound_start_time": float(summary[K.S_REBOUND_START_TIME]),
        "initial_pilot_vxy": float(summary[K.S_INITIAL_VXY]),
        "rebound_pilot_vxy": float(summary[K.S_REBOUND_VXY]),
        "final_pilot_vz": float(summary[K.S_FINAL_VZ]),
        "broken_fraction": float(samples[-1, K.C_BROKEN]),
    }
