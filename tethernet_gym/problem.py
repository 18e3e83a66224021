"""The paper's design problem as an ``optimizers.Problem``: minimise -de (eq. 14).

This adapter lives in ``tethernet_gym`` rather than ``optimizers`` so that the layers point
one way: ``optimizers`` knows nothing of the net, ``tethernet_gym`` may use ``optimizers``
(docs/architecture.md).

    >>> from tethernet_gym.problem import tethernet_problem
    >>> problem = tethernet_problem("chen2019-coarse")
    >>> problem.name, problem.dim
    ('tethernet-chen2019-coarse', 3)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from optimizers.problems import Problem
from tethernet_gym.presets import design_bounds
from tethernet_gym.simulation import simulate_batch

__all__ = ["TetherNetObjective", "tethernet_problem"]


class TetherNetObjective:
    """-de of each design, by ``tethernet_gym.simulate_batch`` (paper eq. (14)).

    One ``simulate_batch`` call per batch, which spreads the batch over the cores. A diverged
    deployment keeps whatever ``de`` the simulator reports; a non-finite ``de`` becomes a
    failed evaluation. A module-level class, so that the problem pickles into process pools
    and onto Dask workers.
    """

    def __init__(self, preset: str = "chen2019", overrides: dict[str, Any] | None = None) -> None:
        self.preset = preset
        self.overrides = dict(overrides or {})

    def __call__(self, X: np.ndarray) -> np.ndarray:
        runs = simulate_batch(np.asarray(X, dtype=float), self.preset, **self.overrides)
        return np.array([-float(run.metrics["de"]) for run in runs])


def tethernet_problem(preset: str = "chen2019", **overrides: Any) -> Problem:
    """The paper's design problem: minimise -de over ``tethernet_gym.design_bounds(preset)``.

    Named ``tethernet-v0`` for the default preset without overrides (the benchmark's problem
    name), ``tethernet-PRESET`` otherwise.
    """
    bounds = design_bounds(preset, **overrides)
    name = "tethernet-v0" if preset == "chen2019" and not overrides else f"tethernet-{preset}"
    return Problem(TetherNetObjective(preset, overrides), bounds, name=name)
