"""Baseline: stable-baselines3 PPO on the problem as a one-step Gymnasium environment.

The design problem seen as reinforcement learning: one episode = one evaluation (``reset``,
one ``step(design)``, ``terminated=True``); the policy's Gaussian over actions is the search
distribution. Every episode is an evaluation counted against the budget.

Implemented as ask/tell by driving SB3's own pieces by hand instead of ``model.learn()``
(which would call the objective itself): ``ask`` samples actions from the current policy
exactly as SB3's ``collect_rollouts`` does (``policy(obs)`` -> actions, values, log-probs;
actions clipped to the action space for the environment, stored unclipped in the buffer),
``tell`` adds the transitions to SB3's ``RolloutBuffer`` and, when it holds ``n_steps``
transitions, computes returns and advantages (episodes end after one step, so the advantage is
reward minus value) and calls ``model.train()``. The policy does not change within a rollout,
so sampling a batch of q actions at once is the same as q sequential steps.

The policy acts in [-1, 1]^d: the problem's ``ProblemEnv`` is wrapped in gymnasium's
``RescaleAction(-1, 1)``, whose ``action()`` maps a policy action back to the design. The
constant observation is ``[0]``. torch and stable-baselines3 are imported on construction
only, so the rest of ``optimizers`` works without them.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer, Recommendation, positive_int
from optimizers.global_rng import PrivateGlobalRNG
from optimizers.problems import Problem, ProblemEnv


@contextlib.contextmanager
def _one_torch_thread(torch: Any) -> Iterator[None]:
    """Run torch with one intra-op thread, then give the caller's setting back.

    With two threads some of PPO's float32 updates come out in other last bits than with
    one, so the same seed gave other runs under ``--workers 1`` and ``--workers 2`` (the
    runner gives each worker ``cores // K`` threads; the stores made with two workers on
    two cores ran PPO with one, which this reproduces).
    """
    outer = torch.get_num_threads()
    if outer != 1:
        torch.set_num_threads(1)
    try:
        yield
    finally:
        if outer != 1:
            torch.set_num_threads(outer)


def _no_objective(X: np.ndarray) -> np.ndarray:  # the env is never stepped: ask/tell instead
    raise RuntimeError("the PPO optimiser's env is never stepped")


class PPO(AskTellOptimizer):
    """PPO (stable-baselines3) as an ask/tell optimiser, registry name ``ppo``.

    Rewards: ``-f`` standardised by the mean and standard deviation of all successful values
    told so far (SB3's ``VecNormalize`` does the same for rewards; raw objective values span
    orders of magnitude and would swamp the value loss). A failed evaluation gets the worst
    standardised reward of the successful ones (0 if none yet). ``recommend()`` returns the
    final policy's mean design (deterministic action), ``f`` NaN unless that exact point was
    evaluated; ``best_seen()`` / ``OptimizeResult.x`` is the best design seen.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``. ``batch_size`` (points per ``ask``, default 8) is capped by
        the room left in the current rollout.
    n_steps : int, default 32
        Rollout size: evaluations per policy update (SB3's default 2048 exceeds the whole
        budget of an expensive problem).
    minibatch_size : int, default 16
        SB3's ``batch_size`` (minibatch of the PPO update); must divide ``n_steps``.
    n_epochs : int, default 10
        Passes over each rollout.
    learning_rate : float, default 1e-3
        Larger than SB3's 3e-4: with a few hundred evaluations there are only a handful of
        updates.
    sigma0 : float, default 0.25
        Initial standard deviation of the policy as a fraction of the box (as ``cmaes``):
        ``log_std_init = log(2 sigma0)`` in the [-1, 1] action space.
    x0 : array or None, default None
        Initial policy mean in problem units (the action head's bias); None = uniform random
        from the seed, as ``cmaes`` (SB3's initial mean, the centre of the box, is the optimum
        of most test functions).
    policy_kwargs : dict or None, default ``{"net_arch": [32, 32]}``
        Passed to SB3 (a small network: the observation is constant), plus ``log_std_init``.
    **ppo_kwargs
        Any other ``stable_baselines3.PPO`` argument (``ent_coef``, ``clip_range``, ...).
    """

    name = "ppo"
    default_batch_size = 8

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n_steps: int = 32,
        minibatch_size: int = 16,
        n_epochs: int = 10,
        learning_rate: float = 1e-3,
        sigma0: float = 0.25,
        x0: Any = None,
        policy_kwargs: dict | None = None,
        **ppo_kwargs: Any,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        self.n_steps = positive_int(n_steps, "n_steps", minimum=2)
        self.minibatch_size = positive_int(minibatch_size, "minibatch_size")
        if self.n_steps % self.minibatch_size:
            raise ValueError(
                f"minibatch_size: must divide n_steps={self.n_steps}, got {minibatch_size}"
            )
        import gymnasium
        import stable_baselines3
        import torch

        self._torch = torch
        seed_int = int(np.random.SeedSequence(self.seed).generate_state(1)[0] % 2**31)
        # SB3 seeds and draws from the global numpy / random / torch RNGs: keep ours private
        self._global_rng = PrivateGlobalRNG(seed_int, torch=True)
        problem = Problem(_no_objective, (self.lower, self.upper), name="ppo-env")
        unit = np.ones(self.dim)
        self._env = gymnasium.wrappers.RescaleAction(ProblemEnv(problem), -unit, unit)
        if not sigma0 > 0:
            raise ValueError(f"sigma0: must be > 0, got {sigma0!r}")
        kwargs = {"net_arch": [32, 32], "log_std_init": float(np.log(2.0 * sigma0))}
        kwargs.update(policy_kwargs or {})
        u0 = self.rng.random(self.dim) if x0 is None else self.to_unit(x0)
        with self._global_rng, _one_torch_thread(torch):
            self.model = stable_baselines3.PPO(
                "MlpPolicy",
                self._env,
                n_steps=self.n_steps,
                batch_size=self.minibatch_size,
                n_epochs=n_epochs,
                learning_rate=learning_rate,
                seed=seed_int,
                verbose=0,
                device="cpu",
                policy_kwargs=kwargs,
                **ppo_kwargs,
            )
            with torch.no_grad():  # the policy mean starts at x0 (in [-1, 1] coordinates)
                bias: Any = self.model.policy.action_net.bias  # a torch Parameter
                bias.copy_(torch.as_tensor(2.0 * np.clip(u0, 0.0, 1.0) - 1.0, dtype=torch.float32))
            self.model._setup_learn(total_timesteps=max(budget or 10**6, 1))
        self._obs = np.zeros((1, 1), dtype=np.float32)
        # (actions, values, log-probabilities): an array and two torch tensors
        self._pending: tuple[np.ndarray, Any, Any] | None = None
        self.n_updates = 0

    def _policy_to_design(self, actions: np.ndarray) -> np.ndarray:
        a = np.clip(actions, -1.0, 1.0)
        return np.array([self._env.action(row) for row in a], dtype=float)

    def _ask(self) -> np.ndarray:
        buf = self.model.rollout_buffer
        q = min(self.batch_size, self.n_steps - buf.pos)
        obs = self._torch.as_tensor(np.zeros((q, 1), dtype=np.float32))
        with self._global_rng, _one_torch_thread(self._torch), self._torch.no_grad():
            self.model.policy.set_training_mode(False)
            actions, values, log_probs = self.model.policy(obs)
        actions = actions.cpu().numpy()
        self._pending = (actions, values, log_probs)
        return np.clip(self._policy_to_design(actions), self.lower, self.upper)

    def _rewards(self, y: np.ndarray) -> np.ndarray:
        ok = np.isfinite(self.y)  # every value told so far, this batch included
        if not ok.any():
            return np.zeros(len(y))
        mean, std = float(np.mean(self.y[ok])), float(np.std(self.y[ok])) or 1.0
        r = -(y - mean) / std
        worst = float(np.min(-(self.y[ok] - mean) / std))
        return np.where(np.isfinite(y), r, worst)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        assert self._pending is not None  # the base class tells only what was asked
        actions, values, log_probs = self._pending
        rewards = self._rewards(y)
        buf = self.model.rollout_buffer
        start = np.ones(1, dtype=np.float32)
        for i in range(len(y)):  # a batch cut by the budget adds only its evaluated rows
            buf.add(
                self._obs,
                actions[i : i + 1],
                rewards[i : i + 1].astype(np.float32),
                start,
                values[i : i + 1],
                log_probs[i : i + 1],
            )
        self.model.num_timesteps += len(y)
        self._pending = None
        if buf.full:
            with self._global_rng, _one_torch_thread(self._torch):
                last_values = self._torch.zeros((1, 1))
                buf.compute_returns_and_advantage(
                    last_values=last_values, dones=np.ones(1, dtype=bool)
                )
                self.model._update_current_progress_remaining(
                    self.model.num_timesteps, self.model._total_timesteps
                )
                self.model.train()
                buf.reset()
            self.n_updates += 1

    def recommend(self) -> Recommendation:
        """The final policy's mean design (deterministic action)."""
        with self._global_rng, _one_torch_thread(self._torch):
            action, _ = self.model.predict(self._obs, deterministic=True)
        x = np.clip(
            self._policy_to_design(np.asarray(action).reshape(1, -1))[0], self.lower, self.upper
        )
        hit: np.ndarray | list[int] = (
            np.flatnonzero(np.all(self.X == x, axis=1)) if len(self.X) else []
        )
        f = float(self.y[hit[0]]) if len(hit) else float("nan")
        return Recommendation(x, f)
