"""``TetherNet-v0``: one deployment of the tethered net per episode (Chen et al. 2019)."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from tethernet_gym import render
from tethernet_gym.config import NetConfig
from tethernet_gym.design import as_float_array, is_finite_number
from tethernet_gym.envs.episode import (  # noqa: F401 - re-exported: the variants import them here
    Episode,
    EvaluationCost,
    LaunchConditions,
    Outcome,
    metrics_info,
    safe_de,
)
from tethernet_gym.errors import DesignError
from tethernet_gym.presets import design_bounds, resolve_config
from tethernet_gym.simulation import Deployment, simulate_launches, stable_time_step

#: Where ``render()`` looks at the deployment: the snapshot of largest expanded area, of
#: largest thread tension, or the last one. A number picks the snapshot nearest that time (s).
RENDER_AT = ("w_max", "max_tension", "end")


class TetherNetEnv(gym.Env[np.ndarray, np.ndarray]):
    """
    ## Description

    The passive control problem of a space tethered net (Q. Chen et al., "Optimal Design of
    Passive Control of Space Tethered-Net Capture System", IEEE Access 7, 2019). Four pilot
    masses pull a folded square net out of its launcher; energy dissipation bands (EDB) sewn
    beside the net's contour threads tear stitch by stitch as the net opens and brake the
    pilots, so that the net stays open longer. The design is the stitch stiffness of each
    band class (paper eq. (13)). One episode is one deployment: ``reset()``, then one
    ``step(design)``, which simulates the whole flight (about 1e4 time steps of a 100-knot
    mass-spring net) and ends the episode. The objective of the paper, eq. (14), is to
    maximise the effective working distance ``de``: how far the net flies while its expanded
    area ratio ``w`` stays above 0.6.

    ## Action Space

    The action is a `ndarray` with shape `(d,)`, `d = ceil((n_knots - 1) / 2)` (5 for the
    `chen2019` preset, 3 for `chen2019-coarse`): the stitch stiffness of each band class, band
    next to the corner first, in **physical units** of `stiffness_unit` N/m (the preset's
    value, 4.52 N/m for `chen2019`). The space is float32, as learners expect; the step
    simulates the action exactly as given, so a float64 design stays float64. That matters:
    the deployment is chaotic in the design (designs 1e-7 apart can differ in de by tens of
    per cent), and the float32 rounding of a design is another design. The space is
    `Box(*tethernet_gym.design_bounds(preset))`, `[0, 10]` per entry; all zeros is the
    uncontrolled net.

    | Num | Action                                   | Min | Max |
    |-----|------------------------------------------|-----|-----|
    | i   | stitch stiffness of band class i (N/m)   | 0   | 10  |

    The space is deliberately not normalised (it keeps the paper's units, and its x* lies
    inside it). Learners that want `[-1, 1]`, as Stable-Baselines3 advises, wrap the env:
    `gymnasium.wrappers.RescaleAction(env, -1.0, 1.0)`. Finite values outside the box are
    clipped (`info["action_clipped"]` is then True, `info["design"]` holds the clipped
    design); NaN, infinite, boolean, complex, text or wrongly shaped actions raise
    `tethernet_gym.errors.DesignError` (a `ValueError`) naming the entry.

    ## Observation Space

    The observation is a `ndarray` with shape `(3,)` and dtype float32 describing the launch,
    so that a policy can condition on it. For `TetherNet-v0` it is constant.

    | Num | Observation                                  | Min | Max            |
    |-----|----------------------------------------------|-----|----------------|
    | 0   | launch speed of each pilot mass v0 (m/s)     | 0   | 2 x preset v0  |
    | 1   | launch angle from the oz axis alpha (deg)    | 0   | 90             |
    | 2   | stitch stiffness scale (x `stiffness_unit`)  | 0   | 2              |

    ## Rewards

    The reward is `de` (metres, larger is better) of the deployment, exactly
    `tethernet_gym.simulate(design, preset, **overrides).metrics["de"]`.
    `info["objective"] = -reward` is the paper's eq. (14) objective that minimisers use.
    A deployment that diverged numerically (`info["diverged"]` True, `de` undefined) gets
    reward 0, the worst value a deployment can have (de >= 0), never NaN.

    ## Starting State

    The folded net at rest in the launcher, the pilot masses leaving at the preset's launch
    speed and angle (20 m/s, 45 degrees for `chen2019`); deterministic (same bits for the same
    design). `reset(seed=...)` seeds `np_random` (the variants draw their launch from it).

    ## Episode End

    Every episode is one step: `step` returns `terminated=True`, `truncated=False`. Calling
    `step` again, or before `reset`, raises `gymnasium.error.ResetNeeded`.

    `info` after the step holds every key of `Deployment.metrics` (`de`, `w_max`,
    `flight_distance`, `max_tension`, `max_tension_distance`, `t_end`, `steps`, `end_reason`,
    `diverged`, ...; as there, NaN marks a metric undefined for the run), `objective`,
    `design` (the design simulated, after clipping, float64), `action_clipped`,
    `launch_speed`, `launch_angle_deg`, `stiffness_scale`, and `cost`, an `EvaluationCost`
    (`steps`, `runs`, `dt`, `fidelity`, `n_knots` and `wall_time_s`, the wall time of the
    simulation; equality of two costs ignores the wall time, a measurement).

    ```python
    >>> import gymnasium as gym
    >>> import tethernet_gym
    >>> env = gym.make("TetherNet-v0", preset="chen2019-coarse")
    >>> env
    <OrderEnforcing<PassiveEnvChecker<TetherNetEnv<TetherNet-v0>>>>
    >>> env.action_space.shape
    (3,)
    >>> obs, info = env.reset(seed=0)
    >>> obs
    array([20., 45.,  1.], dtype=float32)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.high / 2)
    >>> terminated, truncated
    (True, False)
    >>> reward == info["de"] == -info["objective"]
    True
    >>> info["cost"].steps == info["steps"]
    True

    ```

    ## Arguments

    | Parameter     | Type           | Default      | Description                                |
    |---------------|----------------|--------------|--------------------------------------------|
    | `preset`      | **str**        | `"chen2019"` | a name of `tethernet_gym.PRESETS`          |
    | `render_mode` | **str**        | `None`       | `"rgb_array"` or `"human"`                 |
    | `fidelity`    | **float**      | `1.0`        | time step = preset `dt` / fidelity         |
    | `render_at`   | **str, float** | `"w_max"`    | which instant `render()` shows             |
    | `**overrides` | config fields  |              | any `NetConfig` field, e.g. `n_knots=12`   |

    Overrides change the net: `gym.make("TetherNet-v0", n_knots=12)` has a 6-entry action.
    A bad name or value raises `ValueError` (`ConfigError`) naming it. `fidelity` is the
    knob for multi-fidelity methods: the design space stays the same, the cost
    (`info["cost"]`) scales with it; the env refuses (at construction) a fidelity whose time
    step would be unstable anywhere in the design box. Without a render mode the env stores
    no net snapshots (`snapshot_interval=0`, faster); the physics is the same.

    ## Vectorized environment

    `gym.make_vec("TetherNet-v0", num_envs=N, vectorization_mode="vector_entry_point")` runs
    the N deployments of a step in one batched simulator call across the cores (the same
    kernel `simulate_batch` uses), with the same results as `vectorization_mode="sync"` for
    the same seed and actions. It takes the arguments above plus `autoreset_mode`
    (`AutoresetMode.SAME_STEP` suits one-step episodes: no empty reset steps).

    ```python
    >>> envs = gym.make_vec("TetherNet-v0", num_envs=3, vectorization_mode="vector_entry_point")
    >>> envs
    TetherNetVectorEnv(TetherNet-v0, num_envs=3)
    >>> envs = gym.make_vec("TetherNet-v0", num_envs=3, vectorization_mode="sync")
    >>> envs
    SyncVectorEnv(TetherNet-v0, num_envs=3)

    ```

    ## Version History
    * v0: Initial version.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 4}

    def __init__(
        self,
        preset: str | NetConfig = "chen2019",
        *,
        render_mode: str | None = None,
        fidelity: float = 1.0,
        render_at: str | float = "w_max",
        **overrides: Any,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode={render_mode!r}: expected None or one of "
                f"{self.metadata['render_modes']}"
            )
        if (
            render_at not in RENDER_AT
            if isinstance(render_at, str)
            else not is_finite_number(render_at)
        ):
            raise ValueError(f"render_at={render_at!r}: expected a time (s) or one of {RENDER_AT}")
        if not (is_finite_number(fidelity) and fidelity > 0):
            raise ValueError(f"fidelity={fidelity!r}: expected a finite number > 0")
        self.render_mode = render_mode
        self.render_at = render_at
        self.fidelity = float(fidelity)
        self.preset = preset if isinstance(preset, str) else preset.name
        overrides = dict(overrides)
        if render_mode is None:
            # nothing will be drawn: skip storing the net's shape (the physics is the same)
            overrides.setdefault("snapshot_interval", 0.0)
        cfg = resolve_config(preset, overrides)
        if self.fidelity != 1.0:
            cfg = cfg.replace(dt=cfg.dt / self.fidelity)
        self.config = cfg
        self.overrides = overrides
        lower, upper = design_bounds(cfg)
        self.design_lower = lower.astype(float)
        self.design_upper = upper.astype(float)
        self.nominal = LaunchConditions(cfg.launch_speed, cfg.launch_angle_deg, 1.0, cfg.seed)
        self._check_time_step()
        self.action_space = spaces.Box(
            low=self.design_lower.astype(np.float32),
            high=self.design_upper.astype(np.float32),
            dtype=np.float32,
        )
        self.observation_space = spaces.Box(
            low=np.zeros(3, dtype=np.float32),
            high=np.array([2.0 * cfg.launch_speed, 90.0, 2.0], dtype=np.float32),
            dtype=np.float32,
        )
        self._episode: Episode | None = None
        self._outcome: Outcome | None = None
        self._done = False
        self._viewer = None

    # -- what the variants change ---------------------------------------------------------
    def max_stiffness_scale(self) -> float:
        """The largest stitch stiffness scale any episode can draw (for the stability check)."""
        return 1.0

    def draw_episode(self, rng: np.random.Generator) -> Episode:
        """The launch of the next episode; v0 always launches the preset's way."""
        return Episode(self.nominal, (self.nominal,))

    def summarise(
        self,
        design: np.ndarray,
        clipped: bool,
        episode: Episode,
        runs: list[Deployment],
        cost: EvaluationCost,
    ) -> tuple[float, dict[str, Any]]:
        """Reward and info of a step from its deployments."""
        (run,) = runs
        reward = safe_de(run)
        info = metrics_info(run.metrics)
        info.update(self._common_info(design, clipped, episode, cost, reward))
        return reward, info

    # -- shared machinery -----------------------------------------------------------------
    def _common_info(
        self,
        design: np.ndarray,
        clipped: bool,
        episode: Episode,
        cost: EvaluationCost,
        reward: float,
    ) -> dict[str, Any]:
        c = episode.observed
        return {
            "objective": 0.0 - reward,  # never -0.0
            "design": design.copy(),
            "action_clipped": clipped,
            "launch_speed": c.launch_speed,
            "launch_angle_deg": c.launch_angle_deg,
            "stiffness_scale": c.stiffness_scale,
            "launch_seed": c.seed,  # seed of the start noise: simulate(..., seed=) repeats it
            "cost": cost,
        }

    def _check_time_step(self) -> None:
        scaled = self.config.replace(
            stiffness_unit=self.config.stiffness_unit * self.max_stiffness_scale()
        )
        bound = stable_time_step(scaled, self.design_upper)
        if self.config.dt > bound:
            knob = f"fidelity={self.fidelity!r}" if self.fidelity != 1.0 else "dt"
            raise ValueError(
                f"{knob}: the time step {self.config.dt:.3g} s exceeds the stability bound "
                f"{bound:.3g} s of this net at the top of the design box; use a time step "
                f"<= {bound:.3g} s (fidelity >= {self.config.dt * self.fidelity / bound:.3g})"
            )

    def check_action(self, action: Any, *, name: str = "action") -> tuple[np.ndarray, bool]:
        """The design an action asks for, clipped into the box, and whether it was clipped."""
        x = as_float_array(action, field=name, ndim=None)
        d = self.design_lower.shape[0]
        if x.shape != (d,):
            raise DesignError(f"{name}: expected shape ({d},), got shape {x.shape}")
        design = np.clip(x, self.design_lower, self.design_upper)
        return design, bool(np.any(design != x))

    def evaluate(
        self, designs: list[np.ndarray], clipped: list[bool], episodes: list[Episode]
    ) -> list[Outcome]:
        """Deploy ``designs[i]`` under every launch of ``episodes[i]``, all in ONE batched
        simulator call (the vector env hands it every sub-env at once)."""
        configs, xs, owner = [], [], []
        for i, (x, ep) in enumerate(zip(designs, episodes, strict=True)):
            for launch in ep.launches:
                configs.append(launch.config(self.config))
                xs.append(x)
                owner.append(i)
        tic = time.perf_counter()
        runs = simulate_launches(xs, configs) if configs else []
        per_run = (time.perf_counter() - tic) / max(len(configs), 1)
        grouped: list[list[Deployment]] = [[] for _ in designs]
        for i, run in zip(owner, runs, strict=True):
            grouped[i].append(run)
        out = []
        for x, was_clipped, ep, group in zip(designs, clipped, episodes, grouped, strict=True):
            cost = EvaluationCost(
                steps=int(sum(r.metrics["steps"] for r in group)),
                runs=len(group),
                dt=self.config.dt,
                fidelity=self.fidelity,
                n_knots=self.config.n_knots,
                wall_time_s=per_run * len(group),
            )
            reward, info = self.summarise(x, was_clipped, ep, group, cost)
            out.append(Outcome(float(reward), info, group))
        return out

    def reset_info(self, episode: Episode) -> dict[str, Any]:
        c = episode.observed
        return {
            "launch_speed": c.launch_speed,
            "launch_angle_deg": c.launch_angle_deg,
            "stiffness_scale": c.stiffness_scale,
        }

    # -- the Gymnasium API ----------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ValueError(
                f"options: {type(self).__name__} takes no reset options, got {sorted(options)}"
            )
        self._episode = self.draw_episode(self.np_random)
        self._outcome = None
        self._done = False
        if self.render_mode == "human":
            self.render()
        return self._episode.observed.observation(), self.reset_info(self._episode)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._episode is None:
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        if self._done:
            raise ResetNeeded(
                "Cannot call env.step() after the episode ended (terminated=True): one "
                "episode is one deployment; call env.reset() first"
            )
        design, clipped = self.check_action(action)
        (outcome,) = self.evaluate([design], [clipped], [self._episode])
        self._outcome = outcome
        self._done = True
        if self.render_mode == "human":
            self.render()
        return self._episode.observed.observation(), outcome.reward, True, False, outcome.info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. "
                "You can specify the render_mode at initialization, "
                f'e.g. gym.make("{self.spec.id if self.spec else "TetherNet-v0"}", '
                'render_mode="rgb_array")'
            )
            return None
        frame = self.episode_frame(self._episode, self.last_deployment())
        if self.render_mode == "rgb_array":
            return frame
        self._viewer = render.show(frame, self._viewer, fps=self.metadata["render_fps"])
        return None

    def episode_frame(self, episode: Episode | None, run: Deployment | None) -> np.ndarray:
        """The frame of an episode: its deployment once stepped, else the net at launch."""
        if run is not None:
            return render.frame(run, at=self.render_at)
        cfg = episode.launches[0].config(self.config) if episode is not None else self.config
        return render.frame(
            render.launch_deployment(cfg), 0, title=f"{self.preset}: folded net, launch"
        )

    def last_deployment(self) -> Deployment | None:
        """The deployment of the last step (the first launch for the robust env), or None."""
        return self._outcome.runs[0] if self._outcome is not None else None

    def close(self) -> None:
        if self._viewer is not None:
            render.close_viewer(self._viewer)
            self._viewer = None
        super().close()
