"""Vector forms of the TetherNet envs: the N deployments of a step in one batched kernel call.

Unlike Gymnasium's ``CartPoleVectorEnv``, which restates the physics for arrays, these hold one
instance of the single env and call its ``evaluate`` with every sub-env at once; that goes to
``simulate_launches``, the numba kernel that runs a batch in parallel across the cores (each run
gives the same bits as it would alone). Seeding follows ``SyncVectorEnv``: ``reset(seed=s)``
seeds sub-env i with ``s + i``, so both vectorisations give the same launches and rewards.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tethernet_gym.design import as_float_array
from tethernet_gym.envs.randomized import TetherNetRandomizedEnv
from tethernet_gym.envs.robust import TetherNetRobustEnv
from tethernet_gym.envs.tethernet import Episode, Outcome, TetherNetEnv
from tethernet_gym.errors import DesignError


class TetherNetVectorEnv(VectorEnv):
    """``num_envs`` copies of ``TetherNet-v0`` stepped by one batched simulator call.

    Takes the single env's arguments (``preset``, ``fidelity``, config overrides, ...) plus
    ``num_envs`` and ``autoreset_mode`` (``NEXT_STEP``, Gymnasium's default, as
    ``SyncVectorEnv``; ``SAME_STEP`` suits one-step episodes: every ``step`` deploys all N
    designs and returns the next episode's observations, the finished ones in
    ``info["final_obs"]`` and ``info["final_info"]``; ``DISABLED``: reset with
    ``options={"reset_mask": mask}``). ``render_mode="rgb_array"`` gives one frame per sub-env.
    """

    env_class: type[TetherNetEnv] = TetherNetEnv
    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": TetherNetEnv.metadata["render_fps"],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 1,
        *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        if (
            isinstance(num_envs, bool)
            or not isinstance(num_envs, (int, np.integer))
            or (num_envs < 1)
        ):
            raise ValueError(f"num_envs={num_envs!r}: expected an integer >= 1")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"render_mode={render_mode!r}: expected None or one of "
                f"{self.metadata['render_modes']}"
            )
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode={autoreset_mode!r}: expected one of "
                f"{[m.value for m in AutoresetMode]}"
            ) from None
        # the prototype: its config, spaces, launch draws and evaluate() serve every sub-env
        self.env = self.env_class(render_mode=render_mode, **kwargs)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.single_action_space = self.env.action_space
        self.single_observation_space = self.env.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator | None] = [None] * self.num_envs
        self._episodes: list[Episode | None] = [None] * self.num_envs
        self._outcomes: list[Outcome | None] = [None] * self.num_envs
        self._done = np.zeros(self.num_envs, dtype=bool)

    # -- helpers --------------------------------------------------------------------------
    def _seeds(self, seed: int | list[int | None] | None) -> list[int | None]:
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(
                f"seed: a list of seeds must have num_envs={self.num_envs} "
                f"entries, got {len(seeds)}"
            )
        return seeds

    def _reset_one(self, i: int, seed: int | None, infos: dict[str, Any]) -> np.ndarray:
        if seed is not None or self._rngs[i] is None:
            self._rngs[i], _ = seeding.np_random(seed)
        ep = self.env.draw_episode(self._rngs[i])
        self._episodes[i] = ep
        self._outcomes[i] = None
        self._done[i] = False
        self._add_info(infos, self.env.reset_info(ep), i)
        return ep.observed.observation()

    def _observations(self) -> np.ndarray:
        return np.stack([ep.observed.observation() for ep in self._episodes])

    # -- the VectorEnv API ----------------------------------------------------------------
    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if options:
            raise ValueError(
                f"options: {type(self).__name__} takes no reset options "
                f"besides reset_mask, got {sorted(options)}"
            )
        if mask is None:
            mask = np.ones(self.num_envs, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
                raise ValueError(
                    f"options['reset_mask']: expected a bool array of shape "
                    f"({self.num_envs},), got {mask.dtype} {mask.shape}"
                )
        if any(ep is None for ep, m in zip(self._episodes, mask, strict=True) if not m):
            raise ResetNeeded("Cannot leave a sub-environment out of the first reset")
        infos: dict[str, Any] = {}
        for i, s in enumerate(self._seeds(seed)):
            if mask[i]:
                self._reset_one(i, s, infos)
        return self._observations(), infos

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if any(ep is None for ep in self._episodes):
            raise ResetNeeded("Cannot call env.step() before calling env.reset()")
        acts = as_float_array(actions, field="actions", ndim=None)
        shape = (self.num_envs, *self.single_action_space.shape)
        if acts.shape != shape:
            raise DesignError(f"actions: expected shape {shape}, got shape {acts.shape}")
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            to_reset = self._done.copy()
        else:
            if self._done.any():
                raise ResetNeeded(
                    f"sub-environments {np.flatnonzero(self._done).tolist()} ended: reset them "
                    "with reset(options={'reset_mask': mask}) (autoreset_mode=DISABLED)"
                )
            to_reset = np.zeros(self.num_envs, dtype=bool)
        run = np.flatnonzero(~to_reset)
        checked = [self.env.check_action(acts[i], name=f"actions[{i}]") for i in run]
        outcomes = self.env.evaluate(
            [d for d, _ in checked], [c for _, c in checked], [self._episodes[i] for i in run]
        )
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(to_reset):
            self._reset_one(int(i), None, infos)
        for i, out in zip(run, outcomes, strict=True):
            i = int(i)
            self._outcomes[i] = out
            self._done[i] = True
            rewards[i] = out.reward
            terminated[i] = True
            if self.autoreset_mode == AutoresetMode.SAME_STEP:
                final_obs = self._episodes[i].observed.observation()
                self._add_info(infos, {"final_obs": final_obs, "final_info": out.info}, i)
                self._reset_one(i, None, infos)
            else:
                self._add_info(infos, out.info, i)
        return self._observations(), rewards, terminated, truncated, infos

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            return None
        return tuple(
            self.env.episode_frame(ep, out.runs[0] if out is not None else None)
            for ep, out in zip(self._episodes, self._outcomes, strict=True)
        )

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()


class TetherNetRandomizedVectorEnv(TetherNetVectorEnv):
    """``num_envs`` copies of ``TetherNetRandomized-v0``; each draws its own launch."""

    env_class = TetherNetRandomizedEnv


class TetherNetRobustVectorEnv(TetherNetVectorEnv):
    """``num_envs`` copies of ``TetherNetRobust-v0``: N x K deployments per kernel call."""

    env_class = TetherNetRobustEnv
