"""What ``tethernet simulate`` and ``tethernet animate`` read alike: a preset, ``--set``
overrides, a ``--model`` file and a design, validated and merged in one place.

Precedence: the model's preset, design and overrides first, then ``--preset``, ``--design``
and ``--set`` on top. A design outside the design box is simulated as given (the simulator
takes any stiffness >= 0) with a warning on stderr; the env clips instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tethernet_gym.cli._common import UsageError, parse_assignments, warn
from tethernet_gym.config import NetConfig
from tethernet_gym.design import outside_bounds, show, validate_design
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.presets import design_bounds, resolve_config

DEFAULT_PRESET = "chen2019"


@dataclass(frozen=True)
class RunInputs:
    """A deployment as the command line asked for it."""

    preset: str
    overrides: dict[str, Any]
    config: NetConfig
    design: np.ndarray


def read_run_inputs(args: Any, prog: str) -> RunInputs:
    """Preset, overrides, config and design from ``args`` (``preset``, ``design``,
    ``overrides`` and optionally ``model``); ``ValueError`` naming the field for bad input."""
    overrides = parse_assignments(args.overrides)
    preset = args.preset
    design: Any = args.design
    field = "--design"
    model_path = getattr(args, "model", None)
    if model_path is not None:
        try:
            model = load_model(model_path)
            model._need("deployment")
            overrides = {**model.overrides(), **overrides}
        except (TypeError, ValueError) as exc:  # name the file: the user did not type these
            text = str(exc)
            prefixed = text if text.startswith(str(model_path)) else f"{model_path}: {text}"
            raise UsageError(prefixed) from None
        preset = preset if preset is not None else model.preset
        if design is None and model.design is not None:
            design, field = model.design, f"{model_path}: design"
    preset = DEFAULT_PRESET if preset is None else preset
    cfg = resolve_config(preset, overrides)
    x = np.zeros(cfg.design_length) if design is None else validate_design(design, cfg, field=field)
    lower, upper = design_bounds(cfg)
    out = outside_bounds(x, lower, upper)
    if out:
        i = out[0]
        warn(
            prog,
            f"{field}[{i}]={show(float(x[i]))} is outside the design box "
            f"[{show(float(lower[i]))}, {show(float(upper[i]))}] ({len(out)} "
            f"entr{'y' if len(out) == 1 else 'ies'} outside); simulated as given",
        )
    return RunInputs(preset, overrides, cfg, x)
