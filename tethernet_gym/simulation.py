"""Run deployments: ``simulate`` (one design) and ``simulate_batch`` (many, across the cores).

Data flows one way: a :class:`~tethernet_gym.config.NetConfig` and a design vector become the
kernel's arrays here (:class:`KernelInputs`), the kernel integrates them, and
:class:`Deployment` wraps what comes back (metrics, time series, net shapes).

Start (DESIGN.md section 3): the folded net is the flat net scaled down to ``stowed_size``,
at rest in the z = 0 plane, every thread slack, its knots displaced by ``start_noise``
(0.1 mm by default, drawn from ``seed``); the pilot masses sit at ``launcher_radius`` on their
corners' axes and leave at ``launch_speed`` and ``launch_angle_deg`` from oz. The noise is
seeded, the kernels use no fastmath and a fixed order of operations, so the same inputs give
the same bits, alone or in a batch. ``start_noise=0`` gives the exactly symmetric start, whose
symmetry only round-off breaks (see ``NetConfig.start_noise``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
import pandas as pd

from tethernet_gym import kernels as K
from tethernet_gym.bands import BandGeometry
from tethernet_gym.config import EARTH_MU, ConfigError, NetConfig
from tethernet_gym.design import DesignError, validate_design, validate_designs  # noqa: F401
from tethernet_gym.metrics import deployment_metrics, timeseries_frame
from tethernet_gym.presets import resolve_config
from tethernet_gym.topology import TOPOLOGY_FIELDS, NetTopology, build_topology


def net_topology(cfg: NetConfig) -> NetTopology:
    """The topology of ``cfg``'s net, built once per distinct net (seeds, launches, drag and
    gravity do not change it)."""
    return _topology_for(topology_key(cfg))


@lru_cache(maxsize=256)
def topology_key(cfg: NetConfig) -> NetConfig:
    """``cfg`` with every field outside ``TOPOLOGY_FIELDS`` at its default: a cache key
    (itself cached: building and validating a NetConfig costs more than hashing one)."""
    return NetConfig(**{f: getattr(cfg, f) for f in TOPOLOGY_FIELDS})


@lru_cache(maxsize=32)
def _topology_for(key: NetConfig) -> NetTopology:
    return build_topology(key)


def drag_factor(cfg: NetConfig, topo: NetTopology) -> np.ndarray:
    """rho Cd A / 2 of every node: threads by their lumped length, pilots by their own area."""
    area = cfg.thread_drag_coefficient * cfg.thread_diameter * topo.lumped_length
    area[topo.pilots] += cfg.pilot_drag_area
    return 0.5 * cfg.air_density * area


def band_stitches(cfg: NetConfig, topo: NetTopology, design: np.ndarray):
    """Per-stitch rest length, break length, stiffness and damping, each (n_bands, N_xi)."""
    rest_rows = []
    for seg in np.unique(topo.band_segment_rest):
        geo = BandGeometry(
            cfg.band_start_ratio * seg, cfg.band_end_ratio * seg, cfg.n_stitches, cfg.stitch_lag
        )
        rest_rows.append((seg, geo.stitch_rest_lengths, geo.stitch_break_lengths))
    s_rest = np.empty((topo.n_bands, cfg.n_stitches))
    s_break = np.empty_like(s_rest)
    for seg, rest, brk in rest_rows:
        sel = topo.band_segment_rest == seg
        s_rest[sel] = rest
        s_break[sel] = brk
    ks = design[topo.band_class] * cfg.stiffness_unit
    s_k = np.repeat(ks[:, None], cfg.n_stitches, axis=1)
    s_c = s_k * cfg.band_damping_time
    return s_rest, s_break, s_k, s_c


def field_terms(cfg: NetConfig) -> tuple[np.ndarray, np.ndarray]:
    """(T, g) of the external field: acceleration T r + g at position r.

    ``tidal``: eq. (8) in the launcher's free-falling, non-rotating frame leaves only the
    tidal difference, T = (mu / R^3) (3 R_hat R_hat^T - I), about 5e-9 s^-2 on a
    geostationary orbit: 1e-6 m/s^2 at 100 m, a fraction of a millimetre over a deployment.
    It is computed anyway, because it is what eq. (8) says. ``uniform``: T = 0, g as given.
    """
    matrix = np.zeros((3, 3))
    accel = np.zeros(3)
    if cfg.gravity_model == "tidal":
        r_hat = np.asarray(cfg.radial_direction, dtype=float)
        r_hat = r_hat / np.linalg.norm(r_hat)
        matrix = EARTH_MU / cfg.orbit_radius**3 * (3.0 * np.outer(r_hat, r_hat) - np.eye(3))
    elif cfg.gravity_model == "uniform":
        accel = np.asarray(cfg.gravity_vector, dtype=float)
    return matrix, accel


def launch_state(cfg: NetConfig, topo: NetTopology) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities at launch (stowed net, pilots leaving at v0 and alpha)."""
    pos = topo.stowed_positions.copy()
    if cfg.start_noise > 0:
        rng = np.random.default_rng(cfg.seed)
        n_knots = topo.n_nodes - 4
        pos[:n_knots] += rng.normal(0.0, cfg.start_noise, size=(n_knots, 3))
    vel = np.zeros_like(pos)
    alpha = math.radians(cfg.launch_angle_deg)
    radial = topo.flat_positions[topo.pilots].copy()
    radial[:, 2] = 0.0
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    vel[topo.pilots] = cfg.launch_speed * (
        math.sin(alpha) * radial + math.cos(alpha) * np.array([0.0, 0.0, 1.0])
    )
    return pos, vel


