"""The ask/tell interface every optimiser implements, and the input checks they share.

The loop is pycma's: the optimiser proposes points (``ask``), somebody else evaluates them and
reports the values (``tell``); the optimiser never calls the objective. ``recommend`` keeps
Nevergrad's distinction between the point an optimiser would recommend (a CMA-ES mean, a
policy's mean action: possibly never evaluated) and the best point it has seen.

Conventions shared by all optimisers:

- Points are in the problem's own units; the optimisers work internally in the unit box
  ``u = (x - lower) / (upper - lower)`` (``to_unit`` / ``from_unit``), so that scale-dependent
  settings (RBF shape parameter, CMA-ES step size) mean the same on every problem.
- ``tell(X, y)`` takes the rows of the last ``ask()`` in the order asked, possibly only the
  first ``k`` of them (``minimize`` truncates the last batch to the budget). Optimisers that
  keep no per-ask state (``rbfbs``, ``random``, ``lhs``) also accept points they did not ask
  for (a warm start).
- A value that is NaN or infinite marks a *failed* evaluation. The base class records it in
  ``failed`` and never counts it as the best; what each optimiser does with it is documented
  in its class (never fed into a surrogate or a model as a number).
"""

from __future__ import annotations

import abc
from typing import Any, NamedTuple

import numpy as np


class Recommendation(NamedTuple):
    """The optimiser's recommended point and its value: ``x, f = opt.recommend()``.

    ``f`` is the observed value when ``x`` was evaluated, NaN otherwise (e.g. a CMA-ES mean).
    """

    x: np.ndarray
    f: float


def check_bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray]:
    """Validate ``bounds = (lower, upper)``: two finite 1-D arrays of one length, lower < upper.

    Raises ``ValueError`` naming the field and the offending value.
    """
    try:
        lower, upper = bounds
    except (TypeError, ValueError):
        raise ValueError(f"bounds: expected a pair (lower, upper), got {bounds!r}") from None
    try:
        lower = np.atleast_1d(np.asarray(lower, dtype=float)).copy()
        upper = np.atleast_1d(np.asarray(upper, dtype=float)).copy()
    except (TypeError, ValueError):
        raise ValueError(f"bounds: lower and upper must be numeric, got {bounds!r}") from None
    if lower.ndim != 1 or upper.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
        raise ValueError(
            f"bounds: lower and upper must be 1-D arrays of the same non-zero length, "
            f"got shapes {lower.shape} and {upper.shape}"
        )
    bad = ~(np.isfinite(lower) & np.isfinite(upper))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"bounds: must be finite, got lower[{i}]={lower[i]!r}, upper[{i}]={upper[i]!r}"
        )
    bad = ~(lower < upper)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"bounds: lower must be < upper, got lower[{i}]={lower[i]!r} >= upper[{i}]={upper[i]!r}"
        )
    lower.flags.writeable = False
    upper.flags.writeable = False
    return lower, upper


