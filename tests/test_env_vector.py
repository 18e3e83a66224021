"""The vector forms: one batched kernel call per step, the same results as SyncVectorEnv."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

from tethernet_gym import kernels

COARSE = "chen2019-coarse"
ENV_IDS = ("TetherNet-v0", "TetherNetRandomized-v0", "TetherNetRobust-v0")


def kwargs_for(env_id):
    kw = {"preset": COARSE}
    if env_id == "TetherNetRobust-v0":
        kw["n_launches"] = 2
    return kw


def designs(n, d, seed=0):
    return np.random.default_rng(seed).uniform(0, 10, size=(n, d)).astype(np.float32)


def test_make_vec_gives_the_batched_vector_env():
    envs = gym.make_vec(
        "TetherNet-v0", num_envs=3, vectorization_mode="vector_entry_point", preset=COARSE
    )
    assert repr(envs) == "TetherNetVectorEnv(TetherNet-v0, num_envs=3)"
    assert envs.action_space.shape == (3, 3) and envs.observation_space.shape == (3, 3)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_one_step_of_n_envs_is_one_batched_kernel_call(env_id, monkeypatch):
    calls = []
    real = kernels.run_batch

    def counting(net, launches, records):
        calls.append(launches.pos.shape[0])
        return real(net, launches, records)

    monkeypatch.setattr(kernels, "run_batch", counting)
    n = 4
    envs = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs_for(env_id)
    )
    envs.reset(seed=0)
    envs.step(designs(n, envs.single_action_space.shape[0]))
    runs_per_env = 2 if env_id == "TetherNetRobust-v0" else 1
    assert calls == [n * runs_per_env]


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_vector_env_matches_sync_vector_env_bit_for_bit(env_id, mode):
    n = 3
    kw = kwargs_for(env_id)
    vec = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kw
    )
    sync = gym.make_vec(
        env_id, num_envs=n, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kw
    )
    obs_v, info_v = vec.reset(seed=5)
    obs_s, info_s = sync.reset(seed=5)
    np.testing.assert_array_equal(obs_v, obs_s)
    assert sorted(info_v) == sorted(info_s)
    d = vec.single_action_space.shape[0]
    for k in range(3):
        a = designs(n, d, seed=k)
        out_v, out_s = vec.step(a), sync.step(a)
        for x, y in zip(out_v[:4], out_s[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        assert sorted(out_v[4]) == sorted(out_s[4])
        key = "final_info" if mode == AutoresetMode.SAME_STEP else None
        iv = out_v[4][key] if key else out_v[4]
        is_ = out_s[4][key] if key else out_s[4]
        if "objective" in iv:
            np.testing.assert_array_equal(iv["objective"], is_["objective"])
            np.testing.assert_array_equal(iv["design"], is_["design"])


def test_next_step_autoreset_resets_after_the_episode():
    n = 2
    envs = gym.make_vec(
        "TetherNet-v0", num_envs=n, vectorization_mode="vector_entry_point", preset=COARSE
    )
    envs.reset(seed=0)
    a = designs(n, 3)
    _, r, term, trunc, info = envs.step(a)
    assert term.all() and not trunc.any() and (r > 0).all()
    np.testing.assert_array_equal(info["objective"], -r)
    _, r, term, _, info = envs.step(a)  # the autoreset step: no deployment, reward 0
    assert (r == 0).all() and not term.any() and "objective" not in info
    _, r2, term, _, _ = envs.step(a)
    assert term.all() and (r2 > 0).all()


def test_same_step_autoreset_deploys_every_step():
    n = 2
    envs = gym.make_vec(
        "TetherNetRandomized-v0",
        num_envs=n,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        preset=COARSE,
    )
    obs0, _ = envs.reset(seed=0)
    obs1, r, term, _, info = envs.step(designs(n, 3))
    assert term.all() and info["_final_obs"].all()
    np.testing.assert_array_equal(np.stack(info["final_obs"]), obs0)
    assert not np.array_equal(obs1, obs0)  # the next episode's launches
    np.testing.assert_array_equal(info["final_info"]["objective"], -r)


def test_vector_env_errors():
    envs = gym.make_vec(
        "TetherNet-v0", num_envs=2, vectorization_mode="vector_entry_point", preset=COARSE
    )
    with pytest.raises(ResetNeeded):
        envs.step(designs(2, 3))
    envs.reset(seed=0)
    bad = designs(2, 3).astype(float)
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"actions\[1\]\[0\]=nan"):
        envs.step(bad)
    with pytest.raises(ValueError, match="shape"):
        envs.step(designs(3, 3))
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec("TetherNet-v0", num_envs=0, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match="autoreset_mode"):
        gym.make_vec(
            "TetherNet-v0",
            num_envs=2,
            vectorization_mode="vector_entry_point",
            autoreset_mode="sometimes",
        )


def test_disabled_autoreset_needs_a_masked_reset():
    envs = gym.make_vec(
        "TetherNet-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
        preset=COARSE,
    )
    envs.reset(seed=0)
    envs.step(designs(2, 3))
    with pytest.raises(ResetNeeded):
        envs.step(designs(2, 3))
    envs.reset(options={"reset_mask": np.array([True, True])})
    _, r, term, _, _ = envs.step(designs(2, 3))
    assert term.all()


def test_vector_render_gives_one_frame_per_env():
    envs = gym.make_vec(
        "TetherNet-v0",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        preset=COARSE,
        render_mode="rgb_array",
    )
    envs.reset(seed=0)
    envs.step(designs(2, 3))
    frames = envs.render()
    assert len(frames) == 2 and all(f.shape[-1] == 3 and f.dtype == np.uint8 for f in frames)
