"""Gymnasium's and Stable-Baselines3's environment checkers on every registered TetherNet env.

The one message the checkers emit is their advice to normalise a Box action space to [-1, 1]:
docs/interfaces.md fixes ``action_space = Box(design_bounds())`` in stiffness units, [0, 10],
and the
PPO baseline meets the advice with ``RescaleAction``. Every other warning fails these tests.
"""

import re
import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

from tethernet_gym.envs.registration import ENVS

#: The checkers' normalisation advice (Gymnasium's and SB3's wording), the only warning allowed.
ACTION_SCALE_ADVICE = re.compile(r"recommend (you to )?us(e|ing) a symmetric and normalized")


def make(env_id, **kwargs):
    kwargs = {"preset": "chen2019-coarse", **kwargs}
    if env_id == "TetherNetRobust-v0":
        kwargs.setdefault("n_launches", 2)
    return gym.make(env_id, **kwargs)


def run_recording(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    return [str(w.message) for w in caught]


@pytest.mark.parametrize("env_id", sorted(ENVS))
def test_gymnasium_check_env_passes_with_render_checks(env_id):
    env = make(env_id)
    messages = run_recording(check_env, env.unwrapped)
    unexpected = [m for m in messages if not ACTION_SCALE_ADVICE.search(m)]
    assert unexpected == []
    # the advice is there because the action space keeps physical units, not by accident
    assert len(messages) == 1


@pytest.mark.parametrize("env_id", sorted(ENVS))
def test_stable_baselines3_check_env_passes(env_id):
    sb3_checker = pytest.importorskip(
        "stable_baselines3.common.env_checker", reason="pip install tethernet-gym[rl]"
    )
    env = make(env_id)
    messages = run_recording(sb3_checker.check_env, env.unwrapped, warn=True)
    assert [m for m in messages if not ACTION_SCALE_ADVICE.search(m)] == []


def test_rescaled_env_satisfies_the_normalisation_advice():
    env = gym.wrappers.RescaleAction(make("TetherNet-v0"), -1, 1)
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(env.action_space.high)
    assert terminated
    assert (info["design"] == env.unwrapped.action_space.high).all()