def check_positive_int(
    value: Any, field: str, *, minimum: int = 1, allow_none: bool = False
) -> int | None:
    """``value`` as an int >= ``minimum``, or a ``ValueError`` naming ``field``."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        if isinstance(value, (float, np.floating)) and float(value).is_integer():
            value = int(value)
        else:
            raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def positive_int(value: Any, field: str, *, minimum: int = 1) -> int:
    """``check_positive_int`` for a required value (never None)."""
    out = check_positive_int(value, field, minimum=minimum)
    assert out is not None
    return out


class AskTellOptimizer(abc.ABC):
    """Base class of every optimiser: ``ask() -> (q, d)``, ``tell(X, y)``, ``recommend()``.

    Parameters
    ----------
    bounds : (lower, upper)
        Finite box bounds, arrays of length d with lower < upper.
    seed : int, default 0
        Seed of every random choice the optimiser makes; same seed, same points.
    batch_size : int or None, default None
        Points per ``ask``; None takes the optimiser's own default (``default_batch_size``).
    budget : int or None, default None
        The number of evaluations the caller intends to spend. A hint some optimisers use
        (``lhs`` stratifies over it, population sizes adapt to it); ``minimize`` passes it.

    Subclasses implement ``_ask()`` and optionally ``_tell(X, y, failed)`` and ``recommend``.
    They may set ``self._origins`` (one short string per asked row) in ``_ask`` to say where
    each point comes from; ``minimize`` records it in the history column ``origin``.
    """

    #: Registry name of the optimiser (``optimizers.available()``).
    name: str = "base"
    #: Points per ``ask`` when ``batch_size`` is None.
    default_batch_size: int = 1

    def __init__(
        self, bounds: Any, seed: int = 0, batch_size: int | None = None, budget: int | None = None
    ) -> None:
        self.lower, self.upper = check_bounds(bounds)
        self.dim = int(self.lower.size)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise ValueError(f"seed: expected an integer, got {seed!r}")
        self.seed = int(seed)
        q = check_positive_int(batch_size, "batch_size", allow_none=True)
        self.batch_size: int = self.default_batch_size if q is None else q
        self.budget: int | None = check_positive_int(budget, "budget", allow_none=True)
        self.rng = np.random.default_rng(np.random.SeedSequence(self.seed))
        self._X = np.zeros((0, self.dim))
        self._y = np.zeros(0)
        self._origins: list[str] = []
        self.n_asks = 0
        self.n_tells = 0

    # -- the initial design -------------------------------------------------------------------
    @property
    def min_budget(self) -> int:
        """The smallest budget the optimiser can run with (its initial design); default 1."""
        return 1

    def check_budget(self, budget: int) -> int:
        budget = positive_int(budget, "budget")
        if budget < self.min_budget:
            raise ValueError(
                f"budget: {budget} is smaller than the initial design of {self.name} "
                f"({self.min_budget} evaluations)"
            )
        return budget

    # -- unit box -------------------------------------------------------------------------------
    def to_unit(self, X: np.ndarray) -> np.ndarray:
        return (np.asarray(X, dtype=float) - self.lower) / (self.upper - self.lower)

    def from_unit(self, U: np.ndarray) -> np.ndarray:
        X = self.lower + np.asarray(U, dtype=float) * (self.upper - self.lower)
        return np.clip(X, self.lower, self.upper)

    # -- the protocol ---------------------------------------------------------------------------
    def ask(self) -> np.ndarray:
        """A ``(q, d)`` array of points to evaluate next (in the problem's units, within bounds)."""
        self._origins = []
        X = np.array(self._ask(), dtype=float, copy=True)
        if X.ndim != 2 or X.shape[1] != self.dim or X.shape[0] == 0:
            raise RuntimeError(
                f"{self.name}: _ask returned shape {X.shape}, expected (q, {self.dim})"
            )
        if len(self._origins) != X.shape[0]:
            self._origins = [self.name] * X.shape[0]
        self.n_asks += 1
        return X

    @property
    def last_origins(self) -> list[str]:
        """Where each row of the last ``ask`` came from (e.g. ``"lhs"``, ``"x_f1"``)."""
        return list(self._origins)

    def tell(self, X: Any, y: Any) -> None:
        """Report the values ``y`` (length q) of the points ``X`` (q, d); NaN/inf = failed."""
        X = np.array(X, dtype=float, ndmin=2)
        y = np.array(y, dtype=float).reshape(-1)
        if X.shape[1] != self.dim:
            raise ValueError(f"X: expected shape (q, {self.dim}), got {X.shape}")
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"y: expected {X.shape[0]} values, got {y.shape[0]}")
        failed = ~np.isfinite(y)
        self._X = np.vstack([self._X, X])
        self._y = np.concatenate([self._y, y])
        self.n_tells += 1
        self._tell(X, y, failed)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:  # noqa: B027
        """Update the optimiser's state; the base class has already recorded the points."""

    @abc.abstractmethod
    def _ask(self) -> np.ndarray:
        """Propose the next batch, in the problem's units."""

    # -- results --------------------------------------------------------------------------------
    @property
    def X(self) -> np.ndarray:
        """Every point told so far, in order."""
        return self._X

    @property
    def y(self) -> np.ndarray:
        """Every value told so far (NaN/inf for failed evaluations)."""
        return self._y

    @property
    def failed(self) -> np.ndarray:
        return ~np.isfinite(self._y)

    def best_seen(self) -> Recommendation:
        """The best point told so far and its value; ``(NaN array, inf)`` if none succeeded."""
        ok = np.isfinite(self._y)
        if not ok.any():
            return Recommendation(np.full(self.dim, np.nan), float("inf"))
        i = int(np.flatnonzero(ok)[np.argmin(self._y[ok])])
        return Recommendation(self._X[i].copy(), float(self._y[i]))

    def recommend(self) -> Recommendation:
        """The point the optimiser recommends; by default the best point seen."""
        return self.best_seen()

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, dim={self.dim}, seed={self.seed}, "
            f"batch_size={self.batch_size}, told={len(self._y)})"
        )
