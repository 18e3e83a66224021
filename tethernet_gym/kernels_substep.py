"""The inner loop of multiple time stepping: the fast elements' own velocity Verlet steps."""

from __future__ import annotations

from numba import njit

from tethernet_gym.kernels_forces import fast_forces


@njit(cache=True, error_model="numpy", inline="always")
def sub_cycle(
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
):
    """``substeps`` steps of dt / substeps of the fast elements' nodes under the fast forces
    alone (kick, drift, forces with the predicted velocity, kick); returns (dissipated
    energy so far, largest fast tension, the fast dampers' power now).

    ``vel`` carries the slow forces' whole half kick, (dt/2) a_slow, from the start of the
    outer step (r-RESPA), but at the end of substep k only the fraction (k + 1) / substeps
    of the step has passed: the fast dampers' predicted velocity takes out the part of the
    slow kick not yet due, ``lead`` (dt/2) (1 - 2 (k + 1) / substeps) times a_slow. Without
    it the damping impulse has a bias of order dt and the scheme is first order
    (tests/test_integrator_order.py); at the last substep this is the slow nodes' own
    predictor. ``hp`` = 0 (predictor off) gives the leapfrog velocity, as everywhere.
    """
    peak = 0.0
    for k in range(substeps):
        lead = hp * (1.0 - 2.0 * (k + 1) / substeps)
        for q in range(fast_nodes.shape[0]):
            i = fast_nodes[q]
            a = hi * inv_mass[i]
            ap = hip * inv_mass[i]
            al = lead * inv_mass[i]
            for c in range(3):
                vel[i, c] += a * f_fast[i, c]
                pos[i, c] += dti * vel[i, c]
                v_pred[i, c] = (
                    vel[i, c] + ap * f_fast[i, c] - al * force[i, c] - lead * a_field[i, c]
                )
        p_old = p_fast
        t_fast, p_fast = fast_forces(
            pos, v_pred, f_fast, fast_nodes, e_nodes, e_rest, e_k, e_c, tension, n_slow, onset_dti
        )
        dissipated += 0.5 * (p_old + p_fast) * dti
        peak = max(peak, t_fast)
        for q in range(fast_nodes.shape[0]):
            i = fast_nodes[q]
            a = hi * inv_mass[i]
            for c in range(3):
                vel[i, c] += a * f_fast[i, c]
    return dissipated, peak, p_fast
