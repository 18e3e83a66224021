"""The integrator against analytic snaps: one tether, a wave along a line, and its order.

The kernel is driven directly with hand-built arrays (no net), so each case is exactly the
textbook problem: two masses on one tension-only spring-damper, or a chain of them.
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from tethernet_gym import kernels as K


def _run(
    mass, pos, vel, nodes, rest, k, c, dt, t_max, substeps=1, n_slow=None, predictor=True,
    locate=False,
):  # fmt: skip
    """Run the deployment kernel on a bare chain; returns (summary, final velocities)."""
    n = mass.shape[0]
    n_el = rest.shape[0]
    n_slow = n_el if n_slow is None else n_slow
    fast = np.unique(nodes[n_slow:]).astype(np.int64)
    slow = np.setdiff1d(np.arange(n), fast).astype(np.int64)
    p = np.zeros(K.N_PARAMS)
    p[K.P_DT] = dt
    p[K.P_MAX_STEPS] = round(t_max / dt)
    p[K.P_SAMPLE_EVERY] = p[K.P_MAX_STEPS]
    p[K.P_NET_AREA] = 1.0
    p[K.P_W_OPEN] = 0.6
    p[K.P_W_END] = 0.05
    p[K.P_W_ARM] = 0.2
    p[K.P_SPEED_LIMIT] = 1e9
    p[K.P_FIELD_EVERY] = 1
    p[K.P_SUBSTEPS] = substeps
    p[K.P_N_SLOW] = n_slow
    p[K.P_PREDICTOR] = float(predictor)
    p[K.P_LOCATE_ONSETS] = float(locate)
    quad = np.array([0, 1, 0, 1], dtype=np.int64)
    summary = np.zeros(K.N_SUMMARY)
    pos, vel = pos.copy(), vel.copy()
    no_bands = np.zeros((0, 1))
    net = K.Net(
        mass=mass,
        e_nodes=nodes.astype(np.int64),
        e_rest=rest,
        e_k=k,
        e_c=c,
        fast_nodes=fast,
        slow_nodes=slow,
        b_nodes=np.zeros((0, 2), np.int64),
        pilots=quad,
        corners=quad,
        dist_weight=mass / mass.sum(),
    )
    launch = K.Launch(
        pos=pos,
        vel=vel,
        drag_factor=np.zeros(n),
        s_rest=no_bands,
        s_break=no_bands,
        s_k=no_bands,
        s_c=no_bands,
        params=p,
        field_matrix=np.zeros((3, 3)),
        field_accel=np.zeros(3),
    )
    record = K.Record(
        samples=np.zeros((4, K.N_COLUMNS)),
        snap_pos=np.zeros((0, n, 3)),
        snap_tension=np.zeros((0, n_el)),
        snap_broken=np.zeros((0, 0), np.int64),
        summary=summary,
    )
    K.run_deployment(net, launch, record)
    return summary, vel


M1, M2, KS, V = 0.41, 3e-3, 5.0e3, 12.0
MU = M1 * M2 / (M1 + M2)


def _tether(dt, c=0.0, substeps=1, fast=False, stretch=0.0, predictor=True, locate=False):
    """Two masses on one tether, taut by ``stretch``, separating at V: one snap, then slack
    again."""
    pos = np.array([[0.0, 0, 0], [1.0 + stretch, 0, 0]])
    vel = np.array([[-V * M2 / (M1 + M2), 0, 0], [V * M1 / (M1 + M2), 0, 0]])
    period = 2 * math.pi * math.sqrt(MU / KS)
    return _run(
        np.array([M1, M2]),
        pos,
        vel,
        np.array([[0, 1]]),
        np.array([1.0]),
        np.array([KS]),
        np.array([c]),
        dt,
        period,
        substeps,
        0 if fast else None,
        predictor,
        locate,
    )


def _damped_peak(c, x0=0.0):
    """Largest k x + c x' of x'' + (c / mu) x' + (k / mu) x = 0 from x = x0, x' = V."""
    w0 = math.sqrt(KS / MU)
    z = c / (2 * math.sqrt(KS * MU))
    wd = w0 * math.sqrt(1 - z * z)
    a, b = x0, (V + z * w0 * x0) / wd

    def force(t):
        e = math.exp(-z * w0 * t)
        cs, sn = math.cos(wd * t), math.sin(wd * t)
        x = e * (a * cs + b * sn)
        xd = e * ((b * wd - z * w0 * a) * cs - (a * wd + z * w0 * b) * sn)
        return -(KS * x + c * xd)

    return -minimize_scalar(
        force, bounds=(0, math.pi / wd), method="bounded", options={"xatol": 1e-12}
    ).fun


