"""Test functions: values against hand computations, optima, vectorisation, names, pickling."""

import pickle

import numpy as np
import pytest

from benchmarks.functions import FUNCTIONS, get_function

HALF = {
    "ellipsoid": 5.12,
    "rosenbrock": 2.048,
    "ackley": 32.768,
    "griewank": 600.0,
    "rastrigin": 5.12,
    "sphere": 100.0,
}


@pytest.mark.parametrize("family", FUNCTIONS)
@pytest.mark.parametrize("d", [2, 5, 20])
def test_known_optimum_and_bounds(family, d):
    f = get_function(f"{family}-{d}d")
    assert f.name == f"{family}-{d}d" and f.dim == d
    np.testing.assert_array_equal(f.lower, -HALF[family])
    np.testing.assert_array_equal(f.upper, HALF[family])
    assert f(f.x_opt)[0] == pytest.approx(0.0, abs=1e-15)
    # no point of the box is below the minimum
    rng = np.random.default_rng(0)
    X = f.lower + rng.random((2000, d)) * (f.upper - f.lower)
    assert np.all(f(X) > f.f_opt)


def test_hand_computed_values():
    # ellipsoid: 1 * 1^2 + 2 * 2^2
    assert get_function("ellipsoid-2d")([1.0, 2.0])[0] == 9.0
    # rosenbrock at 0: (1 - 0)^2 per term
    assert get_function("rosenbrock-3d")([0.0, 0.0, 0.0])[0] == 2.0
    # rosenbrock at (1, 2): 100 (2 - 1)^2 + 0
    assert get_function("rosenbrock-2d")([1.0, 2.0])[0] == 100.0
    # ackley at integer points: the cosine term is exp(1), so f = 20 (1 - exp(-0.2 |x|_rms))
    assert get_function("ackley-2d")([1.0, 1.0])[0] == pytest.approx(20 * (1 - np.exp(-0.2)))
    # rastrigin at (1, 1): 20 + 2 (1 - 10)
    assert get_function("rastrigin-2d")([1.0, 1.0])[0] == pytest.approx(2.0)
    # griewank at (pi sqrt(1) / 2 ... ) : cos term vanishes when x_1 = pi/2
    g = get_function("griewank-1d")([np.pi / 2])[0]
    assert g == pytest.approx(1 + (np.pi / 2) ** 2 / 4000)


@pytest.mark.parametrize("family", FUNCTIONS)
def test_vectorised_rows_match_single_points(family):
    f = get_function(f"{family}-7d")
    rng = np.random.default_rng(1)
    X = f.lower + rng.random((13, 7)) * (f.upper - f.lower)
    batch = f(X)
    assert batch.shape == (13,)
    singles = np.array([f(x)[0] for x in X])
    np.testing.assert_array_equal(batch, singles)


def test_any_dimension_and_case():
    assert get_function("Ackley-123d").dim == 123
    assert get_function("ellipsoid-1d").dim == 1


@pytest.mark.parametrize(
    "bad", ["foo-10d", "ellipsoid", "ellipsoid-0d", "rosenbrock-1d", "ellipsoid-10", "", None, 3]
)
def test_bad_names(bad):
    with pytest.raises(ValueError, match="problem"):
        get_function(bad)


def test_pickles():
    f = get_function("griewank-4d")
    g = pickle.loads(pickle.dumps(f))
    x = np.full((1, 4), 3.0)
    assert g(x)[0] == f(x)[0]
