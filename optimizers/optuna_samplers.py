"""Peers a practitioner would pick instead: Optuna's TPE and GP samplers, via its ask/tell API.

One Optuna trial per point, with one ``FloatDistribution(0, 1)`` per coordinate of the unit box.
A batch of q points is q trials asked before any is told (Optuna's own batch mode): TPE then
uses the *constant liar* (``constant_liar=True``, set explicitly: the running trials are
given the worst value seen, so the q points spread apart), and the GP sampler conditions on
the running trials through its q-batch log EI (Optuna >= 4.5). Optuna 5 changed TPE's
defaults (multivariate on); ``optimizers.versions()`` records the Optuna a result used. Failed
evaluations are told as ``TrialState.FAIL``, which the samplers skip. Optuna's logging is set to
WARNING (its INFO line per trial would flood a benchmark's stderr). ``optuna-gp`` needs torch.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from optimizers.base import AskTellOptimizer


class _OptunaSearch(AskTellOptimizer):
    """Shared ask/tell plumbing around an ``optuna.Study`` (see the subclasses)."""

    default_batch_size = 1

    def __init__(
        self,
        bounds: Any,
        seed: int = 0,
        batch_size: int | None = None,
        budget: int | None = None,
        **sampler_kwargs: Any,
    ) -> None:
        super().__init__(bounds, seed, batch_size, budget)
        import optuna

        optuna.logging.set_verbosity(optuna.logging.WARNING)
        self._optuna = optuna
        self._names = [f"x{i}" for i in range(self.dim)]
        self._dists: dict[str, Any] = {
            n: optuna.distributions.FloatDistribution(0.0, 1.0) for n in self._names
        }
        seed_int = int(np.random.SeedSequence(self.seed).generate_state(1)[0])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # ExperimentalWarning of some samplers
            sampler = self._make_sampler(optuna, seed_int, **sampler_kwargs)
        self.study = optuna.create_study(direction="minimize", sampler=sampler)
        self._pending: list[Any] = []

    def _make_sampler(self, optuna: Any, seed: int, **kwargs: Any) -> Any:
        raise NotImplementedError

    def _ask(self) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self._pending = [self.study.ask(self._dists) for _ in range(self.batch_size)]
        U = np.array([[t.params[n] for n in self._names] for t in self._pending])
        return self.from_unit(U)

    def _tell(self, X: np.ndarray, y: np.ndarray, failed: np.ndarray) -> None:
        fail = self._optuna.trial.TrialState.FAIL
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for trial, value, bad in zip(self._pending, y, failed, strict=False):
                if bad:
                    self.study.tell(trial, state=fail)
                else:
                    self.study.tell(trial, float(value))
            # trials asked but cut by the budget are closed as failed, never left running
            for trial in self._pending[len(y) :]:
                self.study.tell(trial, state=fail)
        self._pending = []


class OptunaTPE(_OptunaSearch):
    """Optuna ``TPESampler`` (tree-structured Parzen estimator), registry name ``optuna-tpe``.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1.
    **sampler_kwargs
        Passed to ``optuna.samplers.TPESampler`` (defaults: Optuna's, e.g. 10 random startup
        trials, except ``constant_liar=True`` for batches).
    """

    name = "optuna-tpe"

    def _make_sampler(self, optuna: Any, seed: int, **kwargs: Any) -> Any:
        kwargs.setdefault("constant_liar", True)
        return optuna.samplers.TPESampler(seed=seed, **kwargs)


class OptunaGP(_OptunaSearch):
    """Optuna ``GPSampler`` (Gaussian-process Bayesian optimisation), name ``optuna-gp``.

    Parameters
    ----------
    bounds, seed, batch_size, budget
        See ``AskTellOptimizer``; ``batch_size`` defaults to 1.
    **sampler_kwargs
        Passed to ``optuna.samplers.GPSampler`` (Optuna's defaults, e.g. 10 startup trials).
    """

    name = "optuna-gp"

    def _make_sampler(self, optuna: Any, seed: int, **kwargs: Any) -> Any:
        return optuna.samplers.GPSampler(seed=seed, **kwargs)
