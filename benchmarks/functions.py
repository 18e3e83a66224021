"""Standard test functions for expensive optimisation, any dimension, vectorised over (n, d).

Named ``NAME-dD`` (``ellipsoid-10d``, ``rosenbrock-20d``, ...) and built by ``get_function``.
Domains are those of the surrogate-assisted optimisation literature (e.g. GPEME, Liu et al.
2014), whose published 20-D numbers ``benchmarks/published_comparison.py`` compares against:

| name | f(x) | domain | minimum |
|---|---|---|---|
| ellipsoid | sum_i i x_i^2 | [-5.12, 5.12] | 0 at 0 |
| rosenbrock | sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2 | [-2.048, 2.048] | 0 at 1 |
| ackley | -20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos 2 pi x) + 20 + e | [-32.768, 32.768] | 0 |
| griewank | 1 + sum x^2 / 4000 - prod cos(x_i / sqrt(i)) | [-600, 600] | 0 at 0 |
| rastrigin | 10 d + sum x^2 - 10 cos(2 pi x) | [-5.12, 5.12] | 0 at 0 |
| sphere | sum x^2 | [-100, 100] | 0 at 0 (JADE's f1) |
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from optimizers.problems import Problem


def _rows(X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    return X[None, :] if X.ndim == 1 else X


def ellipsoid(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    return np.sum(np.arange(1, X.shape[1] + 1) * X**2, axis=1)


def rosenbrock(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def ackley(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    d = X.shape[1]
    a = -20.0 * np.exp(-0.2 * np.sqrt(np.sum(X**2, axis=1) / d))
    b = -np.exp(np.sum(np.cos(2.0 * np.pi * X), axis=1) / d)
    return a + b + 20.0 + np.e


def griewank(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    i = np.arange(1, X.shape[1] + 1)
    return 1.0 + np.sum(X**2, axis=1) / 4000.0 - np.prod(np.cos(X / np.sqrt(i)), axis=1)


def rastrigin(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


def sphere(X: np.ndarray) -> np.ndarray:
    X = _rows(X)
    return np.sum(X**2, axis=1)


# name -> (function, half-width of the symmetric box, location of the minimum)
_FUNCTIONS = {
    "ellipsoid": (ellipsoid, 5.12, 0.0),
    "rosenbrock": (rosenbrock, 2.048, 1.0),
    "ackley": (ackley, 32.768, 0.0),
    "griewank": (griewank, 600.0, 0.0),
    "rastrigin": (rastrigin, 5.12, 0.0),
    "sphere": (sphere, 100.0, 0.0),
}

#: Names of the test-function families (``get_function`` takes ``FAMILY-dD``).
FUNCTIONS: tuple[str, ...] = tuple(_FUNCTIONS)

_NAME = re.compile(r"^([a-z]+)-(\d+)d$")


@dataclasses.dataclass(frozen=True, eq=False)
class TestFunction(Problem):
    """A ``Problem`` with a known minimum: ``f_opt`` at ``x_opt``."""

    __test__ = False  # not a pytest test class

    f_opt: float = 0.0
    x_opt: np.ndarray | None = None


def get_function(name: str) -> TestFunction:
    """The test function ``NAME-dD`` (e.g. ``"ackley-20d"``), as a picklable ``Problem``.

    >>> f = get_function("rosenbrock-3d")
    >>> f.dim, float(f(f.x_opt)[0])
    (3, 0.0)
    """
    match = _NAME.match(str(name).strip().lower()) if isinstance(name, str) else None
    if not match or match.group(1) not in _FUNCTIONS:
        raise ValueError(
            f"problem: unknown test function {name!r}; expected NAME-dD with NAME one of "
            f"{', '.join(FUNCTIONS)} (e.g. 'ellipsoid-10d')"
        )
    family, d = match.group(1), int(match.group(2))
    d_min = 2 if family == "rosenbrock" else 1
    if d < d_min:
        raise ValueError(f"problem: {name!r}: dimension must be >= {d_min}")
    fun, half, loc = _FUNCTIONS[family]
    return TestFunction(fun=fun, bounds=(np.full(d, -half), np.full(d, half)),
                        name=f"{family}-{d}d", f_opt=0.0, x_opt=np.full(d, loc))
