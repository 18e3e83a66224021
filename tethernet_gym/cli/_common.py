"""The one command-line kit of the project: ``tethernet``, ``tethernet-bench`` and the studies.

- Exit status: 0 success; 2 bad usage or bad input (one line on stderr naming the offending
  field or value, no traceback); 1 any other failure of the program itself.
- ``--json`` prints exactly one JSON object on stdout (non-finite floats become null);
  progress, warnings and messages go to stderr.
- A reader that closes the pipe early (``tethernet ... | head``) ends the command quietly with
  status 0: the output was cut by choice, nothing failed.
- Validators for ``type=`` (positive integers, finite floats, design vectors, files and
  directories) raise ``argparse.ArgumentTypeError``, which argparse reports as
  ``PROG: error: argument --FLAG: MESSAGE`` (the field named) with status 2.
- An option's value may start with a minus sign (``--design -1,1,1,1,1``): the parser joins
  such a value to its option before argparse would read it as another option.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_USAGE = EXIT_BAD_INPUT  # the name tethernet-bench used

#: The environment variable the simulator's work limits read (``--allow-large`` sets it).
ALLOW_LARGE_ENV = "TETHERNET_ALLOW_LARGE"

#: Largest magnitude of a real number given with ``--set`` (integers, e.g. seeds, are free).
MAX_MAGNITUDE = 1e12

_DASH_VALUE = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)


class UsageError(ValueError):
    """Bad command-line input; reported as one line and exit status 2."""


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line usage errors (status 2) and values that may start with ``-``."""

    def error(self, message: str) -> None:  # type: ignore[override]  # argparse hook
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {one_line(message)} (see --help)\n")

    def parse_known_args(self, args: Sequence[str] | None = None, namespace: Any = None) -> Any:
        argv = list(sys.argv[1:] if args is None else args)
        return super().parse_known_args(self._join_dash_values(argv), namespace)

    def _join_dash_values(self, argv: list[str]) -> list[str]:
        """``--opt -1,2`` -> ``--opt=-1,2`` for options of this parser taking one value."""
        single = {
            s
            for a in self._actions
            if a.option_strings and a.nargs is None
            for s in a.option_strings
        }
        out: list[str] = []
        i = 0
        while i < len(argv):
            tok = argv[i]
            if tok == "--":
                out.extend(argv[i:])
                break
            if tok in single and i + 1 < len(argv) and _DASH_VALUE.match(argv[i + 1]):
                out.append(f"{tok}={argv[i + 1]}")
                i += 2
                continue
            out.append(tok)
            i += 1
        return out


def one_line(text: Any) -> str:
    """``text`` on one line (a message on stderr is exactly one line)."""
    return " ".join(str(text).split())


def warn(prog: str, message: str) -> None:
    """One ``PROG: warning: MESSAGE`` line on stderr."""
    print(f"{prog}: warning: {one_line(message)}", file=sys.stderr)


def main_status(
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None,
    prog_of: Callable[[Any], str],
    **kwargs: Any,
) -> int:
    """Parse ``argv`` and run ``args.func``; the exit status, also for ``--help`` and usage
    errors (argparse's ``SystemExit`` becomes the returned status, so that a caller in the
    same process, a test or the fuzz suite, gets a number)."""
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    return run_command(args.func, args, prog_of(args), **kwargs)


