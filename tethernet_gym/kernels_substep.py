"""The inner loop of multiple time stepping: the fast elements' own velocity Verlet steps."""

from __future__ import annotations

from numba import njit

from tethernet_gym.kernels_forces import fast_forces


@njit(cache=True, inline="always")
def sub_cycle(
    pos,
    vel,
    v_pred,
    f_fast,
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
    p_fast,
    dissipated,
):
    """``substeps`` steps of dt / substeps of the fast elements' nodes under the fast forces
    alone (kick, drift, forces with the predicted velocity, kick); returns (dissipated
    energy so far, largest fast tension, the fast dampers' power now)."""
    peak = 0.0
    for _ in range(substeps):
        for q in range(fast_nodes.shape[0]):
            i = fast_nodes[q]
            a = hi * inv_mass[i]
            ap = hip * inv_mass[i]
            for c in range(3):
                vel[i, c] += a * f_fast[i, c]
                pos[i, c] += dti * vel[i, c]
                v_pred[i, c] = vel[i, c] + ap * f_fast[i, c]
        p_old = p_fast
        t_fast, p_fast = fast_forces(
            pos, v_pred, f_fast, fast_nodes, e_nodes, e_rest, e_k, e_c, tension, n_slow
        )
        dissipated += 0.5 * (p_old + p_fast) * dti
        peak = max(peak, t_fast)
        for q in range(fast_nodes.shape[0]):
            i = fast_nodes[q]
            a = hi * inv_mass[i]
            for c in range(3):
                vel[i, c] += a * f_fast[i, c]
    return dissipated, peak, p_fast
