"""The TetherNet problems of the benchmark, COCO-style: families, presets and instances.

Names are ``FAMILY-PRESET[-iN]``; ``PRESET`` is ``v0`` (the ``chen2019`` preset) or any
``tethernet_gym`` preset name, ``N`` the instance (default 0). Every value is -de (m), the
paper's eq. (14) objective, minimised.

- ``tethernet``: one deployment, the 5-D border-band design. Instance 0 is the nominal launch
  (start-noise seed 0); instance N >= 1 one launch drawn from seed N (speed, angle, stitch
  strength and start-noise seed, as ``TetherNetRandomized-v0`` draws them), fixed for the
  instance: a randomised-launch instance.
- ``tethernet25``: the same with ``band_layout="all"`` (the 25-D layout); instances as above.
- ``tethernetrobust``: the mean de over ROBUST_LAUNCHES launches of ``TetherNetRobust-v0``;
  instance N draws them with reset seed N (shared by every design: common random numbers).

Held-out score (``ProblemSpec.heldout``): the mean -de over K scenarios drawn once from
HELDOUT_SEED, which no instance uses for its own values, and the same for every design,
optimiser and seed. For ``tethernet`` and ``tethernet25`` the scenarios are K start-noise seeds
at the instance's launch (the problem fixes the launch; only the chaos of the opening is held
out); for ``tethernetrobust`` they are K fresh perturbed launches with their start noise.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from benchmarks.problem_spec import ProblemSpec

#: Launches per evaluation of ``tethernetrobust`` problems.
ROBUST_LAUNCHES = 8
#: Reset seed of ``tethernetrobust-v0`` (instance 0).
ROBUST_RESET_SEED = 0
#: Seed the held-out scenarios are drawn from.
HELDOUT_SEED = 20190
#: Largest instance id (the held-out seed stays out of reach of every instance).
MAX_INSTANCE = 9999
TETHERNET_V0 = "tethernet-v0"
TETHERNET_ROBUST = "tethernetrobust-v0"
FAMILIES = ("tethernet", "tethernet25", "tethernetrobust")
GRAMMAR = (
    "tethernet-v0, tethernetrobust-v0, tethernet25-v0, FAMILY-PRESET or FAMILY-PRESET-iN "
    "(FAMILY tethernet, tethernet25 or tethernetrobust)"
)
_NAME = re.compile(r"^(tethernet|tethernet25|tethernetrobust)-(.+?)(?:-i(\d+))?$")
_DEFAULT_PRESET = "chen2019"


def _parse(name: str) -> tuple[str, str, int] | None:
    import tethernet_gym

    match = _NAME.match(name) if len(name) < 80 else None
    if not match:
        return None
    family, preset, instance = match.group(1), match.group(2), int(match.group(3) or 0)
    preset = _DEFAULT_PRESET if preset == "v0" else preset
    if preset not in tethernet_gym.PRESETS:
        return None
    if instance > MAX_INSTANCE:
        raise ValueError(
            f"problem: {name!r}: the instance must be between 0 and {MAX_INSTANCE}, got {instance}"
        )
    return family, preset, instance


def instance_launch(instance: int) -> dict[str, Any]:
    """The config overrides of ``tethernet`` instance N: {} for 0, else the launch drawn from
    ``default_rng(N)`` as ``TetherNetRandomized-v0`` draws one."""
    if instance == 0:
        return {}
    import tethernet_gym
    from tethernet_gym.envs.randomized import LaunchDistribution
    from tethernet_gym.envs.tethernet import LaunchConditions

    base = tethernet_gym.get_preset(_DEFAULT_PRESET)
    nominal = LaunchConditions(base.launch_speed, base.launch_angle_deg)
    launch = LaunchDistribution().sample(np.random.default_rng(instance), nominal)
    return {
        "launch_speed": launch.launch_speed,
        "launch_angle_deg": launch.launch_angle_deg,
        "stiffness_scale": launch.stiffness_scale,
        "seed": launch.seed,
    }


def _config_overrides(preset: str, layout: bool, launch: dict[str, Any]) -> dict[str, Any]:
    import tethernet_gym

    overrides: dict[str, Any] = {"band_layout": "all"} if layout else {}
    if launch:
        unit = tethernet_gym.get_preset(preset).stiffness_unit
        overrides.update(
            launch_speed=launch["launch_speed"],
            launch_angle_deg=launch["launch_angle_deg"],
            stiffness_unit=unit * launch["stiffness_scale"],
            seed=launch["seed"],
        )
    return overrides


def nominal_problem(name: str, preset: str, overrides: dict[str, Any]) -> Any:
    """``tethernet`` / ``tethernet25``: minimise -de of one deployment."""
    import dataclasses

    from tethernet_gym.problem import tethernet_problem

    return dataclasses.replace(tethernet_problem(preset, **overrides), name=name)


def robust_problem(name: str, preset: str, n_launches: int, reset_seed: int) -> Any:
    """``tethernetrobust``: minimise the mean -de over the launches of ``reset_seed``."""
    import tethernet_gym  # noqa: F401 - registers the environments
    from optimizers.problems import env_problem

    return env_problem(
        "TetherNetRobust-v0",
        name=name,
        reset_seed=reset_seed,
        exact_actions=True,
        preset=preset,
        n_launches=n_launches,
        disable_env_checker=True,
    )


def heldout_problem(
    preset: str, overrides: dict[str, Any], spreads: bool, k: int, seed: int
) -> Any:
    """Mean -de over the K held-out scenarios drawn from ``seed`` (module docstring)."""
    import tethernet_gym  # noqa: F401 - registers the environments
    from optimizers.problems import env_problem

    zero = (
        {} if spreads else {"speed_spread": 0.0, "angle_spread_deg": 0.0, "stiffness_spread": 0.0}
    )
    return env_problem(
        "TetherNetRobust-v0",
        name="heldout",
        reset_seed=seed,
        exact_actions=True,
        preset=preset,
        n_launches=int(k),
        disable_env_checker=True,
        **zero,
        **overrides,
    )


def spec(name: str) -> ProblemSpec | None:
    """The spec of TetherNet problem ``name`` (lower case), None if it is not one."""
    parsed = _parse(name)
    if parsed is None:
        return None
    import tethernet_gym

    family, preset, instance = parsed
    robust = family == "tethernetrobust"
    launch = {} if robust else instance_launch(instance)
    overrides = _config_overrides(preset, family == "tethernet25", launch)
    lower, upper = tethernet_gym.design_bounds(preset, **overrides)
    config = tethernet_gym.get_preset(preset).replace(**overrides).to_dict()
    configuration: dict[str, Any] = {
        "kind": "tethernet-robust" if robust else "tethernet",
        "preset": preset,
        "instance": instance,
        "overrides": overrides,
        "objective": "-mean de over the launches" if robust else "-de",
        "bounds": [list(map(float, lower)), list(map(float, upper))],
        "config": config,
    }
    args: tuple[tuple[str, Any], ...]
    if robust:
        seed = ROBUST_RESET_SEED + instance
        configuration.update(n_launches=ROBUST_LAUNCHES, reset_seed=seed)
        factory, args = (
            f"{__name__}:robust_problem",
            (
                ("name", name),
                ("preset", preset),
                ("n_launches", ROBUST_LAUNCHES),
                ("reset_seed", seed),
            ),
        )
        cost = f"{ROBUST_LAUNCHES} deployments (one batched simulator call)"
        note = "mean -de over K fresh perturbed launches with start noise"
    else:
        factory, args = (
            f"{__name__}:nominal_problem",
            (("name", name), ("preset", preset), ("overrides", overrides)),
        )
        cost = "1 deployment"
        note = "mean -de over K start-noise seeds at the instance's launch"
    heldout_overrides = {k: v for k, v in overrides.items() if k != "seed"}
    return ProblemSpec(
        name=name,
        kind=configuration["kind"],
        factory=factory,
        args=args,
        dim=int(len(lower)),
        f_opt=None,
        instance=instance,
        configuration=configuration,
        heldout_factory=f"{__name__}:heldout_problem",
        heldout_args=(("preset", preset), ("overrides", heldout_overrides), ("spreads", robust)),
        heldout_note=note,
        cost=cost,
        sense="-de",
    )


def examples() -> list[str]:
    """One name per family and preset (``tethernet-bench problems`` lists them)."""
    import tethernet_gym

    names = [TETHERNET_V0, TETHERNET_ROBUST, "tethernet25-v0", "tethernet-v0-i1"]
    names += [
        f"{family}-{p}"
        for p in tethernet_gym.PRESETS
        if p != _DEFAULT_PRESET
        for family in ("tethernet", "tethernetrobust")
    ]
    return names
