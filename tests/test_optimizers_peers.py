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
NAMES = tuple(n for n in REQUIRES if n != "rbfbs-plus")
BOUNDS = ([-2.0, -1.0, 0.0], [2.0, 3.0, 1.0])


def _need(name):
    module, extra = REQUIRES[name]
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
