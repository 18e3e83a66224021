"""The benchmark's problems as frozen specs, by name, and the registry users add to.

A ``ProblemSpec`` says everything a run needs to rebuild its problem in any process: the
factory (an importable ``"module:function"``), its keyword arguments, the dimension, the known
optimum (``None`` when unknown), the instance id (COCO's word: the same function family under
another fixed draw of its randomness), the held-out scorer and a JSON-able *configuration*
that pins down every number behind the values (for TetherNet: the whole preset). The
configuration enters the benchmark's fingerprint and the evaluation cache's key, so a
recalibrated preset is a different problem and its results are never mixed with the old ones.

Names resolve in this order:

- names registered with ``register_problem(name, factory)`` (``factory()`` returns an
  ``optimizers.Problem``) or through the entry-point group ``tethernet_gym.problems``;
- ``NAME-dD`` and ``noisy-NAME-dD``: the test functions of ``benchmarks.functions``
  (optimum 0; the noisy track is held-out-scored on the noise-free value);
- the TetherNet family of ``benchmarks.tethernet_problems`` (``tethernet-v0``,
  ``tethernetrobust-v0``, ``tethernet25-v0``, ``tethernet-PRESET``, instances ``-iN``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from benchmarks import functions, tethernet_problems
from benchmarks.problem_spec import ProblemSpec, qualified_name, resolve

#: What each kind of problem holds out (``tethernet-bench problems`` and the docs say it).
HELDOUT_KINDS = {
    "test-function": "the value itself (deterministic)",
    "noisy-test-function": "the noise-free value",
    "plugin": "the problem's heldout_problem(k, seed) if it has one, else its value",
}


# -- the registry ----------------------------------------------------------------------------
_REGISTERED: dict[str, str] = {}
_ENTRY_POINTS_LOADED = False
ENTRY_POINT_GROUP = "tethernet_gym.problems"


def register_problem(name: str, factory: Callable[[], Any] | str) -> None:
    """Add problem ``name``: ``factory()`` returns an ``optimizers.Problem``. ``factory`` is a
    module-level function or a ``"module:function"`` string; register it in a module that
    ``--plugin`` (or the entry-point group ``tethernet_gym.problems``) imports, so that every
    worker registers it too. The problem may carry ``f_opt`` (known optimum) and a method
    ``heldout_problem(k, seed)`` (its held-out scorer)."""
    if not isinstance(name, str) or not name.strip() or "," in name:
        raise ValueError(f"name: expected a non-empty problem name without commas, got {name!r}")
    _REGISTERED[name.strip().lower()] = qualified_name(factory)


def load_entry_points() -> None:
    """Register the problems of the entry-point group ``tethernet_gym.problems`` (once)."""
    global _ENTRY_POINTS_LOADED
    if _ENTRY_POINTS_LOADED:
        return
    _ENTRY_POINTS_LOADED = True
    from importlib.metadata import entry_points

    for entry in entry_points(group=ENTRY_POINT_GROUP):
        _REGISTERED.setdefault(entry.name.strip().lower(), entry.value)


def registered() -> tuple[str, ...]:
    load_entry_points()
    return tuple(_REGISTERED)


def _plugin_spec(name: str, factory: str) -> ProblemSpec:
    problem = resolve(factory)()
    lower, upper = (list(map(float, b)) for b in problem.bounds)
    f_opt = getattr(problem, "f_opt", None)
    extra = getattr(problem, "configuration", None)
    return ProblemSpec(
        name=name,
        kind="plugin",
        factory=factory,
        args=(),
        dim=int(problem.dim),
        f_opt=None if f_opt is None else float(f_opt),
        instance=0,
        configuration={
            "kind": "plugin",
            "factory": factory,
            "bounds": [lower, upper],
            **({"problem": extra} if isinstance(extra, Mapping) else {}),
        },
        heldout_note=HELDOUT_KINDS["plugin"],
        cost="one call of the plugin's objective",
    )


def _function_spec(name: str) -> ProblemSpec:
    noisy, family, d = functions.parse_function_name(name)
    fun = functions.get_function(name)
    kind = "noisy-test-function" if noisy else "test-function"
    bounds = [list(map(float, fun.lower)), list(map(float, fun.upper))]
    configuration: dict[str, Any] = {"kind": kind, "name": fun.name, "bounds": bounds}
    if noisy:
        configuration["noise"] = {
            "model": "multiplicative gaussian",
            "sigma": functions.NOISE_SIGMA,
        }
    return ProblemSpec(
        name=fun.name,
        kind=kind,
        factory="benchmarks.functions:get_function",
        args=(("name", fun.name),),
        dim=d,
        f_opt=float(fun.f_opt),
        instance=0,
        configuration=configuration,
        heldout_factory="benchmarks.problems:noise_free" if noisy else None,
        heldout_args=(("name", f"{family}-{d}d"),) if noisy else (),
        heldout_note=HELDOUT_KINDS[kind],
        cost="analytic (microseconds)",
    )


def noise_free(name: str, k: int, seed: int) -> Any:
    """Held-out scorer of ``noisy-NAME-dD``: the noise-free function (k, seed unused)."""
    return functions.get_function(name)


def _unknown(name: Any) -> ValueError:
    extra = f", a registered problem ({', '.join(_REGISTERED)})" if _REGISTERED else ""
    return ValueError(
        f"problem: unknown problem {name!r}; expected {tethernet_problems.GRAMMAR}, NAME-dD or "
        f"noisy-NAME-dD with NAME one of {', '.join(functions.FUNCTIONS)} (e.g. "
        f"ellipsoid-10d){extra}"
    )


_SPECS: dict[str, ProblemSpec] = {}


def get_spec(name: Any) -> ProblemSpec:
    """The ``ProblemSpec`` called ``name`` (case and surrounding spaces ignored); a
    ``ValueError`` naming it when it is unknown or its dimension is out of range."""
    if not isinstance(name, str) or not name.strip():
        raise _unknown(name)
    key = name.strip().lower()
    if key in _SPECS:
        return _SPECS[key]
    load_entry_points()
    if key in _REGISTERED:
        spec = _plugin_spec(key, _REGISTERED[key])
    elif functions.looks_like_function(key):
        spec = _function_spec(key)
    else:
        found = tethernet_problems.spec(key)
        if found is None:
            raise _unknown(name)
        spec = found
    _SPECS[key] = spec
    return spec


def canonical_name(name: Any) -> str:
    return get_spec(name).name


def describe(name: Any) -> ProblemSpec:
    """The spec of ``name`` (dimension, known optimum, configuration, ...)."""
    return get_spec(name)


def get_problem(name: Any) -> Any:
    """The ``optimizers.Problem`` called ``name`` (picklable; TetherNet simulates lazily)."""
    return get_spec(name).build()


def parse_problems(value: str | list[Any] | tuple[Any, ...]) -> tuple[str, ...]:
    """A comma-separated list (or a sequence) of problem names, checked and de-duplicated
    into canonical form; ``ValueError`` for an empty list, an unknown name or a repeat."""
    items = value.split(",") if isinstance(value, str) else list(value)
    names = [canonical_name(item) for item in items if str(item).strip()]
    if not names:
        raise ValueError(f"problems: expected at least one problem name, got {value!r}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"problems: {', '.join(repeated)} given more than once")
    return tuple(names)


def listing() -> list[dict[str, Any]]:
    """The named problems (``tethernet-bench problems``): every TetherNet instance family,
    the registered problems and the test-function families at 10-D as examples."""
    from benchmarks.tethernet_problems import examples

    names = [
        *examples(),
        *registered(),
        *(f"{f}-10d" for f in functions.FUNCTIONS),
        "noisy-ellipsoid-10d",
    ]
    return [get_spec(n).describe() for n in names]


def __getattr__(name: str) -> Any:
    """The first version's constants, now in ``benchmarks.tethernet_problems``."""
    if name in ("ROBUST_LAUNCHES", "ROBUST_RESET_SEED", "TETHERNET_V0", "TETHERNET_ROBUST"):
        return getattr(tethernet_problems, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
