"""The net as a graph: knots and pilot masses, thread segments, and where the bands sit.

The net is a square grid of ``n_knots`` x ``n_knots`` knots (paper: N_lambda = 10). Knot (i, j)
lies in row i and column j; it is stored at index ``i * n_knots + j``, and the four pilot
masses follow the knots. The o-xyz frame of the paper has ox pointing at a net corner, so the
grid is turned by 45 degrees: corner (0, 0) lies on -x, (0, n-1) on -y, (n-1, n-1) on +x and
(n-1, 0) on +y, and each pilot is launched outwards along its corner's axis.

Threads (paper section IV and Fig. 5):
    contour lines   the border of the grid
    inner lines     every other grid segment
    diagonal lines  ``diagonals="corner"``: the two corner-to-corner lines through the knots
                    (i, i) and (i, n-1-i), the lines that carry a pilot's pull straight into
                    the net; ``"cells"``: both diagonals of every mesh cell; ``"none"``.
                    We default to ``"corner"``: the paper names contour, inner and diagonal
                    lines as three families of one square net, and a diamond (45 degree) mesh
                    would leave no separate diagonal family.
    pilot risers    pilot mass to its corner knot

Thread mass is lumped into the end knots (section IV): each segment weighs its family's
linear density times its rest length (:mod:`tethernet_gym.lines`), half to each end knot.
Each segment's damping is its family's Kelvin-Voigt time times its stiffness, c = tau k.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tethernet_gym.config import NetConfig
from tethernet_gym.grid import (
    band_symmetry_classes,
    border_band_positions,
    diagonal_segments,
    grid_segments,
)
from tethernet_gym.lines import damping_times, linear_densities

CONTOUR, INNER, DIAGONAL, RISER = 0, 1, 2, 3
THREAD_KINDS = ("contour", "inner", "diagonal", "riser")


@dataclass(frozen=True, eq=False)
class NetTopology:
    """Arrays describing one net; built by :func:`build_topology`, shared read-only."""

    n_knots: int
    flat_positions: np.ndarray  # (n_nodes, 3) the unstretched, fully open net
    stowed_positions: np.ndarray  # (n_nodes, 3) at launch, before noise
    masses: np.ndarray  # (n_nodes,)
    lumped_length: np.ndarray  # (n_nodes,) half the rest length of every adjacent segment (m)
    element_nodes: np.ndarray  # (n_elements, 2) int64
    element_rest: np.ndarray  # (n_elements,)
    element_kind: np.ndarray  # (n_elements,) CONTOUR / INNER / DIAGONAL / RISER
    element_stiffness: np.ndarray  # (n_elements,) k = EA / l0
    element_damping: np.ndarray  # (n_elements,) c = tau k (Kelvin-Voigt)
    band_nodes: np.ndarray  # (n_bands, 2) int64
    band_segment_rest: np.ndarray  # (n_bands,) rest length of the segment beside the band
    band_class: np.ndarray  # (n_bands,) index into the design vector
    pilots: np.ndarray  # (4,) node indices, in cyclic order around the net
    corners: np.ndarray  # (4,) the corner knots the pilots are tied to, same order
    net_area: float  # S0 of eq. (12)

    @property
    def n_nodes(self) -> int:
        return self.masses.shape[0]

    @property
    def n_elements(self) -> int:
        return self.element_rest.shape[0]

    @property
    def n_bands(self) -> int:
        return self.band_nodes.shape[0]


#: The fields a net's topology (and its time-step bound) depends on; the rest of a config
#: (launch, environment, numerics, start noise) leaves the net as it is.
TOPOLOGY_FIELDS = (
    "n_knots",
    "side_length",
    "diagonals",
    "riser_length",
    "stowed_size",
    "launcher_radius",
    "pilot_mass",
    "net_mass",
    "thread_EA",
    "diagonal_EA",
    "riser_EA",
    "thread_damping_ratio",
    "band_layout",
    "thread_linear_density",
    "diagonal_linear_density",
    "riser_linear_density",
    "thread_damping_time",
    "diagonal_damping_time",
    "riser_damping_time",
)


def _grid_xy(n: int, spacing: float) -> np.ndarray:
    """Knot positions of a flat n x n grid turned so that its corners lie on the axes."""
    c = (n - 1) / 2.0
    i, j = np.divmod(np.arange(n * n), n)
    u = (j - c) * spacing
    v = (i - c) * spacing
    s = np.sqrt(0.5)
    return np.column_stack([(u + v) * s, (v - u) * s, np.zeros(n * n)])


def build_topology(cfg: NetConfig) -> NetTopology:
    """Knots, pilots, segments and bands of the net described by ``cfg``."""
    n = cfg.n_knots
    h = cfg.mesh_length
    n_net = n * n
    flat = _grid_xy(n, h)
    stowed = _grid_xy(n, cfg.stowed_size / (n - 1))

    corners = np.array([0, n - 1, n * n - 1, (n - 1) * n], dtype=np.int64)  # -x, -y, +x, +y
    pilots = np.arange(n_net, n_net + 4, dtype=np.int64)
    corner_dirs = flat[corners] / np.linalg.norm(flat[corners], axis=1, keepdims=True)
    flat_pilots = flat[corners] + corner_dirs * cfg.riser_length
    stowed_pilots = corner_dirs * cfg.launcher_radius

    grid, is_contour = grid_segments(n)
    diag = diagonal_segments(n, cfg.diagonals)
    risers = np.column_stack([corners, pilots])
    nodes = np.vstack([grid, diag, risers]).astype(np.int64)
    kind = np.concatenate(
        [
            np.where(is_contour, CONTOUR, INNER),
            np.full(len(diag), DIAGONAL),
            np.full(4, RISER),
        ]
    ).astype(np.int64)
    rest = np.concatenate(
        [
            np.full(len(grid), h),
            np.full(len(diag), h * np.sqrt(2.0)),
            np.full(4, cfg.riser_length),
        ]
    )
    family = np.where(kind == RISER, 2, np.where(kind == DIAGONAL, 1, 0))
    ea = np.array([cfg.thread_EA, cfg.diagonal_EA, cfg.riser_EA])[family]

    positions_flat = np.vstack([flat, flat_pilots])
    positions_stowed = np.vstack([stowed, stowed_pilots])

    masses = np.zeros(n_net + 4)
    line_density = np.array(linear_densities(cfg))[family]
    np.add.at(masses, nodes[:, 0], 0.5 * line_density * rest)
    np.add.at(masses, nodes[:, 1], 0.5 * line_density * rest)
    masses[pilots] += cfg.pilot_mass

    lumped = np.zeros(n_net + 4)
    np.add.at(lumped, nodes[:, 0], 0.5 * rest)
    np.add.at(lumped, nodes[:, 1], 0.5 * rest)

    stiffness = ea / rest
    damping = np.array(damping_times(cfg))[family] * stiffness

    if cfg.band_layout == "border":
        band_nodes, _ = border_band_positions(n)
        band_rest = np.full(len(band_nodes), h)
    else:
        band_nodes, band_rest = grid, np.full(len(grid), h)
    band_class = band_symmetry_classes(n, cfg.band_layout)

    return NetTopology(
        n_knots=n,
        flat_positions=positions_flat,
        stowed_positions=positions_stowed,
        masses=masses,
        lumped_length=lumped,
        element_nodes=nodes,
        element_rest=rest,
        element_kind=kind,
        element_stiffness=stiffness,
        element_damping=damping,
        band_nodes=band_nodes,
        band_segment_rest=band_rest,
        band_class=band_class,
        pilots=pilots,
        corners=corners,
        net_area=cfg.side_length**2,
    )


def net_topology(cfg: NetConfig) -> NetTopology:
    """The topology of ``cfg``'s net, built once per distinct net (seeds, launches, drag and
    gravity do not change it)."""
    return topology_for(topology_key(cfg))


@lru_cache(maxsize=256)
def topology_key(cfg: NetConfig) -> NetConfig:
    """``cfg`` with every field outside ``TOPOLOGY_FIELDS`` at its default: a cache key
    (itself cached: building and validating a NetConfig costs more than hashing one)."""
    return NetConfig(**{f: getattr(cfg, f) for f in TOPOLOGY_FIELDS})


@lru_cache(maxsize=32)
def topology_for(key: NetConfig) -> NetTopology:
    """The topology of a key of :func:`topology_key`, cached."""
    return build_topology(key)
