"""RBFBS and its parts: eq. (22), the RBF against the paper's formula, NSGA-II sorting, the
no-duplicate rule, failed evaluations, batch sizes, paper defaults, convergence."""

import inspect

import numpy as np
import pytest
from scipy.spatial.distance import pdist

import optimizers
from benchmarks.functions import get_function
from optimizers.nsde import crowding_distance, de_rand_1_bin, non_dominated_fronts, survival
from optimizers.rbf import RBFSurrogate
from optimizers.rbfbs import RBFBS, select_f1_and_slope


# -- eq. (22) -------------------------------------------------------------------------------------
def test_slope_selection_by_hand():
    # front of (f1, f2): slopes relative to x_f1 = (0, 0) are 1/1, 3/2, 4/4 -> x_s is index 2
    f1 = np.array([1.0, 0.0, 2.0, 4.0])
    f2 = np.array([-1.0, 0.0, -3.0, -4.0])
    assert select_f1_and_slope(f1, f2) == (1, 2)


def test_slope_selection_paper_figure_17_shape():
    # a convex front: the knee after x1 has the largest slope, not the far end
    f1 = np.array([0.0, 0.1, 0.5, 2.0])
    f2 = np.array([0.0, -0.5, -0.8, -1.0])
    # slopes: 5.0, 1.6, 0.5
    assert select_f1_and_slope(f1, f2) == (0, 1)


def test_slope_selection_degenerate():
    assert select_f1_and_slope(np.array([1.0]), np.array([-1.0])) == (0, None)
    # a member with the same f1 as x_f1 has no slope
    assert select_f1_and_slope(np.array([1.0, 1.0, 3.0]), np.array([0.0, 0.0, -1.0])) == (0, 2)


# -- the RBF -------------------------------------------------------------------------------
def _distances(V, U):
    return np.sqrt(((V[:, None, :] - U[None, :, :]) ** 2).sum(-1))


def _paper_toolbox_rbf(U, y, c):
    """Eqs. (15)-(19) as the paper's toolbox solves them: Phi w = y - mean(y), mean added back
    (numpy's dense solve, no tail)."""
    Phi = np.sqrt(c**2 + _distances(U, U) ** 2)
    w = np.linalg.solve(Phi, y - y.mean())
    return lambda V: np.sqrt(c**2 + _distances(V, U) ** 2) @ w + y.mean()


def _constant_rbf(U, y, c):
    """Eq. (15) plus a fitted constant with sum w = 0, solved by numpy (the bordered system)."""
    n = len(U)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = np.sqrt(c**2 + _distances(U, U) ** 2)
    A[:n, n] = A[n, :n] = 1.0
    sol = np.linalg.solve(A, np.append(y, 0.0))
    w, b = sol[:n], sol[n]
    return lambda V: np.sqrt(c**2 + _distances(V, U) ** 2) @ w + b


