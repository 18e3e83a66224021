"""The bare reference loops: the runs-together layout against one run at a time."""

import numpy as np

import tethernet_gym as tg
from studies.batch_layout import stacked_runs
from studies.sim_speed import bare_loop_arguments
from tethernet_gym.kernel_inputs import launch_state
from tethernet_gym.kernels_reference import spring_steps, spring_steps_runs
from tethernet_gym.topology import net_topology


def test_runs_together_are_bit_identical_to_one_run_at_a_time():
    # Runs that differ in which segments are taut: two start-noise seeds and one launched at
    # half speed. A force applied to a run where its segment is slack (a missing max(l - l0,
    # 0)), a wrong run index or a skipped segment that one run has taut changes that run's
    # positions, and the comparison fails.
    cfg = tg.get_preset("chen2019")
    topo = net_topology(cfg)
    starts = [launch_state(cfg.replace(seed=s), topo) for s in (1, 2)]
    pos, vel = launch_state(cfg.replace(seed=3), topo)
    starts.append((pos, 0.5 * vel))
    # 5000 steps: the net opens, segments come taut at different times in the runs
    args = bare_loop_arguments(cfg, topo, 5000)
    alone = []
    for p, v in starts:
        p, v = p.copy(), v.copy()
        spring_steps(p, v, *args)
        alone.append(p)
    pos_runs, vel_runs = stacked_runs(starts)
    spring_steps_runs(pos_runs, vel_runs, *args)
    for r, p in enumerate(alone):
        np.testing.assert_array_equal(pos_runs[:, :, r], p)
    # the runs really differ in their taut segments, or the test would not test the branch
    lengths = [
        np.linalg.norm(p[topo.element_nodes[:, 1]] - p[topo.element_nodes[:, 0]], axis=1)
        for p in alone
    ]
    taut = [ln > topo.element_rest for ln in lengths]
    assert (taut[0] != taut[2]).any()
