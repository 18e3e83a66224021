"""The ablation harness scores recommendations by the noise-free value, with one noise stream per
seed shared by every variant (common random numbers)."""

import numpy as np
import pytest

from benchmarks.functions import get_function
from studies.optimizer_ablation import box_sd, make_problem, run_one, summarise


def test_noisy_problem_is_noisy_and_scored_without_noise():
    """The objective differs from the function by noise of the stated size; the score is the
    function itself (it would fail if the score saw the noise)."""
    f = get_function("sphere-3d")
    objective, bounds, score = make_problem("sphere-3d~0.1", seed=0)
    X = np.random.default_rng(0).uniform(-100, 100, (2000, 3))
    resid = objective(X) - f(X)
    assert abs(np.std(resid) / (0.1 * box_sd(f)) - 1) < 0.1
    assert score(X[0]) == f(X[:1])[0]
    # the same seed gives the same noise stream (common random numbers), another seed another
    again, _, _ = make_problem("sphere-3d~0.1", seed=0)
    other, _, _ = make_problem("sphere-3d~0.1", seed=1)
    np.testing.assert_array_equal(again(X) - f(X), resid)
    assert not np.allclose(other(X) - f(X), resid)


def test_run_one_scores_the_recommendation_at_each_budget():
    """Random search recommends its best *noisy* observation; the score is that point's
    noise-free value, recomputed here by replaying the same run."""
    import optimizers

    run = run_one("sphere-3d~0.1", ("random", "random", {}), 0, [5, 10], batch_size=2)
    assert set(run["scores"]) == {5, 10}
    objective, bounds, score = make_problem("sphere-3d~0.1", seed=0)
    opt = optimizers.get("random", bounds=bounds, seed=0, batch_size=2, budget=10)
    noisy = []
    while len(opt.y) < 10:
        X = opt.ask()
        y = objective(X)
        opt.tell(X, y)
        noisy.append(y)
    x_best = opt.X[int(np.argmin(np.concatenate(noisy)))]
    assert run["scores"][10] == score(x_best)
    assert run["scores"][10] != float(np.min(np.concatenate(noisy)))  # not the noisy value
    text = summarise([run], [5, 10])
    assert "sphere-3d~0.1" in text and "random" in text


def test_the_benchmarks_noisy_track_is_scored_without_noise():
    """``noisy-ellipsoid-10d`` (the benchmark's multiplicative noise) is optimised noisy and
    scored on the noise-free Ellipsoid; fails if the score were the noisy value."""
    objective, _, score = make_problem("noisy-ellipsoid-10d", seed=0)
    x = np.full(10, 0.3)
    clean = float(get_function("ellipsoid-10d")(x[None, :])[0])
    assert float(objective(x[None, :])[0]) != pytest.approx(clean)
    assert score(x) == clean
