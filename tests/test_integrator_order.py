"""Convergence order of the integrator on the real net, damping on, one rate and sub-cycled.

Richardson-style: the same run at dt, dt/2 and dt/4 gives the order
log2(|q(dt) - q(dt/2)| / |q(dt/2) - q(dt/4)|) without an exact solution. The state q is
every node's position and velocity at a fixed time (max norm over nodes and components).

Two regimes of the deployment are told apart:

- A Kelvin-Voigt line that comes taut while stretching has a force jump c dl/dt at that
  instant; an explicit step that does not locate the instant is first order there whatever
  the velocity it gives the damper (``test_snap.py`` shows it on one tether). The deployment
  from launch has such onsets within 0.2 s (the risers, then the mesh). The kernel weights
  a damper's force in the step it comes taut by the share of the step after the onset
  (``kernels_forces``, ``locate_damper_onsets``), which makes the damped deployment second
  order (``test_damped_deployment_is_second_order_with_onsets_located``); without it, first.
- The integrator's own order is measured on the chen2019 net pre-stretched by 2 %,
  expanding at 20 /s (each damper's force 8-35 % of its line's elastic force) with a seeded 0.2 m/s
  jitter on every node: no line comes taut during the window (asserted from the stored
  tensions), so the force is Lipschitz in the state and second order is the bar.
"""

import math

import numpy as np
import pytest

from tethernet_gym import kernels as K
from tethernet_gym.kernel_inputs import kernel_net, launch_state, prepare
from tethernet_gym.presets import resolve_config
from tethernet_gym.topology import net_topology

UNDAMPED = dict(thread_damping_time=0.0, diagonal_damping_time=0.0, riser_damping_time=0.0)


def _state_at(preset, dt, t_end, refine, taut=True, plan_dt=None, **overrides):
    """Positions, velocities and stored tensions (every step) at ``t_end`` after
    ``refine`` times more steps of dt / ``refine``, the time-step plan (fast elements and
    substeps) fixed by ``plan_dt`` so that every refinement runs the same scheme."""
    cfg = resolve_config(
        preset, dict(dt=plan_dt or dt, t_max=t_end, snapshot_interval=0.0, **overrides)
    )
    topo = net_topology(cfg)
    inp = prepare(cfg, np.zeros((1, cfg.design_length)))
    if taut:
        pos = topo.flat_positions * 1.02
        vel = 20.0 * topo.flat_positions
        vel += np.random.default_rng(1).normal(0.0, 0.2, vel.shape)
    else:
        pos, vel = launch_state(cfg, topo)
    steps = int(round(t_end / dt)) * refine
    p = inp.params[0].copy()
    p[K.P_DT] = dt / refine
    p[K.P_MAX_STEPS] = steps
    p[K.P_SAMPLE_EVERY] = steps
    p[K.P_SNAPSHOT_EVERY] = 1 if taut else 0
    p[K.P_FIELD_EVERY] *= refine
    p[K.P_SPEED_LIMIT] = 1e9  # the expanding net's pilots move at 240 m/s
    p[K.P_W_END] = -1.0
    n_snap = steps + 2 if taut else 0
    tensions = np.zeros((n_snap, topo.n_elements))
    summary = np.zeros(K.N_SUMMARY)
    launch = K.run_of(inp.launches(), 0)._replace(pos=pos, vel=vel, params=p)
    record = K.Record(
        np.zeros((4, K.N_COLUMNS)),
        np.zeros((n_snap, topo.n_nodes, 3)),
        tensions,
        np.zeros((n_snap, topo.n_bands), np.int64),
        summary,
    )
    K.run_deployment(kernel_net(cfg, topo, inp.plan), launch, record)
    assert summary[K.S_STEPS] == steps and summary[K.S_END_CODE] == K.END_T_MAX
    return pos, vel, tensions[: int(summary[K.S_N_SNAPSHOTS])], inp.plan


def _orders(preset, dt, t_end, **kw):
    """(position order, velocity order, the three runs)."""
    runs = [_state_at(preset, dt, t_end, m, **kw) for m in (1, 2, 4)]
    out = []
    for q in (0, 1):
        d1 = np.abs(runs[0][q] - runs[1][q]).max()
        d2 = np.abs(runs[1][q] - runs[2][q]).max()
        out.append(math.log2(d1 / d2))
    return out[0], out[1], runs


def _onsets(tensions):
    """Lines that come taut between two stored steps (the force jump that costs an order)."""
    return int(((tensions[:-1] <= 0.0) & (tensions[1:] > 0.0)).sum())


def test_damped_taut_net_is_second_order_at_one_rate():
    """chen2019 (every element at one rate), 2.5 ms from the pre-stretched state: measured
    order 2.00 (positions) and 2.02 (velocities). The half-step velocity in the dampers
    (``damping_predictor=False``, the earlier scheme) lags them by dt / 2 and gives 1.01
    and 1.01, which the bound fails: the control below shows that the test can tell."""
    po, vo, runs = _orders("chen2019", 1e-5, 2.5e-3)
    assert all(_onsets(r[2]) == 0 for r in runs)
    assert runs[0][3].substeps == 1 and runs[0][3].n_fast == 0
    assert min(po, vo) >= 1.9, (po, vo)
    po, vo, _ = _orders("chen2019", 1e-5, 2.5e-3, damping_predictor=False)
    assert 0.8 <= min(po, vo) and max(po, vo) <= 1.3, (po, vo)


