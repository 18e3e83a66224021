"""Standard test functions for expensive optimisation, any dimension, vectorised over (n, d).

Named ``NAME-dD`` (``ellipsoid-10d``, ``rosenbrock-20d``, ...) and built by ``get_function``.
Domains are those of the surrogate-assisted optimisation literature (e.g. GPEME, Liu et al.
2014), whose published 20-D numbers ``studies/published_comparison.py`` compares against:

| name | f(x) | domain | minimum |
|---|---|---|---|
| ellipsoid | sum_i i x_i^2 | [-5.12, 5.12] | 0 at 0 |
| rosenbrock | sum_i 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2 | [-2.048, 2.048] | 0 at 1 |
| ackley | -20 exp(-0.2 sqrt(mean x^2)) - exp(mean cos 2 pi x) + 20 + e | [-32.768, 32.768] | 0 |
| griewank | 1 + sum x^2 / 4000 - prod cos(x_i / sqrt(i)) | [-600, 600] | 0 at 0 |
| rastrigin | 10 d + sum x^2 - 10 cos(2 pi x) | [-5.12, 5.12] | 0 at 0 |
| sphere | sum x^2 | [-100, 100] | 0 at 0 (JADE's f1) |

The noisy track ``noisy-NAME-dD`` (``noisy-ellipsoid-10d``) returns
``f_opt + (f(x) - f_opt) (1 + NOISE_SIGMA z(x))``, ``z(x)`` a standard normal drawn from a hash
of the point's float64 bytes: multiplicative Gaussian noise, so the scatter is largest far from
the optimum and can carry a bad point below the optimum, as start noise carries some poor
TetherNet designs to an outlying de. The same point always gets the same value (a frozen noise
realisation, like TetherNet's fixed start-noise seed), so the evaluation cache stays valid and
runs are deterministic. Its held-out score is the noise-free ``f(x)``.

Dimensions are limited to ``MAX_DIM`` (the optimisers keep n x d arrays and RBF and GP models
n x n ones; a larger d is refused before anything is allocated).
"""

from __future__ import annotations

import dataclasses
import hashlib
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

_NAME = re.compile(r"^(noisy-)?([a-z]+)-(\d+)d$")
#: Largest dimension of ``NAME-dD``.
MAX_DIM = 1000
#: sigma of the noisy track's multiplicative noise.
NOISE_SIGMA = 0.5


@dataclasses.dataclass(frozen=True, eq=False)
class TestFunction(Problem):
    """A ``Problem`` with a known minimum: ``f_opt`` at ``x_opt``."""

    __test__ = False  # not a pytest test class

    f_opt: float = 0.0
    x_opt: np.ndarray | None = None


class NoisyObjective:
    """``f_opt + (f(x) - f_opt)(1 + sigma z(x))``, ``z(x)`` standard normal seeded by the
    point's bytes (module docstring); picklable."""

    def __init__(self, fun, f_opt: float, sigma: float) -> None:  # noqa: ANN001
        self.fun = fun
        self.f_opt = float(f_opt)
        self.sigma = float(sigma)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = _rows(X)
        f = self.fun(X)
        return self.f_opt + (f - self.f_opt) * (1.0 + self.sigma * point_normals(X))


def point_normals(X: np.ndarray) -> np.ndarray:
    """One standard normal per row of ``X``, a pure function of the row's float64 bytes."""
    out = np.empty(len(X))
    for i, row in enumerate(np.ascontiguousarray(X, dtype=np.float64)):
        digest = hashlib.blake2b(row.tobytes(), digest_size=8).digest()
        out[i] = np.random.default_rng(int.from_bytes(digest, "little")).standard_normal()
    return out


def get_function(name: str) -> TestFunction:
    """The test function ``NAME-dD`` (e.g. ``"ackley-20d"``), as a picklable ``Problem``.

    >>> f = get_function("rosenbrock-3d")
    >>> f.dim, float(f(f.x_opt)[0])
    (3, 0.0)
    """
    noisy, family, d = parse_function_name(name)
    fun, half, loc = _FUNCTIONS[family]
    objective = NoisyObjective(fun, 0.0, NOISE_SIGMA) if noisy else fun
    return TestFunction(
        fun=objective,
        bounds=(np.full(d, -half), np.full(d, half)),
        name=f"{'noisy-' if noisy else ''}{family}-{d}d",
        f_opt=0.0,
        x_opt=np.full(d, loc),
    )


def looks_like_function(name: str) -> bool:
    """Whether ``name`` is ``[noisy-]FAMILY-dD`` for a known family (any digits)."""
    match = _NAME.match(str(name).strip().lower()) if len(str(name)) < 64 else None
    return match is not None and match.group(2) in _FUNCTIONS


def parse_function_name(name: str) -> tuple[bool, str, int]:
    """(noisy, family, dimension) of ``[noisy-]NAME-dD``; ``ValueError`` naming the problem
    for an unknown family or a dimension outside 1 (2 for rosenbrock) .. MAX_DIM."""
    text = str(name).strip().lower() if isinstance(name, str) else ""
    match = _NAME.match(text) if len(text) < 64 else None
    if not match or match.group(2) not in _FUNCTIONS:
        raise ValueError(
            f"problem: unknown test function {name!r}; expected NAME-dD or noisy-NAME-dD with "
            f"NAME one of {', '.join(FUNCTIONS)} (e.g. 'ellipsoid-10d')"
        )
    family, d = match.group(2), int(match.group(3))
    d_min = 2 if family == "rosenbrock" else 1
    if not d_min <= d <= MAX_DIM:
        raise ValueError(
            f"problem: {name!r}: the dimension must be between {d_min} and {MAX_DIM}, got {d}"
        )
    return bool(match.group(1)), family, d
