"""TetherNet-v0 and its variants: the contract of docs/interfaces.md "Gymnasium" and issue 3."""

import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded

import tethernet_gym as tg
from tethernet_gym.envs import EvaluationCost

COARSE = "chen2019-coarse"
ENV_IDS = ("TetherNet-v0", "TetherNetRandomized-v0", "TetherNetRobust-v0")


def make(env_id="TetherNet-v0", **kwargs):
    kwargs.setdefault("preset", COARSE)
    if env_id == "TetherNetRobust-v0":
        kwargs.setdefault("n_launches", 2)
    return gym.make(env_id, **kwargs)


def mid_design(env):
    return (env.action_space.low + env.action_space.high) / 2


def same(a, b):
    """Equal, bit for bit, NaN equal to NaN (a diverged or censored run has NaN metrics)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    return a == b


# -- registration ------------------------------------------------------------------------------
def test_import_registers_every_env_cheaply():
    code = (
        "import sys, tethernet_gym, gymnasium as gym\n"
        "ids = [i for i in gym.registry if i.startswith('TetherNet')]\n"
        "heavy = [m for m in ('torch', 'stable_baselines3', 'matplotlib', "
        "'tethernet_gym.envs.tethernet') if m in sys.modules]\n"
        "print(sorted(ids), heavy)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == f"{sorted(ENV_IDS)} []"


def test_module_prefix_form_works_without_import():
    code = (
        "import gymnasium as gym\n"
        "env = gym.make('tethernet_gym:TetherNet-v0', preset='chen2019-coarse')\n"
        "print(env.unwrapped.spec.id, env.action_space.shape)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "TetherNet-v0 (3,)"


# -- spaces and kwargs -------------------------------------------------------------------------
def test_action_space_is_design_bounds_in_stiffness_units():
    env = gym.make("TetherNet-v0")
    lo, hi = tg.design_bounds("chen2019")
    assert isinstance(env.action_space, gym.spaces.Box)
    assert env.action_space.dtype == np.float32
    np.testing.assert_array_equal(env.action_space.low, lo.astype(np.float32))
    np.testing.assert_array_equal(env.action_space.high, hi.astype(np.float32))


def test_overrides_pass_through_and_change_the_action_length():
    env = gym.make("TetherNet-v0", n_knots=12)
    assert env.action_space.shape == (tg.get_preset("chen2019").replace(n_knots=12).design_length,)
    assert env.unwrapped.config.n_knots == 12
    with pytest.raises(ValueError, match="no_such_field"):
        gym.make("TetherNet-v0", no_such_field=1)
    with pytest.raises(ValueError, match="n_knots"):
        gym.make("TetherNet-v0", n_knots=1)


def test_observation_describes_the_launch_and_is_constant_for_v0():
    env = make()
    cfg = tg.get_preset(COARSE)
    obs1, _ = env.reset(seed=0)
    obs2, _ = env.reset(seed=99)
    expected = np.array([cfg.launch_speed, cfg.launch_angle_deg, 1.0], dtype=np.float32)
    np.testing.assert_array_equal(obs1, expected)
    np.testing.assert_array_equal(obs2, expected)
    assert obs1 in env.observation_space


# -- reward and info ---------------------------------------------------------------------------
def test_reward_equals_simulate_de_on_the_paper_preset(x_star):
    env = gym.make("TetherNet-v0")
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(x_star)
    run = tg.simulate(x_star)
    assert reward == run.metrics["de"]
    assert terminated is True and truncated is False
    assert info["objective"] == -reward
    for key, value in run.metrics.items():
        assert same(info[key], value), key
    np.testing.assert_array_equal(info["design"], x_star)
    assert info["design"].dtype == np.float64
    assert info["action_clipped"] is False
    cost = info["cost"]
    assert isinstance(cost, EvaluationCost)
    assert cost.steps == run.metrics["steps"] and cost.runs == 1
    assert cost.dt == tg.get_preset("chen2019").dt and cost.wall_time_s > 0


def test_reward_with_overrides_equals_simulate_with_them():
    env = make(n_knots=7, t_max=5.0)
    x = np.linspace(1.0, 6.0, env.action_space.shape[0])
    env.reset()
    _, reward, *_ = env.step(x)
    assert reward == tg.simulate(x, COARSE, n_knots=7, t_max=5.0).metrics["de"]


def test_snapshots_for_rendering_do_not_change_the_physics():
    x = np.array([1.0, 4.0, 8.0])
    rewards = []
    for mode in (None, "rgb_array"):
        env = make(render_mode=mode)
        env.reset(seed=0)
        rewards.append(env.step(x)[1])
    assert rewards[0] == rewards[1]


def test_diverged_run_gets_reward_zero_not_nan():
    # a speed limit just above the launch speed flags the run as diverged at once
    env = make(divergence_speed_factor=1.01)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(mid_design(env))
    assert info["diverged"] is True and math.isnan(info["de"])
    assert reward == 0.0 and info["objective"] == 0.0 and terminated


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_seeded_reset_and_same_action_give_identical_reward_and_info(env_id):
    env = make(env_id)
    results = []
    for _ in range(2):
        obs0, info0 = env.reset(seed=7)
        obs, reward, terminated, truncated, info = env.step(mid_design(env))
        results.append((obs0, info0, obs, reward, terminated, truncated, info))
    a, b = results
    assert same(a, b)
    # the wall time is a measurement: equality of costs ignores it, the rest is exact
    assert a[-1]["cost"] == b[-1]["cost"]


# -- variants ----------------------------------------------------------------------------------
def test_randomized_same_seed_same_launch_different_seeds_different():
    env = make("TetherNetRandomized-v0")
    o1, i1 = env.reset(seed=3)
    o2, i2 = env.reset(seed=3)
    o3, i3 = env.reset(seed=4)
    assert same(o1, o2) and same(i1, i2)
    assert not np.any(o1 == o3)
    o4, _ = env.reset()  # unseeded: continues the generator
    assert not np.array_equal(o3, o4)
    for o in (o1, o3, o4):
        assert o in env.observation_space


def test_randomized_draws_follow_the_documented_distributions():
    env = make(
        "TetherNetRandomized-v0", speed_spread=0.1, angle_spread_deg=5.0, stiffness_spread=0.2
    )
    cfg = tg.get_preset(COARSE)
    draws = np.array([env.reset(seed=s)[0] for s in range(200)], dtype=float)
    v0, a0 = cfg.launch_speed, cfg.launch_angle_deg
    assert np.all(np.abs(draws[:, 0] / v0 - 1) <= 0.1 + 1e-6)
    assert np.all(np.abs(draws[:, 1] - a0) <= 5.0 + 1e-5)
    assert np.all(np.abs(draws[:, 2] - 1) <= 0.2 + 1e-6)
    # uniform: the spread fills the interval (a constant would not)
    assert np.ptp(draws[:, 0]) > 0.15 * v0 and np.ptp(draws[:, 2]) > 0.3


def test_randomized_reward_is_the_deployment_under_the_drawn_launch():
    env = make("TetherNetRandomized-v0")
    x = np.array([2.0, 5.0, 7.0])
    env.reset(seed=11)
    _, reward, _, _, info = env.step(x)
    cfg = tg.get_preset(COARSE)
    run = tg.simulate(
        x,
        COARSE,
        launch_speed=info["launch_speed"],
        launch_angle_deg=info["launch_angle_deg"],
        stiffness_unit=cfg.stiffness_unit * info["stiffness_scale"],
        seed=info["launch_seed"],
    )
    assert reward == run.metrics["de"]


def test_randomized_spreads_are_validated():
    with pytest.raises(ValueError, match="speed_spread"):
        make("TetherNetRandomized-v0", speed_spread=1.5)
    with pytest.raises(ValueError, match="angle_spread_deg"):
        make("TetherNetRandomized-v0", angle_spread_deg=-1)


def test_robust_reward_is_the_mean_over_k_noisy_launches():
    env = make("TetherNetRobust-v0", n_launches=3)
    x = mid_design(env)
    env.reset(seed=0)
    _, r1, _, _, info = env.step(x)
    assert info["cost"].runs == 3 and info["de_launches"].shape == (3,)
    assert r1 == info["de_mean"] == pytest.approx(info["de_launches"].mean(), abs=0)
    assert info["de_worst"] <= r1 <= info["de_best"]
    assert info["de_std"] == pytest.approx(info["de_launches"].std())
    assert len(info["launches"]) == 3 and "de" in info["launches"][0]
    assert info["cost"].steps == sum(m["steps"] for m in info["launches"])
    env.reset(seed=1)
    _, r2, *_ = env.step(x)
    assert r1 != r2  # a noisy objective: another episode, other launches
    with pytest.raises(ValueError, match="n_launches"):
        make("TetherNetRobust-v0", n_launches=0)


def test_fidelity_scales_the_time_step_and_the_cost():
    x = np.array([3.0, 3.0, 3.0])
    costs = {}
    for f in (1.0, 0.5):
        env = make(fidelity=f)
        env.reset(seed=0)
        costs[f] = env.step(x)[4]["cost"]
    base = tg.get_preset(COARSE).dt
    assert costs[1.0].dt == base and costs[0.5].dt == base / 0.5
    assert costs[0.5].fidelity == 0.5
    assert costs[0.5].steps < 0.7 * costs[1.0].steps
    cfg = tg.get_preset(COARSE)
    bound = tg.stable_time_step(cfg, tg.design_bounds(COARSE)[1])
    too_low = 0.5 * cfg.dt / bound
    with pytest.raises(ValueError, match="fidelity"):
        make(fidelity=too_low)
    with pytest.raises(ValueError, match="fidelity"):
        make(fidelity=float("nan"))


# -- bad actions and episode order -------------------------------------------------------------
@pytest.mark.parametrize(
    ("action", "message"),
    [
        ([1.0, float("nan"), 2.0], r"action\[1\]=nan"),
        ([1.0, 2.0, float("inf")], r"action\[2\]=inf"),
        ([1.0, 2.0], r"shape \(3,\).*\(2,\)"),
        ([[1.0, 2.0, 3.0]], r"shape \(3,\).*\(1, 3\)"),
        (["a", "b", "c"], r"action: expected real numbers, got 'a'"),
        ("123", r"action: expected numbers, got the text '123'"),
        ([True, False, True], r"action: expected real numbers, got True"),
        ([1j, 1.0, 1.0], r"action: expected real numbers, got 1j"),
        ([[1.0], 2.0, 3.0], r"action: cannot read .* \(ragged"),
    ],
)
def test_bad_actions_raise_value_error_naming_the_problem(action, message):
    """Strings of digits, booleans and complex numbers were read as designs by numpy before
    issue 16; each now raises DesignError naming the action."""
    from tethernet_gym.errors import DesignError

    env = make()
    env.reset(seed=0)
    with pytest.raises(DesignError, match=message):
        env.step(action)


def test_out_of_bounds_actions_are_clipped_and_say_so():
    env = make()
    env.reset(seed=0)
    hi = env.action_space.high.astype(float)
    _, reward, _, _, info = env.step([-1.0, 5.0, hi[2] + 3.0])
    assert info["action_clipped"] is True
    np.testing.assert_array_equal(info["design"], [0.0, 5.0, hi[2]])
    assert reward == tg.simulate([0.0, 5.0, hi[2]], COARSE).metrics["de"]


@pytest.mark.parametrize("unwrapped", [False, True])
def test_step_before_reset_and_after_the_end_raise_reset_needed(unwrapped):
    env = make()
    env = env.unwrapped if unwrapped else env
    with pytest.raises(ResetNeeded):
        env.step(mid_design(env))
    env.reset(seed=0)
    env.step(mid_design(env))
    with pytest.raises(ResetNeeded):
        env.step(mid_design(env))
    env.reset()
    env.step(mid_design(env))  # a new episode steps again


def test_reset_rejects_options():
    env = make()
    env.reset(options={})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"launch_speed": 10})