def test_rbf_is_the_papers_multiquadric():
    """The default is the paper's form; it would fail if a constant term were fitted (the two
    forms differ by far more than the tolerance away from the data, checked below)."""
    rng = np.random.default_rng(0)
    U = rng.random((30, 4))
    y = np.sin(3 * U).sum(1) + 5.0
    model = RBFSurrogate(U, y, c=0.8)
    assert model.form == "paper"
    V = rng.random((50, 4))
    np.testing.assert_allclose(model(V), _paper_toolbox_rbf(U, y, 0.8)(V), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(model(U), y, atol=1e-8)  # eq. (17): interpolation
    assert model.smoothing == 0.0
    far = 3.0 + rng.random((20, 4))  # outside the data: the forms extrapolate differently
    gap = np.abs(_paper_toolbox_rbf(U, y, 0.8)(far) - _constant_rbf(U, y, 0.8)(far))
    assert gap.max() > 1e-3


def test_rbf_constant_form_option():
    rng = np.random.default_rng(3)
    U = rng.random((25, 3))
    y = np.cos(4 * U).sum(1)
    model = RBFSurrogate(U, y, c=0.8, form="constant")
    V = rng.random((40, 3))
    np.testing.assert_allclose(model(V), _constant_rbf(U, y, 0.8)(V), rtol=1e-8, atol=1e-8)
    with pytest.raises(ValueError, match="form"):
        RBFSurrogate(U, y, form="cubic")


def test_rbfbs_c_scale_raw_measures_in_the_problems_units():
    """c_scale='raw' fits the RBF on the problem's coordinates (box 0..10 here): the model of
    the first iteration equals the paper's form fitted on X directly, and differs from the
    unit-box model (c = 0.8 means another width)."""
    bounds = ([0.0] * 3, [10.0] * 3)
    f = get_function("ellipsoid-3d")
    raw = RBFBS(bounds=bounds, seed=0, c_scale="raw", **_fast())
    unit = RBFBS(bounds=bounds, seed=0, **_fast())
    for opt in (raw, unit):
        X = opt.ask()
        opt.tell(X, f(X - 5.0))
        opt.ask()
    X, y = raw.X, raw.y
    V = np.random.default_rng(0).random((10, 3)) * 10
    np.testing.assert_allclose(raw.surrogate(V), _paper_toolbox_rbf(X, y, 0.8)(V), rtol=1e-7)
    assert not np.allclose(unit.surrogate(V / 10), raw.surrogate(V))
    with pytest.raises(ValueError, match="c_scale"):
        RBFBS(bounds=bounds, c_scale="metres")
    with pytest.raises(ValueError, match="rbf_form"):
        RBFBS(bounds=bounds, rbf_form="cubic")


def test_rbf_survives_duplicates_and_near_duplicates():
    rng = np.random.default_rng(1)
    U = rng.random((20, 3))
    U = np.vstack([U, U[:5], U[5:10] + 1e-15])
    y = np.concatenate([np.arange(20.0), np.arange(5.0) + 100, np.arange(5.0) + 5])
    model = RBFSurrogate(U, y)
    assert len(model.U) == 20  # merged, the better value kept
    assert np.all(np.isfinite(model(rng.random((10, 3)))))
    np.testing.assert_allclose(model(U[:20]), np.arange(20.0), atol=1e-6)


def test_rbf_ill_conditioned_cluster_falls_back_to_smoothing():
    rng = np.random.default_rng(2)
    # a tight cluster: distinct points, but a numerically singular multiquadric matrix
    U = 0.5 + 1e-7 * rng.random((60, 2))
    y = rng.random(60)
    model = RBFSurrogate(U, y)
    assert np.all(np.isfinite(model(rng.random((10, 2)))))
    assert model.smoothing > 0


def test_rbf_rejects_bad_input():
    with pytest.raises(ValueError, match="U"):
        RBFSurrogate(np.zeros((1, 2)), np.zeros(1))
    with pytest.raises(ValueError, match="c"):
        RBFSurrogate(np.eye(2), np.zeros(2), c=0.0)


# -- NSGA-II pieces -------------------------------------------------------------------------------
def _brute_force_ranks(F):
    n = len(F)
    ranks = np.full(n, -1)
    remaining = set(range(n))
    k = 0
    while remaining:
        front = [
            i
            for i in remaining
            if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in remaining if j != i)
        ]
        for i in front:
            ranks[i] = k
        remaining -= set(front)
        k += 1
    return ranks


@pytest.mark.parametrize("seed", range(5))
def test_non_dominated_sorting_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    F = rng.integers(0, 6, (40, 2)).astype(float)  # many ties and duplicates
    ranks = np.full(40, -1)
    for k, front in enumerate(non_dominated_fronts(F)):
        ranks[front] = k
    np.testing.assert_array_equal(ranks, _brute_force_ranks(F))


def test_crowding_and_survival():
    F = np.array([[0.0, 4.0], [1.0, 3.0], [1.1, 2.9], [3.0, 1.0], [4.0, 0.0], [5.0, 5.0]])
    cd = crowding_distance(F[:5])
    assert np.isinf(cd[0]) and np.isinf(cd[4])
    keep = survival(F, 4)
    assert 5 not in keep  # dominated
    assert {0, 4} <= set(keep)  # extremes
    # of the two crowded neighbours, only one survives
    assert len({1, 2} & set(keep)) == 1


