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

from optimizers.base import AskTellOptimizer, Recommendation, positive_int
from optimizers.global_rng import PrivateGlobalRNG


class CMAES(AskTellOptimizer):
    """pycma ``CMAEvolutionStrategy`` on the expensive objective.

    A CMA-ES generation of ``popsize`` points (pycma's default ``4 + 3 ln d`` unless given) is
    handed out ``batch_size`` points per ``ask`` and told to pycma once all its points are
    back, so that every optimiser of a benchmark's batch track can ask for the same q (pycma
    needs at least two points a generation: q = 1 hands a generation out one point at a time).
    Without ``popsize``, a ``batch_size`` of 2 or more is the population, as before. Failed
    evaluations are ranked worst of their generation (CMA-ES uses ranks only, so no number
    from them enters the update). When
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
    popsize : int or None, default None
        Points per generation; None = ``batch_size`` when it is 2 or more, else pycma's
        default.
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
        popsize: int | None = None,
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
        if popsize is not None:
            self._popsize: int | None = positive_int(popsize, "popsize", minimum=2)
        else:
            self._popsize = batch_size if batch_size is not None and batch_size >= 2 else None
        self.n_restarts = 0
        self._es = self._new_strategy(self._x0)
        self.batch_size = int(batch_size) if batch_size is not None else int(self._es.popsize)
        # the generation being handed out, how many of its points were asked, and their values
        self._pending: list[np.ndarray] | None = None
        self._handed = 0
        self._values: list[float] = []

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
        if self._pending is None or self._handed >= len(self._pending):
            if self._es.stop():
                self.n_restarts += 1
                self._es = self._new_strategy(None)
            with self._global_rng, warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._pending = self._es.ask()
            self._handed = 0
            self._values = []
        chunk = self._pending[self._handed : self._handed + self.batch_size]
        self._handed += len(chunk)
        self._origins = [f"restart{self.n_restarts}" if self.n_restarts else "cmaes"] * len(chunk)
        U = np.clip(np.array(chunk), 0.0, 1.0)[:, : self.dim]
        return self.from_unit(U)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        if self._pending is None:
            return
        self._values.extend(float(v) for v in y)
        if len(self._values) < len(self._pending):
            return  # the rest of the generation is still out (or cut short by the budget)
        values = np.array(self._values[: len(self._pending)])
        failed = ~np.isfinite(values)
        if failed.any():
            finite = values[~failed]
            worst = float(finite.max()) if finite.size else 0.0
            step = 1.0 + abs(worst)
            values[failed] = worst + step * (1.0 + np.arange(int(failed.sum())))
        with self._global_rng, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._es.tell(self._pending, values.tolist())
        self._pending = None
        self._values = []

    def recommend(self) -> Recommendation:
        mean = np.clip(np.asarray(self._es.result.xfavorite, dtype=float), 0.0, 1.0)[: self.dim]
        return Recommendation(self.from_unit(mean), float("nan"))
