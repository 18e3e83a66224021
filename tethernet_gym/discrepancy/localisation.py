"""Where the disagreement lives when neither tier explains it: the ``unexplained`` block.

The residual of the nominal model (the corrections of both tiers did not explain the data,
so what is localised is how the data leave the model as given; for the deployment the
analysis window and the held-out rebound together) is read per channel:

channels  those with disagreement windows left, most significant first (the smallest
          window p-value); with no window left (only the overall chi^2 failed) the channels
          with the largest mean squared standardised residual;
window    from the first to the last flagged window of the reported channels (seconds);
shape     the best of five one-line explanations of the leading channel's residual r(t),
          each fitted by least squares on the standardised residual, chosen by
          BIC = SSE / sd^2 + k ln n:

          constant  r = c                           (a load cell offset, a fixed force)
          jump      r = c for t >= t0, else 0        (a marker swapped, a clamp let go)
          drift     r = b (t - t0) for t >= t0       (a growing drift)
          delay     r = -tau dy/dt                   (the data late by tau: a clock, a slack)
          gain      r = g y                          (a calibration factor: gain, scale)

          y the model's prediction of that channel; t0 is searched over the samples;
          when the best explains under a quarter of the residual's chi^2 the shape is
          "other" (none of these);
size      the fitted amplitude in the channel's unit (c, b per second, tau in s, g as a
          fraction) and the peak residual in the window.

The shapes are descriptions, not candidates: the model was not corrected with them, and a
residual can look like one of them for other reasons. They say where to look.
"""

from __future__ import annotations

import math

import numpy as np

SHAPES = ("constant", "jump", "drift", "delay", "gain")
#: Below this share of the residual's chi^2 explained, no shape is claimed ("other").
MIN_EXPLAINED = 0.25
#: Most channels listed in the block.
MAX_CHANNELS = 4


def _fit_shape(t, r, sd, y) -> dict:
    """The best shape for one channel (see the module docstring)."""
    n = r.size
    w = 1.0 / sd
    rw = r * w
    base_chi2 = float(rw @ rw)
    best: dict | None = None

    def consider(shape, cols, extra, k):
        nonlocal best
        A = cols * w[:, None]
        coef, *_ = np.linalg.lstsq(A, rw, rcond=None)
        chi2 = float(np.sum((rw - A @ coef) ** 2))
        bic = chi2 + k * math.log(max(n, 2))
        if best is None or bic < best["bic"]:
            best = {"shape": shape, "bic": bic, "chi2": chi2, "coef": float(coef[0]), **extra}
            best["curve"] = cols[:, 0] * coef[0]

    consider("constant", np.ones((n, 1)), {}, 1)
    dy = np.gradient(y, t) if n > 2 else np.zeros(n)
    if np.any(dy):
        consider("delay", -dy[:, None], {}, 1)
    if np.any(y):
        consider("gain", y[:, None], {}, 1)
    # t0 on a grid of at most 200 sample positions (the scan costs O(n) per position)
    for j in np.unique(np.linspace(1, n - 2, min(n - 2, 200)).astype(int)) if n > 3 else []:
        step = (t >= t[j]).astype(float)
        consider("jump", step[:, None], {"t0": float(t[j])}, 2)
        consider("drift", (step * (t - t[j]))[:, None], {"t0": float(t[j])}, 2)
    best["explained"] = 1.0 - best["chi2"] / base_chi2 if base_chi2 > 0 else 0.0
    if best["explained"] < MIN_EXPLAINED:
        best["shape"] = "other"
    return best


def _size(shape: dict, unit: str) -> dict:
    c = shape["coef"]
    if shape["shape"] == "delay":
        return {"delay_s": c}
    if shape["shape"] == "gain":
        return {"gain": c}
    if shape["shape"] == "drift":
        return {f"rate_{unit}_per_s": c, "t0": shape["t0"]}
    if shape["shape"] == "jump":
        return {f"jump_{unit}": c, "t0": shape["t0"]}
    if shape["shape"] == "other":
        return {}
    return {f"offset_{unit}": c}


def series(parts: list):
    """Time, residual, sd and prediction of ``parts`` joined in time order."""
    t = np.concatenate([raw.x for raw, _ in parts])
    r = np.concatenate([raw.residual for raw, _ in parts])
    sd = np.concatenate([raw.sd for raw, _ in parts])
    y = np.concatenate([pred for _, pred in parts])
    order = np.argsort(t, kind="stable")
    return t[order], r[order], sd[order], y[order]


def localise(problem, check, parts: list, model: list[str]) -> dict:
    """The ``unexplained`` block from the final model's ``check`` (windows) and ``parts``,
    pairs of raw residuals (:class:`RawResiduals`) and the model's predictions (n, c), one
    per part of the record (the window, the held-out frames); ``model`` its terms."""
    windows = list(check.windows) + (list(check.holdout.windows) if check.holdout else [])
    t, r, sd, y = series(parts)
    channels = parts[0][0].channels
    if windows:
        score: dict = {}
        for w in windows:
            score[w.channel] = min(score.get(w.channel, 1.0), w.p_value)
        ranked = sorted(score, key=lambda c: score[c])
    else:
        msr = np.mean((r / sd) ** 2, axis=0)
        ranked = [channels[i] for i in np.argsort(-msr)]
    top = ranked[:MAX_CHANNELS]
    mine = [w for w in windows if w.channel in top]
    if mine:
        start, end = min(w.start for w in mine), max(w.end for w in mine)
    else:
        start, end = float(t[0]), float(t[-1])
    unit = problem.channel_unit
    per_channel = []
    for name in top:
        c = channels.index(name)
        shape = _fit_shape(t, r[:, c], sd[:, c], y[:, c])
        inside = (t >= start) & (t <= end)
        seg = r[inside, c] if inside.any() else r[:, c]
        per_channel.append(
            {
                "channel": name,
                "shape": shape["shape"],
                "size": _size(shape, unit),
                "explained_share": shape["explained"],
                "peak_residual": float(seg[np.argmax(np.abs(seg))]),
                "windows": sum(1 for w in windows if w.channel == name),
            }
        )
    lead = per_channel[0]
    return {
        "channels": top,
        "window": {"start": float(start), "end": float(end), "unit": "s"},
        "shape": lead["shape"],
        "size": lead["size"],
        "peak_residual": lead["peak_residual"],
        "unit": unit,
        "by_channel": per_channel,
        "windows_left": len(windows),
        "model": "+".join(model) or "nominal",
    }
