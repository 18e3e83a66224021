"""The numba kernels: pure functions of arrays, and the only module that knows numba exists.

Three compiled entry points, kept few because a clean clone compiles them once (``cache=True``):

``run_deployment``  one deployment, the whole time loop compiled;
``run_batch``       many deployments of one net in parallel (``prange``), each by calling
                    ``run_deployment``, so a design gives the same bits alone or in a batch;
``band_force_series`` a band pulled along a prescribed length history (the tensile test),
                    through the same stitch law as the net.

Integrator: velocity Verlet (kick-drift-kick), stored in its leapfrog form: the velocity
array holds v(n + 1/2), the two half kicks between drifts are one kick of dt, and v(n) =
v(n + 1/2) - dt/2 a(n) is rebuilt only where it is reported. Thread and stitch damping are
evaluated with the half-step velocity, the usual first-order treatment of velocity-dependent
forces; with damping off the scheme is symplectic and second order, so the energy of an
undamped net does not drift. No ``fastmath``: floating-point results must not depend on how
LLVM vectorises or inlines, which keeps runs bit-reproducible.

Force laws (paper eqs. (4), (7), (8)):
  thread segment   F = max(0, k (l - l0) + c dl/dt) while l > l0, else 0      (tension only)
  stitch           f = max(0, Ks (L - l0k) + Cs dL/dt) while L > l0k and not broken
  tidal gravity    a = T r, T = (mu / R^3) (3 R_hat R_hat^T - I): eq. (8) less the launcher's
                   own free fall, linearised in |r| / |R| (about 3e-6 here, exact enough for
                   an acceleration that is itself about 1e-6 m/s^2)
  uniform          a = g (a ground test)
  drag             F = -drag_factor |v| v, drag_factor = rho Cd A / 2 per node

The external field (tidal plus uniform) is smooth in space and, on orbit, a millionth of a g:
it is evaluated at the start of every sampling interval and held for that interval, folded
into the velocity kicks, which saves a quarter of the step time. Its work is then exactly
m a . (change of position) per interval. Uniform gravity is exact either way. Drag depends on
the velocity and is evaluated every step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# --- layout of the scalar parameter vector ------------------------------------------------
P_DT = 0
P_MAX_STEPS = 1
P_SAMPLE_EVERY = 2
P_SNAPSHOT_EVERY = 3
P_NET_AREA = 4
P_W_OPEN = 5
P_W_END = 6
P_W_ARM = 7
P_SPEED_LIMIT = 8
P_HAS_DRAG = 9
P_HAS_FIELD = 10
P_FIELD_EVERY = 11
N_PARAMS = 12

# --- columns of the sampled time series ---------------------------------------------------
C_T = 0
C_DISTANCE = 1
C_W = 2
C_MAX_TENSION = 3  # peak thread tension since the previous sample
C_PILOT_VXY = 4
C_PILOT_VZ = 5
C_PILOT_VR = 6  # radial (outwards) component of the pilots' xy velocity
C_KINETIC = 7
C_ELASTIC = 8
C_DISSIPATED = 9
C_RELEASED = 10  # elastic energy of stitches at the moment they broke
C_EXTERNAL_WORK = 11
C_BROKEN = 12  # fraction of stitches broken
N_COLUMNS = 13

# --- summary of one run -------------------------------------------------------------------
S_OPEN_DISTANCE = 0  # d_a
S_CLOSE_DISTANCE = 1  # d_b
S_OPEN_TIME = 2
S_CLOSE_TIME = 3
S_OPENED = 4
S_CLOSED = 5
S_W_MAX = 6
S_W_MAX_DISTANCE = 7
S_MAX_TENSION = 8
S_MAX_TENSION_DISTANCE = 9
S_MAX_TENSION_TIME = 10
S_T_END = 11
S_STEPS = 12
S_END_CODE = 13
S_N_SAMPLES = 14
S_N_SNAPSHOTS = 15
S_DISTANCE_END = 16
N_SUMMARY = 17

END_RUNNING = 0
END_W_BELOW = 1
END_T_MAX = 2
END_DIVERGED = 3


@njit(cache=True, inline="always")
def _stitch_force(length, rate, rest, brk, stiff, damp, broken):
    """Force of one stitch and whether it breaks now; returns (force, elastic, breaks)."""
    if broken or length <= rest:
        return 0.0, 0.0, False
    if length >= brk:
        return 0.0, 0.5 * stiff * (length - rest) ** 2, True
    f = stiff * (length - rest) + damp * rate
    if f < 0.0:
        f = 0.0
    return f, 0.0, False


@njit(cache=True, inline="always")
def _pull_together(force, i, j, scale, dx, dy, dz):
    """Equal and opposite forces along (dx, dy, dz), the vector from node i to node j."""
    force[i, 0] += scale * dx
    force[i, 1] += scale * dy
    force[i, 2] += scale * dz
    force[j, 0] -= scale * dx
    force[j, 1] -= scale * dy
    force[j, 2] -= scale * dz


@njit(cache=True, inline="always")
def _forces(pos, vel, force, e_nodes, e_rest, e_k, e_c, tension,
            b_nodes, b_first, s_rest, s_break, s_k, s_c, s_broken, drag_factor, has_drag):
    """Fill ``force`` with the thread, stitch and drag forces.

    Returns (largest thread tension, dissipation power, energy released by stitches breaking
    now, drag power, number of stitches broken now).
    """
    n = pos.shape[0]
    for i in range(n):
        force[i, 0] = 0.0
        force[i, 1] = 0.0
        force[i, 2] = 0.0
    t_max = 0.0
    p_diss = 0.0
    released = 0.0
    n_new_broken = 0
    for e in range(e_rest.shape[0]):
        i = e_nodes[e, 0]
        j = e_nodes[e, 1]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        dz = pos[j, 2] - pos[i, 2]
        l2 = dx * dx + dy * dy + dz * dz
        r0 = e_rest[e]
        if l2 <= r0 * r0:
            tension[e] = 0.0
            continue
        ln = math.sqrt(l2)
        inv = 1.0 / ln
        rate = (dx * (vel[j, 0] - vel[i, 0]) + dy * (vel[j, 1] - vel[i, 1])
                + dz * (vel[j, 2] - vel[i, 2])) * inv
        elastic = e_k[e] * (ln - r0)
        f = elastic + e_c[e] * rate
        if f < 0.0:
            f = 0.0
        p_diss += (f - elastic) * rate
        tension[e] = f
        if f > t_max:
            t_max = f
        _pull_together(force, i, j, f * inv, dx, dy, dz)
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
        rate = (dx * (vel[j, 0] - vel[i, 0]) + dy * (vel[j, 1] - vel[i, 1])
                + dz * (vel[j, 2] - vel[i, 2])) * inv
        fb = 0.0
        for k in range(k0, n_st):
            if ln <= s_rest[b, k]:
                break  # rest lengths ascend: this stitch and all after it are slack
            f, e_rel, brk = _stitch_force(ln, rate, s_rest[b, k], s_break[b, k],
                                          s_k[b, k], s_c[b, k], s_broken[b, k])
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
            _pull_together(force, i, j, fb * inv, dx, dy, dz)
    p_drag = 0.0
    if has_drag:
        for i in range(n):
            c = drag_factor[i]
            if c > 0.0:
                sp = math.sqrt(vel[i, 0] ** 2 + vel[i, 1] ** 2 + vel[i, 2] ** 2)
                force[i, 0] -= c * sp * vel[i, 0]
                force[i, 1] -= c * sp * vel[i, 1]
                force[i, 2] -= c * sp * vel[i, 2]
                p_drag -= c * sp * sp * sp
    return t_max, p_diss, released, p_drag, n_new_broken


@njit(cache=True, inline="always")
def _field(pos, field_matrix, field_accel, a_field):
    """Acceleration of the external field at every node: T r + g."""
    for i in range(pos.shape[0]):
        for a in range(3):
            a_field[i, a] = (field_accel[a] + field_matrix[a, 0] * pos[i, 0]
                             + field_matrix[a, 1] * pos[i, 1] + field_matrix[a, 2] * pos[i, 2])


@njit(cache=True, inline="always")
def _field_work(pos, pos_ref, a_field, mass):
    """Work of a field held constant while the nodes moved from ``pos_ref`` to ``pos``."""
    w = 0.0
    for i in range(pos.shape[0]):
        w += mass[i] * (a_field[i, 0] * (pos[i, 0] - pos_ref[i, 0])
                        + a_field[i, 1] * (pos[i, 1] - pos_ref[i, 1])
                        + a_field[i, 2] * (pos[i, 2] - pos_ref[i, 2]))
    return w


@njit(cache=True, inline="always")
def _expanded_area(pos, pilots):
    """Area of the polygon through the pilot masses, projected on the xy plane (shoelace)."""
    a = 0.0
    n = pilots.shape[0]
    for q in range(n):
        p = pilots[q]
        r = pilots[(q + 1) % n]
        a += pos[p, 0] * pos[r, 1] - pos[r, 0] * pos[p, 1]
    return 0.5 * abs(a)


@njit(cache=True, inline="always")
def _forward_distance(pos, weight):
    """z of the centre of mass of the nodes that ``weight`` (m_i / their total mass) selects."""
    s = 0.0
    for i in range(pos.shape[0]):
        s += weight[i] * pos[i, 2]
    return s


@njit(cache=True)
def run_deployment(pos, vel, mass, drag_factor, e_nodes, e_rest, e_k, e_c,
                   b_nodes, s_rest, s_break, s_k, s_c, pilots, dist_weight, params,
                   field_matrix, field_accel, samples, snap_pos, snap_tension, snap_broken,
                   summary):
    """Integrate one deployment from (pos, vel) in place; fill samples, snapshots, summary.

    ``s_rest``, ``s_break``, ``s_k``, ``s_c`` are (n_bands, N_xi) arrays of every stitch's
    rest length, break length, stiffness and damping; each band's rest lengths ascend.
    ``samples`` has ``N_COLUMNS`` columns and room for ``P_MAX_STEPS / P_SAMPLE_EVERY + 2``
    rows; the snapshot arrays may have zero rows.
    """
    n = pos.shape[0]
    n_el = e_rest.shape[0]
    n_b = b_nodes.shape[0]
    n_st = s_rest.shape[1]
    dt = params[P_DT]
    max_steps = int(params[P_MAX_STEPS])
    sample_every = int(params[P_SAMPLE_EVERY])
    snapshot_every = int(params[P_SNAPSHOT_EVERY])
    field_every = int(params[P_FIELD_EVERY])
    net_area = params[P_NET_AREA]
    w_open = params[P_W_OPEN]
    w_end = params[P_W_END]
    w_arm = params[P_W_ARM]
    speed_limit2 = params[P_SPEED_LIMIT] ** 2
    has_drag = params[P_HAS_DRAG] > 0.0
    has_field = params[P_HAS_FIELD] > 0.0

    inv_mass = np.empty(n)
    for i in range(n):
        inv_mass[i] = 1.0 / mass[i]
    force = np.zeros((n, 3))
    tension = np.zeros(n_el)
    s_broken = np.zeros((n_b, n_st), dtype=np.bool_)
    # index of each band's first unbroken stitch; a band whose stitches have neither
    # stiffness nor damping exerts nothing and starts as if all were broken
    b_first = np.zeros(n_b, dtype=np.int64)
    total_stitches = 0
    for b in range(n_b):
        acts = False
        for k in range(n_st):
            if s_k[b, k] != 0.0 or s_c[b, k] != 0.0:
                acts = True
            if s_k[b, k] > 0.0:
                total_stitches += 1
        if not acts:
            b_first[b] = n_st
    total_stitches = max(total_stitches, 1)
    a_field = np.zeros((n, 3))
    v_now = vel.copy()
    pos_ref = pos.copy()
    if has_field:
        _field(pos, field_matrix, field_accel, a_field)

    t_peak, p_diss, released, p_drag, n_brk = _forces(
        pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, b_nodes, b_first, s_rest,
        s_break, s_k, s_c, s_broken, drag_factor, has_drag)
    dissipated = 0.0
    released_total = released
    field_work = 0.0
    drag_work = 0.0
    n_broken = n_brk

    w = _expanded_area(pos, pilots) / net_area
    dist = _forward_distance(pos, dist_weight)
    d_prev = dist
    opened = False
    closed = False
    armed = w > w_arm
    d_open = 0.0
    d_close = 0.0
    t_open = 0.0
    t_close = 0.0
    w_max = w
    w_max_dist = dist
    max_tension = t_peak
    max_tension_dist = dist
    max_tension_time = 0.0
    interval_tension = t_peak
    end_code = END_RUNNING
    n_samples = 0
    n_snaps = 0
    step = 0
    t = 0.0

    # leapfrog form: vel holds v(n + 1/2); the first half kick
    h = 0.5 * dt
    for i in range(n):
        a = h * inv_mass[i]
        vel[i, 0] += a * force[i, 0] + h * a_field[i, 0]
        vel[i, 1] += a * force[i, 1] + h * a_field[i, 1]
        vel[i, 2] += a * force[i, 2] + h * a_field[i, 2]

    while True:
        # -- v(n) for reports and the divergence check: v(n + 1/2) less half a kick --------
        record_sample = step % sample_every == 0 or end_code != END_RUNNING
        if record_sample or step % 64 == 0:
            ke = 0.0
            v2max = 0.0
            for i in range(n):
                a = h * inv_mass[i]
                for c in range(3):
                    v_now[i, c] = vel[i, c] - a * force[i, c] - h * a_field[i, c]
                v2 = v_now[i, 0] ** 2 + v_now[i, 1] ** 2 + v_now[i, 2] ** 2
                ke += 0.5 * mass[i] * v2
                if v2 > v2max:
                    v2max = v2
            if end_code == END_RUNNING and not (math.isfinite(ke) and v2max <= speed_limit2):
                end_code = END_DIVERGED
                record_sample = True
        # -- record (at step 0, every sample_every steps, and at the end) -----------------
        if record_sample and n_samples < samples.shape[0]:
            elastic = 0.0
            for e in range(n_el):
                i = e_nodes[e, 0]
                j = e_nodes[e, 1]
                ln = math.sqrt((pos[j, 0] - pos[i, 0]) ** 2 + (pos[j, 1] - pos[i, 1]) ** 2
                               + (pos[j, 2] - pos[i, 2]) ** 2)
                if ln > e_rest[e]:
                    elastic += 0.5 * e_k[e] * (ln - e_rest[e]) ** 2
            for b in range(n_b):
                i = b_nodes[b, 0]
                j = b_nodes[b, 1]
                ln = math.sqrt((pos[j, 0] - pos[i, 0]) ** 2 + (pos[j, 1] - pos[i, 1]) ** 2
                               + (pos[j, 2] - pos[i, 2]) ** 2)
                for k in range(n_st):
                    if not s_broken[b, k] and ln > s_rest[b, k]:
                        elastic += 0.5 * s_k[b, k] * (ln - s_rest[b, k]) ** 2
            vxy = 0.0
            vz = 0.0
            vr = 0.0
            for q in range(pilots.shape[0]):
                p = pilots[q]
                vxy += math.sqrt(v_now[p, 0] ** 2 + v_now[p, 1] ** 2)
                vz += v_now[p, 2]
                rxy = math.sqrt(pos[p, 0] ** 2 + pos[p, 1] ** 2)
                if rxy > 0.0:
                    vr += (pos[p, 0] * v_now[p, 0] + pos[p, 1] * v_now[p, 1]) / rxy
            npil = pilots.shape[0]
            row = samples[n_samples]
            row[C_T] = t
            row[C_DISTANCE] = _forward_distance(pos, dist_weight)
            row[C_W] = w
            row[C_MAX_TENSION] = interval_tension
            row[C_PILOT_VXY] = vxy / npil
            row[C_PILOT_VZ] = vz / npil
            row[C_PILOT_VR] = vr / npil
            row[C_KINETIC] = ke
            row[C_ELASTIC] = elastic
            row[C_DISSIPATED] = dissipated
            row[C_RELEASED] = released_total
            row[C_EXTERNAL_WORK] = field_work + _field_work(pos, pos_ref, a_field, mass) + drag_work
            row[C_BROKEN] = n_broken / total_stitches
            n_samples += 1
            interval_tension = 0.0
        if snapshot_every > 0 and (step % snapshot_every == 0 or end_code != END_RUNNING):
            if n_snaps < snap_pos.shape[0]:
                for i in range(n):
                    snap_pos[n_snaps, i, 0] = pos[i, 0]
                    snap_pos[n_snaps, i, 1] = pos[i, 1]
                    snap_pos[n_snaps, i, 2] = pos[i, 2]
                for e in range(n_el):
                    snap_tension[n_snaps, e] = tension[e]
                for b in range(n_b):
                    c = 0
                    for k in range(n_st):
                        if s_broken[b, k]:
                            c += 1
                    snap_broken[n_snaps, b] = c
                n_snaps += 1
        if end_code != END_RUNNING:
            break
        if step >= max_steps:
            end_code = END_T_MAX
            continue
        # -- the field: held over an interval, its work booked when it is re-evaluated ----
        if has_field and step > 0 and step % field_every == 0:
            field_work += _field_work(pos, pos_ref, a_field, mass)
            for i in range(n):
                pos_ref[i, 0] = pos[i, 0]
                pos_ref[i, 1] = pos[i, 1]
                pos_ref[i, 2] = pos[i, 2]
            _field(pos, field_matrix, field_accel, a_field)

        # -- one leapfrog step: drift with v(n + 1/2), forces at n + 1, kick to n + 3/2 -----
        for i in range(n):
            pos[i, 0] += dt * vel[i, 0]
            pos[i, 1] += dt * vel[i, 1]
            pos[i, 2] += dt * vel[i, 2]
        p_diss_old = p_diss
        p_drag_old = p_drag
        t_peak, p_diss, released, p_drag, n_brk = _forces(
            pos, vel, force, e_nodes, e_rest, e_k, e_c, tension, b_nodes, b_first, s_rest,
            s_break, s_k, s_c, s_broken, drag_factor, has_drag)
        step += 1
        t = step * dt
        dissipated += 0.5 * (p_diss_old + p_diss) * dt
        drag_work += 0.5 * (p_drag_old + p_drag) * dt
        released_total += released
        n_broken += n_brk

        # -- metrics that need every step (vel still holds the drift velocity) ------------
        w_prev = w
        w = _expanded_area(pos, pilots) / net_area
        if t_peak > interval_tension:
            interval_tension = t_peak
        if t_peak > max_tension:
            max_tension = t_peak
            max_tension_dist = _forward_distance(pos, dist_weight)
            max_tension_time = t
        if w > w_max:
            w_max = w
            w_max_dist = _forward_distance(pos, dist_weight)
        crossing_up = not opened and w_prev < w_open <= w
        crossing_down = opened and not closed and w_prev >= w_open > w
        if crossing_up or crossing_down:
            dist = _forward_distance(pos, dist_weight)
            d_prev = dist - dt * _forward_distance(vel, dist_weight)
            if crossing_up:
                opened = True
                frac = (w_open - w_prev) / (w - w_prev)
                d_open = d_prev + frac * (dist - d_prev)
                t_open = t - dt + frac * dt
            else:
                closed = True
                frac = (w_prev - w_open) / (w_prev - w)
                d_close = d_prev + frac * (dist - d_prev)
                t_close = t - dt + frac * dt
        if w > w_arm:
            armed = True
        if armed and w < w_end:
            end_code = END_W_BELOW

        for i in range(n):
            a = dt * inv_mass[i]
            vel[i, 0] += a * force[i, 0] + dt * a_field[i, 0]
            vel[i, 1] += a * force[i, 1] + dt * a_field[i, 1]
            vel[i, 2] += a * force[i, 2] + dt * a_field[i, 2]

    # hand back v(n), not v(n + 1/2)
    for i in range(n):
        for c in range(3):
            vel[i, c] = v_now[i, c]
    if has_field:
        field_work += _field_work(pos, pos_ref, a_field, mass)
    dist = _forward_distance(pos, dist_weight)

    summary[S_OPEN_DISTANCE] = d_open
    summary[S_CLOSE_DISTANCE] = d_close
    summary[S_OPEN_TIME] = t_open
    summary[S_CLOSE_TIME] = t_close
    summary[S_OPENED] = 1.0 if opened else 0.0
    summary[S_CLOSED] = 1.0 if closed else 0.0
    summary[S_W_MAX] = w_max
    summary[S_W_MAX_DISTANCE] = w_max_dist
    summary[S_MAX_TENSION] = max_tension
    summary[S_MAX_TENSION_DISTANCE] = max_tension_dist
    summary[S_MAX_TENSION_TIME] = max_tension_time
    summary[S_T_END] = t
    summary[S_STEPS] = step
    summary[S_END_CODE] = end_code
    summary[S_N_SAMPLES] = n_samples
    summary[S_N_SNAPSHOTS] = n_snaps
    summary[S_DISTANCE_END] = dist


@njit(cache=True, parallel=True)
def run_batch(pos, vel, mass, drag_factor, e_nodes, e_rest, e_k, e_c,
              b_nodes, s_rest, s_break, s_k, s_c, pilots, dist_weight, params,
              field_matrix, field_accel, samples, snap_pos, snap_tension, snap_broken, summary):
    """``run_deployment`` for every run r of a batch; arrays indexed by run on axis 0.

    Runs share the net (masses, threads, bands' node pairs) and differ in their initial
    state, stitch properties, drag, external field and parameters.
    """
    for r in prange(pos.shape[0]):
        run_deployment(pos[r], vel[r], mass, drag_factor[r], e_nodes, e_rest, e_k, e_c,
                       b_nodes, s_rest[r], s_break[r], s_k[r], s_c[r], pilots, dist_weight,
                       params[r], field_matrix[r], field_accel[r], samples[r], snap_pos[r],
                       snap_tension[r], snap_broken[r], summary[r])


@njit(cache=True)
def band_force_series(length, rate, s_rest, s_break, s_k, s_c, force, broken_count, elastic):
    """Force of one band along a prescribed length history, by the net's stitch law.

    ``length`` and ``rate`` are the band length L_AB(t) and dL_AB/dt at each sample; stitch
    arrays are (N_xi,). Fills ``force``, the number of broken stitches and the elastic
    energy of the unbroken stitches at each sample.
    """
    n_st = s_rest.shape[0]
    broken = np.zeros(n_st, dtype=np.bool_)
    nb = 0
    for t in range(length.shape[0]):
        fb = 0.0
        el = 0.0
        for k in range(n_st):
            f, _, brk = _stitch_force(length[t], rate[t], s_rest[k], s_break[k], s_k[k],
                                      s_c[k], broken[k])
            if brk:
                broken[k] = True
                nb += 1
            else:
                fb += f
                if not broken[k] and length[t] > s_rest[k]:
                    el += 0.5 * s_k[k] * (length[t] - s_rest[k]) ** 2
        force[t] = fb
        broken_count[t] = nb
        elastic[t] = el
