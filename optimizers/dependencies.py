"""Optional libraries of the optimisers: which extra installs them, whether they are installed,
their versions (recorded with results), and the one-line error when one is missing.

``MissingDependencyError`` is a ``ValueError`` (the command lines map it to exit status 2):
the user asked for something this installation cannot do, and the message says how to fix it.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
from types import ModuleType

#: import name -> (distribution name, the project's extra that installs it; None = core)
LIBRARIES: dict[str, tuple[str, str | None]] = {
    "numpy": ("numpy", None),
    "scipy": ("scipy", None),
    "pymoo": ("pymoo", None),
    "cma": ("cma", None),
    "optuna": ("optuna", "optuna"),
    "torch": ("torch", "bo"),
    "gpytorch": ("gpytorch", "bo"),
    "botorch": ("botorch", "bo"),
    "pySOT": ("pySOT", "pysot"),
    "poap": ("poap", "pysot"),
    "stable_baselines3": ("stable-baselines3", "rl"),
}


class MissingDependencyError(ValueError):
    """An optimiser's optional library is not installed; the message names the extra."""


def installed(module: str) -> bool:
    """Whether ``module`` can be imported (found on the path; not imported)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def require(module: str, optimizer: str) -> ModuleType:
    """Import ``module`` for ``optimizer``, or raise ``MissingDependencyError`` in one line."""
    try:
        return importlib.import_module(module)
    except ImportError:
        dist, extra = LIBRARIES.get(module, (module, None))
        hint = f"pip install 'tethernet-gym[{extra}]'" if extra else f"pip install {dist}"
        raise MissingDependencyError(
            f"optimizer: {optimizer} needs {dist}, which is not installed; install it with {hint}"
        ) from None


def versions() -> dict[str, str | None]:
    """Installed version of every optimiser library (None when absent), for results to record."""
    out: dict[str, str | None] = {}
    for dist, _ in LIBRARIES.values():
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out
