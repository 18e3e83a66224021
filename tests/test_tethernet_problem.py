"""The TetherNet adapter ``tethernet_gym.problem`` against the simulator itself."""

import pickle

import numpy as np

import tethernet_gym
from tethernet_gym.problem import tethernet_problem


def test_tethernet_problem_is_minus_de():
    """Values are -de of ``simulate`` one design at a time; fails if the batch path, the sign
    or the bounds drift from the simulator's."""
    p = tethernet_problem("chen2019-coarse")
    lower, upper = tethernet_gym.design_bounds("chen2019-coarse")
    np.testing.assert_array_equal(p.lower, lower)
    np.testing.assert_array_equal(p.upper, upper)
    X = np.array([[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]])
    expected = [-tethernet_gym.simulate(x, "chen2019-coarse").metrics["de"] for x in X]
    np.testing.assert_allclose(p(X), expected)
    assert tethernet_problem().name == "tethernet-v0"
    assert tethernet_problem("chen2019", n_stitches=12).name == "tethernet-chen2019"


def test_tethernet_problem_pickles_with_its_overrides():
    """Process pools and Dask workers receive the problem by pickle: the copy must evaluate
    the same preset with the same overrides (fails if an override is dropped)."""
    p = tethernet_problem("chen2019-coarse", n_stitches=12)
    q = pickle.loads(pickle.dumps(p))
    assert q.fun.overrides == {"n_stitches": 12}
    x = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(q(x), p(x))