def _max_taut_stitches(cfg: NetConfig) -> int:
    """How many stitches of a band can be taut at once: those with l0k < L < l0k + lsmax,
    spaced a * lsmax apart, so at most floor(1 / a) + 1 (and never more than N_xi)."""
    return min(cfg.n_stitches, int(math.floor(1.0 / cfg.stitch_lag + 1e-12)) + 1)


def stable_time_step(cfg: NetConfig, design: Any | None = None) -> float:
    """The largest stable time step of velocity Verlet for this net and design (s).

    With K and C the stiffness and damping matrices of every thread taut along its flat-net
    direction (and, for each band, the most stitches that can be taut at once), omega^2 and
    gamma are the largest eigenvalues of M^-1/2 K M^-1/2 and M^-1/2 C M^-1/2. An explicit
    scheme for x'' + gamma x' + omega^2 x = 0 is stable for
    dt < 2 / (gamma / 2 + sqrt(omega^2 + gamma^2 / 4)): 2 / omega without damping,
    2 / gamma for a pure damper. Taking the worst omega and the worst gamma together makes the
    bound a little conservative.
    """
    topo = net_topology(cfg)
    x = np.zeros(cfg.design_length) if design is None else validate_design(design, cfg)
    _, _, s_k, s_c = band_stitches(cfg, topo, x)
    return _bound_for(cfg, s_k, s_c)


def _bound_for(cfg: NetConfig, s_k: np.ndarray, s_c: np.ndarray) -> float:
    taut = _max_taut_stitches(cfg)
    k_band = float(s_k.max(initial=0.0)) * taut
    c_band = float(s_c.max(initial=0.0)) * taut
    return _time_step_bound(topology_key(cfg), round(k_band, 9), round(c_band, 9))


@lru_cache(maxsize=64)
def _time_step_bound(key: NetConfig, band_stiffness: float, band_damping: float) -> float:
    topo = _topology_for(key)
    pairs = [topo.element_nodes]
    stiff = [topo.element_stiffness]
    damp = [topo.element_damping]
    if band_stiffness > 0 or band_damping > 0:
        pairs.append(topo.band_nodes)
        stiff.append(np.full(topo.n_bands, band_stiffness))
        damp.append(np.full(topo.n_bands, band_damping))
    nodes = np.vstack(pairs)
    inv_sqrt_m = 1.0 / np.sqrt(topo.masses)
    u = topo.flat_positions[nodes[:, 1]] - topo.flat_positions[nodes[:, 0]]
    uu = np.einsum("ea,eb->eab", u, u) / np.einsum("ea,ea->e", u, u)[:, None, None]
    omega2 = _largest_eigenvalue(nodes, np.concatenate(stiff), uu, inv_sqrt_m)
    gamma = _largest_eigenvalue(nodes, np.concatenate(damp), uu, inv_sqrt_m)
    return 2.0 / (0.5 * gamma + math.sqrt(omega2 + 0.25 * gamma * gamma))


