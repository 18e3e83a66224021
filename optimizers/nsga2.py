"""Baseline: pymoo's NSGA-II run directly on the expensive objective, through pymoo's ask/tell.

With one objective NSGA-II's rank-and-crowding survival is an elitist (mu + lambda) genetic
algorithm (SBX crossover, polynomial mutation, binary tournaments; pymoo's defaults), which is
what a practitioner gets from "NSGA-II" on a single-objective design problem.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer


def default_pop_size(budget: int | None) -> int:
    """Population suited to small budgets: ``clip(budget // 10, 10, 40)``; 20 without a budget.

    So a budget of 50 runs 5 generations of 10, 200 runs 10 of 20, 1000 runs 25 of 40.
    """
    if budget is None:
        return 20
    return int(np.clip(budget // 10, 10, 40))


class NSGA2(AskTellOptimizer):
    """pymoo NSGA-II (``pymoo.algorithms.moo.nsga2.NSGA2``) on the expensive objective.

    Each ``ask`` is one generation of offspring (the initial random population first), so the
    batch is the population and ``batch_size``, when given, sets it. Works in the unit box.
    Failed evaluations become infeasible for pymoo (a constraint violation of 1, objective 0),
    so they lose every comparison with a successful point and no number from them is used.
    pymoo removes duplicate offspring, so a point is rarely evaluated twice.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``.
    pop_size : int or None, default None
        Population; None = ``default_pop_size(budget)``.
    **algorithm_kwargs
        Passed to pymoo's ``NSGA2`` (e.g. ``crossover``, ``mutation``).
    """

    name = "nsga2"

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        pop_size: int | None = None,
        **algorithm_kwargs: Any,
    ) -> None:
        from pymoo.algorithms.moo.nsga2 import NSGA2 as PymooNSGA2
        from pymoo.core.problem import Problem as PymooProblem

        pop = int(batch_size or pop_size or default_pop_size(budget))
        self.default_batch_size = pop
        super().__init__(bounds, seed, pop, budget)
        self.pop_size = pop
        self._problem = PymooProblem(
            n_var=self.dim, n_obj=1, n_ieq_constr=1, xl=np.zeros(self.dim), xu=np.ones(self.dim)
        )
        self._algorithm = PymooNSGA2(pop_size=pop, **algorithm_kwargs)
        # pymoo draws from its own Generator, seeded here (it never touches np.random)
        seed_int = int(np.random.SeedSequence(self.seed).generate_state(1)[0])
        self._algorithm.setup(
            self._problem, termination=("n_gen", 10**9), seed=seed_int, verbose=False
        )
        self._pending: Any = None  # the pymoo Population of the last ask

    @property
    def min_budget(self) -> int:
        return self.pop_size

    def _ask(self) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pop = self._algorithm.ask()
        self._pending = pop
        self._origins = ["initial" if self.n_asks == 0 else "offspring"] * len(pop)
        return self.from_unit(np.asarray(pop.get("X"), dtype=float))

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        from pymoo.core.evaluator import Evaluator
        from pymoo.problems.static import StaticProblem

        pop = self._pending[: len(y)]
        F = np.where(failed, 0.0, y)[:, None]
        G = np.where(failed, 1.0, -1.0)[:, None]
        Evaluator().eval(StaticProblem(self._problem, F=F, G=G), pop)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._algorithm.tell(infills=pop)
        self._pending = None
