"""The optimizers interface: minimize, get, available, results, history, callbacks, executors,
bad input, failed evaluations, adapters, determinism."""

import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import gymnasium
import numpy as np
import pandas as pd
import pytest
from extras import require_extra

import optimizers
from benchmarks.functions import ellipsoid, get_function
from optimizers import HISTORY_COLUMNS, Problem, ProblemEnv, env_problem, from_pymoo

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("rbfbs", "nsga2", "cmaes", "ppo", "random", "lhs", "optuna-tpe", "optuna-gp", "jade")
# small, fast settings per optimiser for interface tests (the algorithms are unchanged)
FAST = {
    "rbfbs": dict(
        n0=6, nsga_pop_size=20, nsga_generations=10, jade_pop_size=20, jade_generations=10
    ),
    "nsga2": dict(pop_size=6),
    "jade": dict(pop_size=6),
    "ppo": dict(n_steps=8, minibatch_size=4),
    "optuna-gp": dict(n_startup_trials=4),
}
BUDGET = 14


def _run(name, fun=ellipsoid, bounds=([-2] * 3, [2] * 3), budget=BUDGET, **kw):
    return optimizers.minimize(
        fun, bounds, budget, optimizer=name, seed=0, **{**FAST.get(name, {}), **kw}
    )


def test_available_names():
    assert set(NAMES) <= set(optimizers.available())


@pytest.mark.parametrize("name", NAMES)
def test_every_optimizer_spends_the_budget_within_bounds(name):
    res = _run(name)
    h = res.history
    assert list(h.columns) == list(HISTORY_COLUMNS)
    assert res.nfev == BUDGET == len(h)
    assert list(h.eval_index) == list(range(BUDGET))
    assert h.batch_index.is_monotonic_increasing and h.batch_index.iloc[-1] == res.nit - 1
    X = np.array(h.x.tolist())
    assert X.shape == (BUDGET, 3) and np.all(np.abs(X) <= 2)
    np.testing.assert_array_equal(h.f, ellipsoid(X))  # f is the value of x
    assert res.fun == h.f.min()
    np.testing.assert_array_equal(res.x, X[h.f.argmin()])
    assert (h.eval_seconds >= 0).all() and (h.optimizer_seconds >= 0).all()
    # optimizer_seconds is split evenly over a batch
    assert (h.groupby("batch_index").optimizer_seconds.nunique() == 1).all()
    assert res.success and res.message == "budget exhausted"
    assert res.optimizer == name
    x, f = res.recommendation
    assert x.shape == (3,) and np.all(np.abs(x) <= 2)
    assert np.isnan(f) or f in set(h.f)


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_history(name):
    a, b = _run(name), _run(name)
    pd.testing.assert_frame_equal(
        a.history[["x", "f", "batch_index", "origin"]],
        b.history[["x", "f", "batch_index", "origin"]],
    )


@pytest.mark.parametrize("name", ["rbfbs", "cmaes", "nsga2", "random", "optuna-tpe"])
def test_seeds_differ(name):
    a = _run(name)
    b = optimizers.minimize(
        ellipsoid, ([-2] * 3, [2] * 3), BUDGET, optimizer=name, seed=1, **FAST.get(name, {})
    )
    assert a.history.x.tolist() != b.history.x.tolist()


@pytest.mark.parametrize("name", NAMES)
def test_failed_evaluations_are_recorded_and_never_best(name):
    def broken(X):
        v = ellipsoid(X)
        v[X[:, 0] > 0.0] = np.nan
        v[X[:, 1] > 1.5] = np.inf
        return v

    res = _run(name, fun=broken, budget=20)
    h = res.history
    bad = ~np.isfinite(h.f)
    assert (h.failed == bad).all()
    assert bad.any(), "the test objective must fail somewhere"
    if (~bad).any():
        assert np.isfinite(res.fun) and res.x[0] <= 0.0 and res.x[1] <= 1.5
    assert res.nfev == 20


