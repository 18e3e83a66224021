"""A bare reference loop for speed measurements: the machine's speed on the same net.

``spring_steps`` advances a net of tension-only springs (no damping, bands, field, metrics or
records) with plain velocity Verlet. ``studies/sim_speed.py`` times it beside the real
kernel in the same run, so that the kernel's cost is quoted as a ratio to it, which a shared
and noisy machine moves far less than a wall time. It is a yardstick, not an oracle (no
test checks the kernel's numbers against it), so it applies a line's pull by the kernel's own
``add_pair_force``: the same inlined code costs the same in both.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tethernet_gym.kernels_forces import add_pair_force


@njit(cache=True)
def spring_steps(pos, vel, inv_mass, e_nodes, e_rest, e_k, dt, steps):
    """``steps`` velocity-Verlet steps of springs ``e_nodes`` in place; returns a checksum."""
    n = pos.shape[0]
    force = np.zeros((n, 3))
    for _ in range(steps):
        for i in range(n):
            for c in range(3):
                pos[i, c] += dt * vel[i, c]
                force[i, c] = 0.0
        for e in range(e_rest.shape[0]):
            i = e_nodes[e, 0]
            j = e_nodes[e, 1]
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            dz = pos[j, 2] - pos[i, 2]
            ln = math.sqrt(dx * dx + dy * dy + dz * dz)
            if ln > e_rest[e]:
                add_pair_force(force, i, j, e_k[e] * (ln - e_rest[e]) / ln, dx, dy, dz)
        for i in range(n):
            for c in range(3):
                vel[i, c] += dt * inv_mass[i] * force[i, c]
    return pos.sum()
