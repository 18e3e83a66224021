"""The noise floor: given by the sidecar, or estimated from the data and said so.

The estimate needs no model: a smooth signal nearly cancels in k-th order differences of
consecutive, evenly spaced samples while white noise of standard deviation sigma leaves a
variance C(2k, k) sigma^2. A median first guess (1.4826 times the median absolute
difference) finds the few differences that straddle a kink or a jump (a stitch breaking, a
riser snapping taut); the standard deviation of the others is the estimate. Differences
across a gap (a dropped frame) are not used.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

#: Order of the differences: the band force is piecewise linear in time (order 2 cancels
#: it); pilot positions are smooth with jumps in acceleration (order 3 cancels a parabola).
DIFFERENCE_ORDER = {"tensile": 2, "deployment": 3}


@dataclass(frozen=True)
class NoiseFloor:
    sigma: float
    source: str  # "sidecar" or "estimated"
    method: str
    estimate: float  # the data's own estimate, also when the sidecar gives sigma
    #: relative variance of sigma^2 as used (0 when the sidecar gives it): what a goodness of
    #: fit test must allow for when sigma itself comes from the data
    rel_var: float = 0.0


def even_windows(t: np.ndarray, width: int, rel_tol: float = 0.02) -> np.ndarray:
    """Start indices i such that t[i .. i + width - 1] are evenly spaced (no gap inside)."""
    d = np.diff(t)
    if d.size == 0:
        return np.zeros(0, dtype=int)
    step = np.median(d)
    even = np.abs(d - step) <= rel_tol * step
    if width <= 1:
        return np.arange(t.size)
    run = np.convolve(even.astype(int), np.ones(width - 1, dtype=int), mode="valid")
    return np.flatnonzero(run == width - 1)


def _difference_coefficients(order: int) -> np.ndarray:
    return np.array([(-1) ** (order - j) * comb(order, j) for j in range(order + 1)], float)


def variance_inflation(order: int) -> float:
    """1 + 2 sum rho_k^2 of overlapping ``order``-th differences of white noise: how much less
    a sum of their squares is worth than as many independent squares."""
    c = _difference_coefficients(order)
    acov = np.correlate(c, c, mode="full")[c.size - 1 :]
    rho = acov[1:] / acov[0]
    return float(1.0 + 2.0 * np.sum(rho**2))


def difference_sigma(t: np.ndarray, y: np.ndarray, order: int) -> tuple[float, int]:
    """Sigma from ``order``-th differences of each column of ``y`` (n,) or (n, c).

    A median (robust) first guess, then the standard deviation of the differences within 4.5
    of those sigmas (efficient, and still blind to the few jumps)."""
    y2 = y.reshape(y.shape[0], -1)
    starts = even_windows(t, order + 1)
    if starts.size < 5:
        return float("nan"), 0
    coef = _difference_coefficients(order)
    diffs = sum(coef[j] * y2[starts + j] for j in range(order + 1)).ravel()
    scale = np.sqrt(comb(2 * order, order))
    mad = 1.4826 * np.median(np.abs(diffs - np.median(diffs)))
    keep = np.abs(diffs) <= 4.5 * mad
    if keep.sum() < 5 or mad == 0:
        return float(mad / scale), int(diffs.size)
    # the trimmed second moment of a normal within +-4.5 sd is 0.99966 of the full one
    sd = np.sqrt(np.mean(diffs[keep] ** 2) / 0.99966)
    return float(sd / scale), int(keep.sum())


def noise_floor(experiment: str, t: np.ndarray, y: np.ndarray, given: float | None) -> NoiseFloor:
    order = DIFFERENCE_ORDER[experiment]
    est, n = difference_sigma(t, y, order)
    method = (
        f"median absolute {order}th-order difference of consecutive samples "
        f"({n} differences), scaled to a standard deviation"
    )
    if given is not None:
        return NoiseFloor(float(given), "sidecar", "noise_std of the sidecar", est)
    if not np.isfinite(est) or est <= 0:
        raise ValueError(
            "noise_std: the sidecar gives none and the data cannot give an estimate (too few "
            "evenly spaced samples, or a noiseless signal); add noise_std to the sidecar"
        )
    rel_var = 2.0 * variance_inflation(order) / max(n, 1)
    return NoiseFloor(est, "estimated", method, est, rel_var)
