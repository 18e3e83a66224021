"""The data formats both experiments share: columns, the sidecar, the CSV table, checks.

Every problem is a :class:`DataError` naming the file, and the column and row where there is
one (rows are counted as in a spreadsheet: the header is row 1, the first sample row 2).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym.discrepancy.errors import DataError
from tethernet_gym.discrepancy.limits import read_json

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


# -- the sidecar -------------------------------------------------------------------------------
def read_sidecar(side_path: Path, csv_path: Path) -> dict:
    if not side_path.is_file():
        raise DataError(
            f"{side_path}: sidecar not found (every data CSV needs a JSON sidecar of the same "
            f"stem beside it, here for {csv_path.name})"
        )
    sidecar = read_json(side_path, DataError, "sidecar")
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
        values = _parse_floats(text)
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


def _parse_floats(text: pd.Series) -> np.ndarray:
    """Each cell as the float it spells, correctly rounded; NaN where it spells none.

    Python's float() rounds correctly, so a file written with repr() reads back bit for bit;
    pandas' own parser (``to_numeric`` before pandas 2.2) can be one unit in the last place
    off, which moves a sample lying exactly on a stitch's rest length to the other side of
    the kink and changes the verdict."""
    try:
        return text.to_numpy(dtype=object).astype(float)
    except ValueError:  # a cell that is not a number: found below, by name and row
        values = np.array(pd.to_numeric(text, errors="coerce"), dtype=float)
        ok = np.isfinite(values)
        values[ok] = text[ok].to_numpy(dtype=object).astype(float)
        return values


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
