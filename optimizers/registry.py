"""Optimiser names and their classes: ``get``, ``available``, ``describe``, ``register``.

Classes are imported on first use, so that optional, heavy dependencies (torch for ``ppo``,
optuna for ``optuna-*``, BoTorch for ``botorch-qlognei`` and ``turbo``, pySOT for
``pysot-dycors``) are only needed by the optimisers that use them. An optimiser whose library
is missing stays listed (``describe()`` marks it ``installed=False`` with the extra to install);
``get`` raises ``MissingDependencyError`` naming the extra.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from optimizers.base import AskTellOptimizer
from optimizers.dependencies import LIBRARIES, installed, require

# name -> "module:attribute" (lazy) or a callable registered at run time
_REGISTRY: dict[str, str | Callable[..., AskTellOptimizer]] = {
    "rbfbs": "optimizers.rbfbs:RBFBS",
    "nsga2": "optimizers.nsga2:NSGA2",
    "cmaes": "optimizers.cmaes:CMAES",
    "ppo": "optimizers.ppo:PPO",
    "random": "optimizers.sampling:RandomSearch",
    "lhs": "optimizers.sampling:LatinHypercubeSearch",
    "optuna-tpe": "optimizers.optuna_samplers:OptunaTPE",
    "optuna-gp": "optimizers.optuna_samplers:OptunaGP",
    "jade": "optimizers.jade:JADESearch",
    "botorch-qlognei": "optimizers.botorch_qlognei:BoTorchQLogNEI",
    "turbo": "optimizers.turbo:TuRBO",
    "pysot-dycors": "optimizers.pysot_dycors:PySOTDYCORS",
    "rbfbs-plus": "optimizers.rbfbs_plus:RBFBSPlus",
}

#: name -> the optional libraries (import names) it needs
_REQUIRES: dict[str, tuple[str, ...]] = {
    "ppo": ("torch", "stable_baselines3"),
    "optuna-tpe": ("optuna",),
    "optuna-gp": ("optuna", "torch"),
    "botorch-qlognei": ("torch", "gpytorch", "botorch"),
    "turbo": ("torch", "gpytorch", "botorch"),
    "pysot-dycors": ("pySOT", "poap"),
}


def available() -> tuple[str, ...]:
    """The names ``get`` and ``minimize`` accept."""
    return tuple(_REGISTRY)


def describe() -> list[dict[str, Any]]:
    """One dict per optimiser: ``name``, ``requires`` (libraries), ``extra`` (the pip extra
    that installs them, None for the core) and ``installed`` (every library importable)."""
    rows = []
    for name in _REGISTRY:
        needs = _REQUIRES.get(name, ())
        extras = sorted({e for m in needs if (e := LIBRARIES.get(m, (m, None))[1])})
        rows.append(
            {
                "name": name,
                "requires": list(needs),
                "extra": ",".join(extras) or None,
                "installed": all(installed(m) for m in needs),
            }
        )
    return rows


def register(name: str, factory: Callable[..., AskTellOptimizer] | str) -> None:
    """Add an optimiser: ``factory(bounds=..., seed=..., batch_size=..., budget=..., **opts)``
    returning an ``AskTellOptimizer``, or a ``"module:Class"`` string."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"name: expected a non-empty string, got {name!r}")
    _REGISTRY[name] = factory


def get_class(name: str) -> Callable[..., AskTellOptimizer]:
    """The class (factory) registered as ``name``; ``ValueError`` for an unknown name."""
    try:
        entry = _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"optimizer: unknown optimizer {name!r}; available: {', '.join(available())}"
        ) from None
    if isinstance(entry, str):
        for lib in _REQUIRES.get(name, ()):
            require(lib, name)  # one line naming the extra, before any deeper import fails
        module, _, attr = entry.partition(":")
        entry = getattr(importlib.import_module(module), attr)
    return entry


def get(
    name: str,
    *,
    bounds: Any,
    seed: int = 0,
    batch_size: int | None = None,
    budget: int | None = None,
    **options: Any,
) -> AskTellOptimizer:
    """A fresh ask/tell optimiser ``name`` on ``bounds``; ``options`` go to its constructor.

    >>> opt = get("random", bounds=([0, 0], [1, 1]), seed=1, batch_size=4)
    >>> opt.ask().shape
    (4, 2)
    """
    cls = get_class(name)
    try:
        opt = cls(bounds=bounds, seed=seed, batch_size=batch_size, budget=budget, **options)
    except TypeError as exc:  # an option the optimiser does not take
        raise ValueError(f"options: {name}: {exc}") from None
    if budget is not None:
        opt.check_budget(budget)
    return opt
