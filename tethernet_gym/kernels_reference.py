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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def spring_steps_runs(pos, vel, inv_mass, e_nodes, e_rest, e_k, dt, steps):
    """``spring_steps`` for R runs of one net at once, the run index innermost: ``pos`` and
    ``vel`` are (n, 3, R), so each segment's index loads serve every run and the loops over
    runs are contiguous (LLVM can vectorise them). The layout issue 12's item 5 asks about,
    on the bare loop: ``studies/batch_layout.py`` times it against R calls of ``spring_steps``.

    A segment is skipped only when it is slack in every run; where some run has it taut, the
    force is applied branch-free (``max(l - l0, 0)``: zero for the slack runs), so each run's
    numbers are bit-identical to ``spring_steps`` on that run alone. Returns one checksum per
    run.
    """
    n, _, n_runs = pos.shape
    force = np.zeros((n, 3, n_runs))
    length2 = np.empty(n_runs)
    for _ in range(steps):
        for i in range(n):
            for c in range(3):
                for r in range(n_runs):
                    pos[i, c, r] += dt * vel[i, c, r]
                    force[i, c, r] = 0.0
        for e in range(e_rest.shape[0]):
            i = e_nodes[e, 0]
            j = e_nodes[e, 1]
            rest = e_rest[e]
            taut = False
            for r in range(n_runs):
                dx = pos[j, 0, r] - pos[i, 0, r]
                dy = pos[j, 1, r] - pos[i, 1, r]
                dz = pos[j, 2, r] - pos[i, 2, r]
                length2[r] = dx * dx + dy * dy + dz * dz
                taut |= length2[r] > rest * rest
            if not taut:
                continue
            for r in range(n_runs):
                dx = pos[j, 0, r] - pos[i, 0, r]
                dy = pos[j, 1, r] - pos[i, 1, r]
                dz = pos[j, 2, r] - pos[i, 2, r]
                ln = math.sqrt(length2[r])
                s = e_k[e] * max(ln - rest, 0.0) / ln
                force[i, 0, r] += s * dx
                force[i, 1, r] += s * dy
                force[i, 2, r] += s * dz
                force[j, 0, r] -= s * dx
                force[j, 1, r] -= s * dy
                force[j, 2, r] -= s * dz
        for i in range(n):
            for c in range(3):
                a = dt * inv_mass[i]
                for r in range(n_runs):
                    vel[i, c, r] += a * force[i, c, r]
    out = np.empty(n_runs)
    for r in range(n_runs):
        out[r] = pos[:, :, r].sum()
    return out
