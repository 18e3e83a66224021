"""Plugins: modules that register optimisers and problems, imported wherever runs execute.

A plugin is any importable module that calls ``optimizers.register(name, factory)`` and/or
``benchmarks.register_problem(name, factory)`` when imported. ``tethernet-bench run --plugin
MODULE`` imports it in the runner, and every run imports the plugins of its configuration
before it starts (``benchmarks.execute``), so process-pool workers and Dask workers, which
start with fresh registries, know the names too. Installed packages can do the same through
the entry-point groups ``tethernet_gym.optimizers`` and ``tethernet_gym.problems`` (the entry
point's name is the registered name, its value ``module:factory``); they are loaded by the same
calls.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterable

OPTIMIZER_GROUP = "tethernet_gym.optimizers"
_LOADED: set[str] = set()
_ENTRY_POINTS = False


def load_entry_points() -> None:
    """Register the optimisers and problems of both entry-point groups (once per process)."""
    global _ENTRY_POINTS
    if _ENTRY_POINTS:
        return
    _ENTRY_POINTS = True
    from importlib.metadata import entry_points

    import optimizers
    from benchmarks import problems

    for entry in entry_points(group=OPTIMIZER_GROUP):
        if entry.name not in optimizers.available():
            optimizers.register(entry.name, entry.value)
    problems.load_entry_points()


def load(modules: Iterable[str]) -> None:
    """Import every plugin module (once per process) and the entry points; ``ValueError``
    naming a module that cannot be imported."""
    load_entry_points()
    for name in modules:
        if name in _LOADED:
            continue
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise ValueError(
                f"plugin: cannot import {name!r} ({exc}); the module must be "
                "importable in the runner and in every worker (PYTHONPATH or an "
                "installed package)"
            ) from None
        except Exception as exc:  # noqa: BLE001 - a plugin that fails on import is bad input
            raise ValueError(
                f"plugin: importing {name!r} failed ({type(exc).__name__}: {exc})"
            ) from None
        _LOADED.add(name)


def loaded() -> tuple[str, ...]:
    return tuple(sorted(_LOADED & set(sys.modules)))
