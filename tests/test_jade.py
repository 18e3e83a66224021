"""JADE: published accuracy, its adaptation rules checked by hand, bounds, archive, failures."""

import numpy as np
import pytest

import optimizers
from benchmarks.functions import ackley, get_function, sphere
from optimizers.jade import JADE, jade


def test_sphere_30d_at_most_10x_published_mean():
    # Zhang and Sanderson (2009), JADE with archive, f1, 1500 generations: mean 1.3e-54
    best = [jade(sphere, ([-100] * 30, [100] * 30), generations=1500, seed=s).fun for s in range(3)]
    assert np.mean(best) <= 10 * 1.3e-54


def test_ackley_30d_at_most_10x_published_mean():
    # f10, 2000 generations: mean 4.4e-15
    best = [jade(ackley, ([-32] * 30, [32] * 30), generations=2000, seed=s).fun for s in range(3)]
    assert np.mean(best) <= 10 * 4.4e-15


def _one_generation(all_win: bool):
    rng = np.random.default_rng(3)
    opt = JADE(np.zeros(4), np.ones(4), rng, pop_size=20)
    X0 = opt.ask()
    opt.tell(np.full(20, 10.0))
    U = opt.ask()
    _, cr, F = opt._trial
    f = np.where(np.arange(20) % 2 == 0, 1.0, 20.0) if not all_win else np.ones(20)
    opt.tell(f)
    return opt, X0, U, cr, F, f


def test_parameter_adaptation_by_hand():
    opt, X0, U, cr, F, f = _one_generation(all_win=False)
    win = f < 10.0
    c = 0.1
    assert opt.mu_cr == pytest.approx((1 - c) * 0.5 + c * cr[win].mean())
    lehmer = np.sum(F[win] ** 2) / np.sum(F[win])
    assert opt.mu_f == pytest.approx((1 - c) * 0.5 + c * lehmer)
    # winners replace their parents, losers keep them; replaced parents go to the archive
    np.testing.assert_array_equal(opt.X[win], U[win])
    np.testing.assert_array_equal(opt.X[~win], X0[~win])
    assert len(opt.A) == win.sum()


def test_sampled_parameters_and_bounds():
    rng = np.random.default_rng(0)
    opt = JADE(-np.ones(3), np.ones(3), rng, pop_size=30)
    opt.tell(sphere(opt.ask()))
    for _ in range(50):
        U = opt.ask()
        _, cr, F = opt._trial
        assert np.all((cr >= 0) & (cr <= 1))
        assert np.all((F > 0) & (F <= 1))
        assert np.all((U >= -1) & (U <= 1))
        opt.tell(sphere(U))
        assert len(opt.A) <= opt.pop_size


def test_equal_trial_keeps_parent():
    # the paper: x_{i,g+1} = x_{i,g} if f(x) <= f(u)
    rng = np.random.default_rng(5)
    opt = JADE(np.zeros(2), np.ones(2), rng, pop_size=8)
    X0 = opt.ask()
    opt.tell(np.ones(8))
    opt.ask()
    opt.tell(np.ones(8))
    np.testing.assert_array_equal(opt.X, X0)
    assert opt.mu_cr == 0.5 and opt.mu_f == 0.5  # no success, no update


def test_failed_values_never_win():
    rng = np.random.default_rng(1)
    opt = JADE(np.zeros(2), np.ones(2), rng, pop_size=8)
    X0 = opt.ask()
    opt.tell(np.ones(8))
    opt.ask()
    opt.tell(np.full(8, np.nan))
    np.testing.assert_array_equal(opt.X, X0)


def test_deterministic_and_seed_dependent():
    b = ([-5] * 4, [5] * 4)
    a1 = jade(sphere, b, generations=30, seed=7)
    a2 = jade(sphere, b, generations=30, seed=7)
    a3 = jade(sphere, b, generations=30, seed=8)
    np.testing.assert_array_equal(a1.population, a2.population)
    assert a1.fun != a3.fun
    assert a1.nfev == 100 * 31


def test_jade_as_an_optimiser():
    f = get_function("ellipsoid-3d")
    res = optimizers.minimize(f, budget=400, optimizer="jade", seed=0)
    assert res.nfev == 400
    assert res.fun < 0.05
    assert set(res.history["origin"]) == {"initial", "trial"}
