"""Bounded inputs of the workflow: JSON files read safely, the simulation work an override
asks for, and long records decimated with the cost stated.

JSON. A sidecar or model.json that is a directory, not UTF-8, not JSON or nested beyond
reason is one error naming the file (``DataError`` or ``ModelFileError``, exit status 2),
never a traceback.

Work. Overrides from a sidecar or model.json (``dt=1e-9``, ``n_knots=300``) could make every
run of the workflow's ensembles take hours: they are checked with the simulator's own
:func:`tethernet_gym.limits.check_work` before any run (its documented limits; its
``TETHERNET_ALLOW_LARGE=1`` lifts them), re-exported here for the loaders.

Long records. The analysis costs O(n) per model evaluation and a tensile fit evaluates the
model thousands of times: records longer than ``MAX_SAMPLES`` are thinned to every k-th
sample (k the smallest that fits). Thinning keeps the noise white and its level, so every
test stays valid; what it costs is information: standard errors grow by about sqrt(k),
and a disagreement shorter than k samples can be missed. The JSON says so (``decimation``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from tethernet_gym.limits import check_work

#: Samples used of a record at most; longer records are thinned (see above).
MAX_SAMPLES = {"tensile": 20_000, "deployment": 3_000}
#: Deepest nesting of a JSON file (a sidecar is three levels deep).
MAX_JSON_DEPTH = 20

__all__ = ["MAX_JSON_DEPTH", "MAX_SAMPLES", "check_work", "decimation", "read_json"]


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


def decimation(experiment: str, n: int) -> int:
    """The thinning factor k for a record of ``n`` samples (1: every sample is used)."""
    return max(1, math.ceil(n / MAX_SAMPLES[experiment]))