def test_undamped_taut_net_is_second_order_sub_cycled():
    """chen2019-stiff with its 18 stiff diagonal segments and their buffer ring (90 elements)
    sub-cycled eight times inside the outer step (the plan of dt = 2e-4 s), run at outer
    dt = 2e-5 s and finer, no damping:
    r-RESPA is second order (measured 2.00 and 2.00). A wrong half kick, a lost drift of
    the slow nodes or fast forces stepped at the outer step would show order 1 or none."""
    po, vo, runs = _orders("chen2019-stiff", 2e-5, 6e-4, plan_dt=2e-4, **UNDAMPED)
    plan = runs[0][3]
    assert (plan.substeps, plan.n_stiff, plan.n_fast) == (8, 18, 90)
    assert all(_onsets(r[2]) == 0 for r in runs)
    assert min(po, vo) >= 1.9, (po, vo)


def test_damped_taut_net_is_second_order_sub_cycled():
    """As above with the preset's damping on. Inside the outer step the fast nodes'
    velocity includes the slow half kick not yet due (+(dt/2) a_slow at the start,
    -(dt/2) a_slow at the end); the fast dampers' predictor takes that lead out
    (``kernels_substep.sub_cycle``). Fails without it: the fast dampers, evaluated at the
    end of each substep only, then see a bias of order dt in the damping impulse that
    does not average out (measured before the fix: positions -0.57, velocities 1.92 from
    outer dt = 2e-5 s; 0.59 and 1.83 from 1e-5 s, both tending to 1). With it: 1.99, 2.01
    (2.00 and 2.02 before the buffer ring)."""
    po, vo, runs = _orders("chen2019-stiff", 2e-5, 6e-4, plan_dt=2e-4)
    assert all(_onsets(r[2]) == 0 for r in runs)
    assert min(po, vo) >= 1.9, (po, vo)


def test_damped_sub_cycled_half_step_velocity_is_first_order():
    """The control for the sub-cycled case: without the predictor the damped r-RESPA run
    is first order (measured 1.01 and 1.04; 0.92 and 1.15 before the buffer ring). Fails if
    the sub-cycled run stops converging."""
    po, vo, _ = _orders("chen2019-stiff", 2e-5, 6e-4, plan_dt=2e-4, damping_predictor=False)
    assert 0.8 <= min(po, vo) and max(po, vo) <= 1.3, (po, vo)


def test_damped_deployment_is_second_order_with_onsets_located():
    """The real deployment from launch (x = 0, chen2019), 0.2 s in: the risers have snapped
    and the mesh is coming taut, hundreds of damper onsets. With the onsets located the
    measured orders are 2.04 and 2.05 from dt = 2e-5 s (1.93 and 1.92 from 1e-5 s); with
    ``locate_damper_onsets=False`` 0.72 and 0.72 (1.06 from 1e-5 s): the Kelvin-Voigt
    onset jump, not the integrator. Fails if the onset weighting is lost or wrong (order
    about 1) or if the deployment stops converging; the control fails if the switch stops
    switching. The undamped half (0.18 s, 5e-6 s: measured 2.03 and 2.02) fails if the
    integrator itself loses an order on the snaps."""
    po, vo, _ = _orders("chen2019", 2e-5, 0.2, taut=False)
    assert min(po, vo) >= 1.9, (po, vo)
    po, vo, _ = _orders("chen2019", 2e-5, 0.2, taut=False, locate_damper_onsets=False)
    assert max(po, vo) <= 1.3, (po, vo)
    po, vo, _ = _orders("chen2019", 5e-6, 0.18, taut=False, **UNDAMPED)
    assert min(po, vo) >= 1.9, (po, vo)


def test_no_slow_force_acts_on_a_stiff_elements_nodes(x_star):
    """The plan sub-cycles each stiff element with every element that shares a node with
    it (chen2019-stiff at dt = 1e-4 and 2e-4 s, x = 0 and x*; chen2019-v2 at 1.5e-4 s). A slow
    element on a stiff line's knot would kick that knot twice per outer step, the splitting
    error that biased x*'s peak force by +2 % whatever the substeps (docs/model.md); were
    the buffer ring dropped from the plan, the intersection below would not be empty."""
    from tethernet_gym.stability import FAST_FACTOR, element_bounds

    for preset, dt, design in (
        ("chen2019-stiff", 1e-4, np.zeros(5)),
        ("chen2019-stiff", 1e-4, x_star),
        ("chen2019-stiff", 2e-4, x_star),
        ("chen2019-v2", 1.5e-4, x_star),
    ):
        cfg = resolve_config(preset, dict(dt=dt))
        plan = prepare(cfg, design[None, :]).plan
        topo = net_topology(cfg)
        stiff = np.flatnonzero(element_bounds(topo) < FAST_FACTOR * dt)
        slow = plan.order[: plan.n_slow]
        assert plan.substeps >= 2 and plan.n_stiff == stiff.size > 0, (preset, dt)
        assert not np.isin(stiff, slow).any(), (preset, dt)
        shared = np.intersect1d(topo.element_nodes[slow], topo.element_nodes[stiff])
        assert shared.size == 0, (preset, dt, shared)


def test_plan_override_changes_the_plan_inside_its_block_only():
    """``plan_override`` (for studies of the scheme) sets the substeps and drops the ring
    inside the block, and the plan outside is the rule's again (the plans are cached: a
    cache keyed without the override would hand the overridden plan out afterwards)."""
    from tethernet_gym.stability import plan_override

    cfg = resolve_config("chen2019-stiff", dict(dt=1e-4))
    design = np.zeros((1, 5))
    before = prepare(cfg, design).plan
    with plan_override(8, buffer_ring=False):
        inside = prepare(cfg, design).plan
    after = prepare(cfg, design).plan
    assert (before.substeps, before.n_fast) == (5, 90)
    assert (inside.substeps, inside.n_stiff, inside.n_fast) == (8, 18, 18)
    assert (after.substeps, after.n_fast) == (before.substeps, before.n_fast)
    with pytest.raises(ValueError, match="substeps"):
        with plan_override(1):
            pass
