"""Saying so when the numba kernels compile: the first run of a fresh install waits for it.

``numba`` compiles the simulator's kernels on their first call and keeps the machine code in
its on-disk cache (``cache=True``), so a fresh clone spends tens of seconds before its first
deployment and later runs start at once. Without a word that wait looks like a hang (a
progress bar at 0 % for a minute). :func:`warm_up` compiles them on a tiny problem, with one
line on stderr before and one saying how long it took; it prints nothing when the cache
is warm. The cache is read through numba's own cache index, an internal of numba: if a numba
release renames it, the notice is skipped rather than wrong.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

import numpy as np

from tethernet_gym import kernels as K
from tethernet_gym.presets import get_preset
from tethernet_gym.simulation import simulate, simulate_batch
from tethernet_gym.tensile import TensileConfig, run_tensile

#: The compiled entry points by use: one deployment, a batch across the cores, a band pull.
KERNELS = {
    "simulate": ("run_deployment",),
    "batch": ("run_batch",),
    "tensile": ("band_force_series",),
}

_announced: set[str] = set()


def _cached(dispatcher: Any) -> bool | None:
    """Whether numba's cache holds compiled code for ``dispatcher``; None if it cannot tell."""
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - a numba internal: unknown means "say nothing"
        return None


def needs_compile(use: str) -> bool:
    """True when the kernels of ``use`` (a key of ``KERNELS``) are neither compiled in this
    process nor in numba's on-disk cache."""
    for name in KERNELS[use]:
        disp = getattr(K, name, None)
        if disp is None or getattr(disp, "signatures", None):
            continue  # unknown, or already compiled in this process
        if _cached(disp) is False:
            return True
    return False


def _compile(use: str) -> None:
    """Call the kernels of ``use`` once on a tiny problem (a few steps of the coarse net)."""
    if use == "tensile":
        run_tensile(TensileConfig(final_length_m=0.0066))
        return
    cfg = get_preset("chen2019-coarse").replace(t_max=0.001, snapshot_interval=0.0)
    x = np.zeros((1, cfg.design_length))
    if use == "batch":
        simulate_batch(x, cfg)
    else:
        simulate(x[0], cfg)


def warm_up(prog: str, use: str = "simulate", stream: TextIO | None = None) -> float | None:
    """Compile the kernels of ``use`` now if they are not cached, with one line on stderr
    before and one with the time after; returns the seconds spent (None: nothing to do)."""
    out = sys.stderr if stream is None else stream
    if use in _announced or not needs_compile(use):
        return None
    _announced.add(use)
    print(
        f"{prog}: compiling the simulator's numba kernels ({use}) once; later runs load "
        "them from numba's cache...",
        file=out,
        flush=True,
    )
    tic = time.perf_counter()
    _compile(use)
    seconds = time.perf_counter() - tic
    print(f"{prog}: kernels compiled in {seconds:.0f} s", file=out, flush=True)
    return seconds
