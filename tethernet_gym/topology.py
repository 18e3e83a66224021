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

Thread mass is lumped into the end knots (section IV): ``net_mass`` is spread over all
segments, risers included, in proportion to their rest length.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tethernet_gym.config import NetConfig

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
    element_damping: np.ndarray  # (n_elements,) c = 2 zeta sqrt(k mu)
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
    "n_knots", "side_length", "diagonals", "riser_length", "stowed_size", "launcher_radius",
    "pilot_mass", "net_mass", "thread_EA", "diagonal_EA", "riser_EA", "thread_damping_ratio",
    "band_layout",
)


def _grid_xy(n: int, spacing: float) -> np.ndarray:
    """Knot positions of a flat n x n grid turned so that its corners lie on the axes."""
    c = (n - 1) / 2.0
    i, j = np.divmod(np.arange(n * n), n)
    u = (j - c) * spacing
    v = (i - c) * spacing
    s = np.sqrt(0.5)
    return np.column_stack([(u + v) * s, (v - u) * s, np.zeros(n * n)])


def _grid_segments(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Grid segments as (node pairs, is_contour)."""
    pairs, contour = [], []
    for i in range(n):
        for j in range(n - 1):
            pairs.append((i * n + j, i * n + j + 1))  # along a row
            contour.append(i in (0, n - 1))
            pairs.append((j * n + i, (j + 1) * n + i))  # along a column
            contour.append(i in (0, n - 1))
    return np.asarray(pairs, dtype=np.int64), np.asarray(contour, dtype=bool)


def _diagonal_segments(n: int, layout: str) -> np.ndarray:
    if layout == "none" or n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    if layout == "corner":
        main = [(i * n + i, (i + 1) * n + i + 1) for i in range(n - 1)]
        anti = [(i * n + (n - 1 - i), (i + 1) * n + (n - 2 - i)) for i in range(n - 1)]
        return np.asarray(main + anti, dtype=np.int64)
    cells = []
    for i in range(n - 1):
        for j in range(n - 1):
            cells.append((i * n + j, (i + 1) * n + j + 1))
            cells.append((i * n + j + 1, (i + 1) * n + j))
    return np.asarray(cells, dtype=np.int64)


def _square_symmetries(n: int) -> list:
    """The 8 symmetries of the square grid (dihedral group D4) acting on (i, j)."""
    m = n - 1
    return [
        lambda i, j: (i, j),
        lambda i, j: (j, m - i),
        lambda i, j: (m - i, m - j),
        lambda i, j: (m - j, i),
        lambda i, j: (i, m - j),
        lambda i, j: (m - i, j),
        lambda i, j: (j, i),
        lambda i, j: (m - j, m - i),
    ]


@lru_cache(maxsize=64)
def _segment_orbits(n: int) -> tuple[tuple[int, ...], int]:
    """For each grid segment, the index of its orbit under D4 (orbits ordered from the border)."""
    pairs, _ = _grid_segments(n)
    syms = _square_symmetries(n)
    keys = []
    for a, b in pairs:
        ia, ja = divmod(int(a), n)
        ib, jb = divmod(int(b), n)
        images = []
        for s in syms:
            pa, pb = s(ia, ja), s(ib, jb)
            images.append(tuple(sorted((pa, pb))))
        keys.append(min(images))

    def border_distance(key):
        (ia, ja), (ib, jb) = key
        return min(ia, ja, ib, jb, n - 1 - ia, n - 1 - ja, n - 1 - ib, n - 1 - jb)

    ordered = sorted(set(keys), key=lambda k: (border_distance(k), k))
    index = {k: r for r, k in enumerate(ordered)}
    return tuple(index[k] for k in keys), len(ordered)


def border_band_positions(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Bands of the border layout: node pairs and position i = 1..n-1 along their side.

    Each side is walked from one corner to the next; the band between the side's knots s and
    s+1 has position i = s + 1, so that the paper's symmetry psi_i = psi_(N_lambda - i) of
    eq. (13) is ``class = min(i, n - i) - 1``.
    """
    sides = [
        [0 * n + j for j in range(n)],  # row 0
        [i * n + (n - 1) for i in range(n)],  # column n-1
        [(n - 1) * n + (n - 1 - j) for j in range(n)],  # row n-1, reversed
        [(n - 1 - i) * n for i in range(n)],  # column 0, reversed
    ]
    pairs, positions = [], []
    for side in sides:
        for s in range(n - 1):
            pairs.append((side[s], side[s + 1]))
            positions.append(s + 1)
    return np.asarray(pairs, dtype=np.int64), np.asarray(positions, dtype=np.int64)


def band_symmetry_classes(cfg: NetConfig) -> np.ndarray:
    """Design-vector index of every band (the symmetry reduction of eq. (13))."""
    n = cfg.n_knots
    if cfg.band_layout == "border":
        _, pos = border_band_positions(n)
        return np.minimum(pos, n - pos) - 1
    orbits, _ = _segment_orbits(n)
    return np.asarray(orbits, dtype=np.int64)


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

    grid, is_contour = _grid_segments(n)
    diag = _diagonal_segments(n, cfg.diagonals)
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
    ea = np.select(
        [kind == RISER, kind == DIAGONAL], [cfg.riser_EA, cfg.diagonal_EA], cfg.thread_EA
    )

    positions_flat = np.vstack([flat, flat_pilots])
    positions_stowed = np.vstack([stowed, stowed_pilots])

    masses = np.zeros(n_net + 4)
    line_density = cfg.net_mass / rest.sum()
    np.add.at(masses, nodes[:, 0], 0.5 * line_density * rest)
    np.add.at(masses, nodes[:, 1], 0.5 * line_density * rest)
    masses[pilots] += cfg.pilot_mass

    lumped = np.zeros(n_net + 4)
    np.add.at(lumped, nodes[:, 0], 0.5 * rest)
    np.add.at(lumped, nodes[:, 1], 0.5 * rest)

    stiffness = ea / rest
    mi, mj = masses[nodes[:, 0]], masses[nodes[:, 1]]
    damping = 2.0 * cfg.thread_damping_ratio * np.sqrt(stiffness * mi * mj / (mi + mj))

    if cfg.band_layout == "border":
        band_nodes, _ = border_band_positions(n)
        band_rest = np.full(len(band_nodes), h)
    else:
        band_nodes, band_rest = grid, np.full(len(grid), h)
    band_class = band_symmetry_classes(cfg)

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
