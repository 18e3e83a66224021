"""The peers run through their own libraries (BoTorch qLogNEI, TuRBO-1, pySOT DYCORS, Optuna with
the constant liar) and ``rbfbs-plus``: same seed same points, batch shapes at q = 1 and 4,
bounds, failed evaluations, recommendations, progress on a sphere; the missing-library path.

Each is skipped, with the extra to install, when its library is absent."""

import importlib.util

import numpy as np
import pytest

import optimizers
from optimizers.dependencies import MissingDependencyError

REQUIRES = {
    "botorch-qlognei": ("botorch", "bo"),
    "turbo": ("botorch", "bo"),
    "pysot-dycors": ("pySOT", "pysot"),
    "optuna-tpe": ("optuna", "optuna"),
    "rbfbs-plus": ("scipy", "core"),
}
# small inner searches keep the tests quick; the algorithms are unchanged
FAST = {
    "botorch-qlognei": dict(n_init=6, num_restarts=2, raw_samples=32, mc_samples=32),
    "turbo": dict(n_init=6, n_candidates=200),
    "pysot-dycors": {},
    "optuna-tpe": {},
    "rbfbs-plus": dict(n0=6),
}
NAMES = tuple(REQUIRES)
BOUNDS = ([-2.0, -1.0, 0.0], [2.0, 3.0, 1.0])


def _need(name):
    module, extra = REQUIRES[name]
    if extra == "core":
        return
    pytest.importorskip(
        module, reason=f"{name} needs the '{extra}' extra: pip install 'tethernet-gym[{extra}]'"
    )


def _sphere(X):
    return np.sum((np.asarray(X) - 0.3) ** 2, axis=1)


def _run(name, q, budget=14, seed=0, fun=_sphere, **kw):
    _need(name)
    return optimizers.minimize(
        fun, BOUNDS, budget, optimizer=name, seed=seed, batch_size=q, **{**FAST[name], **kw}
    )


@pytest.mark.parametrize("q", [1, 4])
@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_points_batch_shape_and_bounds(name, q):
    """Fails if a library draws from an unseeded stream (the two runs would differ), if a
    batch is not q points, or if a point leaves the box."""
    a, b = _run(name, q, budget=11), _run(name, q, budget=11)
    Xa, Xb = np.array(a.history.x.tolist()), np.array(b.history.x.tolist())
    np.testing.assert_array_equal(Xa, Xb)
    assert Xa.shape == (11, 3)
    assert np.all(Xa >= BOUNDS[0]) and np.all(Xa <= BOUNDS[1])
    sizes = a.history.groupby("batch_index").size().to_numpy()
    assert np.all(sizes[:-1] == q) and sizes[-1] <= q  # the last batch is cut to the budget
    c = _run(name, q, budget=11, seed=1)
    assert not np.array_equal(Xa, np.array(c.history.x.tolist()))


@pytest.mark.parametrize("name", NAMES)
def test_failed_evaluations_and_recommendation(name):
    """Half the box fails (NaN): the run goes on, no failed point is best or recommended."""

    def half_broken(X):
        v = _sphere(X)
        v[np.asarray(X)[:, 0] > 0.5] = np.nan
        return v

    res = _run(name, 4, budget=24, fun=half_broken)
    h = res.history
    assert h.failed.any() and not h.failed.all()
    x, f = res.recommendation
    assert x[0] <= 0.5 and np.isfinite(f)
    assert f in set(h.f[~h.failed])


@pytest.mark.parametrize("name", NAMES)
def test_progress_on_a_sphere(name):
    """After 40 evaluations the recommendation beats the median (over 5 seeds) of the best of 40
    uniform random points, and the run's own first 8 points tenfold (a broken model or infill
    would not)."""
    res = _run(name, 4, budget=40)
    rand = np.median(
        [optimizers.minimize(_sphere, BOUNDS, 40, optimizer="random", seed=s).fun for s in range(5)]
    )
    value = _sphere(res.recommendation.x[None])[0]
    assert value < rand
    assert value < 0.1 * res.history.f[:8].min()


