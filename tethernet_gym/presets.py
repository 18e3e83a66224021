"""Named configurations: ``chen2019`` (the paper's net, its lost Table 1 reconstructed; the
default, today ``chen2019-v3``), the earlier reconstructions ``chen2019-v2`` and
``chen2019-v1``, and variants for tests and quick experiments.

Every value is listed with its origin (paper, inferred, calibrated or chosen) in
``docs/parameters.md``. ``studies/calibrate_chen2019.py`` calibrated v1's unknowns,
``studies/calibrate_chen2019_v2.py`` v2's bands, ``studies/chen2019_v2_tradeoff.py`` the grid
on which v3's were chosen; ``studies/chen2019_v2_targets.py`` checks a preset against every
target and picks the default by the rule in docs/parameters.md.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from tethernet_gym.config import ConfigError, NetConfig
from tethernet_gym.lines import line_mass

# Values from studies/calibrate_chen2019.py (results/calibration/chen2019.json), rounded
# to three figures; docs/parameters.md gives every value's origin.
_CHEN2019 = NetConfig(
    name="chen2019",
    side_length=12.0,
    diagonals="corner",
    riser_length=3.55,
    stowed_size=0.3,
    launcher_radius=0.15,
    pilot_mass=0.41,
    net_mass=0.21,
    thread_EA=1.07e3,
    diagonal_EA=5.2e4,
    riser_EA=1.88e4,
    thread_damping_ratio=0.159,
    # Kelvin-Voigt times of each family: the median c / k that zeta = 0.159 gave each family
    # on this mesh when damping still used the end knots' masses (c = 2 zeta sqrt(k mu)),
    # so that the calibration carries over; they no longer change with n_knots.
    thread_damping_time=3.5e-4,
    diagonal_damping_time=7.8e-5,
    riser_damping_time=2.37e-4,
    band_layout="border",
    n_stitches=10,
    stitch_lag=0.894,
    band_start_ratio=0.0,
    band_end_ratio=0.81,
    stiffness_unit=4.52,
    band_damping_time=0.0304,
    launch_speed=20.0,
    launch_angle_deg=45.0,
    distance_reference="system",
    dt=1.0e-4,
    t_max=20.0,
)


@dataclass(frozen=True)
class Material:
    """A line material: effective (braided) Young's modulus and fibre density."""

    name: str
    modulus: float  # Pa, the braid's effective E (far below the fibre's nominal value)
    density: float  # kg/m^3

    def linear_density(self, ea: float) -> float:
        """Mass per length (kg/m) of a line of this material with axial stiffness ``ea`` (N)."""
        return self.density * ea / self.modulus


#: The mesh (contour and inner lines) of chen2019 v2: a thin aramid braid.
MESH_MATERIAL = Material("aramid (Kevlar 29) braid", modulus=1.5e10, density=1440.0)
#: The diagonal lines and risers of chen2019 v2: UHMWPE (Dyneema) braid.
ROPE_MATERIAL = Material("UHMWPE (Dyneema) braid", modulus=6.0e10, density=970.0)
#: Cs / Ks and a of the band tested in section III.B (0.923 N s/m over 628.7 N/m; a = 30 %).
TESTED_BAND_DAMPING_TIME = 0.923 / 628.7
TESTED_STITCH_LAG = 0.30
#: The tethered-net's total mass, section VI.A.
TOTAL_MASS = 1.85


def _with_materials(cfg: NetConfig, **overrides: Any) -> NetConfig:
    """``cfg`` with each family's linear density following from its EA and material, and the
    pilots carrying what the lines leave of the 1.85 kg total."""
    cfg = cfg.replace(**overrides)
    cfg = cfg.replace(
        thread_linear_density=MESH_MATERIAL.linear_density(cfg.thread_EA),
        diagonal_linear_density=ROPE_MATERIAL.linear_density(cfg.diagonal_EA),
        riser_linear_density=ROPE_MATERIAL.linear_density(cfg.riser_EA),
    )
    return cfg.replace(pilot_mass=(TOTAL_MASS - line_mass(cfg)) / 4.0)


# chen2019 v2 (studies/calibrate_chen2019_v2.py, results/chen2019-v2/): the v1 mesh with
# diagonal lines twice and risers ten times stiffer and lines of stated materials (a light
# aramid mesh, Dyneema diagonals and risers), so that the uncontrolled peak force comes at the
# rebound; bands with the tested stitches' lag and damping time, their geometry and the unit
# of x calibrated so that breaking carries the gain. docs/parameters.md gives every origin.
_CHEN2019_V2 = _with_materials(
    _CHEN2019,
    name="chen2019-v2",
    diagonal_EA=1.04e5,
    riser_EA=1.88e5,
    stitch_lag=TESTED_STITCH_LAG,
    band_damping_time=TESTED_BAND_DAMPING_TIME,
    stiffness_unit=4.54,
    band_start_ratio=0.002,
    band_end_ratio=0.413,
    dt=1.0e-4,
)

