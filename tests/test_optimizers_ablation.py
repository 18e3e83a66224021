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


def test_an_interrupted_study_resumes_without_rerunning_finished_runs(tmp_path, monkeypatch):
    """The second invocation with the same arguments reruns nothing and writes the same runs;
    a changed budget is a different run. Fails if finished runs were recomputed (the first
    release of the script kept everything in memory until the end)."""
    import studies.optimizer_ablation as ab

    argv = ["--study", "plus-peers", "--problems", "sphere-3d~0.1", "--variants", "random"]
    argv += ["--seeds", "2", "--batch-size", "2", "--budgets", "4", "--out", str(tmp_path)]
    assert ab.main(argv) == 0
    first = ab.load_runs(tmp_path / "plus-peers.json")
    calls = []
    real = ab.run_one
    monkeypatch.setattr(ab, "run_one", lambda *a, **k: calls.append(a) or real(*a, **k))
    assert ab.main(argv) == 0
    assert calls == [] and ab.load_runs(tmp_path / "plus-peers.json") == first
    assert ab.main(argv[:-3] + ["6", "--out", str(tmp_path)]) == 0
    assert len(calls) == 2


def test_paired_rows_compare_each_variant_with_the_first_seed_by_seed():
    """Differences are taken per seed (variant minus the first), not between medians."""
    from studies.optimizer_ablation import paired_lines

    runs = [
        {"variant": v, "seed": s, "scores": {10: base + s + shift}}
        for s in range(6)
        for v, base, shift in (("a", 0.0, 0.0), ("b", 100.0, -100.0 - (s % 2)))
    ]
    text = "\n".join(paired_lines(runs, ["a", "b"], [10]))
    # b - a = -(s % 2): median -0.5, three seeds won, p from three nonzero differences
    assert "| b | -0.5, 3/0 of 6, " in text


def test_extending_a_study_to_other_seeds_keeps_the_earlier_seeds_runs(tmp_path):
    """``--first-seed`` with the same tag extends the file: the earlier seeds' runs stay in
    the JSON. Fails if a later invocation wrote only its own runs (the earlier ones lost)."""
    import studies.optimizer_ablation as ab

    argv = ["--study", "plus-peers", "--problems", "sphere-3d~0.1", "--variants", "random"]
    argv += ["--batch-size", "2", "--budgets", "4", "--out", str(tmp_path)]
    assert ab.main(argv + ["--seeds", "2"]) == 0
    assert ab.main(argv + ["--seeds", "1", "--first-seed", "2"]) == 0
    seeds = sorted(r["seed"] for r in ab.load_runs(tmp_path / "plus-peers.json"))
    assert seeds == [0, 1, 2]
