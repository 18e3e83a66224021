"""Bounded work: refuse, before anything is allocated, a run the machine cannot finish.

:func:`check_work` estimates from the configuration alone (no net is built, no array
allocated) the number of time steps, the elements per step, the work (element updates) and
the memory a deployment or a tensile test would need, and raises :class:`WorkLimitError`
(a ``ValueError``) naming the field, its value and the limit when one estimate exceeds the
documented limit below. ``allow_large=True``, or the environment variable
``TETHERNET_ALLOW_LARGE=1``, lifts every limit for those who mean it.

The limits sit one to two orders of magnitude above the largest runs of the project (the
chen2019 deployment: 2e5 steps of 202 elements, 4e7 element updates, a few MB; a tensile
test: 2,000 samples of 16 stitches), so that nothing reasonable is refused and nothing
refused would finish in minutes.
"""

from __future__ import annotations

import os
from typing import Any

#: Time steps of one deployment (t_max / dt): 100x the chen2019 run.
MAX_STEPS = 2.0e7
#: Nodes of the net (n_knots**2 + 4): a 100 x 100 net.
MAX_NODES = 10_004
#: Thread segments, bands and stitches of the net, each.
MAX_ELEMENTS = 40_000
MAX_STITCHES = 1.0e6
#: Element updates of one deployment (steps x (elements + bands + sub-cycled elements)).
MAX_WORK = 5.0e9
#: Memory of the arrays one call allocates (all runs of a batch together), bytes.
MAX_BYTES = 2.0 * 2**30
#: Samples and stitch updates of one tensile test.
MAX_TENSILE_SAMPLES = 1.0e7
MAX_TENSILE_WORK = 2.0e9

ENV_VAR = "TETHERNET_ALLOW_LARGE"


class WorkLimitError(ValueError):
    """A configuration whose estimated work or memory exceeds a documented limit."""


def limits_lifted(allow_large: bool = False) -> bool:
    """True when ``allow_large`` or ``TETHERNET_ALLOW_LARGE=1`` lifts the limits."""
    return allow_large or os.environ.get(ENV_VAR, "").strip() == "1"


def _refuse(field: str, value: Any, what: str, estimate: float, limit: float) -> None:
    raise WorkLimitError(
        f"{field}={value!r}: {what} {estimate:.3g} would exceed the limit {limit:.3g}; "
        f"pass allow_large=True (or set {ENV_VAR}=1, or --allow-large) if you mean it"
    )


def deployment_estimate(cfg: Any, runs: int = 1) -> dict[str, float]:
    """Steps, nodes, elements, stitches, work and bytes of a deployment of ``cfg``."""
    n = cfg.n_knots
    nodes = n * n + 4
    grid = 2 * n * (n - 1)
    diag = {"corner": 2 * (n - 1), "cells": 2 * (n - 1) ** 2}.get(cfg.diagonals, 0)
    elements = grid + diag + 4
    bands = 4 * (n - 1) if cfg.band_layout == "border" else grid
    stitches = bands * cfg.n_stitches
    steps = cfg.t_max / cfg.dt
    samples = steps / max(1.0, round(cfg.sample_interval / cfg.dt)) + 2
    snaps = steps / round(cfg.snapshot_interval / cfg.dt) + 2 if cfg.snapshot_interval else 0
    sample_bytes = 8.0 * samples * 14
    snapshot_bytes = 8.0 * snaps * (3 * nodes + elements + bands)
    per_run = sample_bytes + snapshot_bytes + 8.0 * (12 * nodes + 4 * elements + 5 * stitches)
    return {
        "steps": steps,
        "nodes": float(nodes),
        "elements": float(elements),
        "bands": float(bands),
        "stitches": float(stitches),
        "work": steps * (elements + bands),
        "bytes": per_run * runs,
        "snapshot_share": snapshot_bytes / per_run,
    }


def tensile_estimate(cfg: Any) -> dict[str, float]:
    """Samples, work and bytes of a tensile test of ``cfg`` (a ``TensileConfig``)."""
    duration = (cfg.end_length - cfg.initial_length_m) / cfg.pull_speed_m_per_s
    samples = duration * cfg.sample_rate_hz + 1
    return {
        "samples": samples,
        "work": samples * cfg.n_stitches,
        "bytes": 8.0 * (8 * samples + 5 * cfg.n_stitches),
    }


def check_work(config: Any, *, allow_large: bool = False, runs: int = 1) -> None:
    """Refuse ``config`` (a ``NetConfig`` or a ``TensileConfig``) when its estimated work or
    memory exceeds a limit of this module; ``runs`` deployments of it in one batch."""
    if limits_lifted(allow_large):
        return
    if hasattr(config, "pull_speed_m_per_s"):
        est = tensile_estimate(config)
        if not est["samples"] <= MAX_TENSILE_SAMPLES:
            _refuse(
                "sample_rate_hz",
                config.sample_rate_hz,
                "samples of the pull",
                est["samples"],
                MAX_TENSILE_SAMPLES,
            )
        if not est["work"] <= MAX_TENSILE_WORK:
            _refuse(
                "n_stitches",
                config.n_stitches,
                "stitch updates (samples x stitches)",
                est["work"],
                MAX_TENSILE_WORK,
            )
        return
    est = deployment_estimate(config, runs)
    if not est["steps"] <= MAX_STEPS:
        field, value = ("dt", config.dt) if config.t_max <= 1e3 else ("t_max", config.t_max)
        _refuse(
            field,
            value,
            f"time steps (t_max={config.t_max!r} / dt={config.dt!r})",
            est["steps"],
            MAX_STEPS,
        )
    if not est["nodes"] <= MAX_NODES:
        _refuse("n_knots", config.n_knots, "nodes (n_knots**2 + 4)", est["nodes"], MAX_NODES)
    for key in ("elements", "bands"):
        if not est[key] <= MAX_ELEMENTS:
            _refuse("n_knots", config.n_knots, key, est[key], MAX_ELEMENTS)
    if not est["stitches"] <= MAX_STITCHES:
        _refuse(
            "n_stitches", config.n_stitches, "stitches of the net", est["stitches"], MAX_STITCHES
        )
    if not est["work"] <= MAX_WORK:
        _refuse("dt", config.dt, "element updates (steps x elements)", est["work"], MAX_WORK)
    if not est["bytes"] <= MAX_BYTES:
        field = "snapshot_interval" if est["snapshot_share"] > 0.5 else "sample_interval"
        _refuse(
            field,
            getattr(config, field),
            f"bytes of output for {runs} run(s)",
            est["bytes"],
            MAX_BYTES,
        )