@pytest.mark.parametrize(
    "name", ["rbfbs", "cmaes", "nsga2", "random", "lhs", "optuna-tpe", "jade", "ppo"]
)
def test_everything_failed(name):
    res = _run(name, fun=lambda X: np.full(len(X), np.nan), budget=12)
    assert res.nfev == 12 and res.history.failed.all()
    assert not res.success and res.fun == np.inf and np.isnan(res.x).all()
    assert "every evaluation failed" in res.message


def test_callback_gets_each_batch_and_can_stop():
    seen = []

    def cb(rows):
        seen.append(rows)
        return len(seen) == 2

    res = optimizers.minimize(
        ellipsoid, ([-1] * 2, [1] * 2), 30, optimizer="random", batch_size=4, callback=cb
    )
    assert len(seen) == 2 and res.nfev == 8 and res.nit == 2
    assert res.message == "stopped by callback" and res.success
    assert all(list(r.columns) == list(HISTORY_COLUMNS) for r in seen)
    pd.testing.assert_frame_equal(pd.concat(seen, ignore_index=True), res.history)


def test_executor_histories_identical_with_1_and_3_workers():
    f = get_function("ellipsoid-4d")
    kw = dict(budget=21, optimizer="rbfbs", seed=3, **FAST["rbfbs"])
    runs = []
    for workers in (1, 3):
        with ProcessPoolExecutor(workers) as pool:
            runs.append(optimizers.minimize(f, executor=pool, **kw))
    runs.append(optimizers.minimize(f, **kw))  # no executor: one vectorised call per batch
    cols = ["eval_index", "batch_index", "x", "f", "failed", "origin"]
    for other in runs[1:]:
        pd.testing.assert_frame_equal(runs[0].history[cols], other.history[cols])
    assert (runs[0].history.eval_seconds > 0).all()


def test_dask_executor():
    distributed = pytest.importorskip("dask.distributed", reason="pip install tethernet-gym[dask]")
    f = get_function("ellipsoid-3d")
    kw = dict(budget=15, optimizer="rbfbs", seed=0, **FAST["rbfbs"])
    with distributed.Client(
        processes=False, n_workers=2, threads_per_worker=1, dashboard_address=None
    ) as client:
        res = optimizers.minimize(f, executor=client.get_executor(), **kw)
    assert res.history.f.tolist() == optimizers.minimize(f, **kw).history.f.tolist()


def test_problem_in_place_of_fun_and_bounds():
    f = get_function("ellipsoid-2d")
    a = optimizers.minimize(f, budget=10, optimizer="lhs")
    b = optimizers.minimize(f, 10, optimizer="lhs")
    c = optimizers.minimize(f.fun, f.bounds, 10, optimizer="lhs")
    assert a.history.f.tolist() == b.history.f.tolist() == c.history.f.tolist()
    with pytest.raises(ValueError, match="bounds"):
        optimizers.minimize(f, f.bounds, 10)


def test_ask_tell_by_hand_matches_minimize():
    f = get_function("rosenbrock-2d")
    opt = optimizers.get("cmaes", bounds=f.bounds, seed=4)
    while len(opt.y) < 30:
        X = opt.ask()
        opt.tell(X, f(X))
    res = optimizers.minimize(f, budget=30, optimizer="cmaes", seed=4)
    np.testing.assert_array_equal(np.array(res.history.x.tolist()), opt.X[:30])
    x, fx = opt.recommend()
    assert np.isnan(fx)  # the CMA-ES mean was never evaluated
    assert opt.best_seen().f == res.fun


# -- bad input -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "bounds, pattern",
    [
        (([0, 1], [1, 1]), "lower must be < upper"),
        (([2], [1]), "lower must be < upper"),
        (([0, -np.inf], [1, 1]), "finite"),
        (([0, np.nan], [1, 1]), "finite"),
        (([0, 0], [1, 1, 1]), "same non-zero length"),
        (([], []), "same non-zero length"),
        ((0, 1, 2), "pair"),
        ((["a"], ["b"]), "numeric"),
    ],
)
def test_bad_bounds(bounds, pattern):
    with pytest.raises(ValueError, match=f"bounds: .*{pattern}"):
        optimizers.minimize(ellipsoid, bounds, 20, optimizer="random")


