"""CMA-ES in a benchmark's batch tracks: a generation handed out q points at a time.

Fails if q = 1 raises (pycma refuses a population of one, the benchmark's q = 1 track did), if
handing out a generation in pieces changes what pycma sees (the pieces must give the same
points as one whole ask of the same generation), or if the search stops making progress.
"""

import numpy as np
import pytest

import optimizers

pytest.importorskip("cma", reason="pip install tethernet-gym (cma is a core dependency)")

BOUNDS = (np.full(5, -2.0), np.full(5, 2.0))


def sphere(X):
    return np.sum(np.asarray(X) ** 2, axis=1)


def _drive(opt, n_evals):
    xs = []
    while len(xs) < n_evals:
        X = opt.ask()
        opt.tell(X, sphere(X))
        xs.extend(X)
    return np.array(xs[:n_evals])


@pytest.mark.parametrize("q", [1, 3, 4])
def test_q_points_per_ask_and_progress(q):
    opt = optimizers.get("cmaes", bounds=BOUNDS, seed=3, batch_size=q)
    X = opt.ask()
    assert X.shape == (q, 5)
    opt.tell(X, sphere(X))
    xs = _drive(opt, 200)
    first, last = sphere(xs[:20]).min(), sphere(xs[-20:]).min()
    assert last < 0.1 * first


def test_pieces_of_a_generation_are_the_whole_generation():
    popsize = 8
    whole = optimizers.get("cmaes", bounds=BOUNDS, seed=5, batch_size=popsize)
    pieces = optimizers.get("cmaes", bounds=BOUNDS, seed=5, batch_size=2, popsize=popsize)
    np.testing.assert_array_equal(_drive(whole, 48), _drive(pieces, 48))


def test_popsize_below_two_is_refused():
    with pytest.raises(ValueError, match="popsize"):
        optimizers.get("cmaes", bounds=BOUNDS, seed=0, popsize=1)
