"""Baseline: CMA-ES, the reference implementation (pycma), through its own ask/tell.

Runs in the unit box with pycma's bound handling (``bounds=[0, 1]``), so ``sigma0 = 0.25`` is a
quarter of the box in every coordinate. The start ``x0`` is uniform random in the box from the
seed: the centre of the box is the optimum of most test functions, and starting there would
flatter CMA-ES.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer, Recommendation
from optimizers.global_rng import PrivateGlobalRNG


class CMAES(AskTellOptimizer):
    """pycma ``CMAEvolutionStrategy`` on the expensive objective.

    Each ``ask`` is one CMA-ES generation; ``batch_size``, when given, sets the population
    (pycma's default ``4 + 3 ln d`` otherwise). Failed evaluations are ranked worst of their
    generation (CMA-ES uses ranks only, so no number from them enters the update). When
    pycma's own stopping criteria fire before the budget is spent, CMA-ES restarts from a new
    random ``x0`` with the same ``sigma0`` and population (a plain restart, no population
    increase). A generation cut short by the budget is recorded but not told to pycma.
    ``recommend()`` returns the distribution mean (``xfavorite``), with ``f`` NaN (never
    evaluated as such). pycma does not run in one dimension: for d = 1 it searches a 2-D box
    whose second coordinate is ignored.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``.
    sigma0 : float, default 0.25
        Initial step size in the unit box (a quarter of the box).
    x0 : array or None, default None
        Start point in problem units; None = uniform random from the seed.
    **cma_options
        Further pycma options (``cma.CMAOptions``), e.g. ``CMA_diagonal=True``.
    """

    name = "cmaes"

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        sigma0: float = 0.25,
        x0: Any = None,
        **cma_options: Any,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        import cma

        self._cma = cma
        self.sigma0 = float(sigma0)
        if not self.sigma0 > 0:
            raise ValueError(f"sigma0: must be > 0, got {sigma0!r}")
        self._x0 = None if x0 is None else self.to_unit(np.asarray(x0, dtype=float))
        self.cma_options = dict(cma_options)
        # pycma's seed 0 means "from the clock": derive a positive seed from ours
        seeds = np.random.SeedSequence(self.seed).generate_state(2)
        # pycma samples from np.random (global): give it a private stream
        self._global_rng = PrivateGlobalRNG(int(seeds[0]))
        self._popsize = batch_size
        self.n_restarts = 0
        self._es = self._new_strategy(self._x0)
        self.batch_size = int(self._es.popsize)
        self._pending: list[np.ndarray] | None = None

    def _new_strategy(self, x0: np.ndarray | None):
        if x0 is None:
            x0 = self.rng.random(self.dim)
        if self.dim == 1:  # pycma needs d >= 2: a dummy coordinate, never used
            x0 = np.append(x0, 0.5)
        opts = {
            "bounds": [0.0, 1.0],
            "seed": int(self.rng.integers(1, 2**31 - 1)),
            "verbose": -9,
            "verb_disp": 0,
            "verb_log": 0,
            "verb_filenameprefix": "",
            **self.cma_options,
        }
        if self._popsize is not None:
            opts["popsize"] = int(self._popsize)
        with self._global_rng, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return self._cma.CMAEvolutionStrategy(np.asarray(x0, dtype=float), self.sigma0, opts)

    @property
    def default_batch_size(self) -> int:  # type: ignore[override]
        return int(4 + 3 * np.log(max(self.dim, 2)))

    def _ask(self) -> np.ndarray:
        if self._es.stop():
            self.n_restarts += 1
            self._es = self._new_strategy(None)
        with self._global_rng, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._pending = self._es.ask()
        self._origins = [f"restart{self.n_restarts}" if self.n_restarts else "cmaes"] * len(
            self._pending
        )
        U = np.clip(np.array(self._pending), 0.0, 1.0)[:, : self.dim]
        return self.from_unit(U)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        if self._pending is None or len(y) < len(self._pending):
            return  # a generation cut short by the budget
        values = y.copy()
        if failed.any():
            finite = y[~failed]
            worst = float(finite.max()) if finite.size else 0.0
            step = 1.0 + abs(worst)
            values[failed] = worst + step * (1.0 + np.arange(int(failed.sum())))
        with self._global_rng, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._es.tell(self._pending, values.tolist())
        self._pending = None

    def recommend(self) -> Recommendation:
        mean = np.clip(np.asarray(self._es.result.xfavorite, dtype=float), 0.0, 1.0)[: self.dim]
        return Recommendation(self.from_unit(mean), float("nan"))
