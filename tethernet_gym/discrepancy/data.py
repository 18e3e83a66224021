"""Measured data in: the CSV and JSON sidecar formats of docs/interfaces.md, validated on load.

A data set is ``run.csv`` plus ``run.json`` (same stem). Two experiments:

tensile     columns ``time_s, elongation_m, force_N``; sidecar ``experiment``, ``band``
            (``L0_m, LN_m, n_stitches, a, Ks_N_per_m, Cs_Ns_per_m``), ``pull_speed_m_per_s``,
            optional ``noise_std: {"force_N": ..}`` and ``sample_rate_hz``.
deployment  columns ``time_s, p1_x_m, p1_y_m, p1_z_m, ..., p4_z_m`` (pilot masses, o-xyz frame
            of the paper, time since launch); sidecar ``experiment``, ``preset``, ``design``,
            optional ``overrides``, ``noise_std: {"position_m": ..}`` and ``frame_rate_hz``.

Both sidecars may carry ``notes`` (free text). Every problem is a :class:`DataError` naming
the file, and the column and row where there is one (rows are counted as in a spreadsheet:
the header is row 1, the first sample row 2). Gaps in time (dropped video frames, lost
load-cell samples) are allowed; repeated or decreasing time stamps are not.
"""

from __future__ import annotations

from pathlib import Path

from tethernet_gym.discrepancy.data_format import (
    DEPLOYMENT_COLUMNS,
    EXPERIMENTS,
    MIN_SAMPLES,
    TENSILE_COLUMNS,
    read_sidecar,
    read_table,
)
from tethernet_gym.discrepancy.deployment_data import DeploymentData, deployment_data
from tethernet_gym.discrepancy.errors import DataError
from tethernet_gym.discrepancy.limits import decimation
from tethernet_gym.discrepancy.tensile_data import TensileData, tensile_data

__all__ = [
    "DEPLOYMENT_COLUMNS",
    "EXPERIMENTS",
    "MIN_SAMPLES",
    "TENSILE_COLUMNS",
    "DeploymentData",
    "TensileData",
    "load",
    "sidecar_path_for",
]


def sidecar_path_for(csv_path: str | Path) -> Path:
    return Path(csv_path).with_suffix(".json")


def load(csv_path: str | Path) -> TensileData | DeploymentData:
    """Read and validate ``csv_path`` and its sidecar; the experiment comes from the sidecar."""
    csv_path = Path(csv_path)
    side_path = sidecar_path_for(csv_path)
    if not csv_path.is_file():
        raise DataError(f"{csv_path}: no such file")
    sidecar = read_sidecar(side_path, csv_path)
    experiment = sidecar["experiment"]
    columns = TENSILE_COLUMNS if experiment == "tensile" else DEPLOYMENT_COLUMNS
    frame = read_table(csv_path, columns, experiment)
    k = decimation(experiment, len(frame))
    if k > 1:  # a long record: every k-th sample (limits.py says what that costs)
        n_read = len(frame)
        frame = frame.iloc[::k].reset_index(drop=True)
    make = tensile_data if experiment == "tensile" else deployment_data
    data = make(csv_path, side_path, sidecar, frame)
    if k > 1:
        data.decimation = {
            "factor": k,
            "samples_read": n_read,
            "samples_used": len(frame),
            "cost": f"every {k}th sample used: standard errors about {k**0.5:.2g} times "
            f"larger, disagreements shorter than {k} samples may be missed",
        }
    return data