@pytest.mark.parametrize("budget", [0, -3, 2.5, "10", None])
def test_bad_budget(budget):
    with pytest.raises(ValueError, match="budget"):
        optimizers.minimize(ellipsoid, ([0], [1]), budget, optimizer="random")


def test_budget_below_initial_design_names_it():
    with pytest.raises(ValueError, match=r"budget: 5 .* initial design of rbfbs \(12"):
        optimizers.minimize(ellipsoid, ([0], [1]), 5)
    with pytest.raises(ValueError, match="budget"):
        optimizers.get("nsga2", bounds=([0], [1]), budget=5, pop_size=10)


def test_unknown_optimizer_and_option():
    with pytest.raises(ValueError, match="optimizer: unknown optimizer 'simplex'.*rbfbs"):
        optimizers.minimize(ellipsoid, ([0], [1]), 20, optimizer="simplex")
    with pytest.raises(ValueError, match="options: random"):
        optimizers.minimize(ellipsoid, ([0], [1]), 20, optimizer="random", colour="red")


def test_bad_objective_output_and_tell_shapes():
    with pytest.raises(ValueError, match="fun: returned 1 values for 3 points"):
        optimizers.minimize(lambda X: [1.0], ([0], [1]), 6, optimizer="random", batch_size=3)
    opt = optimizers.get("random", bounds=([0, 0], [1, 1]))
    with pytest.raises(ValueError, match="X"):
        opt.tell(np.zeros((2, 3)), [1, 2])
    with pytest.raises(ValueError, match="y"):
        opt.tell(np.zeros((2, 2)), [1, 2, 3])


def test_objective_exception_propagates():
    def boom(X):
        raise RuntimeError("simulator crashed")

    with pytest.raises(RuntimeError, match="crashed"):
        optimizers.minimize(boom, ([0], [1]), 5, optimizer="random")


# -- adapters ---------------------------------------------------------------------------------
def test_from_pymoo():
    from pymoo.problems import get_problem

    p = from_pymoo(get_problem("sphere", n_var=3))
    assert p.dim == 3 and p.name == "sphere-3d"
    X = np.array([[0.5, 0.5, 0.5], [0.0, 1.0, 0.5]])
    np.testing.assert_allclose(p(X), ((X - 0.5) ** 2).sum(1))
    res = optimizers.minimize(p, budget=8, optimizer="lhs")
    assert res.nfev == 8


def _make_test_env():
    return ProblemEnv(get_function("rosenbrock-2d"))


def test_one_step_env_round_trip():
    f = get_function("rosenbrock-2d")
    env = ProblemEnv(f)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.0], dtype=np.float32))
    assert terminated and not truncated and info["objective"] == 1.0 and reward == -1.0

    gymnasium.register("OneStepRosenbrock-v0", entry_point=_make_test_env)
    try:
        for source in ("OneStepRosenbrock-v0", _make_test_env):
            p = env_problem(source)
            np.testing.assert_array_equal(p.lower, f.lower)
            X = np.array([[0.0, 0.0], [1.0, 1.0], [0.5, -1.0]])
            np.testing.assert_allclose(p(X), f(X), rtol=1e-6)
        res = optimizers.minimize(env_problem("OneStepRosenbrock-v0"), budget=12, optimizer="lhs")
        assert res.nfev == 12
    finally:
        gymnasium.registry.pop("OneStepRosenbrock-v0", None)


def test_env_problem_without_objective_uses_minus_reward():
    class RewardOnly(ProblemEnv):
        def step(self, action):
            obs, reward, term, trunc, info = super().step(action)
            return obs, reward, term, trunc, {}

    p = env_problem(lambda: RewardOnly(get_function("ellipsoid-2d")))
    assert p(np.array([[1.0, 1.0]]))[0] == pytest.approx(3.0)


