"""The filmed deployment's data: the four pilot masses' positions frame by frame."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from tethernet_gym.discrepancy.data_format import DEPLOYMENT_COLUMNS, _check_rate, _positive
from tethernet_gym.discrepancy.errors import DataError
from tethernet_gym.discrepancy.limits import check_work


@dataclass(eq=False)
class DeploymentData:
    """A deployment filmed: pilot positions (n_frames, 4, 3) at ``time_s``."""

    path: Path
    sidecar_path: Path
    sidecar: dict
    time_s: np.ndarray
    positions: np.ndarray
    preset: str
    design: np.ndarray
    overrides: dict
    noise_std: float | None
    frame_rate_hz: float | None
    decimation: dict | None = None  # when a long record was thinned (limits.py)
    experiment: str = field(default="deployment", init=False)

    @property
    def n_samples(self) -> int:
        return int(self.time_s.shape[0])

    def channels(self) -> np.ndarray:
        """The 12 position channels as (n_frames, 12), in CSV column order."""
        return self.positions.reshape(self.n_samples, 12)


# -- deployment --------------------------------------------------------------------------------
def deployment_data(path: Path, side: Path, sidecar: dict, frame: pd.DataFrame) -> DeploymentData:
    from tethernet_gym.config import ConfigError  # noqa: PLC0415
    from tethernet_gym.presets import resolve_config  # noqa: PLC0415
    from tethernet_gym.simulation import validate_design  # noqa: PLC0415

    preset = sidecar.get("preset")
    if not isinstance(preset, str):
        raise DataError(f"{side}: preset: missing (a preset name such as 'chen2019')")
    overrides = sidecar.get("overrides") or {}
    if not isinstance(overrides, dict):
        raise DataError(f"{side}: overrides must be an object of configuration fields")
    overrides = {k: tuple(v) if isinstance(v, list) else v for k, v in overrides.items()}
    try:
        cfg = resolve_config(preset, overrides)
    except ConfigError as exc:
        where = "preset" if "preset" in str(exc) else "overrides"
        raise DataError(f"{side}: {where}: {exc}") from None
    if "design" not in sidecar:
        raise DataError(f"{side}: design: missing ({cfg.design_length} stitch stiffnesses)")
    try:
        design = validate_design(sidecar["design"], cfg)
    except ValueError as exc:
        raise DataError(f"{side}: {exc}") from None
    t = frame["time_s"].to_numpy()
    pos = frame[list(DEPLOYMENT_COLUMNS[1:])].to_numpy().reshape(len(frame), 4, 3)
    big = np.abs(pos).max()
    if big > 1e3:
        i, j = np.unravel_index(
            int(np.argmax(np.abs(pos).reshape(len(frame), 12))), (len(frame), 12)
        )
        value = pos.reshape(-1, 12)[i, j]
        raise DataError(
            f"{path}: column {DEPLOYMENT_COLUMNS[1 + j]}, row {i + 2}: {value:g} m from the "
            "launcher; are the positions in millimetres? The format wants metres"
        )
    rate = None
    if "frame_rate_hz" in sidecar:
        rate = _positive(sidecar["frame_rate_hz"], side, "frame_rate_hz")
        _check_rate(path, side, t, rate, "frame_rate_hz")
    if t[-1] > cfg.t_max:
        raise DataError(
            f"{path}: column time_s runs to {t[-1]:g} s, beyond the model's t_max={cfg.t_max:g} s "
            f"of {side.name}; the sidecar disagrees with the CSV"
        )
    try:  # the workflow simulates to the last frame, ensembles of runs
        check_work(cfg.replace(t_max=min(cfg.t_max, float(t[-1]) + 0.01)))
    except ValueError as exc:
        raise DataError(f"{side}: overrides: {exc}") from None
    _check_pilot_order(path, side, t, pos, cfg)
    noise = (sidecar.get("noise_std") or {}).get("position_m")
    return DeploymentData(
        path=path,
        sidecar_path=side,
        sidecar=sidecar,
        time_s=t,
        positions=pos,
        preset=preset,
        design=design,
        overrides=dict(overrides),
        noise_std=None if noise is None else float(noise),
        frame_rate_hz=rate,
    )


def _check_pilot_order(path: Path, side: Path, t: np.ndarray, pos: np.ndarray, cfg) -> None:
    """Pilot i of the CSV must fly out along the preset's pilot i: their azimuths about the
    centroid, in the first 0.15 s (long before any effect could turn them), must agree."""
    from tethernet_gym.simulation import net_topology  # noqa: PLC0415

    topo = net_topology(cfg)
    want = topo.flat_positions[topo.pilots, :2]
    want_az = np.degrees(np.arctan2(want[:, 1], want[:, 0]))
    early = np.flatnonzero((t > 0.02) & (t < 0.15))
    if early.size == 0:
        return
    rel = pos[early, :, :2] - pos[early, :, :2].mean(axis=1, keepdims=True)
    spread = np.linalg.norm(rel, axis=2)
    if np.median(spread) < 0.3:  # too close to the launcher to tell directions apart
        return
    az = np.degrees(np.arctan2(rel[..., 1].mean(axis=0), rel[..., 0].mean(axis=0)))
    for q in range(4):
        diff = (az[q] - want_az[q] + 180.0) % 360.0 - 180.0
        if abs(diff) > 30.0:
            raise DataError(
                f"{path}: columns p{q + 1}_x_m, p{q + 1}_y_m: pilot {q + 1} flies out toward "
                f"azimuth {az[q]:.0f} deg, the preset's pilot {q + 1} of {side.name} toward "
                f"{want_az[q]:.0f} deg: the pilot numbering or the frame of the CSV differs "
                "from the model's (o-xyz frame of the paper)"
            )
