"""What the kernels measure on the net's state: areas, distances, the field and energies.

External field (eq. (8)): a = T r + g, T the tidal matrix of the launcher's free-falling frame
linearised in |r| / |R| (about 3e-6 here), g a uniform acceleration (a ground test).
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def field(pos, field_matrix, field_accel, a_field):
    """Acceleration of the external field at every node: T r + g."""
    for i in range(pos.shape[0]):
        for a in range(3):
            a_field[i, a] = (
                field_accel[a]
                + field_matrix[a, 0] * pos[i, 0]
                + field_matrix[a, 1] * pos[i, 1]
                + field_matrix[a, 2] * pos[i, 2]
            )


@njit(cache=True, error_model="numpy", inline="always")
def field_work(pos, pos_ref, a_field, mass):
    """Work of a field held constant while the nodes moved from ``pos_ref`` to ``pos``."""
    w = 0.0
    for i in range(pos.shape[0]):
        w += mass[i] * (
            a_field[i, 0] * (pos[i, 0] - pos_ref[i, 0])
            + a_field[i, 1] * (pos[i, 1] - pos_ref[i, 1])
            + a_field[i, 2] * (pos[i, 2] - pos_ref[i, 2])
        )
    return w


@njit(cache=True, error_model="numpy", inline="always")
def expanded_area(pos, nodes):
    """Area of the polygon through ``nodes`` in order, projected on the xy plane (shoelace)."""
    a = 0.0
    n = nodes.shape[0]
    for q in range(n):
        p = nodes[q]
        r = nodes[(q + 1) % n]
        a += pos[p, 0] * pos[r, 1] - pos[r, 0] * pos[p, 1]
    return 0.5 * abs(a)


@njit(cache=True, error_model="numpy", inline="always")
def forward_distance(pos, weight):
    """z of the centre of mass of the nodes that ``weight`` (m_i / their total mass) selects."""
    s = 0.0
    for i in range(pos.shape[0]):
        s += weight[i] * pos[i, 2]
    return s


@njit(cache=True, error_model="numpy", inline="always")
def elastic_energy(pos, e_nodes, e_rest, e_k, b_nodes, s_rest, s_k, s_broken):
    """Elastic energy of every taut thread and every taut unbroken stitch."""
    energy = 0.0
    for e in range(e_rest.shape[0]):
        i = e_nodes[e, 0]
        j = e_nodes[e, 1]
        ln = math.sqrt(
            (pos[j, 0] - pos[i, 0]) ** 2
            + (pos[j, 1] - pos[i, 1]) ** 2
            + (pos[j, 2] - pos[i, 2]) ** 2
        )
        if ln > e_rest[e]:
            energy += 0.5 * e_k[e] * (ln - e_rest[e]) ** 2
    for b in range(b_nodes.shape[0]):
        i = b_nodes[b, 0]
        j = b_nodes[b, 1]
        ln = math.sqrt(
            (pos[j, 0] - pos[i, 0]) ** 2
            + (pos[j, 1] - pos[i, 1]) ** 2
            + (pos[j, 2] - pos[i, 2]) ** 2
        )
        for k in range(s_rest.shape[1]):
            if not s_broken[b, k] and ln > s_rest[b, k]:
                energy += 0.5 * s_k[b, k] * (ln - s_rest[b, k]) ** 2
    return energy


@njit(cache=True, error_model="numpy", inline="always")
def pilot_velocities(pos, vel, pilots):
    """Mean over the pilots of (xy speed, z velocity, radial xy velocity outwards)."""
    vxy = 0.0
    vz = 0.0
    vr = 0.0
    for q in range(pilots.shape[0]):
        p = pilots[q]
        vxy += math.sqrt(vel[p, 0] ** 2 + vel[p, 1] ** 2)
        vz += vel[p, 2]
        rxy = math.sqrt(pos[p, 0] ** 2 + pos[p, 1] ** 2)
        if rxy > 0.0:
            vr += (pos[p, 0] * vel[p, 0] + pos[p, 1] * vel[p, 1]) / rxy
    npil = pilots.shape[0]
    return vxy / npil, vz / npil, vr / npil