def _largest_eigenvalue(
    nodes: np.ndarray, coef: np.ndarray, uu: np.ndarray, inv_sqrt_m: np.ndarray
) -> float:
    """Largest eigenvalue of M^-1/2 A M^-1/2, A assembled from axial two-node elements."""
    from scipy.sparse import coo_matrix  # noqa: PLC0415
    from scipy.sparse.linalg import eigsh  # noqa: PLC0415

    if not np.any(coef):
        return 0.0
    n = inv_sqrt_m.shape[0]
    i3 = 3 * nodes[:, 0][:, None] + np.arange(3)
    j3 = 3 * nodes[:, 1][:, None] + np.arange(3)
    rows, cols, vals = [], [], []
    blocks = coef[:, None, None] * uu
    for a, b, sign in ((i3, i3, 1.0), (j3, j3, 1.0), (i3, j3, -1.0), (j3, i3, -1.0)):
        rows.append(np.repeat(a, 3, axis=1).ravel())
        cols.append(np.tile(b, (1, 3)).ravel())
        vals.append(sign * blocks.ravel())
    r, c, v = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    w = np.repeat(inv_sqrt_m, 3)
    mat = coo_matrix((v * w[r] * w[c], (r, c)), shape=(3 * n, 3 * n)).tocsr()
    # a fixed start vector keeps the bound (and its error message) deterministic
    value = eigsh(mat, k=1, which="LA", v0=np.ones(3 * n), return_eigenvectors=False)[0]
    return max(float(value), 0.0)


def distance_weights(cfg: NetConfig, topo: NetTopology) -> np.ndarray:
    """m_i / M over the nodes whose centre of mass defines the forward distance."""
    include = np.zeros(topo.n_nodes, dtype=bool)
    if cfg.distance_reference in ("net", "system"):
        include[: topo.n_nodes - 4] = True
    if cfg.distance_reference in ("pilots", "system"):
        include[topo.pilots] = True
    w = np.where(include, topo.masses, 0.0)
    return w / w.sum()


@dataclass(eq=False)
class KernelInputs:
    """The arrays one call of the kernel needs, for a batch of runs of one net."""

    pos: np.ndarray
    vel: np.ndarray
    s_rest: np.ndarray
    s_break: np.ndarray
    s_k: np.ndarray
    s_c: np.ndarray
    params: np.ndarray  # (R, N_PARAMS)
    drag_factor: np.ndarray  # (R, n_nodes)
    field_matrix: np.ndarray  # (R, 3, 3)
    field_accel: np.ndarray  # (R, 3)
    n_samples: int
    n_snapshots: int
    snapshot_every: int


def _check_time_step(cfg: NetConfig, s_k: np.ndarray, s_c: np.ndarray) -> None:
    bound = _bound_for(cfg, s_k, s_c)
    if cfg.dt > bound:
        raise ConfigError(
            f"dt={cfg.dt!r}: above the stability bound {bound:.3g} s of velocity Verlet for "
            f"this net and design (stiffest and most damped element); use dt <= {bound:.3g}"
        )