def test_undamped_snap_peak_and_restitution_are_analytic():
    """Peak v sqrt(k mu) within 0.1 %, and the masses leave at the speed they came
    (restitution 1). A wrong kick order or a lost half step misses both by percent."""
    omega = math.sqrt(KS / MU)
    summary, vel = _tether(0.02 / omega)
    assert summary[K.S_MAX_TENSION] == pytest.approx(V * math.sqrt(KS * MU), rel=1e-3)
    restitution = (vel[0, 0] - vel[1, 0]) / V
    assert restitution == pytest.approx(1.0, abs=1e-3)


def test_damped_snap_peak_converges_at_second_order():
    """With damping the peak error falls as dt^2 (the velocity predictor); the half-step
    velocity makes the damping force lag by dt / 2, order 1, which fails the bound below.

    The tether starts taut (mid-snap): a Kelvin-Voigt damper's force jumps by c v at the
    instant a slack line comes taut, and an explicit scheme that does not locate that instant
    inside the step is first order there whatever its velocity (measured: order 1.0 from a
    just-taut start) unless the onset is located: the test after this one."""
    c = 2 * 0.1 * math.sqrt(KS * MU)
    omega = math.sqrt(KS / MU)
    x0 = 0.3 * V / omega
    exact = _damped_peak(c, x0)
    for predictor, low, high in ((True, 1.9, 9.0), (False, 0.8, 1.5)):
        errors = [
            abs(_tether(h / omega, c, stretch=x0, predictor=predictor)[0][K.S_MAX_TENSION] - exact)
            for h in (0.2, 0.1, 0.05)
        ]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        # the half-step velocity (damping_predictor=False) is the first-order control
        assert low <= orders.min() and orders.max() <= high, (predictor, errors, orders)


def test_damped_snap_from_slack_converges_at_second_order_with_the_onset_located():
    """From a just-taut start the damper's force jumps by c v at the onset. Unlocated, the
    peak converges at first order (measured 1.08, 0.94, 1.01); with the onset weighted by
    the share of the step after it (``P_LOCATE_ONSETS``, ``kernels_forces``) at second
    order (measured 1.91, 2.23 on h = 0.05, 0.025, 0.0125 / omega). Fails if the weighting
    is lost (order 1) or wrong (no convergence), or if the switch stops switching."""
    c = 2 * 0.1 * math.sqrt(KS * MU)
    omega = math.sqrt(KS / MU)
    exact = _damped_peak(c)
    for locate, low, high in ((True, 1.8, 9.0), (False, 0.8, 1.2)):
        errors = [
            abs(_tether(h / omega, c, locate=locate)[0][K.S_MAX_TENSION] - exact)
            for h in (0.05, 0.025, 0.0125)
        ]
        orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
        assert low <= orders.min() and orders.max() <= high, (locate, errors, orders)


def test_sub_cycled_tether_is_the_single_rate_tether_at_the_inner_step():
    """A fast element stepped at dt / 4 inside an outer dt gives what one rate at dt / 4
    gives, to round-off (the inner loop is the same velocity Verlet)."""
    omega = math.sqrt(KS / MU)
    c = 2 * 0.1 * math.sqrt(KS * MU)
    a, va = _tether(0.2 / omega, c, substeps=4, fast=True)
    b, vb = _tether(0.05 / omega, c)
    assert a[K.S_MAX_TENSION] == pytest.approx(b[K.S_MAX_TENSION], rel=1e-3)
    assert va == pytest.approx(vb, rel=1e-6, abs=1e-9)


def test_snap_wave_along_a_line_doubles_at_the_fixed_end():
    """A straight line of 24 segments, at rest and just taut, its far end held (a huge mass),
    its near end pulled at dv: the wave dv sqrt(EA rho) doubles on reflection, so the peak
    tension is 2 dv sqrt(EA rho) (within 10 %: the lumped chain rings a little). Wrong wave
    speed or mass lumping moves it by more."""
    n_seg, length, ea, rho, dv = 24, 12.0, 1.0e3, 7.3e-4, 2.0
    l0 = length / n_seg
    n = n_seg + 1
    mass = np.full(n, rho * l0)
    mass[[0, -1]] = 1.0e6  # ends: pulled at dv, held at rest
    pos = np.zeros((n, 3))
    pos[:, 0] = np.arange(n) * l0
    vel = np.zeros((n, 3))
    vel[0, 0] = -dv
    nodes = np.column_stack([np.arange(n_seg), np.arange(1, n_seg + 1)])
    k = np.full(n_seg, ea / l0)
    travel = length / math.sqrt(ea / rho)
    omega = 2 * math.sqrt(k[0] / mass[1])  # the chain's highest mode
    # Kelvin-Voigt damping with tau = 1 / omega: the chain's shortest waves (the lumping's
    # ringing) at zeta 0.5, the line's fundamental at zeta 0.03
    c = k / omega
    summary, _ = _run(mass, pos, vel, nodes, np.full(n_seg, l0), k, c, 0.2 / omega, 1.2 * travel)
    assert summary[K.S_MAX_TENSION] == pytest.approx(2 * dv * math.sqrt(ea * rho), rel=0.10)
