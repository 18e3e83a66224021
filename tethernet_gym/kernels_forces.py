"""Force laws of the net's elements (paper eqs. (4), (7)) and air drag, as inlined kernels.

thread segment   F = max(0, k (l - l0) + c dl/dt) while l > l0, else 0      (tension only)
stitch           f = max(0, Ks (L - l0k) + Cs dL/dt) while L > l0k and not broken
drag             F = -drag_factor |v| v, drag_factor = rho Cd A / 2 per node

Each function adds into a force array and returns the power its dampers dissipate (and, for
threads, the largest tension), so the caller can keep the energy ledger.

The damper's onset. A Kelvin-Voigt line that comes taut while stretching jumps from no force
to c dl/dt; velocity Verlet gives each evaluated force the impulse of a whole step (half
kick each side), so an onset that falls anywhere inside the step would get the step's
full impulse and the scheme would be first order (tests/test_integrator_order.py). With
``onset_dt`` the step of the evaluation, a line that is taut now but was slack one step
ago (l - l0 < dt dl/dt) has its damping force weighted by (l - l0) / (dt dl/dt) + 1/2: the
share of the evaluation's window [t - dt/2, t + dt/2] after the onset, plus the part of
the previous window the slack evaluation missed. The spring force starts at zero and
needs nothing. The weighted force is what the integrator applies (and books as damping);
the tension recorded (peaks, snapshots) is the line's own, k (l - l0) + c dl/dt.
``onset_dt`` = 0 turns the weighting off (bit for bit the unweighted law). A stitch's break
(its force drops to zero) is not located: the force is Ks lsmax + Cs dL/dt, a few newtons
against the threads' hundreds.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def stretch_rate(vel, i, j, dx, dy, dz, inv):
    """dl/dt of the line from node i to node j (separation d, inv = 1 / |d|): the relative
    velocity along the line."""
    return (
        dx * (vel[j, 0] - vel[i, 0]) + dy * (vel[j, 1] - vel[i, 1]) + dz * (vel[j, 2] - vel[i, 2])
    ) * inv


@njit(cache=True, error_model="numpy", inline="always")
def add_pair_force(force, i, j, s, dx, dy, dz):
    """A line's pull on its two nodes: s d on node i, -s d on node j (d = pos j - pos i; s is
    the tension over the length)."""
    force[i, 0] += s * dx
    force[i, 1] += s * dy
    force[i, 2] += s * dz
    force[j, 0] -= s * dx
    force[j, 1] -= s * dy
    force[j, 2] -= s * dz


@njit(cache=True, error_model="numpy", inline="always")
def onset_weight(excess, rate, onset_dt):
    """Weight of the damping force of a line ``excess`` = l - l0 > 0 past its rest length
    (module docstring): 1, or (l - l0) / (dt dl/dt) + 1/2 in the step it came taut."""
    reach = onset_dt * rate
    if excess < reach:
        return excess / reach + 0.5
    return 1.0


@njit(cache=True, error_model="numpy", inline="always")
def stitch_force(length, rate, rest, brk, stiff, damp, broken):
    """Force of one stitch and whether it breaks now; returns (force, elastic, breaks)."""
    if broken or length <= rest:
        return 0.0, 0.0, False
    if length >= brk:
        return 0.0, 0.5 * stiff * (length - rest) ** 2, True
    f = stiff * (length - rest) + damp * rate
    if f < 0.0:
        f = 0.0
    return f, 0.0, False


@njit(cache=True, error_model="numpy", inline="always")
def element_forces(pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, lo, hi, onset_dt):
    """Add the forces of thread segments lo..hi-1; returns (largest tension, damper power).

    A slack segment (l <= l0) costs one comparison: the square root and the division are only
    taken for taut ones, and l0^2 is compared with l^2 so that no root is needed to tell.
    """
    t_max = 0.0
    p_diss = 0.0
    for e in range(lo, hi):
        i = e_nodes[e, 0]
        j = e_nodes[e, 1]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        l2 = dx * dx + dy * dy + dz * dz
        r0 = e_rest[e]
        f = 0.0
        if l2 > r0 * r0:
            ln = math.sqrt(l2)
            inv = 1.0 / ln
            rate = stretch_rate(vel, i, j, dx, dy, dz, inv)
            elastic = e_k[e] * (ln - r0)
            damping = e_c[e] * rate
            f = max(elastic + damping, 0.0)
            # the impulse's force (module docstring); the tension recorded is the line's own
            weight = onset_weight(ln - r0, rate, onset_dt)
            applied = f if weight == 1.0 else max(elastic + damping * weight, 0.0)
            p_diss += (applied - elastic) * rate
            t_max = max(t_max, f)
            add_pair_force(force, i, j, applied * inv, dx, dy, dz)
        tension[e] = f
    return t_max, p_diss


@njit(cache=True, error_model="numpy", inline="always")
def band_forces(pos, vel, force, b_nodes, b_first, s_rest, s_break, s_k, s_c, s_broken, onset_dt):
    """Add the forces of every band (eq. (5)); returns (damper power, energy released by
    stitches breaking now, number of stiff stitches broken now)."""
    p_diss = 0.0
    released = 0.0
    n_new_broken = 0
    n_st = s_rest.shape[1]
    for b in range(b_nodes.shape[0]):
        k0 = b_first[b]
        if k0 >= n_st:
            continue  # every stitch broken, or the band has none that acts
        i = b_nodes[b, 0]
        j = b_nodes[b, 1]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        l2 = dx * dx + dy * dy + dz * dz
        if l2 <= s_rest[b, k0] * s_rest[b, k0]:
            continue  # shorter than the rest length of every stitch still there
        ln = math.sqrt(l2)
        inv = 1.0 / ln
        rate = stretch_rate(vel, i, j, dx, dy, dz, inv)
        fb = 0.0
        for k in range(k0, n_st):
            if ln <= s_rest[b, k]:
                break  # rest lengths ascend: this stitch and all after it are slack
            rest = s_rest[b, k]
            damp = s_c[b, k] * onset_weight(ln - rest, rate, onset_dt)
            f, e_rel, brk = stitch_force(
                ln, rate, rest, s_break[b, k], s_k[b, k], damp, s_broken[b, k]
            )
            if brk:
                s_broken[b, k] = True
                released += e_rel
                if s_k[b, k] > 0.0:
                    n_new_broken += 1
            elif f > 0.0:
                fb += f
                p_diss += (f - s_k[b, k] * (ln - s_rest[b, k])) * rate
        # stitches usually break in order: skip the broken ones from now on
        while k0 < n_st and s_broken[b, k0]:
            k0 += 1
        b_first[b] = k0
        if fb > 0.0:
            add_pair_force(force, i, j, fb * inv, dx, dy, dz)
    return p_diss, released, n_new_broken


@njit(cache=True, error_model="numpy", inline="always")
def drag_forces(vel, force, drag_factor):
    """Add quadratic drag at every node; returns its (negative) power."""
    p_drag = 0.0
    for i in range(vel.shape[0]):
        c = drag_factor[i]
        if c > 0.0:
            sp = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
            force[i, 0] -= c * sp * vel[i, 0]
            force[i, 1] -= c * sp * vel[i, 1]
            force[i, 2] -= c * sp * vel[i, 2]
            p_drag -= c * sp * sp * sp
    return p_drag


@njit(cache=True, error_model="numpy", inline="always")
def slow_forces(
    pos,
    vel,
    force,
    e_nodes,
    e_rest,
    e_k,
    e_c,
    tension,
    n_slow,
    b_nodes,
    b_first,
    s_rest,
    s_break,
    s_k,
    s_c,
    s_broken,
    drag_factor,
    has_drag,
    onset_dt,
):
    """Slow forces into ``force``: (peak tension, damper power, released, drag power, broken)."""
    for i in range(pos.shape[0]):
        force[i, 0] = 0.0
        force[i, 1] = 0.0
        force[i, 2] = 0.0
    t_peak, p_diss = element_forces(
        pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, 0, n_slow, onset_dt
    )
    p_band, released, n_brk = band_forces(
        pos, vel, force, b_nodes, b_first, s_rest, s_break, s_k, s_c, s_broken, onset_dt
    )
    p_drag = drag_forces(vel, force, drag_factor) if has_drag else 0.0
    return t_peak, p_diss + p_band, released, p_drag, n_brk


@njit(cache=True, error_model="numpy", inline="always")
def fast_forces(pos, vel, f_fast, fast_nodes, e_nodes, e_rest, e_k, e_c, tension, n_slow, onset_dt):
    for q in range(fast_nodes.shape[0]):
        i = fast_nodes[q]
        f_fast[i, 0] = 0.0
        f_fast[i, 1] = 0.0
        f_fast[i, 2] = 0.0
    return element_forces(
        pos, vel, f_fast, e_nodes, e_rest, e_k, e_c, tension, n_slow, e_rest.shape[0], onset_dt
    )
