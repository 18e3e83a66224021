"""Named configurations: ``chen2019`` (the paper's net, its lost Table 1 reconstructed) and
smaller nets for tests and quick experiments.

Every value of ``chen2019`` is listed with its origin (paper, inferred or calibrated) in
``docs/parameters.md``; ``benchmarks/calibrate_chen2019.py`` is the script that calibrated the
unknowns against the paper's uncontrolled deployment.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from tethernet_gym.config import ConfigError, NetConfig

_CHEN2019 = NetConfig(name="chen2019")

_PRESETS: dict[str, NetConfig] = {
    "chen2019": _CHEN2019,
    # The chen2019 net with 6 knots a side: same size, masses, threads and bands, 8x fewer
    # degrees of freedom; for tests and quick experiments, not for numbers to publish.
    "chen2019-coarse": _CHEN2019.replace(n_knots=6, name="chen2019-coarse"),
}

#: The names of the presets, for ``get_preset``.
PRESETS: tuple[str, ...] = tuple(_PRESETS)

#: Upper bound of every entry of the design vector (in units of ``stiffness_unit``). The paper
#: gives no bounds; its optimum x* = [0.50, 2.29, 7.67, 7.80, 4.91] lies inside [0, 10]^5.
DESIGN_UPPER = 10.0


def get_preset(name: str) -> NetConfig:
    """The preset ``name`` as a frozen ``NetConfig``; ``.replace(**overrides)`` gives variants."""
    try:
        return _PRESETS[name]
    except (KeyError, TypeError):
        raise ConfigError(
            f"preset={name!r}: unknown preset; known presets: {', '.join(PRESETS)}"
        ) from None


def resolve_config(
    preset: str | NetConfig, overrides: Mapping[str, Any] | None = None
) -> NetConfig:
    """A preset name or config, with overrides applied."""
    cfg = preset if isinstance(preset, NetConfig) else get_preset(preset)
    return cfg.replace(**overrides) if overrides else cfg


def design_bounds(
    preset: str | NetConfig = "chen2019", **overrides: Any
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the design vector: stitch stiffness in units of ``stiffness_unit``."""
    cfg = resolve_config(preset, overrides)
    d = cfg.design_length
    return np.zeros(d), np.full(d, DESIGN_UPPER)
