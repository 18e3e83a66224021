"""``pysot-dycors``: pySOT's DYCORS strategy (Regis and Shoemaker 2013), driven in ask/tell form.

pySOT strategies are POAP strategies: a controller calls ``propose_action()``, accepts the
proposal with a fresh ``EvalRecord`` and later completes the record, whose callbacks update the
strategy. This adapter is a *synchronous* controller written out by hand (no thread, no POAP
controller object): ``ask`` collects up to q ``eval`` proposals and accepts each with its own
record; ``tell`` completes the records in order. The strategy is built with
``asynchronous=False, batch_size=q``, so it proposes whole batches like pySOT's synchronous
mode. Everything is pySOT's own: the symmetric Latin hypercube initial design (``2 (d + 1)``
points, rounded up to a multiple of q so that batches stay full), the cubic RBF with a linear
tail, the DYCORS candidates and weights, the step-size rule and restarts. pySOT draws from
numpy's global RNG; the adapter keeps that stream private (``optimizers.global_rng``).

Failed evaluations: the record is cancelled (pySOT's "aborted" evaluation, never fed into the
RBF); in the adaptive phase the failures of a batch are cancelled before the successes are
completed, so that the batch's step-size update still runs; a failed point of the initial design,
which pySOT would queue again, is dropped instead (no point is evaluated twice), so that batch
and the next may be short. ``recommend()`` is the best point seen (pySOT's output).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer, positive_int
from optimizers.global_rng import PrivateGlobalRNG


def _unit_box(dim: int) -> Any:
    """A pySOT ``OptimizationProblem`` on the unit box (pySOT never evaluates it here)."""
    from pySOT.optimization_problems import OptimizationProblem

    class UnitBox(OptimizationProblem):  # type: ignore[misc]
        def __init__(self) -> None:
            self.dim = dim
            self.lb, self.ub = np.zeros(dim), np.ones(dim)
            self.int_var = np.array([], dtype=int)
            self.cont_var = np.arange(dim)

        def eval(self, x: np.ndarray) -> float:  # pragma: no cover - the adapter evaluates
            raise RuntimeError("pysot-dycors: the objective is evaluated by the caller")

    return UnitBox()


class PySOTDYCORS(AskTellOptimizer):
    """pySOT ``DYCORSStrategy`` with ``RBFInterpolant`` (cubic kernel, linear tail).

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1. ``budget`` is DYCORS's
        ``max_evals`` (its perturbation probability decays over it); 1000 without one.
    n_init : int or None
        Points of the symmetric Latin hypercube (default ``2 (d + 1)``, rounded up to a
        multiple of q).
    use_restarts : bool, default True
        pySOT's restart after the step size falls below its minimum.
    """

    name = "pysot-dycors"
    default_batch_size = 1

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        n_init: int | None = None,
        use_restarts: bool = True,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        from optimizers.dependencies import require

        require("pySOT", self.name)
        from pySOT.experimental_design import SymmetricLatinHypercube
        from pySOT.strategy import DYCORSStrategy
        from pySOT.surrogate import CubicKernel, LinearTail, RBFInterpolant

        logging.getLogger("pySOT").setLevel(logging.WARNING)
        q = int(self.batch_size)
        n = n_init if n_init is not None else 2 * (self.dim + 1)
        n = positive_int(n, "n_init", minimum=self.dim + 1)
        self.n_init = int(-(-n // q) * q)
        self._rngs = PrivateGlobalRNG(int(np.random.SeedSequence(self.seed).generate_state(1)[0]))
        prob = _unit_box(self.dim)
        with self._rngs:
            surrogate = RBFInterpolant(
                dim=self.dim,
                lb=prob.lb,
                ub=prob.ub,
                kernel=CubicKernel(),
                tail=LinearTail(self.dim),
            )
            design = SymmetricLatinHypercube(dim=self.dim, num_pts=self.n_init)
            self.strategy = DYCORSStrategy(
                max_evals=self.budget or 1000,
                opt_prob=prob,
                exp_design=design,
                surrogate=surrogate,
                asynchronous=False,
                batch_size=q,
                use_restarts=bool(use_restarts),
            )
        self._records: list[tuple[Any, bool]] = []  # (record, from the initial design)

    @property
    def min_budget(self) -> int:
        return 1

    def _ask(self) -> np.ndarray:
        from poap.controller import EvalRecord

        self._cancel_pending()
        out: list[np.ndarray] = []
        origins: list[str] = []
        # while failures keep pySOT's count below its initial design, DYCORS's perturbation
        # probability is log(<= 0): pySOT then perturbs one coordinate per candidate
        with self._rngs, np.errstate(invalid="ignore", divide="ignore"):
            while len(out) < self.batch_size:
                proposal = self.strategy.propose_action()
                if proposal is None or proposal.action != "eval":
                    break  # pySOT waits for the batch (a restart or a short initial batch)
                initial = any(
                    getattr(cb, "__name__", "") == "on_initial_proposal"
                    for cb in proposal.callbacks
                )
                proposal.record = EvalRecord(proposal.args, status="pending")
                proposal.accept()
                self._records.append((proposal.record, initial))
                out.append(np.array(proposal.args[0], dtype=float))
                origins.append("slhd" if initial else "dycors")
        if not out:
            raise RuntimeError("pysot-dycors: the strategy proposed no evaluation")
        self._origins = origins
        return self.from_unit(np.clip(np.array(out), 0.0, 1.0))

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        told = self._records[: len(y)]
        self._records = self._records[len(y) :]
        with self._rngs:
            for (record, initial), bad in zip(told, failed, strict=True):
                if bad:
                    record.cancel()
                    if initial and self.strategy.batch_queue:  # pySOT re-queued it: drop it
                        self.strategy.batch_queue.pop()
            for (record, _), value, bad in zip(told, y, failed, strict=True):
                if not bad:
                    record.complete(float(value))
        self._cancel_pending()

    def _cancel_pending(self) -> None:
        """Points asked but never told (a budget's cut batch) are cancelled, not left open."""
        with self._rngs:
            for record, initial in self._records:
                record.cancel()
                if initial and self.strategy.batch_queue:
                    self.strategy.batch_queue.pop()
        self._records = []
