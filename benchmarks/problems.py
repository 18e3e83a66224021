"""The benchmark's problems by name: ``tethernet-v0`` and the test functions ``NAME-dD``.

- ``tethernet-v0``: the paper's design problem, minimise -de (eq. 14), preset ``chen2019``;
  optimum unknown.
- ``tethernet-PRESET``: the same on another ``tethernet_gym`` preset
  (``tethernet-chen2019-coarse``); optimum unknown.
- ``tethernetrobust-v0``: the same design problem judged on ``TetherNetRobust-v0``, minimise
  the mean -de over ROBUST_LAUNCHES perturbed launches (speed, angle, stitch strength, start
  noise). The launches are drawn once from ROBUST_RESET_SEED and shared by every design
  (common random numbers): a deterministic, smoother and eight times dearer objective whose
  optima hold up under launch scatter; optimum unknown.
- ``NAME-dD``: a test function of ``benchmarks.functions`` (``ellipsoid-10d``, ``ackley-5d``,
  ...); optimum 0.

``get_problem(name)`` builds the picklable ``optimizers.Problem``; ``describe(name)`` gives what
the benchmark needs to know about it without evaluating anything: its dimension, its known
optimum (``None`` when unknown) and its *configuration*, a JSON-able dict that pins down every
number behind its values (for TetherNet: the whole preset). The configuration enters the
benchmark's fingerprint and the evaluation cache's key, so a recalibrated preset is a different
problem and its results are never mixed with the old ones.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from typing import Any

from benchmarks.functions import FUNCTIONS, get_function

TETHERNET_V0 = "tethernet-v0"
TETHERNET_ROBUST = "tethernetrobust-v0"
#: Launches per evaluation of ``tethernetrobust-v0`` and the reset seed they are drawn from.
ROBUST_LAUNCHES = 8
ROBUST_RESET_SEED = 0
_TETHERNET_PREFIX = "tethernet-"
_DEFAULT_PRESET = "chen2019"


@dataclasses.dataclass(frozen=True)
class ProblemInfo:
    """What the runner and the analysis know about a problem before evaluating it.

    ``f_opt`` is the known minimum (None when unknown, as for TetherNet); ``configuration``
    pins down every number behind the problem's values; ``key`` is a short hash of it.
    """

    name: str
    dim: int
    f_opt: float | None
    configuration: dict[str, Any]
    deterministic: bool = True

    @property
    def key(self) -> str:
        text = json.dumps(self.configuration, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _tethernet_preset(name: str) -> str | None:
    """The preset behind a TetherNet problem name, or None if ``name`` is not one."""
    if name == TETHERNET_V0:
        return _DEFAULT_PRESET
    if name.startswith(_TETHERNET_PREFIX):
        import tethernet_gym

        preset = name[len(_TETHERNET_PREFIX):]
        if preset in tethernet_gym.PRESETS:
            return preset
    return None


def _unknown(name: Any) -> ValueError:
    return ValueError(
        f"problem: unknown problem {name!r}; expected {TETHERNET_V0}, {TETHERNET_ROBUST}, "
        "tethernet-PRESET or "
        f"NAME-dD with NAME one of {', '.join(FUNCTIONS)} (e.g. ellipsoid-10d)"
    )


def canonical_name(name: Any) -> str:
    """``name`` stripped and lower-cased, checked; ``ValueError`` naming it if unknown."""
    if not isinstance(name, str) or not name.strip():
        raise _unknown(name)
    name = name.strip().lower()
    if name == TETHERNET_ROBUST or _tethernet_preset(name) is not None:
        return name
    try:
        return get_function(name).name
    except ValueError:
        raise _unknown(name) from None


def get_problem(name: str):
    """The ``optimizers.Problem`` called ``name`` (picklable; TetherNet simulates lazily)."""
    name = canonical_name(name)
    if name == TETHERNET_ROBUST:
        import tethernet_gym  # noqa: F401 - registers the environments
        from optimizers.problems import env_problem

        return env_problem("TetherNetRobust-v0", name=name, reset_seed=ROBUST_RESET_SEED,
                           exact_actions=True, preset=_DEFAULT_PRESET,
                           n_launches=ROBUST_LAUNCHES, disable_env_checker=True)
    preset = _tethernet_preset(name)
    if preset is not None:
        from tethernet_gym.problem import tethernet_problem

        problem = tethernet_problem(preset)
        if problem.name != name:  # tethernet-chen2019 and tethernet-v0 are one problem
            problem = dataclasses.replace(problem, name=name)
        return problem
    return get_function(name)


def describe(name: str) -> ProblemInfo:
    """``ProblemInfo`` of ``name``: dimension, known optimum and configuration."""
    name = canonical_name(name)
    if name == TETHERNET_ROBUST:
        import tethernet_gym

        lower, upper = tethernet_gym.design_bounds(_DEFAULT_PRESET)
        return ProblemInfo(
            name=name, dim=int(len(lower)), f_opt=None,
            configuration={"kind": "tethernet-robust", "preset": _DEFAULT_PRESET,
                           "objective": "-mean de over the launches",
                           "n_launches": ROBUST_LAUNCHES, "reset_seed": ROBUST_RESET_SEED,
                           "bounds": [list(map(float, lower)), list(map(float, upper))],
                           "config": tethernet_gym.get_preset(_DEFAULT_PRESET).to_dict()})
    preset = _tethernet_preset(name)
    if preset is not None:
        import tethernet_gym

        config = tethernet_gym.get_preset(preset).to_dict()
        lower, upper = tethernet_gym.design_bounds(preset)
        return ProblemInfo(
            name=name, dim=int(len(lower)), f_opt=None,
            configuration={"kind": "tethernet", "preset": preset, "objective": "-de",
                           "bounds": [list(map(float, lower)), list(map(float, upper))],
                           "config": config})
    fun = get_function(name)
    return ProblemInfo(
        name=name, dim=fun.dim, f_opt=float(fun.f_opt),
        configuration={"kind": "test-function", "name": name,
                       "bounds": [list(map(float, fun.lower)), list(map(float, fun.upper))]})


def parse_problems(value: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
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
