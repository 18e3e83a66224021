"""Index arithmetic of the square grid of knots: segments, diagonals, border bands, symmetry.

Pure functions of the grid size n (knots on each contour line): knot (i, j) lies in row i and
column j and has index ``i * n + j``. They are kept apart from :mod:`tethernet_gym.topology`
so that the configuration can count the design vector's entries (eq. (13)) without building
a net.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np


def grid_segments(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Grid segments as (node pairs, is_contour)."""
    pairs, contour = [], []
    for i in range(n):
        for j in range(n - 1):
            pairs.append((i * n + j, i * n + j + 1))  # along a row
            contour.append(i in (0, n - 1))
            pairs.append((j * n + i, (j + 1) * n + i))  # along a column
            contour.append(i in (0, n - 1))
    return np.asarray(pairs, dtype=np.int64), np.asarray(contour, dtype=bool)


def diagonal_segments(n: int, layout: str) -> np.ndarray:
    """Node pairs of the diagonal lines: ``"corner"``, ``"cells"`` or ``"none"``."""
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
    pairs, _ = grid_segments(n)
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


def band_symmetry_classes(n: int, band_layout: str) -> np.ndarray:
    """Design-vector index of every band (the symmetry reduction of eq. (13))."""
    if band_layout == "border":
        _, pos = border_band_positions(n)
        return np.minimum(pos, n - pos) - 1
    orbits, _ = _segment_orbits(n)
    return np.asarray(orbits, dtype=np.int64)
