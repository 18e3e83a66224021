"""``ProblemSpec``: a benchmark problem as frozen data that rebuilds itself in any process."""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
from collections.abc import Callable, Mapping
from typing import Any


@dataclasses.dataclass(frozen=True)
class ProblemSpec:
    """A problem as data: ``build()`` makes the ``optimizers.Problem`` in any process.

    ``factory`` and ``heldout_factory`` are ``"module:function"`` strings (they pickle to
    every worker and import there); ``args`` their keyword arguments (JSON values);
    ``heldout_factory(**args, k=K, seed=S)`` builds the problem whose value at a point is the
    held-out score (mean over the K held-out scenarios drawn from S); None means the problem's
    own value. ``cost`` is a sentence on what one evaluation costs; ``sense`` is ``"-de"`` for
    problems whose value is minus a distance in metres (tables show de, larger is better).
    """

    name: str
    kind: str
    factory: str
    args: tuple[tuple[str, Any], ...]
    dim: int
    f_opt: float | None
    instance: int
    configuration: Mapping[str, Any]
    heldout_factory: str | None = None
    heldout_args: tuple[tuple[str, Any], ...] = ()
    heldout_note: str = ""
    cost: str = ""
    sense: str = "f"

    @property
    def key(self) -> str:
        """A short hash of the configuration (the cache's problem key)."""
        text = json.dumps(self.configuration, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def deterministic(self) -> bool:
        return True

    def build(self) -> Any:
        return resolve(self.factory)(**dict(self.args))

    def heldout(self, k: int, seed: int) -> Any:
        """The problem whose value is the held-out score of a point."""
        if self.heldout_factory is None:
            problem = self.build()
            maker = getattr(problem, "heldout_problem", None)
            return maker(k, seed) if callable(maker) else problem
        return resolve(self.heldout_factory)(**dict(self.heldout_args), k=k, seed=seed)

    def describe(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "dim": self.dim,
            "f_opt": self.f_opt,
            "instance": self.instance,
            "cost": self.cost,
            "heldout": self.heldout_note,
            "value": (
                "-de (m): tables show de, larger is better"
                if self.sense == "-de"
                else "f, minimised"
            ),
        }


# Kept for the callers of the first version (``describe(name)`` gave a ProblemInfo).
ProblemInfo = ProblemSpec


def resolve(path: str) -> Callable[..., Any]:
    """The object named ``"module:attribute"`` (importing the module)."""
    module, _, attr = str(path).partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def qualified_name(factory: Callable[..., Any] | str) -> str:
    """``factory`` as an importable ``"module:function"``; ``ValueError`` for a lambda or a
    nested function, which a worker process could not import."""
    if isinstance(factory, str):
        if ":" not in factory:
            raise ValueError(f"factory: expected 'module:function', got {factory!r}")
        return factory
    module = getattr(factory, "__module__", None)
    qualname = getattr(factory, "__qualname__", None)
    if not callable(factory) or not module or not qualname or "<" in qualname:
        raise ValueError(
            f"factory: expected a module-level function (importable in every "
            f"worker), got {factory!r}"
        )
    if module == "__main__":
        raise ValueError(
            "factory: defined in __main__, which worker processes cannot import; "
            "put it in a module and pass --plugin MODULE"
        )
    return f"{module}:{qualname}"
