"""``TetherNetRobust-v0``: the mean de over K perturbed launches, a noisy expensive objective."""

from __future__ import annotations

from typing import Any

import numpy as np

from tethernet_gym.config import NetConfig
from tethernet_gym.envs.randomized import LaunchDistribution
from tethernet_gym.envs.tethernet import (
    Episode,
    EvaluationCost,
    TetherNetEnv,
    metrics_info,
    safe_de,
)
from tethernet_gym.simulation import Deployment

#: Standard deviation of the knot start noise (m) of every launch unless ``start_noise`` is
#: given: 0.1 mm, the ensemble noise of docs/reconstruction.md section 3 (chaos then spreads
#: the runs).
ROBUST_START_NOISE = 1.0e-4


class TetherNetRobustEnv(TetherNetEnv):
    """
    ## Description

    The band design judged on its average over launch scatter: each `step` deploys the design
    K times, under K launches drawn around the preset's (speed, angle, stitch strength and a
    0.1 mm start noise on the folded net), and the reward is the mean de. Different episodes
    draw different launches, so the same design earns a different reward each time: a noisy,
    K times more expensive objective, the kind robust-design and noisy-BO methods target.

    ## Action Space

    As `TetherNet-v0`: stitch stiffness per band class in units of `stiffness_unit` (N/m),
    `Box(*tethernet_gym.design_bounds(preset))`, physical units.

    ## Observation Space

    `ndarray` of shape `(3,)`, float32: the nominal launch (constant; the K perturbed
    launches are the noise, reported in `info`).

    | Num | Observation                                  | Min | Max            |
    |-----|----------------------------------------------|-----|----------------|
    | 0   | nominal launch speed v0 (m/s)                | 0   | 2 x preset v0  |
    | 1   | nominal launch angle alpha (deg)             | 0   | 90             |
    | 2   | nominal stitch stiffness scale (1)           | 0   | 2              |

    ## Rewards

    The mean over the K launches of de (m), a diverged launch counting 0.
    `info["objective"] = -reward`. The spread is in `info`: `de_std` (standard deviation over
    the launches, ddof=0), `de_worst`, `de_best`, `de_launches` (the K values, float64),
    `n_diverged`.

    ## Starting State

    K folded nets at rest, launched with speed, angle and stiffness scale drawn from the same
    uniform distributions as `TetherNetRandomized-v0` and knot start noise `start_noise`
    (default 1e-4 m) with its own seed per launch; all drawn from `np_random`, so
    `reset(seed=s)` followed by the same design gives the same reward bit for bit.

    ## Episode End

    One step: `terminated=True`; stepping again raises `ResetNeeded`. `info` also has
    `objective`, `design`, `action_clipped`, `cost` (all K runs: `runs=K`, steps summed),
    the K launches (`launch_speeds`, `launch_angles_deg`, `stiffness_scales`, float64 arrays)
    and `launches`, a tuple of K metric dicts (every key of `Deployment.metrics`).

    ```python
    >>> import gymnasium as gym
    >>> import tethernet_gym
    >>> env = gym.make("TetherNetRobust-v0", preset="chen2019-coarse", n_launches=4)
    >>> _ = env.reset(seed=0)
    >>> _, reward, terminated, _, info = env.step(env.action_space.high / 2)
    >>> info["cost"].runs, info["de_launches"].shape, terminated
    (4, (4,), True)
    >>> bool(info["de_worst"] <= reward <= info["de_best"])
    True

    ```

    ## Arguments

    | Parameter          | Type      | Default | Description                                    |
    |--------------------|-----------|---------|------------------------------------------------|
    | `n_launches`       | **int**   | `8`     | K, deployments per step                        |
    | `speed_spread`     | **float** | `0.1`   | as `TetherNetRandomized-v0`                    |
    | `angle_spread_deg` | **float** | `5.0`   | as `TetherNetRandomized-v0`                    |
    | `stiffness_spread` | **float** | `0.2`   | as `TetherNetRandomized-v0`                    |
    | `start_noise`      | **float** | `1e-4`  | knot start noise (m), a config override        |

    and every argument of `TetherNet-v0`. `render()` shows the first of the K launches.

    ## Vectorized environment

    `gym.make_vec("TetherNetRobust-v0", num_envs=N, vectorization_mode="vector_entry_point")`
    runs all N x K deployments of a step in one batched simulator call.

    ## Version History
    * v0: Initial version.
    """

    def __init__(
        self,
        preset: str | NetConfig = "chen2019",
        *,
        n_launches: int = 8,
        speed_spread: float = 0.1,
        angle_spread_deg: float = 5.0,
        stiffness_spread: float = 0.2,
        **kwargs: Any,
    ) -> None:
        if (
            isinstance(n_launches, bool)
            or not isinstance(n_launches, (int, np.integer))
            or (n_launches < 1)
        ):
            raise ValueError(f"n_launches={n_launches!r}: expected an integer >= 1")
        self.n_launches = int(n_launches)
        self.distribution = LaunchDistribution(speed_spread, angle_spread_deg, stiffness_spread)
        kwargs.setdefault("start_noise", ROBUST_START_NOISE)
        super().__init__(preset, **kwargs)

    def max_stiffness_scale(self) -> float:
        return self.distribution.max_stiffness_scale

    def draw_episode(self, rng: np.random.Generator) -> Episode:
        launches = tuple(
            self.distribution.sample(rng, self.nominal) for _ in range(self.n_launches)
        )
        return Episode(self.nominal, launches)

    def summarise(
        self,
        design: np.ndarray,
        clipped: bool,
        episode: Episode,
        runs: list[Deployment],
        cost: EvaluationCost,
    ) -> tuple[float, dict[str, Any]]:
        de = np.array([safe_de(r) for r in runs])
        reward = float(de.mean())
        info = {
            "de_mean": reward,
            "de_std": float(de.std()),
            "de_worst": float(de.min()),
            "de_best": float(de.max()),
            "de_launches": de,
            "n_diverged": int(sum(bool(r.metrics["diverged"]) for r in runs)),
            "launch_speeds": np.array([c.launch_speed for c in episode.launches]),
            "launch_angles_deg": np.array([c.launch_angle_deg for c in episode.launches]),
            "stiffness_scales": np.array([c.stiffness_scale for c in episode.launches]),
            "launches": tuple(metrics_info(r.metrics) for r in runs),
        }
        info.update(self._common_info(design, clipped, episode, cost, reward))
        return reward, info