def run_command(
    func: Callable[[Any], int | None],
    args: Any,
    prog: str,
    *,
    interrupted: str = "interrupted",
    interrupt_status: int = EXIT_FAILURE,
) -> int:
    """Run a subcommand and turn what it raises into an exit status and one stderr line:
    ``ValueError`` (bad input, ``UsageError`` and ``DesignError`` included) -> 2, a closed
    output pipe -> 0 quietly, anything else -> 1. ``TETHERNET_DEBUG=1`` adds the traceback."""
    # --allow-large lifts the limits for this command only: a caller in the same process (a
    # test, a notebook) must not inherit it
    allow_large_before = os.environ.get(ALLOW_LARGE_ENV)
    try:
        status = int(func(args) or 0)
        sys.stdout.flush()
        return status
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except ValueError as exc:
        _debug_traceback()
        print(f"{prog}: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"{prog}: {interrupted}", file=sys.stderr)
        return interrupt_status
    except Exception as exc:  # noqa: BLE001 - the last line of defence of a command-line tool
        _debug_traceback()
        print(f"{prog}: failed: {type(exc).__name__}: {one_line(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    finally:
        if allow_large_before is None:
            os.environ.pop(ALLOW_LARGE_ENV, None)
        else:
            os.environ[ALLOW_LARGE_ENV] = allow_large_before


def _debug_traceback() -> None:
    if os.environ.get("TETHERNET_DEBUG"):
        traceback.print_exc()


def _quiet_broken_pipe() -> int:
    """The reader left: point stdout at /dev/null so that the interpreter's final flush does
    not raise again (the recipe of Python's signal documentation)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):  # stdout without a file descriptor (captured in tests)
        pass
    return EXIT_OK


# -- validators for argparse's type= -------------------------------------------------------
def positive_int(text: str) -> int:
    """An integer >= 1 (``--budget``, ``--seeds``, ``--every``)."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """An integer >= 0 (``--seed``, ``--workers``)."""
    return _int_at_least(text, 0)


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected an integer >= {low}, got {value}")
    return value


def nonnegative_float(text: str) -> float:
    """A finite number >= 0 (a start noise, a weight)."""
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number (no NaN or infinity)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (``--fps``)."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def float_list(text: str) -> np.ndarray:
    """``v1,v2,...``: finite numbers (a design vector, a list of thresholds)."""
    parts = [p.strip() for p in text.split(",")]
    if not text.strip() or any(p == "" for p in parts):
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    values = []
    for i, p in enumerate(parts):
        try:
            v = float(p)
        except ValueError:
            raise argparse.ArgumentTypeError(f"entry {i}: {p!r} is not a number") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"entry {i}: {p!r} is not a finite number")
        values.append(v)
    return np.asarray(values, dtype=float)


design_vector = float_list


def name(text: str) -> str:
    """A non-empty name (``--preset``, ``--optimizer``): an empty one never means a default."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a name, got an empty string")
    return text.strip()


def output_dir(text: str) -> Path:
    """A directory to write into (created if missing): not empty, not an existing file, and
    no existing file on its way."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a directory, got an empty string")
    path = Path(text)
    for p in (path, *path.parents):
        if p.exists() and not p.is_dir():
            raise argparse.ArgumentTypeError(f"{str(p)!r} exists and is not a directory")
    return path


def output_file(text: str) -> Path:
    """A file to write (its folder created if missing): not a directory."""
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file name, got an empty string")
    path = Path(text)
    if path.is_dir() or text.endswith(("/", os.sep)):
        raise argparse.ArgumentTypeError(f"{text!r} is a directory; expected a file name")
    for p in path.parents:
        if p.exists() and not p.is_dir():
            raise argparse.ArgumentTypeError(f"{str(p)!r} exists and is not a directory")
    return path


def input_file(text: str) -> Path:
    """An existing, readable file of UTF-8 text (a model.json, a sidecar)."""
    path = Path(text)
    if not text.strip():
        raise argparse.ArgumentTypeError("expected a file, got an empty string")
    if not path.exists():
        raise argparse.ArgumentTypeError(f"{text!r} does not exist")
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory; expected a file")
    read_text(path, field=text, error=argparse.ArgumentTypeError)
    return path


def read_text(
    path: str | os.PathLike, *, field: str | None = None, error: type = UsageError
) -> str:
    """The UTF-8 text of ``path``; any reason it cannot be read becomes ``error`` naming the
    path (default ``UsageError``: exit 2)."""
    label = field or str(path)
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{label}: not UTF-8 text (byte {exc.start}: {exc.reason})") from None
    except IsADirectoryError:
        raise error(f"{label}: is a directory; expected a file") from None
    except FileNotFoundError:
        raise error(f"{label}: does not exist") from None
    except OSError as exc:
        raise error(f"{label}: cannot be read ({exc.strerror})") from None


# -- --set KEY=VALUE -------------------------------------------------------------------------
def parse_assignments(items: list[str] | None, *, option: str = "--set") -> dict[str, Any]:
    """Parse ``key=value`` pairs; values are JSON literals (never evaluated as code).

    A value that is not valid JSON is taken as a plain string, so ``--set gravity_model=none``
    works without quoting; ``--set n_knots=12`` gives the integer 12. Numbers must be finite
    (JSON's ``NaN`` and ``Infinity`` are refused, naming the key) and real numbers within
    +-``MAX_MAGNITUDE``: no quantity of the model comes near it in SI units (the largest,
    ``orbit_radius``, is 4.2e7 m), while 1e300 overflows the force computation to inf or
    gives a finite nonsense (a 1e298 N band force). A list becomes a tuple.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise UsageError(f"{option} expects key=value, got {item!r}")
        if not key.isidentifier():
            raise UsageError(f"{option} {item!r}: {key!r} is not a field name")
        try:
            value = json.loads(raw)
        except (json.JSONDecodeError, RecursionError):
            value = raw
        bad = _first_float(value, lambda v: not math.isfinite(v))
        if bad is not None:
            raise UsageError(f"{option} {key}={raw}: {bad!r} is not a finite number")
        big = _first_float(value, lambda v: abs(v) > MAX_MAGNITUDE)
        if big is not None:
            raise UsageError(
                f"{option} {key}={raw}: {big!r} is outside +-{MAX_MAGNITUDE:g}, beyond any "
                "physical value of the model"
            )
        if isinstance(value, list):
            value = tuple(value)
        out[key] = value
    return out


def _first_float(value: Any, bad: Callable[[float], bool]) -> float | None:
    """The first float of a nested JSON value for which ``bad`` holds, or None."""
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, float) and bad(v):
            return v
        if isinstance(v, (list, tuple)):
            stack.extend(v)
        elif isinstance(v, dict):
            stack.extend(v.values())
    return None


def parse_float_list(text: str, *, field: str) -> np.ndarray:
    """Parse ``v1,v2,...`` into a float array, naming ``field`` in the error."""
    try:
        return float_list(text)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"{field}: {exc}") from None


def add_allow_large(parser: argparse.ArgumentParser) -> None:
    """``--allow-large``: lift the simulator's work limits for this command."""
    parser.add_argument(
        "--allow-large",
        action="store_true",
        help="run inputs above the simulator's work limits (steps, memory, elements) instead "
        f"of refusing them; same as {ALLOW_LARGE_ENV}=1",
    )


def apply_allow_large(args: Any) -> None:
    """Set the variable the work limits read when the command was given ``--allow-large``."""
    if getattr(args, "allow_large", False):
        os.environ[ALLOW_LARGE_ENV] = "1"


# -- JSON on stdout --------------------------------------------------------------------------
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
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if value is None or isinstance(value, (str, int)):
        return value
    return str(value)


def print_json(payload: dict[str, Any]) -> None:
    """Print exactly one JSON object on stdout (non-finite floats become null)."""
    sys.stdout.write(json.dumps(_jsonable(payload), sort_keys=False, allow_nan=False) + "\n")
    sys.stdout.flush()


def to_jsonable(value: Any) -> Any:
    """The JSON-ready form of nested numpy/python values (public for the subcommands)."""
    return _jsonable(value)
