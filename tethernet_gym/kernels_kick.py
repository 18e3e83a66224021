"""The integrator's whole-net loops: the kick, the drift and the damping's velocity predictor.

The predictor v(n+1) ~ v(n+1/2) + (dt/2) a(n) needs the leapfrog velocity after the kick
and the same force and field arrays the kick read, so the kick computes it while they are
loaded (one pass over the nodes instead of two); only a re-evaluated field (every
``P_FIELD_EVERY`` steps) needs it recomputed. Same operations in the same order as
computing it in the drift, so the same bits.

Each loop runs over the (n, 3) arrays as one flat run of 3 n numbers, with the inverse mass
repeated for each component (``inv_mass3 = np.repeat(inv_mass, 3)``): the same operations on
each number in the same order as a loop over nodes with an inner loop over x, y, z (the same
bits), in half the time (results/step_profile.md: LLVM can vectorise the flat loop).
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy", inline="always")
def predict(vel, v_pred, force, a_field, inv_mass3, hp):
    """v_pred = vel + hp (force / m + a_field) at every node (hp = 0: the leapfrog velocity)."""
    v = vel.reshape(-1)
    p = v_pred.reshape(-1)
    f = force.reshape(-1)
    g = a_field.reshape(-1)
    for k in range(v.shape[0]):
        p[k] = v[k] + (hp * inv_mass3[k]) * f[k] + hp * g[k]


@njit(cache=True, error_model="numpy", inline="always")
def kick(vel, force, a_field, inv_mass3, dt):
    """A kick of dt at every node: vel += dt (force / m + a_field)."""
    v = vel.reshape(-1)
    f = force.reshape(-1)
    g = a_field.reshape(-1)
    for k in range(v.shape[0]):
        v[k] += (dt * inv_mass3[k]) * f[k] + dt * g[k]


@njit(cache=True, error_model="numpy", inline="always")
def kick_predict(vel, v_pred, force, a_field, inv_mass3, dt, hp):
    """A kick of dt at every node, then ``predict`` from the kicked velocity."""
    v = vel.reshape(-1)
    p = v_pred.reshape(-1)
    f = force.reshape(-1)
    g = a_field.reshape(-1)
    for k in range(v.shape[0]):
        vk = v[k] + ((dt * inv_mass3[k]) * f[k] + dt * g[k])
        v[k] = vk
        p[k] = vk + (hp * inv_mass3[k]) * f[k] + hp * g[k]


@njit(cache=True, error_model="numpy", inline="always")
def drift(pos, vel, dt):
    """A drift of dt at every node: pos += dt vel."""
    x = pos.reshape(-1)
    v = vel.reshape(-1)
    for k in range(x.shape[0]):
        x[k] += dt * v[k]
