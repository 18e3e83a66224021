"""What one episode of the TetherNet envs is made of: the launch conditions ``reset`` draws,
the episode they form, and what a ``step`` cost and returned."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tethernet_gym.config import NetConfig
from tethernet_gym.simulation import Deployment


@dataclass(frozen=True)
class LaunchConditions:
    """How the pilot masses leave the launcher, and how strong the stitches are.

    ``stiffness_scale`` multiplies the preset's ``stiffness_unit`` (stitch stiffness per unit
    of the design vector): the same design sews stronger or weaker stitches. ``seed`` seeds
    the start noise (used only when the config's ``start_noise`` is positive).
    """

    launch_speed: float
    launch_angle_deg: float
    stiffness_scale: float = 1.0
    seed: int = 0

    def config(self, base: NetConfig) -> NetConfig:
        """``base`` with these launch conditions."""
        return base.replace(
            launch_speed=self.launch_speed,
            launch_angle_deg=self.launch_angle_deg,
            stiffness_unit=base.stiffness_unit * self.stiffness_scale,
            seed=self.seed,
        )

    def observation(self) -> np.ndarray:
        return np.array(
            [self.launch_speed, self.launch_angle_deg, self.stiffness_scale], dtype=np.float32
        )


@dataclass(frozen=True)
class Episode:
    """What ``reset`` decided: the conditions the observation shows, and the launches the
    next ``step`` deploys the design under (one for v0 and the randomised env, K for the
    robust one)."""

    observed: LaunchConditions
    launches: tuple[LaunchConditions, ...]


@dataclass(frozen=True)
class EvaluationCost:
    """What one ``step`` cost: integration steps, deployments, time step and wall time.

    ``wall_time_s`` is a measurement, never reproducible, so equality ignores it: two seeded
    repeats of a step compare equal (``gymnasium.utils.env_checker`` checks exactly that).
    """

    steps: int
    runs: int
    dt: float
    fidelity: float
    n_knots: int
    wall_time_s: float = field(compare=False)


@dataclass(eq=False)
class Outcome:
    """The result of one env's ``step``, before it is handed to the caller."""

    reward: float
    info: dict[str, Any]
    runs: list[Deployment]


def metrics_info(metrics: dict[str, Any]) -> dict[str, Any]:
    """A fresh copy of ``Deployment.metrics`` for ``info``, values as they are: a metric that
    is undefined for the run (``close_distance`` of a net still open at ``t_max``, ``de`` of a
    diverged run) stays NaN, which keeps vector infos numeric arrays."""
    return dict(metrics)


def safe_de(run: Deployment) -> float:
    """The reward of one deployment: de, or 0 when it diverged (de is NaN then)."""
    de = run.metrics["de"]
    if run.metrics["diverged"] or not math.isfinite(de):
        return 0.0
    return float(de)
