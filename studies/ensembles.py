"""Start-noise ensembles of one design, the peak force by phase, and the local-optimality check.

The deployment is chaotic, so every number the chen2019 v2 studies quote is an ensemble mean
over seeded 0.1 mm start noise (common random numbers: member m of every ensemble uses seed
``seed0 + m``). The rebound window is the kernel's (``max_tension_phase``): it opens when the
pilots' mean radial speed first falls below half its launch value, the pulse that stops and
throws back the pilots. Its largest force is read here from the time series (the peak tension
since the previous sample), with the distance where it came.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

import tethernet_gym as tg
from studies.paper_values import FITTED_METRICS
from tethernet_gym import kernels as K
from tethernet_gym.simulation import simulate_launches

#: The calibration's metrics and the fraction of broken stitches.
METRIC_KEYS = (*FITTED_METRICS, "broken_fraction")


def phase_peaks(samples: np.ndarray) -> dict:
    """Largest thread tension before and in the rebound window, and where it occurred."""
    radial = samples[:, K.C_PILOT_VR]
    slow = np.flatnonzero(radial < 0.5 * radial[0])
    start = int(slow[0]) if slow.size else len(samples)
    tension = samples[:, K.C_MAX_TENSION]
    out = {"opening_peak": float(tension[:start].max()) if start else 0.0}
    if start < len(samples):
        j = start + int(np.argmax(tension[start:]))
        out["rebound_peak"] = float(tension[j])
        out["rebound_peak_distance"] = float(samples[j, K.C_DISTANCE])
    else:
        out["rebound_peak"] = 0.0
        out["rebound_peak_distance"] = math.nan
    out["peak_phase"] = "rebound" if out["rebound_peak"] >= out["opening_peak"] else "opening"
    out["released_energy"] = float(samples[-1, K.C_RELEASED])
    out["dissipated_energy"] = float(samples[-1, K.C_DISSIPATED])
    return out


def ensemble(
    cfg: tg.NetConfig,
    design: Sequence[float],
    members: int,
    seed0: int = 1,
    noise: float = 1e-4,
) -> list[dict]:
    """Metrics (with the phase peaks) of ``members`` noisy starts of ``design`` on ``cfg``."""
    configs = [
        cfg.replace(start_noise=noise, seed=seed0 + m, snapshot_interval=0.0)
        for m in range(members)
    ]
    runs = simulate_launches([np.asarray(design, dtype=float)] * members, configs)
    rows = []
    for run in runs:
        row = {k: run.metrics[k] for k in METRIC_KEYS}
        for k in ("max_tension_phase", "corner_w_max"):  # from the engine, when present
            if k in run.metrics:
                row[k] = run.metrics[k]
        row.update(phase_peaks(run.samples))
        if "max_tension_phase" in row:  # the kernel's phase, launch and opening apart
            row["peak_phase"] = row["max_tension_phase"]
        rows.append(row)
    return rows


def summary(rows: list[dict]) -> dict:
    """Mean, sample standard deviation and standard error of every numeric metric."""
    out: dict = {"members": len(rows)}
    for key, value in rows[0].items():
        if isinstance(value, (bool, str)):
            continue
        vals = np.array([r[key] for r in rows], dtype=float)
        n = int(np.isfinite(vals).sum())
        mean = float(np.nanmean(vals)) if n else math.nan
        sd = float(np.nanstd(vals, ddof=1)) if n > 1 else math.nan
        out[key] = {"mean": mean, "sd": sd, "se": sd / math.sqrt(n) if n > 1 else math.nan}
    phases = [r["peak_phase"] for r in rows]
    out["peak_phase"] = max(set(phases), key=phases.count)
    return out


def single_moves(design: Sequence[float], step: float = 1.0, upper: float = 10.0):
    """The designs one coordinate move of ``step`` away (clipped to [0, upper])."""
    x = np.asarray(design, dtype=float)
    for i in range(len(x)):
        for sign in (-1.0, 1.0):
            y = x.copy()
            y[i] = min(max(y[i] + sign * step, 0.0), upper)
            if y[i] != x[i]:
                yield i, sign, y


def local_optimality(
    cfg: tg.NetConfig,
    design: Sequence[float],
    members: int,
    seed0: int = 1,
    centre: list[dict] | None = None,
) -> dict:
    """Does any single-coordinate move of one stiffness unit raise the mean de?

    Each move is compared with the design on the same seeds; z is the difference of the means
    over its standard error (the two ensembles' standard errors in quadrature: chaos makes
    the members of the two ensembles practically independent). The design passes when no
    move has z > 2.
    """
    centre = centre if centre is not None else ensemble(cfg, design, members, seed0)
    de0 = np.array([r["de"] for r in centre])
    moves = []
    for i, sign, y in single_moves(design):
        de = np.array([r["de"] for r in ensemble(cfg, y, members, seed0)])
        se = math.hypot(de0.std(ddof=1), de.std(ddof=1)) / math.sqrt(members)
        diff = float(de.mean() - de0.mean())
        moves.append(
            {
                "coordinate": i,
                "step": sign,
                "design": y.tolist(),
                "de_mean": float(de.mean()),
                "de_sd": float(de.std(ddof=1)),
                "difference": diff,
                "z": diff / se if se > 0 else math.inf * np.sign(diff),
            }
        )
    worst = max(moves, key=lambda m: m["z"])
    return {
        "design": list(map(float, design)),
        "de_mean": float(de0.mean()),
        "de_sd": float(de0.std(ddof=1)),
        "members": members,
        "moves": moves,
        "largest_z": worst["z"],
        "best_move": worst,
        "locally_optimal": bool(worst["z"] <= 2.0),
    }
