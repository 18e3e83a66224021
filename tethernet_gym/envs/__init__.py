"""Gymnasium environments of the tethered-net design problem, one per module.

``TetherNet-v0`` (:mod:`.tethernet`), ``TetherNetRandomized-v0`` (:mod:`.randomized`),
``TetherNetRobust-v0`` (:mod:`.robust`) and their vector forms (:mod:`.vector`); ids are
registered by :mod:`.registration`. The classes load on first access, so that importing this
package (which ``import tethernet_gym`` does, to register the ids) stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

_CLASSES = {
    "TetherNetEnv": "tethernet",
    "TetherNetRandomizedEnv": "randomized",
    "TetherNetRobustEnv": "robust",
    "TetherNetVectorEnv": "vector",
    "TetherNetRandomizedVectorEnv": "vector",
    "TetherNetRobustVectorEnv": "vector",
    "LaunchConditions": "tethernet",
    "EvaluationCost": "tethernet",
    "LaunchDistribution": "randomized",
}

__all__ = sorted(_CLASSES)


def __getattr__(name: str) -> Any:
    if name in _CLASSES:
        return getattr(importlib.import_module(f"{__name__}.{_CLASSES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
