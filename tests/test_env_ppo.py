"""A short PPO run on TetherNet-v0 (stable-baselines3): the README's six lines, slow."""

import numpy as np
import pytest


@pytest.mark.slow
def test_ppo_trains_on_tethernet_v0():
    pytest.importorskip("stable_baselines3", reason="pip install tethernet-gym[rl]")
    pytest.importorskip("rich", reason="pip install tethernet-gym[rl] (rich: SB3's progress bar)")
    import gymnasium as gym
    from stable_baselines3 import PPO

    import tethernet_gym  # noqa: F401 - registers the envs

    # the README's lines, on the coarse net to keep the test short
    env = gym.wrappers.RescaleAction(gym.make("TetherNet-v0", preset="chen2019-coarse"), -1, 1)
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, seed=0)
    model.learn(total_timesteps=320, progress_bar=True)
    obs, _ = env.reset(seed=0)
    _, de, terminated, _, info = env.step(model.predict(obs, deterministic=True)[0])

    assert terminated and np.isfinite(de) and de == -info["objective"]
    lo, hi = env.unwrapped.design_lower, env.unwrapped.design_upper
    assert np.all((lo <= info["design"]) & (info["design"] <= hi))
    # 320 one-step episodes: every step was a deployment
    assert model.num_timesteps == 320