def test_de_rand_1_bin_stays_in_box():
    rng = np.random.default_rng(0)
    X = rng.random((20, 3))
    for _ in range(20):
        X = de_rand_1_bin(X, rng, F=0.9, CR=0.9, lower=np.zeros(3), upper=np.ones(3))
        assert np.all((X >= 0) & (X <= 1))


# -- RBFBS ----------------------------------------------------------------------------------------
def test_paper_defaults():
    sig = inspect.signature(RBFBS)
    defaults = {k: v.default for k, v in sig.parameters.items()}
    assert defaults["n0"] == 12 and defaults["c"] == 0.8
    assert defaults["nsga_pop_size"] == 100 and defaults["nsga_generations"] == 100
    assert defaults["de_f"] == 0.5 and defaults["de_cr"] == 0.9
    assert defaults["jade_pop_size"] == 100 and defaults["jade_generations"] == 100
    assert defaults["rbf_form"] == "paper" and defaults["c_scale"] == "unit"
    assert RBFBS(bounds=([0], [1])).batch_size == 3


def _fast(**kw):
    # small inner searches keep the unit tests quick; the algorithm is the same
    return dict(nsga_pop_size=30, nsga_generations=20, jade_pop_size=30, jade_generations=20, **kw)


def test_batches_follow_algorithm_1():
    f = get_function("ellipsoid-3d")
    res = optimizers.minimize(f, budget=12 + 3 * 4, seed=0, **_fast())
    h = res.history
    assert list(h.loc[h.batch_index == 0, "origin"]) == ["lhs"] * 12
    for b in range(1, 5):
        assert list(h.loc[h.batch_index == b, "origin"]) == ["x_f1", "x_s", "x_star"]
    # the initial design is a Latin hypercube: one point in each of 12 strata per coordinate
    U = (np.array(h.x[:12].tolist()) - f.lower) / (f.upper - f.lower)
    for j in range(3):
        assert sorted(np.floor(U[:, j] * 12).astype(int)) == list(range(12))


def test_never_evaluates_a_point_twice():
    # a flat objective: the surrogate is constant, NSGA-II and JADE have nothing to go on
    def flat(X):
        return np.ones(len(X))

    res = optimizers.minimize(flat, ([0, 0], [1, 1]), budget=60, seed=1, **_fast())
    X = np.array(res.history.x.tolist())
    assert pdist(X).min() >= 1e-6
    # a large min_distance forces the maximin fallback, still without duplicates
    f = get_function("ellipsoid-2d")
    res = optimizers.minimize(f, budget=60, seed=0, **_fast(min_distance=0.05))
    assert "maximin" in set(res.history.origin)
    U = (np.array(res.history.x.tolist()) - f.lower) / (f.upper - f.lower)
    assert pdist(U).min() > 0


def test_duplicate_proposals_are_replaced_by_maximin_points():
    opt = RBFBS(bounds=([0, 0], [1, 1]), seed=0)
    D = np.array([[0.1, 0.1], [0.9, 0.9], [0.5, 0.2]])
    fresh = np.array([0.3, 0.7])
    proposals = [
        ("x_f1", D[0].copy()),
        ("x_s", D[2] + 1e-9),
        ("x_star", fresh),
        ("extra", fresh + 1e-8),
    ]
    opt.batch_size = 4
    out = opt._assemble(proposals, D, front=np.zeros((0, 2)))
    assert opt.last_origins == ["maximin", "maximin", "x_star", "maximin"]
    np.testing.assert_array_equal(out[2], fresh)
    taken = np.vstack([D, out])
    assert pdist(taken).min() >= 1e-6
    # the maximin point is far from everything: better than 0.2 in an almost empty square
    assert np.sqrt(((out[0] - D) ** 2).sum(1)).min() > 0.2


