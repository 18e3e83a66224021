"""Where model and data disagree: residual RMS, windows significantly above the noise, and
whether what is left looks white (Ljung-Box).

Window test. For each channel the standardised residual is scanned with windows of 1, 2, 4,
... samples (each size stepping by half its width). In a window the mean residual m has the
variance the noise gives it, sigma^2 / W, plus, for the deployment, the variance the chaotic
spread of the ensemble gives the same window mean (correlated over the window, so it does
not shrink with W). ``z = m / sd(m)`` is tested two-sided (against Student's t when part
of the variance comes from an ensemble of M runs, with Welch-Satterthwaite degrees of
freedom), and for the tensile test also the
sum of squares against chi^2_W (a misfit of either sign inside the window); the level is
Bonferroni-corrected over every window of every size and channel. A flagged window counts
only where no smaller flagged window lies inside it (so a disagreement is placed where it
is, not smeared over every larger window around it); flagged windows that overlap, or
that a gap short against them separates, are merged into one disagreement window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

#: Family-wise false-alarm level of the window scan (Bonferroni over all windows and channels).
WINDOW_ALPHA = 0.01


@dataclass(frozen=True)
class Window:
    channel: str
    start: float
    end: float
    peak_residual: float
    start_index: int
    end_index: int
    p_value: float

    def to_json(self) -> dict:
        return {
            "channel": self.channel,
            "start": self.start,
            "end": self.end,
            "peak_residual": self.peak_residual,
        }


def rms(r: np.ndarray) -> float:
    r = np.asarray(r, dtype=float)
    return float(np.sqrt(np.mean(r * r))) if r.size else float("nan")


def ljung_box(r: np.ndarray, lags: int | None = None) -> tuple[float, float, int]:
    """Ljung-Box Q over lags 1..h and its p-value against chi^2_h; h = min(20, n // 5)."""
    x = np.asarray(r, dtype=float)
    x = x - x.mean()
    n = x.size
    h = int(lags or max(1, min(20, n // 5)))
    denom = float(np.dot(x, x))
    if n < 3 or denom == 0.0:
        return 0.0, 1.0, h
    acf = np.array([np.dot(x[:-k], x[k:]) / denom for k in range(1, h + 1)])
    q = float(n * (n + 2) * np.sum(acf**2 / (n - np.arange(1, h + 1))))
    return q, float(stats.chi2.sf(q, h)), h


def _sizes(n: int) -> list[int]:
    out, w = [], 1
    while w <= n:
        out.append(w)
        w *= 2
    return out


def _starts(n: int, w: int) -> np.ndarray:
    step = max(1, w // 2)
    s = np.arange(0, n - w + 1, step)
    if s.size and s[-1] != n - w:
        s = np.append(s, n - w)
    return s


def count_tests(n: int, chi2_test: bool) -> int:
    return sum(_starts(n, w).size for w in _sizes(n)) * (2 if chi2_test else 1)


def scan(
    channel: str,
    x: np.ndarray,
    r: np.ndarray,
    sd: np.ndarray,
    *,
    chaos: np.ndarray | None = None,
    chi2_test: bool = False,
    n_tests: int,
    alpha: float = WINDOW_ALPHA,
) -> list[Window]:
    """Disagreement windows of one channel. ``x`` the abscissa (time), ``sd`` the noise sd per
    sample, ``chaos`` (M, n) deviations of an ensemble from its predictor."""
    n = r.size
    level = alpha / max(n_tests, 1)
    c_r = np.concatenate([[0.0], np.cumsum(r)])
    c_v = np.concatenate([[0.0], np.cumsum(sd * sd)])
    c_z2 = np.concatenate([[0.0], np.cumsum((r / sd) ** 2)])
    c_d = None
    if chaos is not None:
        c_d = np.concatenate([np.zeros((chaos.shape[0], 1)), np.cumsum(chaos, axis=1)], axis=1)
    flagged: list[tuple[int, int, float]] = []
    # finest scale first: a window is kept only where no smaller window was flagged, so a
    # disagreement is located where it is, not smeared over every larger window around it
    kept_smaller: list[tuple[int, int]] = []
    for w in _sizes(n):
        s = _starts(n, w)
        e = s + w
        mean = (c_r[e] - c_r[s]) / w
        var = (c_v[e] - c_v[s]) / (w * w)
        if c_d is None:
            p = 2.0 * stats.norm.sf(np.abs(mean) / np.sqrt(var))
        else:
            # the chaos part of the variance is estimated from M runs: Student's t with the
            # Welch-Satterthwaite degrees of freedom (the noise part is known exactly)
            v_chaos = np.mean(((c_d[:, e] - c_d[:, s]) / w) ** 2, axis=0)
            var = var + v_chaos
            dof = (c_d.shape[0] - 1) * var**2 / np.maximum(v_chaos**2, 1e-300)
            p = 2.0 * stats.t.sf(np.abs(mean) / np.sqrt(var), np.minimum(dof, 1e6))
        if chi2_test:
            p = np.minimum(p, stats.chi2.sf(c_z2[e] - c_z2[s], w))
        this_size = []
        for i in np.flatnonzero(p < level):
            a, b = int(s[i]), int(e[i]) - 1
            if any(a <= kb and ka <= b for ka, kb in kept_smaller):
                continue
            flagged.append((a, b, float(p[i])))
            this_size.append((a, b))
        kept_smaller += this_size
    if not flagged:
        return []
    flagged.sort()
    merged = []
    a, b, pmin = flagged[0]
    for s, e, p in flagged[1:]:
        # overlapping, touching, or split by a gap short against the pieces (fine windows
        # flag a disagreement piecewise where noise dips inside it)
        gap = s - b - 1
        if gap <= max(1, 0.5 * min(b - a + 1, e - s + 1)):
            b, pmin = max(b, e), min(pmin, p)
        else:
            merged.append((a, b, pmin))
            a, b, pmin = s, e, p
    merged.append((a, b, pmin))
    out = []
    for a, b, p in merged:
        seg = r[a : b + 1]
        k = int(np.argmax(np.abs(seg)))
        out.append(Window(channel, float(x[a]), float(x[b]), float(seg[k]), a, b, p))
    return out
