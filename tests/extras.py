"""Tests of optional dependencies skip, naming the extra to install, when it is absent.

    from extras import require_extra
    require_extra("rl", "torch", "stable_baselines3")        # at module level or in a test

``OPTIMIZER_EXTRAS`` says which optimisers need which extra; ``conftest.py`` skips a test
parametrised with such an optimiser's name when the extra is missing, so that loops over
``optimizers.available()`` pass on a core install (``pip install -e .``) with skips.
"""

from __future__ import annotations

import importlib.util

import pytest

#: optimiser name -> (extra, modules it needs)
OPTIMIZER_EXTRAS: dict[str, tuple[str, tuple[str, ...]]] = {
    "ppo": ("rl", ("torch", "stable_baselines3")),
    "optuna-tpe": ("optuna", ("optuna",)),
    "optuna-gp": ("optuna", ("optuna", "torch")),
    "botorch-qlognei": ("bo", ("torch", "gpytorch", "botorch")),
    "turbo": ("bo", ("torch", "gpytorch", "botorch")),
    "pysot-dycors": ("pysot", ("pySOT", "poap")),
}


def missing(*modules: str) -> list[str]:
    """The modules of ``modules`` that cannot be imported here."""
    out = []
    for name in modules:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            out.append(name)
    return out


def reason(extra: str, modules: list[str]) -> str:
    return f"needs {', '.join(modules)}: pip install tethernet-gym[{extra}]"


def require_extra(extra: str, *modules: str) -> None:
    """Skip the calling test (or module) unless every one of ``modules`` is importable."""
    absent = missing(*modules)
    if absent:
        pytest.skip(reason(extra, absent), allow_module_level=True)


def optimizer_skip_reason(name: object) -> str | None:
    """Why a test of optimiser ``name`` cannot run here (None when it can)."""
    if not isinstance(name, str) or name not in OPTIMIZER_EXTRAS:
        return None
    extra, modules = OPTIMIZER_EXTRAS[name]
    absent = missing(*modules)
    return reason(extra, absent) if absent else None
