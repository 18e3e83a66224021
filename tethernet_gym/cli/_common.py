"""Pieces every ``tethernet`` subcommand shares: exit codes, ``--json`` output, ``--set``.

Exit status follows INTERFACES.md: 0 success, 2 bad usage or bad input (one line on stderr that
names the offending field or value, no traceback), 1 any other failure.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

import numpy as np

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2


class UsageError(ValueError):
    """Bad command-line input; reported as one line and exit status 2."""


class ArgumentParser(argparse.ArgumentParser):
    """An ``argparse`` parser whose usage errors print one line and exit with status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse hook
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message}\n")


def parse_assignments(items: list[str] | None, *, option: str = "--set") -> dict[str, Any]:
    """Parse ``key=value`` pairs; values are JSON literals (never evaluated as code).

    A value that is not valid JSON is taken as a plain string, so ``--set gravity_model=none``
    works without quoting; ``--set n_knots=12`` gives the integer 12.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{option} expects key=value, got {item!r}")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        if isinstance(value, list):
            value = tuple(value)
        out[key] = value
    return out


def parse_float_list(text: str, *, field: str) -> np.ndarray:
    """Parse ``v1,v2,...`` into a float array, naming ``field`` in the error."""
    try:
        values = [float(v) for v in text.split(",") if v.strip() != ""]
    except ValueError as exc:
        raise UsageError(f"{field}: cannot parse {text!r} as comma-separated numbers") from exc
    if not values:
        raise UsageError(f"{field}: no values given")
    return np.asarray(values, dtype=float)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_jsonable(v) for v in value.tolist()]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (np.floating, float)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def print_json(payload: dict[str, Any]) -> None:
    """Print exactly one JSON object on stdout (non-finite floats become null)."""
    sys.stdout.write(json.dumps(_jsonable(payload), sort_keys=False) + "\n")
    sys.stdout.flush()


def to_jsonable(value: Any) -> Any:
    """The JSON-ready form of nested numpy/python values (public for the subcommands)."""
    return _jsonable(value)
