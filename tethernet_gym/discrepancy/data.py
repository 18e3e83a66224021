"""Measured data in: the CSV and JSON sidecar formats of INTERFACES.md, validated on load.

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

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.discrepancy.errors import DataError

TENSILE_COLUMNS = ("time_s", "elongation_m", "force_N")
DEPLOYMENT_COLUMNS = ("time_s",) + tuple(
    f"p{i}_{axis}_m" for i in range(1, 5) for axis in ("x", "y", "z")
)
EXPERIMENTS = ("tensile", "deployment")

#: Fewest samples a data set may have: below these no noise estimate or window test means much.
MIN_SAMPLES = {"tensile": 50, "deployment": 12}

_SIDECAR_KEYS = {
    "tensile": {"experiment", "band", "pull_speed_m_per_s", "noise_std", "sample_rate_hz", "notes"},
    "deployment": {
        "experiment",
        "preset",
        "design",
        "overrides",
        "noise_std",
        "frame_rate_hz",
        "notes",
    },
}
_BAND_KEYS = ("L0_m", "LN_m", "n_stitches", "a", "Ks_N_per_m", "Cs_Ns_per_m")
_NOISE_KEY = {"tensile": "force_N", "deployment": "position_m"}
_UNIT_WORDS = {"s": "seconds", "m": "metres", "N": "newtons"}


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
    experiment: str = field(default="tensile", init=False)

    @property
    def n_samples(self) -> int:
        return int(self.time_s.shape[0])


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
    experiment: str = field(default="deployment", init=False)

    @property
    def n_samples(self) -> int:
        return int(self.time_s.shape[0])

    def channels(self) -> np.ndarray:
        """The 12 position channels as (n_frames, 12), in CSV column order."""
        return self.positions.reshape(self.n_samples, 12)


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
    if experiment == "tensile":
        return _tensile(csv_path, side_path, sidecar, frame)
    return _deployment(csv_path, side_path, sidecar, frame)


# -- the sidecar -------------------------------------------------------------------------------
def read_sidecar(side_path: Path, csv_path: Path) -> dict:
    if not side_path.is_file():
        raise DataError(
            f"{side_path}: sidecar not found (every data CSV needs a JSON sidecar of the same "
            f"stem beside it, here for {csv_path.name})"
        )
    try:
        sidecar = json.loads(side_path.read_text())
    except json.JSONDecodeError as exc:
        raise DataError(f"{side_path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    if not isinstance(sidecar, dict):
        raise DataError(f"{side_path}: must hold one JSON object")
    experiment = sidecar.get("experiment")
    if experiment not in EXPERIMENTS:
        raise DataError(
            f"{side_path}: experiment={experiment!r}: must be one of {', '.join(EXPERIMENTS)}"
        )
    unknown = sorted(set(sidecar) - _SIDECAR_KEYS[experiment])
    if unknown:
        raise DataError(
            f"{side_path}: unknown key {unknown[0]!r} for a {experiment} sidecar; known keys: "
            f"{', '.join(sorted(_SIDECAR_KEYS[experiment]))}"
        )
    noise = sidecar.get("noise_std")
    if noise is not None:
        key = _NOISE_KEY[experiment]
        if not isinstance(noise, dict):
            raise DataError(f'{side_path}: noise_std must be an object like {{"{key}": 0.1}}')
        bad = sorted(set(noise) - {key})
        if bad:
            raise DataError(
                f"{side_path}: noise_std.{bad[0]}: unknown channel; a {experiment} sidecar "
                f"gives noise_std.{key}"
            )
        if key in noise:
            _positive(noise[key], side_path, f"noise_std.{key}")
    return sidecar


def _positive(value: Any, path: Path, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DataError(f"{path}: {key}={value!r}: must be a number")
    if not math.isfinite(value) or value <= 0:
        raise DataError(f"{path}: {key}={value!r}: must be finite and positive")
    return float(value)


# -- the CSV -----------------------------------------------------------------------------------
def read_table(path: Path, columns: tuple[str, ...], experiment: str) -> pd.DataFrame:
    """The CSV as floats with exactly ``columns``; errors name the column and the row."""
    try:
        raw = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except pd.errors.EmptyDataError:
        raise DataError(f"{path}: empty file (expected the header {','.join(columns)})") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: not a readable CSV file ({str(exc).strip()})") from None
    raw.columns = [str(c).strip() for c in raw.columns]
    _check_columns(path, list(raw.columns), columns, experiment)
    out = {}
    for col in columns:
        text = raw[col].str.strip()
        values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            i = int(bad[0])
            cell = text.iloc[i]
            what = "empty" if cell == "" else ("NaN" if cell.lower() == "nan" else repr(cell))
            more = f" (and {bad.size - 1} more rows)" if bad.size > 1 else ""
            raise DataError(
                f"{path}: column {col}, row {i + 2}: value {what} is not a finite number{more}"
            )
        out[col] = values
    frame = pd.DataFrame(out)
    n_min = MIN_SAMPLES[experiment]
    if len(frame) < n_min:
        raise DataError(
            f"{path}: {len(frame)} samples; a {experiment} data set needs at least {n_min}"
        )
    _check_time(path, frame["time_s"].to_numpy())
    return frame


def _check_columns(path: Path, got: list[str], want: tuple[str, ...], experiment: str) -> None:
    dup = sorted({c for c in got if got.count(c) > 1})
    if dup:
        raise DataError(f"{path}: column {dup[0]} appears more than once")
    missing = [c for c in want if c not in got]
    extra = [c for c in got if c not in want]
    for m in missing:
        stem = m.rsplit("_", 1)[0]
        for e in extra:
            if e.rsplit("_", 1)[0] == stem:
                unit = m.rsplit("_", 1)[1]
                raise DataError(
                    f"{path}: column {e} has the wrong unit: the {experiment} format wants {m} "
                    f"({_UNIT_WORDS.get(unit, unit)}); convert the values and rename the column"
                )
    if missing:
        raise DataError(
            f"{path}: missing column {missing[0]}; a {experiment} CSV has the columns "
            f"{', '.join(want)}"
        )
    if extra:
        raise DataError(
            f"{path}: unexpected column {extra[0]}; a {experiment} CSV has exactly the columns "
            f"{', '.join(want)}"
        )


def _check_time(path: Path, t: np.ndarray) -> None:
    d = np.diff(t)
    same = np.flatnonzero(d == 0)
    if same.size:
        i = int(same[0])
        raise DataError(
            f"{path}: column time_s, row {i + 3}: duplicate time stamp {t[i + 1]!r} (row {i + 2} "
            f"has the same)"
        )
    back = np.flatnonzero(d < 0)
    if back.size:
        i = int(back[0])
        raise DataError(
            f"{path}: column time_s, row {i + 3}: time goes backwards ({t[i + 1]!r} after "
            f"{t[i]!r}); samples must be in increasing time order"
        )
    if t[0] < 0:
        raise DataError(f"{path}: column time_s, row 2: {t[0]!r}: time must be >= 0")


def _check_rate(path: Path, side: Path, t: np.ndarray, rate: float, key: str) -> None:
    """Time stamps on the grid of the sidecar's rate, gaps (dropped samples) allowed."""
    frames = (t - t[0]) * rate
    off = np.abs(frames - np.round(frames))
    bad = np.flatnonzero(off > 0.1)
    if bad.size:
        i = int(bad[0])
        raise DataError(
            f"{path}: column time_s, row {i + 2}: {t[i]!r} s is {off[i]:.2f} of a sample off the "
            f"{rate:g} Hz grid that {side.name} gives as {key}; the sidecar disagrees with the CSV"
        )


# -- tensile -----------------------------------------------------------------------------------
def _tensile(path: Path, side: Path, sidecar: dict, frame: pd.DataFrame) -> TensileData:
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
        for factor, what in ((1e-3, "time_s in milliseconds"), (1e3, "elongation_m in mm")):
            if 0.8 <= ratio * factor <= 1.25 or 0.8 <= ratio / factor <= 1.25:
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


# -- deployment --------------------------------------------------------------------------------
def _deployment(path: Path, side: Path, sidecar: dict, frame: pd.DataFrame) -> DeploymentData:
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
