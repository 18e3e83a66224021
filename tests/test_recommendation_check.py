"""studies.recommendation_check: the rules pick what they say, and refuse a leaked seed."""

import numpy as np
import pytest

from studies.recommendation_check import pick


def _bowl_with_a_lucky_point(seed=0):
    """A noisy 2-D bowl (minimum at the centre) and one far point whose draw was lucky."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.0, 1.0, (60, 2))
    f = ((X - 0.5) ** 2).sum(axis=1) + 0.05 * rng.standard_normal(60)
    X = np.vstack([X, [0.95, 0.95]])
    f = np.append(f, f.min() - 0.2)  # the bowl says 0.405 there
    return X, f


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_model_rules_pass_over_the_lucky_point_that_best_seen_takes(seed):
    """best_seen takes the lucky far point; the nugget GP's posterior mean, and its
    pessimistic bound, recommend a point near the bowl's centre. Fails if a rule ignores
    the model or the GP interpolates the noise."""
    X, f = _bowl_with_a_lucky_point(seed)
    lo, hi = np.zeros(2), np.ones(2)
    assert pick("best_seen", X, f, lo, hi) == len(X) - 1
    for rule in ("gp_mean", "gp_mean+sd"):
        i = pick(rule, X, f, lo, hi)
        assert np.linalg.norm(X[i] - 0.5) < 0.25, (rule, X[i])


def test_units_do_not_change_the_pick():
    """The rules work in the unit box: scaling the bounds and the points alike picks the
    same index."""
    X, f = _bowl_with_a_lucky_point(3)
    lo, hi = np.array([-5.0, 10.0]), np.array([5.0, 30.0])
    Xs = lo + X * (hi - lo)
    for rule in ("mean", "gp_mean+sd"):
        assert pick(rule, Xs, f, lo, hi) == pick(rule, X, f, np.zeros(2), np.ones(2))


def test_a_store_whose_problem_changed_since_its_runs_is_refused(tmp_path, capsys):
    """Replaying a store scores its runs' recommendations on today's problem; after the default
    preset changed (v2 -> v3) that judged v2 runs on v3's net and exited 0. A store whose
    recorded problem configuration differs from today's is refused now, naming --store."""
    import json
    import shutil
    from pathlib import Path

    from studies.recommendation_check import STORE_FILES, main

    source = Path(__file__).resolve().parents[1] / "results" / "benchmark-robust-q4"
    store = tmp_path / "store"
    store.mkdir()
    for name in STORE_FILES:
        shutil.copy(source / name, store / name)
    config = json.loads((store / "config.json").read_text())
    problem = config["config"]["problems"][0]
    config["config"]["problem_configurations"][problem]["config"]["stiffness_unit"] = 99.0
    (store / "config.json").write_text(json.dumps(config))
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["--store", str(store), "--optimizers", "random", "--out", str(out)])
    assert exc.value.code == 2
    assert "--store" in capsys.readouterr().err and not out.exists()
