"""The integrator's whole-net velocity loops: the kick and the damping's velocity predictor.

The predictor v(n+1) ~ v(n+1/2) + (dt/2) a(n) needs the leapfrog velocity after the kick
and the same force and field arrays the kick read, so the kick computes it while they are
loaded (one pass over the nodes instead of two); only a re-evaluated field (every
``P_FIELD_EVERY`` steps) needs it recomputed. Same operations in the same order as
computing it in the drift, so the same bits.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def predict(vel, v_pred, force, a_field, inv_mass, hp):
    """v_pred = vel + hp (force / m + a_field) at every node (hp = 0: the leapfrog velocity)."""
    for i in range(vel.shape[0]):
        ap = hp * inv_mass[i]
        for c in range(3):
            v_pred[i, c] = vel[i, c] + ap * force[i, c] + hp * a_field[i, c]


@njit(cache=True, error_model="numpy", inline="always")
def kick_predict(vel, v_pred, force, a_field, inv_mass, dt, hp):
    """A kick of dt at every node, then ``predict`` from the kicked velocity."""
    for i in range(vel.shape[0]):
        a = dt * inv_mass[i]
        ap = hp * inv_mass[i]
        for c in range(3):
            vel[i, c] += a * force[i, c] + dt * a_field[i, c]
            v_pred[i, c] = vel[i, c] + ap * force[i, c] + hp * a_field[i, c]
