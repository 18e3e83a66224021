"""Model-free baselines: uniform random search and Latin hypercube sampling.

Both ignore the values they are told (a failed evaluation changes nothing) and recommend the
best point seen. They are the floor every other optimiser must beat (Bayesmark normalises its
scores against random search).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.stats import qmc

from optimizers.base import AskTellOptimizer


class RandomSearch(AskTellOptimizer):
    """Independent uniform points in the box.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1.
    """

    name = "random"
    default_batch_size = 1

    def _ask(self) -> np.ndarray:
        return self.from_unit(self.rng.random((self.batch_size, self.dim)))


class LatinHypercubeSearch(AskTellOptimizer):
    """One Latin hypercube of ``budget`` points (scipy ``qmc.LatinHypercube``), handed out
    ``batch_size`` at a time, so the whole run is stratified in every coordinate.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1. Without a ``budget`` the
        design is drawn in blocks of ``block_size`` points, each a Latin hypercube.
    block_size : int, default 100
        Points per design when no budget is known.
    scramble : bool, default True
        Random positions within the strata (scipy's default); False puts points at the
        centres of the strata.
    """

    name = "lhs"
    default_batch_size = 1

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        block_size: int = 100,
        scramble: bool = True,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        self.block_size = int(block_size)
        self._sampler = qmc.LatinHypercube(d=self.dim, scramble=scramble, rng=self.rng)
        self._pool = np.zeros((0, self.dim))

    def _ask(self) -> np.ndarray:
        while len(self._pool) < self.batch_size:
            n = self.budget if (self.budget and self.n_asks == 0) else self.block_size
            self._pool = np.vstack([self._pool, self._sampler.random(max(n, self.batch_size))])
        U, self._pool = self._pool[: self.batch_size], self._pool[self.batch_size :]
        return self.from_unit(U)