def test_missing_library_names_the_extra(monkeypatch):
    """A missing library gives one line naming the extra, as a ValueError (CLI exit 2), and the
    listing marks the optimiser as not installed."""
    from optimizers import registry

    monkeypatch.setitem(registry._REQUIRES, "turbo", ("botorch_not_installed_xyz",))
    monkeypatch.setitem(
        optimizers.dependencies.LIBRARIES, "botorch_not_installed_xyz", ("botorch-xyz", "bo")
    )
    with pytest.raises(MissingDependencyError, match=r"turbo needs botorch-xyz.*\[bo\]") as exc:
        optimizers.get("turbo", bounds=BOUNDS)
    assert isinstance(exc.value, ValueError) and "\n" not in str(exc.value)
    rows = {r["name"]: r for r in optimizers.describe()}
    assert rows["turbo"]["installed"] is False and rows["turbo"]["extra"] == "bo"
    assert rows["random"]["installed"] is True and rows["random"]["extra"] is None
    assert set(rows) == set(optimizers.available())


def test_versions_record_the_installed_libraries():
    v = optimizers.versions()
    assert v["numpy"] == np.__version__
    for dist, module in (("botorch", "botorch"), ("pySOT", "pySOT"), ("optuna", "optuna")):
        assert (v[dist] is None) == (importlib.util.find_spec(module) is None)


def test_tpe_batches_use_the_constant_liar():
    """With the liar, the q points of a batch spread apart; Optuna's TPE without it draws from
    the same model q times."""
    _need("optuna-tpe")
    opt = optimizers.get("optuna-tpe", bounds=BOUNDS, seed=0, batch_size=4)
    assert opt.study.sampler._constant_liar is True


def test_rbfbs_plus_recommends_by_posterior_mean_not_luck():
    """On a flat bowl with one lucky (noise) observation far from the minimum, the best seen is
    the lucky point and the posterior-mean recommendation is not (it would be if the GP
    interpolated the noise or recommend() returned the best observation)."""
    rng = np.random.default_rng(0)
    opt = optimizers.get("rbfbs-plus", bounds=([0.0, 0.0], [1.0, 1.0]), seed=0, n0=6)
    X = rng.random((60, 2))
    y = np.sum((X - 0.5) ** 2, axis=1) + 0.01 * rng.standard_normal(60)
    lucky = int(np.argmax(np.sum((X - 0.5) ** 2, axis=1)))
    y[lucky] = -1.0
    opt.tell(X, y)
    assert opt.best_seen().f == -1.0
    x, _ = opt.recommend()
    assert np.sum((x - 0.5) ** 2) < 0.05
    assert not np.array_equal(x, X[lucky])


def test_pareto_front_2d_matches_the_general_sort():
    from optimizers.nsde import non_dominated_fronts
    from optimizers.rbfbs_plus import pareto_front_2d

    rng = np.random.default_rng(1)
    for _ in range(20):
        F = rng.integers(0, 8, (60, 2)).astype(float)  # ties and duplicates
        ours = {tuple(F[i]) for i in pareto_front_2d(F[:, 0], F[:, 1])}
        assert ours == {tuple(F[i]) for i in non_dominated_fronts(F)[0]}


def test_rbfbs_plus_batch_points_are_spread_and_the_region_adapts():
    """A q = 4 batch never has two points closer than 1e-6 (unit box); the trust-region side
    changes over a run on a sphere (successes double it, failures halve it)."""
    res = _run("rbfbs-plus", 4, budget=60)
    U = (np.array(res.history.x.tolist()) - BOUNDS[0]) / (np.array(BOUNDS[1]) - BOUNDS[0])
    for _, rows in res.history.groupby("batch_index"):
        idx = rows.index.to_numpy()
        d = np.linalg.norm(U[idx][:, None] - U[idx][None], axis=-1)
        assert d[np.triu_indices(len(idx), 1)].min() > 1e-6
    opt = optimizers.get("rbfbs-plus", bounds=BOUNDS, seed=0, batch_size=4, n0=6)
    optimizers.minimize(_sphere, BOUNDS, 60, optimizer=opt)
    assert len(set(opt.length_history)) > 1