def test_problem_validation():
    with pytest.raises(ValueError, match="fun"):
        Problem(3, ([0], [1]))
    with pytest.raises(ValueError, match="bounds"):
        Problem(ellipsoid, ([1], [0]))


def test_torch_and_optuna_are_imported_lazily():
    code = (
        "import sys, numpy as np, optimizers;"
        "optimizers.minimize(lambda X: X.sum(1), ([0], [1]), 20, optimizer='rbfbs', n0=4);"
        "optimizers.minimize(lambda X: X.sum(1), ([0], [1]), 20, optimizer='cmaes');"
        "bad = [m for m in ('torch', 'optuna', 'stable_baselines3') if m in sys.modules];"
        "assert not bad, bad"
    )
    subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        cwd=ROOT,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )


@pytest.mark.parametrize("name", ["cmaes", "ppo"])
def test_global_rng_untouched_and_ignored(name):
    # pycma and SB3 draw from global RNGs; the optimisers keep those streams private
    np.random.seed(123)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = _run(name)
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    np.random.rand(7)  # noqa: NPY002 - disturbing the global RNG between runs changes nothing
    b = _run(name)
    assert a.history.x.tolist() == b.history.x.tolist()


# -- the baselines do what they are for -------------------------------------------------------
def test_cmaes_converges_on_a_smooth_problem():
    res = optimizers.minimize(get_function("ellipsoid-5d"), budget=600, optimizer="cmaes")
    assert res.fun < 1e-4


def test_nsga2_and_tpe_improve_on_random():
    require_extra("optuna", "optuna")
    f = get_function("ellipsoid-4d")
    rand = np.median(
        [optimizers.minimize(f, budget=150, optimizer="random", seed=s).fun for s in range(3)]
    )
    for name in ("nsga2", "optuna-tpe"):
        med = np.median(
            [optimizers.minimize(f, budget=150, optimizer=name, seed=s).fun for s in range(3)]
        )
        assert med < rand, name


def test_ppo_history_does_not_depend_on_torch_threads():
    """The runner gives each worker cores // K threads, so `--workers 1` and `--workers 2`
    ran PPO with 2 and 1 torch threads, and its float32 updates came out in other last bits:
    a replay of results/benchmark-100-q1 with 2 threads parted from the stored runs at the
    first update (evaluation 32). PPO now computes with one thread whatever the process has,
    and gives the caller's setting back."""
    require_extra("rl", "torch", "stable_baselines3")
    import torch

    f = get_function("ellipsoid-5d")
    outer = torch.get_num_threads()
    try:
        for seed in range(6):  # before the fix seed 2 parted at the first update
            runs = []
            for threads in (1, 2):
                torch.set_num_threads(threads)
                res = optimizers.minimize(f, budget=40, optimizer="ppo", seed=seed, batch_size=1)
                assert torch.get_num_threads() == threads
                runs.append((np.stack(res.history.x.to_numpy()), res.recommendation.x))
            assert np.array_equal(runs[0][0], runs[1][0]), seed
            assert np.array_equal(runs[0][1], runs[1][1]), seed
    finally:
        torch.set_num_threads(outer)


def test_ppo_policy_learns_and_reports_its_mean():
    require_extra("rl", "torch", "stable_baselines3")
    f = get_function("ellipsoid-5d")
    res = optimizers.minimize(f, budget=320, optimizer="ppo", seed=0)
    f_all = res.history.f.to_numpy()
    assert np.median(f_all[-64:]) < 0.6 * np.median(f_all[:64])
    x_mean, f_mean = res.recommendation
    assert np.isnan(f_mean) and not np.array_equal(x_mean, res.x)
    # the final policy's mean design is better than a typical first-rollout design
    assert f(x_mean)[0] < np.median(f_all[:64])
