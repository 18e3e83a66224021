"""Reading a design vector (stitch stiffness per band class, paper eq. (13)) from user input.

Every entry point that takes a design (``simulate``, ``simulate_batch``, the envs' ``step``,
the command line) reads it here, so that the same malformed input gives the same
:class:`~tethernet_gym.errors.DesignError` everywhere. NumPy alone converts too much: the
string ``"12345"`` becomes the number 12345, ``[True, False]`` becomes ``[1.0, 0.0]`` and a
ragged list raises a bare ``ValueError`` without the field's name. Messages show values the
way a user typed them (``0.1``, never ``np.float64(0.1)``).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from tethernet_gym.errors import DesignError

_NUMERIC_KINDS = "iuf"  # signed and unsigned integers, floats: booleans and complex are not


def show(value: Any, limit: int = 60) -> str:
    """A short, plain text of ``value`` for an error message (numpy scalars as Python
    numbers, arrays as lists, long texts cut)."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _bad_element(value: Any) -> Any | None:
    """The first entry of a (nested) sequence that is not a real number, or None."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, (list, tuple)):
            stack.extend(reversed(item))
        elif isinstance(item, np.ndarray):  # e.g. a list of design arrays
            if item.dtype.kind == "O":
                stack.append(item.tolist())
            elif item.dtype.kind not in _NUMERIC_KINDS:
                return item
        elif isinstance(item, (bool, np.bool_)) or not isinstance(item, numbers.Real):
            return item
    return None


def as_float_array(value: Any, *, field: str = "design", ndim: int | None = 1) -> np.ndarray:
    """``value`` as a float64 array of ``ndim`` dimensions (any if None), every entry a
    finite real number.

    Refuses (``DesignError`` naming ``field``): strings and bytes, booleans, complex numbers,
    ``None`` and other objects, ragged nesting, the wrong number of dimensions, NaN and
    infinities.
    """
    if isinstance(value, (str, bytes)):
        raise DesignError(f"{field}: expected numbers, got the text {show(value)}")
    if isinstance(value, (list, tuple)):
        bad = _bad_element(value)
        if bad is not None:
            raise DesignError(f"{field}: expected real numbers, got {show(bad)} in {show(value)}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise DesignError(
            f"{field}: cannot read {show(value)} as an array of numbers (ragged or not numeric)"
        ) from None
    if arr.dtype.kind == "O":
        bad = _bad_element(arr.tolist())
        if bad is not None or (ndim is not None and arr.ndim != ndim):
            what = show(bad) if bad is not None else "nested sequences"
            raise DesignError(f"{field}: expected real numbers, got {what} in {show(value)}")
        arr = np.asarray(arr.tolist())
    if arr.dtype.kind not in _NUMERIC_KINDS:
        kind = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes"}.get(
            arr.dtype.kind, f"dtype {arr.dtype}"
        )
        raise DesignError(f"{field}: expected real numbers, got {kind} {show(value)}")
    if ndim is not None and arr.ndim != ndim:
        shape = "a single number" if arr.ndim == 0 else f"shape {arr.shape}"
        raise DesignError(f"{field}: expected a {ndim}-D array of numbers, got {shape}")
    x = arr.astype(np.float64)
    bad_idx = np.argwhere(~np.isfinite(x))
    if bad_idx.size:
        idx = tuple(int(i) for i in bad_idx[0])
        where = "".join(f"[{i}]" for i in idx)
        raise DesignError(f"{field}{where}={show(float(x[idx]))}: every entry must be finite")
    return x


def validate_design(design: Any, cfg: Any, *, field: str = "design") -> np.ndarray:
    """One design for the net of ``cfg`` (a ``NetConfig``): ``design_length`` finite
    stiffnesses >= 0, as float64."""
    x = as_float_array(design, field=field)
    _check_length(x.shape[0], cfg, field)
    neg = np.flatnonzero(x < 0)
    if neg.size:
        i = int(neg[0])
        raise DesignError(f"{field}[{i}]={show(float(x[i]))}: stiffness must be >= 0")
    return x


def validate_designs(designs: Any, cfg: Any, *, field: str = "designs") -> np.ndarray:
    """Many designs for the net of ``cfg``: an (n, design_length) float64 array (n may be 0)."""
    if isinstance(designs, (list, tuple)) and len(designs) == 0:
        return np.zeros((0, cfg.design_length))
    xs = as_float_array(designs, field=field, ndim=2)
    if xs.shape[0]:
        _check_length(xs.shape[1], cfg, f"{field}[0]")
    for r in range(xs.shape[0]):
        validate_design(xs[r], cfg, field=f"{field}[{r}]")
    return xs


def _check_length(n: int, cfg: Any, field: str) -> None:
    if n != cfg.design_length:
        raise DesignError(
            f"{field}: expected {cfg.design_length} values (ceil((n_knots - 1) / 2) for "
            f"n_knots={cfg.n_knots}, band_layout={cfg.band_layout!r}), got {n}"
        )


def outside_bounds(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> list[int]:
    """Indices of the entries of ``x`` outside ``[lower, upper]``."""
    return [int(i) for i in np.flatnonzero((x < lower) | (x > upper))]


def is_finite_number(value: Any) -> bool:
    """A real, finite number that is not a boolean."""
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, (bool, np.bool_))
        and math.isfinite(value)
    )


def design_label(design: Any, digits: int = 3) -> str:
    """``design [0.5, 2.29, 7.67, 7.8, 4.91]``: a design as a figure title or legend shows it
    (plain numbers to ``digits`` significant digits, never a numpy repr)."""
    values = ", ".join(f"{float(v):.{digits}g}" for v in np.asarray(design, dtype=float).ravel())
    return f"design [{values}]"
