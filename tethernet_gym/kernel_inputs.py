"""From a configuration and designs to the kernel's arrays: the launch state, the stitches,
the external field, drag, the time-step plan and the parameter vector.

Start: the folded net is the flat net scaled down to ``stowed_size``, at rest in the z = 0
plane, every thread slack, its knots displaced by ``start_noise`` (0.1 mm by default, drawn
from ``seed``); the pilot masses sit at ``launcher_radius`` on their corners' axes and leave
at ``launch_speed`` and ``launch_angle_deg`` from oz. The noise is seeded, so the same inputs
give the same arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tethernet_gym import kernels as K
from tethernet_gym.bands import BandGeometry
from tethernet_gym.config import EARTH_MU, NetConfig
from tethernet_gym.design import validate_design
from tethernet_gym.stability import (
    TimeStepPlan,
    single_rate_bound,
    single_rate_plan,
    time_step_plan,
)
from tethernet_gym.topology import NetTopology, net_topology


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
    plan: TimeStepPlan

    def launches(self) -> K.Launch:
        """The runs' arrays as the kernel takes them (runs on axis 0)."""
        return K.Launch(
            self.pos,
            self.vel,
            self.drag_factor,
            self.s_rest,
            self.s_break,
            self.s_k,
            self.s_c,
            self.params,
            self.field_matrix,
            self.field_accel,
        )


def kernel_net(cfg: NetConfig, topo: NetTopology, plan: TimeStepPlan) -> K.Net:
    """The net as the kernel takes it: the element arrays in the plan's order (slow first),
    its node groups and the weights of the distance.

    Node indices go in unsigned: numba wraps a negative index around, a test and a branch at
    every gather of a signed one, which an unsigned index does not need (bit-identical;
    `.ci/kernel_ab.py`: 0.87-0.91 of the signed step's CPU time, docs/engine_profile.md)."""
    o = plan.order
    u = np.uintp
    return K.Net(
        topo.masses,
        np.ascontiguousarray(topo.element_nodes[o], dtype=u),
        topo.element_rest[o],
        topo.element_stiffness[o],
        topo.element_damping[o],
        plan.fast_nodes.astype(u),
        plan.slow_nodes.astype(u),
        topo.band_nodes.astype(u),
        topo.pilots.astype(u),
        topo.corners.astype(u),
        distance_weights(cfg, topo),
    )


def stable_time_step(cfg: NetConfig, design=None) -> float:
    """The largest stable time step of single-rate velocity Verlet for this net and design
    (s); with ``multiple_time_stepping`` a larger ``dt`` sub-cycles the stiff elements
    (:mod:`tethernet_gym.stability`)."""
    topo = net_topology(cfg)
    x = np.zeros(cfg.design_length) if design is None else validate_design(design, cfg)
    _, _, s_k, s_c = band_stitches(cfg, topo, x)
    return single_rate_bound(cfg, s_k, s_c)


def prepare(
    cfg: NetConfig,
    designs: np.ndarray,
    launches: list[NetConfig] | None = None,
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
    plan = (
        time_step_plan(cfg, s_k_arr, np.asarray(s_c)) if check_stability else single_rate_plan(topo)
    )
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
            run_cfg.launch_speed + g * cfg.t_max
        )
        run_drag = drag_factor(run_cfg, topo)
        p[K.P_HAS_DRAG] = float(run_drag.max() > 0)
        p[K.P_HAS_FIELD] = float(np.any(field_matrix) or np.any(field_accel))
        p[K.P_FIELD_EVERY] = max(1, int(round(cfg.field_interval / cfg.dt)))
        p[K.P_SUBSTEPS] = plan.substeps
        p[K.P_N_SLOW] = plan.n_slow
        p[K.P_PREDICTOR] = float(cfg.damping_predictor)
        p[K.P_LOCATE_ONSETS] = float(cfg.locate_damper_onsets)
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
        plan=plan,
    )
