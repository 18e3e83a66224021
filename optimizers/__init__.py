"""Optimisers for expensive black-box problems behind one ask/tell interface.

    >>> import numpy as np, optimizers
    >>> def sphere(X):
    ...     return np.sum(X**2, axis=1)
    >>> res = optimizers.minimize(sphere, ([-1, -1], [1, 1]), budget=20, optimizer="random")
    >>> res.nfev, list(res.history.columns[:4])
    (20, ['eval_index', 'batch_index', 'x', 'f'])

``minimize`` drives any optimiser; ``get`` gives the ask/tell object itself (pycma style: the
optimiser never calls the objective); ``available`` lists the names, ``describe`` says which
are installed, ``versions`` gives the libraries' versions for a result to record. See
docs/optimizers.md.
"""

from optimizers.base import AskTellOptimizer, Recommendation, check_bounds
from optimizers.dependencies import MissingDependencyError, versions
from optimizers.minimization import minimize
from optimizers.problems import (
    Problem,
    ProblemEnv,
    env_problem,
    from_pymoo,
)
from optimizers.registry import available, describe, get, register
from optimizers.result import HISTORY_COLUMNS, OptimizeResult

__all__ = [
    "HISTORY_COLUMNS",
    "MissingDependencyError",
    "AskTellOptimizer",
    "OptimizeResult",
    "Problem",
    "ProblemEnv",
    "Recommendation",
    "available",
    "check_bounds",
    "describe",
    "env_problem",
    "from_pymoo",
    "get",
    "minimize",
    "register",
    "versions",
]
