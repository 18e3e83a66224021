"""The band design vector: its validation against a configuration."""

from __future__ import annotations

from typing import Any

import numpy as np

from tethernet_gym.config import NetConfig


class DesignError(ValueError):
    """A design vector of the wrong length or with impossible values."""


def validate_design(design: Any, cfg: NetConfig) -> np.ndarray:
    """The design as a float array of the right length, or a DesignError naming the problem."""
    try:
        x = np.asarray(design, dtype=float)
    except (TypeError, ValueError):
        raise DesignError(f"design: cannot read {design!r} as numbers") from None
    if x.ndim != 1 or x.shape[0] != cfg.design_length:
        raise DesignError(
            f"design: expected {cfg.design_length} values (ceil((n_knots - 1) / 2) for "
            f"n_knots={cfg.n_knots}, band_layout={cfg.band_layout!r}), got shape {x.shape}"
        )
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise DesignError(f"design[{bad[0]}]={float(x[bad[0]])!r}: stiffness must be finite")
    neg = np.flatnonzero(x < 0)
    if neg.size:
        raise DesignError(f"design[{neg[0]}]={float(x[neg[0]])!r}: stiffness must be >= 0")
    return x
