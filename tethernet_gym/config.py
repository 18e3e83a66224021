"""The configuration of one tethered-net deployment: a flat, frozen, validated dataclass.

Every physical and numerical choice of the model is a field here, none is a constant in code.
Fields are flat (not nested) so that one ``key=value`` names any of them, on the command line
(``--set thread_EA=2e4``), in Python (``simulate(design, thread_EA=2e4)``) and as environment
kwargs (``gym.make("TetherNet-v0", n_knots=12)``).

Units are SI throughout. The symbols of the paper (Chen et al. 2019) are given where a field
is one of them; ``docs/parameters.md`` gives each preset value with its origin.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from tethernet_gym.grid import band_symmetry_classes
from tethernet_gym.lines import given_line_mass, line_mass, uses_net_mass

DIAGONAL_LAYOUTS = ("corner", "cells", "none")
DISTANCE_REFERENCES = ("net", "system", "pilots")
BAND_LAYOUTS = ("border", "all")
GRAVITY_MODELS = ("tidal", "uniform", "none")

#: Gravitational parameter of the Earth, G * m_earth (m^3 s^-2), for eq. (8).
EARTH_MU = 3.986004418e14


class ConfigError(ValueError):
    """A configuration field with an impossible value, or an unknown field name."""


@dataclass(frozen=True)
class NetConfig:
    """Everything that defines one deployment of the net, except the band design vector.

    Geometry and topology
        n_knots: N_lambda, knots on each contour line (the net has n_knots**2 knots).
        side_length: side of the square net, flat and unstretched (m); S0 = side_length**2.
        diagonals: which "diagonal lines" the net has: ``"corner"`` the two corner-to-corner
            lines through the knots of the square grid, ``"cells"`` both diagonals of every
            mesh cell, ``"none"``.
        riser_length: rest length of each pilot riser, pilot mass to net corner (m).
        stowed_size: side of the square the folded net occupies at launch (m).
        launcher_radius: distance of each pilot mass from the oz axis at launch (m).
    Masses
        pilot_mass: each of the four pilot masses (kg).
        net_mass: all threads and knots of the net, risers included (kg), shared by length
            among the line families whose linear density is not given (all of them by
            default); every segment's mass is lumped into its end knots (paper section IV).
        thread_linear_density, diagonal_linear_density, riser_linear_density: mass per
            length (kg/m) of the mesh (contour and inner lines), the diagonal lines and the
            risers; 0 (the default) takes the family's share of ``net_mass``. With all three
            given, the net's mass is their sum and ``net_mass`` is unused
            (:mod:`tethernet_gym.lines`).
    Threads, eq. (7)
        thread_EA, diagonal_EA, riser_EA: axial stiffness E*A of the inner and contour
            threads, the diagonal lines and the risers (N); a segment's k = EA / l0.
        thread_damping_time, diagonal_damping_time, riser_damping_time: Kelvin-Voigt
            retardation time tau of each family's material (s): a segment's damping is
            c = tau k, so it does not change when the mesh is refined. Negative (the
            default): derived from ``thread_damping_ratio``.
        thread_damping_ratio: zeta of each family's own fundamental axial mode (the line held
            at both ends), used for the families whose damping time is negative:
            tau = 2 zeta / omega_1, omega_1 = (pi / L) sqrt(EA / rho) (mesh-independent).
    Energy dissipation bands, eqs. (1)-(5)
        band_layout: ``"border"`` (the paper: one band beside each contour segment) or
            ``"all"`` (beside every grid segment, the layout the paper's conclusion proposes).
        n_stitches: N_xi, stitches per band.
        stitch_lag: a (the paper's a%, as a fraction): stitch k+1 starts when stitch k has
            stretched by a * lsmax.
        band_start_ratio, band_end_ratio: L0 and L_Nxi, the band lengths where the first
            stitch starts and the last breaks, as fractions of the segment's rest length.
        stiffness_unit: stitch stiffness Ks (N/m) per unit of the design vector.
        band_damping_time: Cs / Ks (s): the stitch damping scales with its stiffness, so a
            zero design is no band at all.
    Launch
        launch_speed: v0, speed of each pilot mass at launch (m/s).
        launch_angle_deg: alpha, angle of the launch velocity from the oz axis (degrees).
    Environment, eq. (8)
        gravity_model: ``"tidal"`` (orbit, in the free-falling launcher frame), ``"uniform"``
            (``gravity_vector`` on every mass, e.g. a ground test) or ``"none"``.
        orbit_radius: |R|, distance of the launcher from the Earth's centre (m).
        radial_direction: direction of R in the o-xyz frame (normalised on use).
        gravity_vector: the uniform acceleration for ``gravity_model="uniform"`` (m/s^2).
        air_density: rho (kg/m^3); 0 in space.
        pilot_drag_area: Cd * A of each pilot mass (m^2).
        thread_diameter, thread_drag_coefficient: cross-flow drag of threads, Cd * d * l,
            lumped into the knots like the mass.
    Numerics and end of run
        dt: time step (s); the outer step when stiff elements are sub-cycled. Checked against
            the stability bound (``tethernet_gym.stability``).
        multiple_time_stepping: sub-cycle the elements too stiff for ``dt`` (r-RESPA, two
            rates, chosen from each element's own stability bound); False forces one rate
            for every element, and a ``dt`` above the whole net's bound is refused.
        damping_predictor: True: the damping forces see the predicted velocity
            v(n+1) ~ v(n+1/2) + (dt/2) a(n), second order; False: the half-step velocity
            v(n+1/2), first order (what earlier versions did). See docs/model.md for what
            each gives on the chen2019 ensembles at dt = 1e-4 s.
        locate_damper_onsets: True: a line or stitch that comes taut inside a step has its
            damping force weighted by the share of the step after the onset
            (``tethernet_gym.kernels_forces``), which keeps the deployment second order;
            False: the whole step's impulse, first order at every onset (earlier versions).
        field_interval: the external field is re-evaluated every this many seconds of the
            integrator's clock (rounded to whole steps) and held in between; the output
            sampling does not change it.
        t_max: the run ends here at the latest (s).
        w_open: the expanded-area ratio that counts as open, for de (paper: 0.6).
        w_end: the run ends when w falls below this after deployment (paper: 0.05).
        w_arm: the net counts as deployed once w has exceeded this.
        distance_reference: whose centre of mass the forward (flight) distance follows:
            ``"system"`` the whole tethered-net, knots, threads and pilot masses (the paper's
            "tethered-net" is the 1.85 kg system, pilots included), which moves at constant
            speed without external forces; ``"net"`` the knots and threads only;
            ``"pilots"`` the four pilot masses.
        sample_interval: spacing of the time series (s).
        snapshot_interval: spacing of the stored net shapes (s); 0 stores none.
        start_noise: standard deviation of Gaussian noise on the stowed knot positions (m).
            A real folded net is never perfectly symmetric, and from an exactly symmetric
            start (``start_noise=0``) the asymmetry can only grow out of round-off, which
            makes results depend on floating-point details and lets some designs stay open
            far longer than any slightly asymmetric start would. The default 0.1 mm is
            physical and dominates round-off; ensembles vary ``seed``.
        seed: seed of that noise (the default run is seed 0: deterministic).
        divergence_speed_factor: a run has diverged when any mass moves faster than this
            times (launch speed + |gravity| t_max).
    """

    # geometry and topology
    n_knots: int = 10
    side_length: float = 10.0
    diagonals: str = "corner"
    riser_length: float = 1.0
    stowed_size: float = 0.3
    launcher_radius: float = 0.15
    # masses
    pilot_mass: float = 0.41
    net_mass: float = 0.21
    # threads
    thread_EA: float = 1.0e4
    diagonal_EA: float = 1.0e4
    riser_EA: float = 1.0e4
    thread_linear_density: float = 0.0
    diagonal_linear_density: float = 0.0
    riser_linear_density: float = 0.0
    thread_damping_ratio: float = 0.05
    thread_damping_time: float = -1.0
    diagonal_damping_time: float = -1.0
    riser_damping_time: float = -1.0
    # bands
    band_layout: str = "border"
    n_stitches: int = 10
    stitch_lag: float = 0.3
    band_start_ratio: float = 0.15
    band_end_ratio: float = 0.9
    stiffness_unit: float = 1.0
    band_damping_time: float = 0.923 / 628.7
    # launch
    launch_speed: float = 20.0
    launch_angle_deg: float = 45.0
    # environment
    gravity_model: str = "tidal"
    orbit_radius: float = 42_300e3
    radial_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    gravity_vector: tuple[float, float, float] = (0.0, 0.0, 0.0)
    air_density: float = 0.0
    pilot_drag_area: float = 0.0
    thread_diameter: float = 1.0e-3
    thread_drag_coefficient: float = 1.2
    # numerics
    dt: float = 1.0e-4
    multiple_time_stepping: bool = True
    damping_predictor: bool = True
    locate_damper_onsets: bool = True
    field_interval: float = 0.01
    t_max: float = 20.0
    w_open: float = 0.6
    w_end: float = 0.05
    w_arm: float = 0.2
    distance_reference: str = "system"
    sample_interval: float = 0.01
    snapshot_interval: float = 0.05
    start_noise: float = 1.0e-4
    seed: int = 0
    divergence_speed_factor: float = 10.0
    # bookkeeping, not physics
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        _validate(self)

    # -- derived quantities ----------------------------------------------------------------
    @property
    def design_length(self) -> int:
        """Length of the design vector, eq. (13): ceil((N_lambda - 1) / 2) for the border."""
        if self.band_layout == "border":
            return math.ceil((self.n_knots - 1) / 2)
        return int(band_symmetry_classes(self.n_knots, self.band_layout).max()) + 1

    @property
    def mesh_length(self) -> float:
        """Rest length of one grid segment (m)."""
        return self.side_length / (self.n_knots - 1)

    @property
    def total_mass(self) -> float:
        """Lines, knots and the four pilot masses (kg)."""
        return line_mass(self) + 4.0 * self.pilot_mass

    def replace(self, **overrides: Any) -> NetConfig:
        """A copy with some fields changed; unknown names and bad values raise ConfigError."""
        reject_unknown_keys(self, overrides, "configuration")
        return dataclasses.replace(self, **{k: _coerce(self, k, v) for k, v in overrides.items()})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def reject_unknown_keys(obj: Any, overrides: dict, what: str) -> None:
    """ConfigError naming the first key of ``overrides`` that is no field of dataclass ``obj``."""
    known = {f.name for f in dataclasses.fields(obj)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise ConfigError(
            f"unknown {what} key {unknown[0]!r}; known keys: {', '.join(sorted(known))}"
        )


def _coerce(cfg: NetConfig, key: str, value: Any) -> Any:
    """Bring an override to the field's type, so JSON literals and kwargs both work."""
    current = getattr(cfg, key)
    try:
        if isinstance(current, bool):
            if not isinstance(value, bool):
                raise TypeError
            return value
        if isinstance(current, int):
            if isinstance(value, bool) or float(value) != int(value):
                raise TypeError
            return int(value)
        if isinstance(current, float):
            if isinstance(value, (bool, str)):
                raise TypeError
            return float(value)
        if isinstance(current, tuple):
            out = tuple(float(v) for v in value)
            if len(out) != len(current):
                raise TypeError
            return out
        if isinstance(current, str):
            if not isinstance(value, str):
                raise TypeError
            return value
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected a value like {current!r}, got {value!r}") from None
    return value


def _validate(c: NetConfig) -> None:
    def need(ok: bool, key: str, why: str) -> None:
        if not ok:
            raise ConfigError(f"{key}={getattr(c, key)!r}: {why}")

    for f in dataclasses.fields(c):
        v = getattr(c, f.name)
        if isinstance(v, float):
            need(math.isfinite(v), f.name, "must be finite")
        if isinstance(v, tuple):
            need(all(math.isfinite(x) for x in v), f.name, "must be finite")
    need(isinstance(c.n_knots, int) and c.n_knots >= 2, "n_knots", "N_lambda must be >= 2")
    need(c.diagonals in DIAGONAL_LAYOUTS, "diagonals", f"must be one of {DIAGONAL_LAYOUTS}")
    need(c.band_layout in BAND_LAYOUTS, "band_layout", f"must be one of {BAND_LAYOUTS}")
    need(c.gravity_model in GRAVITY_MODELS, "gravity_model", f"must be one of {GRAVITY_MODELS}")
    need(
        c.distance_reference in DISTANCE_REFERENCES,
        "distance_reference",
        f"must be one of {DISTANCE_REFERENCES}",
    )
    for key in (
        "side_length",
        "riser_length",
        "stowed_size",
        "pilot_mass",
        "net_mass",
        "thread_EA",
        "diagonal_EA",
        "riser_EA",
        "launch_speed",
        "dt",
        "t_max",
        "orbit_radius",
        "sample_interval",
        "stiffness_unit",
        "field_interval",
    ):
        need(getattr(c, key) > 0, key, "must be positive")
    for key in (
        "launcher_radius",
        "thread_damping_ratio",
        "band_damping_time",
        "air_density",
        "pilot_drag_area",
        "thread_diameter",
        "thread_drag_coefficient",
        "snapshot_interval",
        "start_noise",
        "thread_linear_density",
        "diagonal_linear_density",
        "riser_linear_density",
    ):
        need(getattr(c, key) >= 0, key, "must be >= 0")
    if uses_net_mass(c):
        need(
            given_line_mass(c) < c.net_mass,
            "net_mass",
            f"the families with a given linear density already weigh {given_line_mass(c):.4g} "
            "kg: the others would have no mass",
        )
    need(
        c.stowed_size < c.side_length, "stowed_size", "the stowed net must be smaller than the net"
    )
    need(isinstance(c.n_stitches, int) and c.n_stitches >= 1, "n_stitches", "N_xi must be >= 1")
    need(0 < c.stitch_lag <= 1, "stitch_lag", "a must lie in (0, 1]")
    need(c.band_start_ratio >= 0, "band_start_ratio", "L0 must be >= 0")
    need(
        c.band_end_ratio > c.band_start_ratio,
        "band_end_ratio",
        f"a band needs LN > L0 (band_start_ratio={c.band_start_ratio!r})",
    )
    need(0 <= c.launch_angle_deg <= 90, "launch_angle_deg", "alpha must lie in [0, 90] degrees")
    need(0 < c.w_end < c.w_arm, "w_end", f"need 0 < w_end < w_arm={c.w_arm!r}")
    need(c.w_open > 0, "w_open", "must be positive")
    need(c.divergence_speed_factor > 1, "divergence_speed_factor", "must be > 1")
    need(c.sample_interval >= c.dt, "sample_interval", f"must be >= dt={c.dt!r}")
    need(c.t_max >= c.dt, "t_max", f"must be >= dt={c.dt!r}")
    need(isinstance(c.seed, int) and c.seed >= 0, "seed", "must be a non-negative integer")
    if c.gravity_model == "tidal":
        need(math.hypot(*c.radial_direction) > 0, "radial_direction", "must be non-zero")
