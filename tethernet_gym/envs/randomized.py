"""``TetherNetRandomized-v0``: every episode launches the net under different conditions."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tethernet_gym.config import NetConfig
from tethernet_gym.envs.tethernet import Episode, LaunchConditions, TetherNetEnv

#: Seeds of the start noise are drawn below this (NetConfig.seed is a non-negative int).
_SEED_LIMIT = 2**31 - 1


@dataclass(frozen=True)
class LaunchDistribution:
    """Independent uniform distributions around the nominal launch.

    launch speed ~ U(v0 (1 - speed_spread), v0 (1 + speed_spread)) m/s
    launch angle ~ U(alpha - angle_spread_deg, alpha + angle_spread_deg) deg, cut to [0, 90]
    stiffness scale ~ U(1 - stiffness_spread, 1 + stiffness_spread), multiplying
        ``stiffness_unit``: the stitches of every band come out stronger or weaker as sewn
    seed of the start noise ~ uniform integers (matters only when ``start_noise`` > 0)

    The draws are made in that order from the env's ``np_random``, one launch at a time.
    """

    speed_spread: float = 0.1
    angle_spread_deg: float = 5.0
    stiffness_spread: float = 0.2

    def __post_init__(self) -> None:
        for name, hi in (
            ("speed_spread", 1.0),
            ("stiffness_spread", 1.0),
            ("angle_spread_deg", 90.0),
        ):
            v = getattr(self, name)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not (math.isfinite(v) and 0 <= v < hi)
            ):
                raise ValueError(f"{name}={v!r}: expected a number in [0, {hi:g})")

    @property
    def max_stiffness_scale(self) -> float:
        return 1.0 + self.stiffness_spread

    def sample(self, rng: np.random.Generator, nominal: LaunchConditions) -> LaunchConditions:
        v0 = nominal.launch_speed
        a0 = nominal.launch_angle_deg
        speed = float(rng.uniform(v0 * (1 - self.speed_spread), v0 * (1 + self.speed_spread)))
        angle = float(
            rng.uniform(max(0.0, a0 - self.angle_spread_deg), min(90.0, a0 + self.angle_spread_deg))
        )
        scale = float(rng.uniform(1 - self.stiffness_spread, 1 + self.stiffness_spread))
        seed = int(rng.integers(0, _SEED_LIMIT))
        return LaunchConditions(speed, angle, scale, seed)


class TetherNetRandomizedEnv(TetherNetEnv):
    """
    ## Description

    `TetherNet-v0` with a different launch every episode: `reset` draws the launch speed,
    the launch angle and the stitch strength around the preset's values, and the observation
    shows them. The reward is the de of the deployment under those conditions. A policy that
    maps launch conditions to a band design learns on this env (a contextual design problem);
    the best design for one launch is not the best for another.

    ## Action Space

    As `TetherNet-v0`: the stitch stiffness of each band class in units of the preset's
    `stiffness_unit` (N/m), `Box(*tethernet_gym.design_bounds(preset))`. The stitches
    actually sewn have stiffness `design * stiffness_unit * stiffness_scale`.

    ## Observation Space

    `ndarray` of shape `(3,)`, float32: the launch of this episode.

    | Num | Observation                                  | Distribution                    |
    |-----|----------------------------------------------|---------------------------------|
    | 0   | launch speed v0 (m/s)                        | U(v0 (1 -+ speed_spread))       |
    | 1   | launch angle alpha from oz (deg)             | U(alpha -+ angle_spread_deg)    |
    | 2   | stitch stiffness scale                       | U(1 -+ stiffness_spread)        |

    The bounds of the space are those of `TetherNet-v0`: `[0, 2 v0]`, `[0, 90]`, `[0, 2]`.
    The simulator uses the float64 values drawn; the observation rounds them to float32
    (`info` has the float64 values).

    ## Rewards

    `de` of this episode's deployment (m); 0 if it diverged. `info["objective"] = -reward`.

    ## Starting State

    The folded net at rest; the pilot masses leave at the drawn speed and angle. The draws come
    from `np_random`: `reset(seed=s)` gives the same launch for the same `s`, different seeds
    different launches, and an unseeded `reset()` continues the generator.

    ## Episode End

    One step: `terminated=True` after the step; stepping again raises `ResetNeeded`.
    `info` as for `TetherNet-v0` (every metric, `objective`, `design`, `action_clipped`,
    `cost`), with `launch_speed`, `launch_angle_deg`, `stiffness_scale` of this episode.

    ```python
    >>> import gymnasium as gym
    >>> import tethernet_gym
    >>> env = gym.make("TetherNetRandomized-v0", preset="chen2019-coarse")
    >>> obs_a, _ = env.reset(seed=1)
    >>> obs_b, _ = env.reset(seed=1)
    >>> obs_c, _ = env.reset(seed=2)
    >>> bool((obs_a == obs_b).all()), bool((obs_a == obs_c).all())
    (True, False)

    ```

    ## Arguments

    | Parameter          | Type      | Default      | Description                                 |
    |--------------------|-----------|--------------|---------------------------------------------|
    | `speed_spread`     | **float** | `0.1`        | relative half-width of the speed draw       |
    | `angle_spread_deg` | **float** | `5.0`        | half-width of the angle draw (deg)          |
    | `stiffness_spread` | **float** | `0.2`        | half-width of the stiffness scale draw      |

    and every argument of `TetherNet-v0` (`preset`, `render_mode`, `fidelity`, `render_at`,
    config overrides).

    ## Vectorized environment

    `gym.make_vec("TetherNetRandomized-v0", num_envs=N, vectorization_mode="vector_entry_point")`
    draws each sub-env's launch from its own generator (seeded `s + i` by `reset(seed=s)`, as
    `SyncVectorEnv` does) and runs the N deployments in one batched simulator call.

    ## Version History
    * v0: Initial version.
    """

    def __init__(
        self,
        preset: str | NetConfig = "chen2019",
        *,
        speed_spread: float = 0.1,
        angle_spread_deg: float = 5.0,
        stiffness_spread: float = 0.2,
        **kwargs: Any,
    ) -> None:
        self.distribution = LaunchDistribution(speed_spread, angle_spread_deg, stiffness_spread)
        super().__init__(preset, **kwargs)

    def max_stiffness_scale(self) -> float:
        return self.distribution.max_stiffness_scale

    def draw_episode(self, rng: np.random.Generator) -> Episode:
        launch = self.distribution.sample(rng, self.nominal)
        return Episode(launch, (launch,))
