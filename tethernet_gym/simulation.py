"""Run deployments: ``simulate`` (one design) and ``simulate_batch`` (many, across the cores).

Data flows one way: a :class:`~tethernet_gym.config.NetConfig` and a design vector become the
kernel's arrays in :mod:`tethernet_gym.kernel_inputs`, the kernel integrates them, and
:class:`Deployment` wraps what comes back (metrics, time series, net shapes). The kernels use
no fastmath and a fixed order of operations, so the same inputs give the same bits, alone or
in a batch. ``start_noise=0`` gives the exactly symmetric start, whose symmetry only
round-off breaks (see ``NetConfig.start_noise``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from tethernet_gym import kernels as K
from tethernet_gym.config import ConfigError, NetConfig
from tethernet_gym.design import DesignError, validate_design, validate_designs
from tethernet_gym.kernel_inputs import (
    field_terms,
    kernel_net,
    launch_state,
    prepare,
    stable_time_step,
)
from tethernet_gym.limits import check_work
from tethernet_gym.metrics import deployment_metrics, timeseries_frame
from tethernet_gym.presets import resolve_config
from tethernet_gym.topology import NetTopology, net_topology

if TYPE_CHECKING:  # pandas costs 0.4 s to import; only the time-series frame needs it
    import pandas as pd

#: Names other modules import from here.
__all__ = [
    "Deployment",
    "DesignError",
    "Snapshots",
    "field_terms",
    "launch_state",
    "net_topology",
    "simulate",
    "simulate_batch",
    "simulate_launches",
    "stable_time_step",
    "validate_design",
]


@dataclass(eq=False)
class Snapshots:
    """Net shapes stored every ``snapshot_interval``: positions, tensions, broken stitches."""

    t: np.ndarray  # (S,)
    positions: np.ndarray  # (S, n_nodes, 3)
    tensions: np.ndarray  # (S, n_elements), N
    broken_stitches: np.ndarray  # (S, n_bands), count per band


@dataclass(eq=False)
class Deployment:
    """The outcome of one deployment.

    ``metrics`` holds the keys of docs/interfaces.md (``de``, ``w_max``, ``flight_distance``,
    ``max_tension``, ``max_tension_distance``, ``t_end``, ``steps``, ``end_reason``,
    ``diverged``) and more; ``timeseries`` the columns ``t``, ``distance``, ``w``,
    ``max_tension``, ``pilot_vxy``, ``pilot_vz`` and the energy ledger, built from the
    kernel's ``samples`` when first read (building the DataFrame was half of a deployment's
    Python overhead, and optimisers never read it).
    """

    design: np.ndarray
    config: NetConfig
    metrics: dict
    samples: np.ndarray = field(repr=False)
    snapshots: Snapshots | None = None
    final_positions: np.ndarray | None = None
    final_velocities: np.ndarray | None = None
    wall_time_s: float = math.nan
    extra: dict = field(default_factory=dict)

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        return timeseries_frame(self.samples)

    @property
    def topology(self) -> NetTopology:
        return net_topology(self.config)

    @property
    def preset(self) -> str:
        return self.config.name


def _run(
    cfg: NetConfig,
    designs: np.ndarray,
    launches: list[NetConfig] | None,
    parallel: bool,
    check_stability: bool = True,
) -> list[Deployment]:
    topo = net_topology(cfg)
    inp = prepare(cfg, designs, launches, check_stability)
    runs = len(designs)
    samples = np.empty((runs, inp.n_samples, K.N_COLUMNS))
    snap_pos = np.empty((runs, inp.n_snapshots, topo.n_nodes, 3))
    snap_tension = np.empty((runs, inp.n_snapshots, topo.n_elements))
    snap_broken = np.empty((runs, inp.n_snapshots, topo.n_bands), dtype=np.int64)
    summary = np.zeros((runs, K.N_SUMMARY))
    net = kernel_net(cfg, topo, inp.plan)
    starts = inp.launches()  # the kernel's Launch group (``launches`` are the configs)
    records = K.Record(samples, snap_pos, snap_tension, snap_broken, summary)
    tic = time.perf_counter()
    if parallel and runs > 1:
        K.run_batch(net, starts, records)
    else:
        for r in range(runs):
            K.run_deployment(net, K.run_of(starts, r), K.run_of(records, r))
    wall = (time.perf_counter() - tic) / runs
    unpermute = np.argsort(inp.plan.order)  # the kernel's tensions are in the plan's order
    out = []
    dt_snap = inp.snapshot_every * cfg.dt  # the kernel stores every snapshot_every steps
    for r in range(runs):
        ns = int(summary[r, K.S_N_SAMPLES])
        metrics = deployment_metrics(summary[r], samples[r, :ns])
        nsnap = int(summary[r, K.S_N_SNAPSHOTS])
        snaps = None
        if nsnap:
            t_snap = np.minimum(np.arange(nsnap) * dt_snap, summary[r, K.S_T_END])
            snaps = Snapshots(
                t_snap,
                snap_pos[r, :nsnap].copy(),
                snap_tension[r, :nsnap][:, unpermute],
                snap_broken[r, :nsnap].copy(),
            )
        out.append(
            Deployment(
                design=np.asarray(designs[r], dtype=float).copy(),
                config=launches[r] if launches is not None else cfg,
                metrics=metrics,
                samples=samples[r, :ns].copy(),
                snapshots=snaps,
                final_positions=inp.pos[r].copy(),
                final_velocities=inp.vel[r].copy(),
                wall_time_s=wall,
            )
        )
    return out


def simulate(design: Any, preset: str | NetConfig = "chen2019", **overrides: Any) -> Deployment:
    """Deploy the net of ``preset`` (with ``overrides``) carrying the bands of ``design``.

    ``design`` holds the stitch stiffness of each band class of eq. (13), in units of
    ``stiffness_unit`` N/m; all zeros is the uncontrolled net.
    """
    cfg = resolve_config(preset, overrides)
    check_work(cfg)
    x = validate_design(design, cfg)
    return _run(cfg, x[None, :], None, parallel=False)[0]


def simulate_batch(
    designs: Any, preset: str | NetConfig = "chen2019", **overrides: Any
) -> list[Deployment]:
    """``simulate`` for many designs of one net, run in parallel across the cores.

    Each design gives the same bits as it would alone.
    """
    cfg = resolve_config(preset, overrides)
    xs = validate_designs(designs, cfg)
    if len(xs) == 0:
        return []
    check_work(cfg, runs=len(xs))
    return _run(cfg, xs, None, parallel=True)


def simulate_launches(designs: Any, configs: list[NetConfig]) -> list[Deployment]:
    """Run design r under ``configs[r]``, all on one net (same topology and numerics).

    The configs may differ in launch conditions, start noise, band constants, drag, gravity
    and the w thresholds; the batch runs in parallel like ``simulate_batch``. Used by the
    robust and randomised environments and the discrepancy workflow's ensembles.
    """
    if not configs:
        return []
    base = configs[0]
    check_work(base, runs=len(configs))
    for c in configs[1:]:
        if _net_key(c) != _net_key(base):
            raise ConfigError(
                "simulate_launches: every config must describe the same net "
                "(topology, masses, threads and numerics)"
            )
    xs = np.stack([validate_design(x, c) for x, c in zip(designs, configs, strict=True)])
    return _run(base, xs, list(configs), parallel=True)


_PER_RUN_FIELDS = (
    "air_density",
    "pilot_drag_area",
    "thread_diameter",
    "thread_drag_coefficient",
    "gravity_model",
    "orbit_radius",
    "radial_direction",
    "gravity_vector",
    "divergence_speed_factor",
    "w_open",
    "w_end",
    "w_arm",
    "launch_speed",
    "launch_angle_deg",
    "start_noise",
    "seed",
    "stiffness_unit",
    "band_damping_time",
    "band_start_ratio",
    "band_end_ratio",
    "stitch_lag",
    "name",
)


def _net_key(cfg: NetConfig) -> tuple:
    d = cfg.to_dict()
    return tuple(sorted((k, v) for k, v in d.items() if k not in _PER_RUN_FIELDS))