def prepare(
    cfg: NetConfig, designs: np.ndarray, launches: list[NetConfig] | None = None,
    check_stability: bool = True,
) -> KernelInputs:
    """Kernel inputs for ``designs`` (R, d); ``launches`` may give each run its own config
    (launch conditions, start noise, band constants, drag, gravity) on the same net.
    ``check_stability=False`` lets a test run past the time-step bound."""
    topo = net_topology(cfg)
    runs = launches if launches is not None else [cfg] * len(designs)
    pos, vel, s_rest, s_break, s_k, s_c = [], [], [], [], [], []
    for run_cfg, x in zip(runs, designs, strict=True):
        p, v = launch_state(run_cfg, topo)
        r, b, k, c = band_stitches(run_cfg, topo, x)
        pos.append(p)
        vel.append(v)
        s_rest.append(r)
        s_break.append(b)
        s_k.append(k)
        s_c.append(c)
    s_k_arr = np.asarray(s_k)
    if check_stability:
        _check_time_step(cfg, s_k_arr, np.asarray(s_c))
    max_steps = int(round(cfg.t_max / cfg.dt))
    sample_every = max(1, int(round(cfg.sample_interval / cfg.dt)))
    snapshot_every = int(round(cfg.snapshot_interval / cfg.dt)) if cfg.snapshot_interval else 0
    params, drag, matrices, accels = [], [], [], []
    for run_cfg in runs:
        field_matrix, field_accel = field_terms(run_cfg)
        g = float(np.linalg.norm(field_accel))
        p = np.zeros(K.N_PARAMS)
        p[K.P_DT] = cfg.dt
        p[K.P_MAX_STEPS] = max_steps
        p[K.P_SAMPLE_EVERY] = sample_every
        p[K.P_SNAPSHOT_EVERY] = snapshot_every
        p[K.P_NET_AREA] = topo.net_area
        p[K.P_W_OPEN] = run_cfg.w_open
        p[K.P_W_END] = run_cfg.w_end
        p[K.P_W_ARM] = run_cfg.w_arm
        p[K.P_SPEED_LIMIT] = run_cfg.divergence_speed_factor * (
            run_cfg.launch_speed + g * cfg.t_max)
        run_drag = drag_factor(run_cfg, topo)
        p[K.P_HAS_DRAG] = float(run_drag.max() > 0)
        p[K.P_HAS_FIELD] = float(np.any(field_matrix) or np.any(field_accel))
        p[K.P_FIELD_EVERY] = sample_every
        params.append(p)
        drag.append(run_drag)
        matrices.append(field_matrix)
        accels.append(field_accel)
    return KernelInputs(
        pos=np.ascontiguousarray(pos),
        vel=np.ascontiguousarray(vel),
        s_rest=np.ascontiguousarray(s_rest),
        s_break=np.ascontiguousarray(s_break),
        s_k=np.ascontiguousarray(s_k_arr),
        s_c=np.ascontiguousarray(s_c),
        params=np.ascontiguousarray(params),
        drag_factor=np.ascontiguousarray(drag),
        field_matrix=np.ascontiguousarray(matrices),
        field_accel=np.ascontiguousarray(accels),
        n_samples=max_steps // sample_every + 2,
        n_snapshots=(max_steps // snapshot_every + 2) if snapshot_every else 0,
        snapshot_every=snapshot_every,
    )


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

    ``metrics`` holds the keys of INTERFACES.md (``de``, ``w_max``, ``flight_distance``,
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
    cfg: NetConfig, designs: np.ndarray, launches: list[NetConfig] | None, parallel: bool,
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
    net = (topo.element_nodes, topo.element_rest, topo.element_stiffness,
           topo.element_damping, topo.band_nodes)
    dist_weight = distance_weights(cfg, topo)
    tic = time.perf_counter()
    if parallel and runs > 1:
        K.run_batch(inp.pos, inp.vel, topo.masses, inp.drag_factor, *net, inp.s_rest,
                    inp.s_break, inp.s_k, inp.s_c, topo.pilots, dist_weight, inp.params,
                    inp.field_matrix, inp.field_accel, samples, snap_pos, snap_tension,
                    snap_broken, summary)
    else:
        for r in range(runs):
            K.run_deployment(inp.pos[r], inp.vel[r], topo.masses, inp.drag_factor[r], *net,
                             inp.s_rest[r], inp.s_break[r], inp.s_k[r], inp.s_c[r],
                             topo.pilots, dist_weight, inp.params[r], inp.field_matrix[r],
                             inp.field_accel[r], samples[r], snap_pos[r], snap_tension[r],
                             snap_broken[r], summary[r])
    wall = (time.perf_counter() - tic) / runs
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
                snap_tension[r, :nsnap].copy(),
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
