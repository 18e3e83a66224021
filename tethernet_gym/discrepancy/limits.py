"""Bounded inputs of the workflow: JSON files read safely, the simulation work an override
asks for, and long records decimated with the cost stated.

JSON. A sidecar or model.json that is a directory, not UTF-8, not JSON or nested beyond
reason is one error naming the file (``DataError`` or ``ModelFileError``, exit status 2),
never a traceback.

Work. Overrides from a sidecar or model.json (``dt=1e-9``, ``n_knots=300``) could make every
run of the workflow's ensembles take hours. ``check_work`` estimates the steps and the knots
from the configuration before any run and refuses what exceeds ``MAX_STEPS`` or
``MAX_KNOTS``; the engine's ``tethernet_gym.limits.check_work`` is used instead once it
exists (its limits and its ``TETHERNET_ALLOW_LARGE=1`` override apply then).

Long records. The analysis costs O(n) per model evaluation and a tensile fit evaluates the
model thousands of times: records longer than ``MAX_SAMPLES`` are thinned to every k-th
sample (k the smallest that fits). Thinning keeps the noise white and its level, so every
test stays valid; what it costs is information: standard errors grow by about sqrt(k),
and a disagreement shorter than k samples can be missed. The JSON says so (``decimation``).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

#: Longest runs (time steps) and largest nets (knots) the workflow simulates.
MAX_STEPS = 2_000_000
MAX_KNOTS = 2_500
#: Samples used of a record at most; longer records are thinned (see above).
MAX_SAMPLES = {"tensile": 20_000, "deployment": 3_000}
#: Deepest nesting of a JSON file (a sidecar is three levels deep).
MAX_JSON_DEPTH = 20

try:  # the engine's limits, once they exist: one rule for every command
    from tethernet_gym.limits import check_work as _engine_check_work
except ImportError:  # pragma: no cover - until the engine's limits land
    _engine_check_work = None


def _depth(text: str) -> int:
    depth = most = 0
    in_string = escaped = False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            most = max(most, depth)
        elif ch in "]}":
            depth -= 1
    return most


def read_json(path: Path, error: type[ValueError], what: str):
    """The JSON of ``path``; any problem is ``error`` naming the file."""
    if path.is_dir():
        raise error(f"{path}: is a directory, not a {what} (give the JSON file inside it)")
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except OSError as exc:
        raise error(f"{path}: cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
    if _depth(text) > MAX_JSON_DEPTH:
        raise error(f"{path}: nested deeper than {MAX_JSON_DEPTH} levels; not a {what}")
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON (line {exc.lineno}: {exc.msg})") from None


def check_work(cfg, *, allow_large: bool = False) -> None:
    """Refuse a deployment config whose runs would be unreasonably long or large
    (``ValueError`` naming the field, its value and the limit)."""
    if _engine_check_work is not None:
        _engine_check_work(cfg, allow_large=allow_large)
        return
    if allow_large or os.environ.get("TETHERNET_ALLOW_LARGE") == "1":
        return
    steps = cfg.t_max / cfg.dt
    if not math.isfinite(steps) or steps > MAX_STEPS:
        raise ValueError(
            f"dt={cfg.dt:g}: {steps:.3g} time steps to t_max={cfg.t_max:g} s, more than the "
            f"limit {MAX_STEPS:.0e} (set TETHERNET_ALLOW_LARGE=1 if you mean it)"
        )
    knots = int(cfg.n_knots) ** 2
    if knots > MAX_KNOTS:
        raise ValueError(
            f"n_knots={cfg.n_knots}: {knots} knots, more than the limit {MAX_KNOTS} "
            "(set TETHERNET_ALLOW_LARGE=1 if you mean it)"
        )


def decimation(experiment: str, n: int) -> int:
    """The thinning factor k for a record of ``n`` samples (1: every sample is used)."""
    return max(1, math.ceil(n / MAX_SAMPLES[experiment]))