def test_failed_evaluations_stay_out_of_the_surrogate():
    f = get_function("ellipsoid-2d")

    def half_broken(X):
        v = f(X)
        v[X[:, 0] > 2.0] = np.nan
        return v

    opt = optimizers.get("rbfbs", bounds=f.bounds, seed=0, **_fast())
    res = optimizers.minimize(half_broken, f.bounds, budget=45, optimizer=opt)
    h = res.history
    assert h.failed.any() and (h.failed == h.f.isna()).all()
    failed_U = opt.to_unit(np.array(h.x[h.failed].tolist()))
    centres = opt.surrogate.U
    d = np.sqrt(((failed_U[:, None, :] - centres[None]) ** 2).sum(-1))
    assert d.min() > 1e-9  # no failed point is a centre of the RBF
    assert np.isfinite(res.fun) and res.x[0] <= 2.0
    X = np.array(h.x.tolist())
    assert pdist(X).min() > 0  # failed points are not retried either


def test_all_failed_uses_maximin_and_reports():
    res = optimizers.minimize(
        lambda X: np.full(len(X), np.inf), ([0, 0], [1, 1]), budget=18, seed=0, **_fast()
    )
    assert not res.success and res.fun == np.inf and np.isnan(res.x).all()
    assert set(res.history.origin[12:]) == {"maximin"}
    assert res.history.failed.all()


@pytest.mark.parametrize(
    "q, expected", [(1, {"x_f1"}), (2, {"x_f1", "x_s"}), (5, {"x_f1", "x_s", "x_star", "front"})]
)
def test_batch_size_semantics(q, expected):
    f = get_function("ellipsoid-3d")
    res = optimizers.minimize(f, budget=12 + 2 * q, seed=0, batch_size=q, **_fast())
    origins = set(res.history.origin[12:]) - {"maximin"}
    assert origins == expected
    assert res.nit == 3


def test_last_batch_cut_to_budget():
    f = get_function("ellipsoid-2d")
    res = optimizers.minimize(f, budget=17, seed=0, **_fast())
    assert res.nfev == 17
    assert list(res.history.origin[15:]) == ["x_f1", "x_s"]


def test_warm_start_skips_part_of_the_initial_design():
    f = get_function("ellipsoid-2d")
    opt = RBFBS(bounds=f.bounds, seed=0, **_fast())
    X = np.array([[1.0, 1.0], [2.0, -1.0], [-3.0, 0.5]])
    opt.tell(X, f(X))
    assert len(opt.ask()) == 9


@pytest.mark.parametrize(
    "name, budget, tol", [("ellipsoid-2d", 45, 1e-3), ("rosenbrock-2d", 60, 0.1)]
)
def test_converges_on_easy_problems(name, budget, tol):
    f = get_function(name)
    res = optimizers.minimize(f, budget=budget, seed=0)
    assert res.fun < tol
    assert res.recommendation.f == res.fun  # RBFBS outputs the best of D


def test_budget_below_initial_design():
    with pytest.raises(ValueError, match="budget"):
        optimizers.minimize(get_function("ellipsoid-2d"), budget=11)
    with pytest.raises(ValueError, match="n0"):
        optimizers.get("rbfbs", bounds=([0], [1]), n0=1)


def test_candidates_inside_bounds():
    f = get_function("rastrigin-4d")
    res = optimizers.minimize(f, budget=30, seed=3, **_fast())
    X = np.array(res.history.x.tolist())
    assert np.all((X >= f.lower) & (X <= f.upper))


def test_pairs_of_seeds_differ():
    f = get_function("ellipsoid-2d")
    xs = [
        np.array(optimizers.minimize(f, budget=15, seed=s, **_fast()).history.x.tolist())
        for s in (0, 1)
    ]
    assert not np.array_equal(*xs)
    assert all(len(x) == 15 for x in xs)


@pytest.mark.slow
def test_20d_ellipsoid_500_evaluations_beats_published_cmaes_and_gpeme():
    # published medians at this protocol: CMA-ES 150, GPEME 0.32
    res = optimizers.minimize(get_function("ellipsoid-20d"), budget=500, seed=0)
    assert res.fun < 0.32
