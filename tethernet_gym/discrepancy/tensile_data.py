"""The tensile test's data: the band length history imposed, the force measured."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.discrepancy.data_format import (
    _BAND_KEYS,
    _check_rate,
    _positive,
)
from tethernet_gym.discrepancy.errors import DataError

#: Largest band constants taken (beyond them the band law overflows or means nothing).
BAND_LIMITS = {
    "L0_m": 100.0,
    "LN_m": 100.0,
    "n_stitches": 10_000,
    "a": 1.0e3,
    "Ks_N_per_m": 1.0e9,
    "Cs_Ns_per_m": 1.0e9,
}


@dataclass(eq=False)
class TensileData:
    """A tensile test: the band length history imposed, the force measured."""

    path: Path
    sidecar_path: Path
    sidecar: dict
    time_s: np.ndarray
    elongation_m: np.ndarray
    force_N: np.ndarray
    config: Any  # tethernet_gym.tensile.TensileConfig
    noise_std: float | None
    decimation: dict | None = None  # when a long record was thinned (limits.py)
    experiment: str = field(default="tensile", init=False)

    @property
    def n_samples(self) -> int:
        return int(self.time_s.shape[0])


# -- tensile -----------------------------------------------------------------------------------
def tensile_data(path: Path, side: Path, sidecar: dict, frame: pd.DataFrame) -> TensileData:
    from tethernet_gym.config import ConfigError  # noqa: PLC0415
    from tethernet_gym.tensile import TensileConfig  # noqa: PLC0415

    band = sidecar.get("band")
    if not isinstance(band, dict):
        raise DataError(f"{side}: band: missing (an object with {', '.join(_BAND_KEYS)})")
    for key in _BAND_KEYS:
        if key not in band:
            raise DataError(
                f"{side}: band.{key}: missing (a tensile sidecar gives all of "
                f"{', '.join(_BAND_KEYS)})"
            )
    unknown = sorted(set(band) - set(_BAND_KEYS))
    if unknown:
        raise DataError(f"{side}: band.{unknown[0]}: unknown key; known: {', '.join(_BAND_KEYS)}")
    if "pull_speed_m_per_s" not in sidecar:
        raise DataError(f"{side}: pull_speed_m_per_s: missing")
    speed = _positive(sidecar["pull_speed_m_per_s"], side, "pull_speed_m_per_s")
    for key, most in BAND_LIMITS.items():
        v = band[key]
        if not isinstance(v, bool) and isinstance(v, (int, float)) and abs(v) > most:
            raise DataError(f"{side}: band.{key}={v:g}: beyond {most:g}, no band is like that")
    t = frame["time_s"].to_numpy()
    L = frame["elongation_m"].to_numpy()
    F = frame["force_N"].to_numpy()
    extra: dict[str, Any] = {}
    if "sample_rate_hz" in sidecar:
        rate = _positive(sidecar["sample_rate_hz"], side, "sample_rate_hz")
        _check_rate(path, side, t, rate, "sample_rate_hz")
        extra["sample_rate_hz"] = rate
    try:
        cfg = TensileConfig.from_sidecar(sidecar).replace(
            initial_length_m=max(float(L[0]), 0.0), final_length_m=float(L.max()), **extra
        )
    except ConfigError as exc:
        raise DataError(f"{side}: band: {exc}") from None
    if L.max() > 50.0 * cfg.LN_m:
        raise DataError(
            f"{path}: column elongation_m: values up to {L.max():g} against LN_m={cfg.LN_m:g} in "
            f"{side.name}; are they in millimetres? The format wants metres"
        )
    neg = np.flatnonzero(L < 0)
    if neg.size:
        raise DataError(
            f"{path}: column elongation_m, row {int(neg[0]) + 2}: {L[neg[0]]!r}: a band length "
            "cannot be negative"
        )
    if L.max() <= cfg.L0_m:
        raise DataError(
            f"{path}: column elongation_m never exceeds L0_m={cfg.L0_m:g} of {side.name} "
            f"(largest {L.max():g} m): the band was never loaded; the sidecar disagrees with "
            "the CSV"
        )
    # the crosshead runs at the pull speed: the median slope says whether the sidecar is right
    slope = float(np.median(np.diff(L) / np.diff(t)))
    if not 0.9 <= slope / speed <= 1.1:
        hint = ""
        ratio = slope / speed if speed else math.inf
        # time in ms makes the slope 1000 times smaller, lengths in mm 1000 times larger
        for factor, what in ((1e-3, "time_s in milliseconds"), (1e3, "elongation_m in mm")):
            if 0.8 <= ratio / factor <= 1.25:
                hint = f"; {what}?"
        raise DataError(
            f"{side}: pull_speed_m_per_s={speed:g}, but elongation_m in {path.name} rises at "
            f"{slope:.4g} m/s (median over the rows): the sidecar disagrees with the CSV{hint}"
        )
    noise = (sidecar.get("noise_std") or {}).get("force_N")
    return TensileData(
        path=path,
        sidecar_path=side,
        sidecar=sidecar,
        time_s=t,
        elongation_m=L,
        force_N=F,
        config=cfg,
        noise_std=None if noise is None else float(noise),
    )
