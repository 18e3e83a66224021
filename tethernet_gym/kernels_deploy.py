"""The deployment kernel: one run's whole time loop compiled, and a parallel batch of runs.

Integrator: velocity Verlet (kick-drift-kick) with multiple time stepping (r-RESPA, Tuckerman
et al. 1992). The elements are split in two groups by the Python side: elements [0, n_slow)
(the soft mesh, the bands, drag, the external field) are stepped at the outer step dt, the
stiff rest at dt / substeps inside it. One outer step is

    half kick with the slow forces;
    substeps times: half kick, drift and half kick of the nodes of the fast elements with
        the fast forces alone (velocity Verlet at dt / substeps);
    drift of every other node over dt (their velocity does not change inside the step);
    slow forces at the new positions; half kick with them.

Each piece is a symplectic map, so the composition is symplectic and second order; with no
fast element (``substeps == 1``, no elements after n_slow) it is plain velocity Verlet. The
slow half kicks of consecutive steps are merged (leapfrog form: ``vel`` holds v(n) plus the
slow half kick) and v(n) is rebuilt only where it is reported.

Damping and the external field: see :mod:`tethernet_gym.kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tethernet_gym import kernels_layout as L
from tethernet_gym.kernels_forces import fast_forces, slow_forces
from tethernet_gym.kernels_geometry import (
    elastic_energy,
    expanded_area,
    field,
    field_work,
    forward_distance,
    pilot_velocities,
)
from tethernet_gym.kernels_kick import drift, kick, kick_predict, predict
from tethernet_gym.kernels_record import store_snapshot
from tethernet_gym.kernels_substep import sub_cycle


@njit(cache=True, error_model="numpy")
def run_deployment(net, launch, record):
    """Integrate one deployment of ``net`` from ``launch``'s (pos, vel) in place; fill
    ``record``'s samples, snapshots and summary (the groups of :mod:`.kernels_layout`).

    The groups are taken apart here, once: inside the time loop every array is a plain
    local. (Reading an array out of a named tuple costs numba a reference-count increment
    and decrement, calls through a pointer that LLVM does not remove; passing the groups
    down to the per-step force and sub-cycle kernels made the step 10-25 % slower.)
    """
    mass, e_nodes, e_rest, e_k, e_c, fast_nodes, slow_nodes, b_nodes = net[:8]
    pilots, corners, dist_weight = net[8:]
    pos, vel, drag_factor, s_rest, s_break, s_k, s_c = launch[:7]
    params, field_matrix, field_accel = launch[7:]
    samples, snap_pos, snap_tension, snap_broken, summary = record
    n = pos.shape[0]
    n_el = e_rest.shape[0]
    n_b = b_nodes.shape[0]
    n_st = s_rest.shape[1]
    dt = params[L.P_DT]
    max_steps = int(params[L.P_MAX_STEPS])
    sample_every = int(params[L.P_SAMPLE_EVERY])
    snapshot_every = int(params[L.P_SNAPSHOT_EVERY])
    field_every = int(params[L.P_FIELD_EVERY])
    substeps = int(params[L.P_SUBSTEPS])
    n_slow = int(params[L.P_N_SLOW])
    net_area = params[L.P_NET_AREA]
    w_open = params[L.P_W_OPEN]
    w_end = params[L.P_W_END]
    w_arm = params[L.P_W_ARM]
    speed_limit2 = params[L.P_SPEED_LIMIT] ** 2
    has_drag = params[L.P_HAS_DRAG] > 0.0
    has_field = params[L.P_HAS_FIELD] > 0.0
    has_fast = n_slow < n_el
    dti = dt / substeps
    hi = 0.5 * dti
    h = 0.5 * dt
    # the predictor's half steps: zero gives the half-step velocity, exactly
    hp = h if params[L.P_PREDICTOR] > 0.0 else 0.0
    hip = hi if params[L.P_PREDICTOR] > 0.0 else 0.0
    # each force evaluation's step, for its dampers' onsets (kernels_forces); the first
    # evaluation has no step before it
    onset = params[L.P_LOCATE_ONSETS] > 0.0
    onset_dt = dt if onset else 0.0
    onset_dti = dti if onset else 0.0

    inv_mass = np.empty(n)
    for i in range(n):
        inv_mass[i] = 1.0 / mass[i]
    inv_mass3 = np.repeat(inv_mass, 3)
    force = np.zeros((n, 3))
    f_fast = np.zeros((n, 3))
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
    v_pred = vel.copy()
    pos_ref = pos.copy()
    if has_field:
        field(pos, field_matrix, field_accel, a_field)

    t_peak, p_diss, released, p_drag, n_brk = slow_forces(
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
        0.0,
    )
    p_fast = 0.0
    if has_fast:
        t_fast, p_fast = fast_forces(
            pos, vel, f_fast, fast_nodes, e_nodes, e_rest, e_k, e_c, tension, n_slow, 0.0
        )
        t_peak = max(t_peak, t_fast)
    dissipated = 0.0
    released_total = released
    work_field = 0.0
    drag_work = 0.0
    n_broken = n_brk

    w = expanded_area(pos, pilots) / net_area
    corner_w = expanded_area(pos, corners) / net_area
    dist = forward_distance(pos, dist_weight)
    opened = False
    closed = False
    armed = w > w_arm
    d_open = 0.0
    d_close = 0.0
    t_open = 0.0
    t_close = 0.0
    w_max = w
    w_max_dist = dist
    corner_w_max = corner_w
    max_tension = t_peak
    max_tension_dist = dist
    max_tension_time = 0.0
    interval_tension = t_peak
    vxy0, _, vr0 = pilot_velocities(pos, vel, pilots)
    t_rebound = math.nan
    t_inward = math.nan
    rebound_vxy = 0.0
    end_code = L.END_RUNNING
    n_samples = 0
    n_snaps = 0
    step = 0
    t = 0.0

    # leapfrog form: vel holds v(n) plus the slow half kick
    kick(vel, force, a_field, inv_mass3, h)
    if not has_fast:  # the predictor comes with each kick (kernels_kick)
        predict(vel, v_pred, force, a_field, inv_mass3, hp)

    while True:
        # -- v(n) for reports and the divergence check, amortised over 64 steps ------------
        record_sample = step % sample_every == 0 or end_code != L.END_RUNNING
        if record_sample or step % 64 == 0:
            ke = 0.0
            v2max = 0.0
            for i in range(n):
                a = h * inv_mass[i]
                for c in range(3):
                    v_now[i, c] = vel[i, c] - a * force[i, c] - h * a_field[i, c]
                v2 = v_now[i, 0] ** 2 + v_now[i, 1] ** 2 + v_now[i, 2] ** 2
                ke += 0.5 * mass[i] * v2
                v2max = max(v2max, v2)
            if end_code == L.END_RUNNING and not (math.isfinite(ke) and v2max <= speed_limit2):
                end_code = L.END_DIVERGED
                record_sample = True
        if record_sample and n_samples < samples.shape[0]:
            external = work_field + field_work(pos, pos_ref, a_field, mass) + drag_work
            row = samples[n_samples]
            vxy, vz, vr = pilot_velocities(pos, v_now, pilots)
            row[L.C_T] = t
            row[L.C_DISTANCE] = forward_distance(pos, dist_weight)
            row[L.C_W] = w
            row[L.C_MAX_TENSION] = interval_tension
            row[L.C_PILOT_VXY] = vxy
            row[L.C_PILOT_VZ] = vz
            row[L.C_PILOT_VR] = vr
            row[L.C_KINETIC] = ke
            row[L.C_ELASTIC] = elastic_energy(
                pos, e_nodes, e_rest, e_k, b_nodes, s_rest, s_k, s_broken
            )
            row[L.C_DISSIPATED] = dissipated
            row[L.C_RELEASED] = released_total
            row[L.C_EXTERNAL_WORK] = external
            row[L.C_BROKEN] = n_broken / total_stitches
            row[L.C_CORNER_W] = corner_w
            n_samples += 1
            interval_tension = 0.0
        if snapshot_every > 0 and (step % snapshot_every == 0 or end_code != L.END_RUNNING):
            if n_snaps < snap_pos.shape[0]:
                store_snapshot(n_snaps, pos, tension, s_broken, snap_pos, snap_tension, snap_broken)
                n_snaps += 1
        if end_code != L.END_RUNNING:
            break
        if step >= max_steps:
            end_code = L.END_T_MAX
            continue
        # -- the field on the integrator's clock: its work booked when it is re-evaluated --
        if has_field and step > 0 and step % field_every == 0:
            work_field += field_work(pos, pos_ref, a_field, mass)
            pos_ref[:] = pos
            field(pos, field_matrix, field_accel, a_field)
            if not has_fast:
                predict(vel, v_pred, force, a_field, inv_mass3, hp)

        # -- fast elements: velocity Verlet at dt / substeps on their own nodes ------------
        peak = 0.0
        if has_fast:
            dissipated, peak, p_fast = sub_cycle(
                pos,
                vel,
                v_pred,
                f_fast,
                force,
                a_field,
                inv_mass,
                fast_nodes,
                e_nodes,
                e_rest,
                e_k,
                e_c,
                tension,
                n_slow,
                substeps,
                dti,
                hi,
                hip,
                hp,
                onset_dti,
                p_fast,
                dissipated,
            )
            for q in range(fast_nodes.shape[0]):
                i = fast_nodes[q]
                ap = hp * inv_mass[i]
                for c in range(3):
                    v_pred[i, c] = vel[i, c] + ap * force[i, c] + hp * a_field[i, c]
        # -- the other nodes drift over dt; predicted v(n + 1) for the damping -------------
        if has_fast:
            for q in range(slow_nodes.shape[0]):
                i = slow_nodes[q]
                ap = hp * inv_mass[i]
                for c in range(3):
                    pos[i, c] += dt * vel[i, c]
                    v_pred[i, c] = vel[i, c] + ap * force[i, c] + hp * a_field[i, c]
        else:  # every node, its predictor already made by the kick
            drift(pos, vel, dt)
        p_diss_old = p_diss
        p_drag_old = p_drag
        t_slow, p_diss, released, p_drag, n_brk = slow_forces(
            pos,
            v_pred,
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
        )
        peak = max(peak, t_slow)
        step += 1
        t = step * dt
        dissipated += 0.5 * (p_diss_old + p_diss) * dt
        drag_work += 0.5 * (p_drag_old + p_drag) * dt
        released_total += released
        n_broken += n_brk

        # -- metrics that need every step ---------------------------------------------------
        w_prev = w
        w = expanded_area(pos, pilots) / net_area
        corner_w = expanded_area(pos, corners) / net_area
        corner_w_max = max(corner_w_max, corner_w)
        interval_tension = max(interval_tension, peak)
        if peak > max_tension:
            max_tension = peak
            max_tension_dist = forward_distance(pos, dist_weight)
            max_tension_time = t
        if w > w_max:
            w_max = w
            w_max_dist = forward_distance(pos, dist_weight)
        crossing_up = not opened and w_prev < w_open <= w
        crossing_down = opened and not closed and w_prev >= w_open > w
        if crossing_up or crossing_down:
            dist = forward_distance(pos, dist_weight)
            # vel is the drift velocity of the slow nodes (the fast ones drifted in
            # substeps): d(n) to O(dt^2), within the interpolation's own error
            d_prev = dist - dt * forward_distance(vel, dist_weight)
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
            end_code = L.END_W_BELOW

        # -- the pilots' v(n + 1): the rebound's events and speed ---------------------------
        for q in range(pilots.shape[0]):
            p = pilots[q]
            a = h * inv_mass[p]
            for c in range(3):
                v_pred[p, c] = vel[p, c] + a * force[p, c] + h * a_field[p, c]
        vxy, _, vr = pilot_velocities(pos, v_pred, pilots)
        if math.isnan(t_rebound) and vr < 0.5 * vr0:
            t_rebound = t
        if math.isnan(t_inward) and vr < 0.0:
            t_inward = t
        if not math.isnan(t_inward):
            rebound_vxy = max(rebound_vxy, vxy)

        if has_fast:
            kick(vel, force, a_field, inv_mass3, dt)
        else:
            kick_predict(vel, v_pred, force, a_field, inv_mass3, dt, hp)

    vel[:] = v_now  # hand back v(n), not the leapfrog velocity
    if has_field:
        work_field += field_work(pos, pos_ref, a_field, mass)
    _, vz_end, _ = pilot_velocities(pos, v_now, pilots)

    summary[L.S_OPEN_DISTANCE] = d_open
    summary[L.S_CLOSE_DISTANCE] = d_close
    summary[L.S_OPEN_TIME] = t_open
    summary[L.S_CLOSE_TIME] = t_close
    summary[L.S_OPENED] = 1.0 if opened else 0.0
    summary[L.S_CLOSED] = 1.0 if closed else 0.0
    summary[L.S_W_MAX] = w_max
    summary[L.S_W_MAX_DISTANCE] = w_max_dist
    summary[L.S_MAX_TENSION] = max_tension
    summary[L.S_MAX_TENSION_DISTANCE] = max_tension_dist
    summary[L.S_MAX_TENSION_TIME] = max_tension_time
    summary[L.S_T_END] = t
    summary[L.S_STEPS] = step
    summary[L.S_END_CODE] = end_code
    summary[L.S_N_SAMPLES] = n_samples
    summary[L.S_N_SNAPSHOTS] = n_snaps
    summary[L.S_DISTANCE_END] = forward_distance(pos, dist_weight)
    summary[L.S_CORNER_W_MAX] = corner_w_max
    summary[L.S_REBOUND_START_TIME] = t_rebound
    summary[L.S_INWARD_TIME] = t_inward
    summary[L.S_REBOUND_VXY] = rebound_vxy
    summary[L.S_INITIAL_VXY] = vxy0
    summary[L.S_FINAL_VZ] = vz_end