# chen2019 v3: v2 with the bands' two free parameters moved along the ridge of x*'s gain to
# where x* is a local optimum of the ensemble-mean de (studies/chen2019_v2_tradeoff.py,
# results/chen2019-v2/tradeoff/): a softer unit of x and stitches that keep breaking until the
# segment is 90 % open, so that the bands brake through the whole opening. docs/parameters.md.
_CHEN2019_V3 = _CHEN2019_V2.replace(name="chen2019-v3", stiffness_unit=1.5, band_end_ratio=0.9)

_PRESETS: dict[str, NetConfig] = {
    # The default: chen2019-v3 meets every must-show target of the reconstruction issue, and
    # of the full table the most (10 of 12: x* a local optimum besides; v2 and v1 meet 9)
    # (results/chen2019/targets.md; the rule is in docs/parameters.md).
    "chen2019": _CHEN2019_V3.replace(name="chen2019"),
    # The first reconstruction, frozen so that the numbers published with it stay
    # reproducible (it was chen2019 until v2 replaced it).
    "chen2019-v1": _CHEN2019.replace(name="chen2019-v1"),
    "chen2019-v2": _CHEN2019_V2,
    "chen2019-v3": _CHEN2019_V3,
    # The other end of the trade-off (docs/parameters.md, "Which preset is the default"): the
    # v2 net with v1's heavily damped bands (Cs / Ks 21 times the tested band's, a = 0.894).
    # It keeps x*'s flight and rebound but its gain comes from stitch damping, and its band
    # damping on the light mesh knots needs a 3.3 times smaller step.
    "chen2019-v2-xstar": _CHEN2019_V2.replace(
        name="chen2019-v2-xstar",
        stitch_lag=_CHEN2019.stitch_lag,
        band_damping_time=_CHEN2019.band_damping_time,
        stiffness_unit=_CHEN2019.stiffness_unit,
        band_start_ratio=_CHEN2019.band_start_ratio,
        band_end_ratio=_CHEN2019.band_end_ratio,
        # the heavy stitch damping on light knots: stable to 3.4e-5 s at x = 10, to 2.92e-5 s
        # with the robust problem's stiffest launch scatter (3e-5 made that problem refuse
        # every design; the figures in docs/parameters.md were computed at 3e-5)
        dt=2.8e-5,
    ),
    # chen2019-v1 with diagonal lines and risers ten times stiffer, at a five times smaller time
    # step: its uncontrolled peak force lands on the paper's 566 N (v1 gives about a
    # third of it). Diagonal lines of EA 5.2e5 N would need about 3 mm of Dyneema, heavier
    # than the whole net's 0.21 kg: the paper's peak force cannot come from a net this light.
    # (Damping times: what zeta = 0.159 gave these stiffer lines, as for chen2019.)
    "chen2019-stiff": _CHEN2019.replace(
        diagonal_EA=5.2e5,
        riser_EA=1.88e5,
        dt=2.0e-5,
        diagonal_damping_time=2.47e-5,
        riser_damping_time=7.48e-5,
        name="chen2019-stiff",
    ),
    # The chen2019-v1 net with 6 knots a side: same size, masses, threads and bands, 8x fewer
    # degrees of freedom; for tests and quick experiments, not for numbers to publish.
    "chen2019-coarse": _CHEN2019.replace(n_knots=6, name="chen2019-coarse"),
}

#: The names of the presets, for ``get_preset``.
PRESETS: tuple[str, ...] = tuple(_PRESETS)

#: Upper bound of every entry of the design vector (in units of ``stiffness_unit``). The paper
#: gives no bounds; its optimum x* = [0.50, 2.29, 7.67, 7.80, 4.91] lies inside [0, 10]^5.
DESIGN_UPPER = 10.0


def get_preset(name: str) -> NetConfig:
    """The preset ``name`` as a frozen ``NetConfig``; ``.replace(**overrides)`` gives variants."""
    try:
        return _PRESETS[name]
    except (KeyError, TypeError):
        raise ConfigError(
            f"preset={name!r}: unknown preset; known presets: {', '.join(PRESETS)}"
        ) from None


def resolve_config(
    preset: str | NetConfig, overrides: Mapping[str, Any] | None = None
) -> NetConfig:
    """A preset name or config, with overrides applied."""
    cfg = preset if isinstance(preset, NetConfig) else get_preset(preset)
    return cfg.replace(**overrides) if overrides else cfg


def design_bounds(
    preset: str | NetConfig = "chen2019", **overrides: Any
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) of the design vector: stitch stiffness in units of ``stiffness_unit``."""
    cfg = resolve_config(preset, overrides)
    d = cfg.design_length
    return np.zeros(d), np.full(d, DESIGN_UPPER)
