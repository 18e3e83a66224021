"""Performance indices against analytic cases."""

import math

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym import kernels as K
from tethernet_gym.topology import build_topology


def test_expanded_area_of_the_flat_open_net_is_analytic():
    cfg = tg.get_preset("chen2019")
    topo = build_topology(cfg)
    pos = topo.flat_positions
    area = K._expanded_area.py_func(pos, topo.pilots)
    r = cfg.side_length / math.sqrt(2) + cfg.riser_length  # pilots on the axes at radius r
    assert area == pytest.approx(2 * r * r, rel=1e-12)
    assert area / topo.net_area == pytest.approx(2 * r * r / cfg.side_length**2, rel=1e-12)


def test_design_symmetry_classes_follow_eq13():
    for n in (2, 3, 6, 9, 10, 11):
        cfg = tg.get_preset("chen2019").replace(n_knots=n)
        topo = build_topology(cfg)
        assert topo.n_bands == 4 * (n - 1)
        assert cfg.design_length == math.ceil((n - 1) / 2)
        # every side carries the same classes, mirrored about its middle
        side = topo.band_class[: n - 1]
        assert list(side) == list(side[::-1])
        assert set(topo.band_class) == set(range(cfg.design_length))


def test_all_bands_layout_reduced_by_the_square_symmetry():
    cfg = tg.get_preset("chen2019").replace(band_layout="all")
    topo = build_topology(cfg)
    assert topo.n_bands == 2 * 10 * 9
    # each orbit of D4 on the grid segments has at most 8 members, at least 4
    counts = np.bincount(topo.band_class)
    assert counts.min() >= 4 and counts.max() <= 8
    assert counts.sum() == topo.n_bands


def test_de_is_the_distance_between_the_w_crossings():
    run = tg.simulate(np.zeros(5), snapshot_interval=0.0)
    m = run.metrics
    ts = run.timeseries
    assert m["de"] == pytest.approx(m["close_distance"] - m["open_distance"], rel=1e-12)
    # crossings are interpolated within a step; the 10 ms samples bracket them
    w, d = ts["w"].to_numpy(), ts["distance"].to_numpy()
    up = np.flatnonzero((w[:-1] < 0.6) & (w[1:] >= 0.6))[0]
    assert d[up] <= m["open_distance"] <= d[up + 1]
    down = up + np.flatnonzero((w[up:-1] >= 0.6) & (w[up + 1 :] < 0.6))[0]
    assert d[down] <= m["close_distance"] <= d[down + 1]
    assert m["end_reason"] == "w_below_end" and w[-1] < 0.05
    assert m["w_max"] >= w.max() - 1e-12


def test_a_net_that_never_opens_has_zero_de():
    run = tg.simulate(np.zeros(5), launch_speed=3.0, t_max=1.0, snapshot_interval=0.0)
    assert run.metrics["de"] == 0.0
    assert math.isnan(run.metrics["open_distance"])
    assert run.metrics["end_reason"] == "t_max"


def test_still_open_at_t_max_is_a_censored_lower_bound():
    run = tg.simulate(np.zeros(5), t_max=0.6, snapshot_interval=0.0)
    m = run.metrics
    if m["open_distance"] == m["open_distance"]:  # opened before t_max
        assert m["de_censored"]
        assert m["de"] == pytest.approx(m["flight_distance"] - m["open_distance"])


def test_initial_pilot_speed_in_the_xy_plane_is_v0_sin_alpha():
    run = tg.simulate(np.zeros(5), snapshot_interval=0.0)
    cfg = run.config
    expected = cfg.launch_speed * math.sin(math.radians(cfg.launch_angle_deg))
    assert run.metrics["initial_pilot_vxy"] == pytest.approx(expected, rel=1e-12)


def test_corner_area_ratio_of_the_flat_net_is_one():
    """The corners' own polygon is the net's square: S0 exactly when flat and open."""
    cfg = tg.get_preset("chen2019")
    topo = build_topology(cfg)
    area = K.expanded_area.py_func(topo.flat_positions, topo.corners)
    assert area / topo.net_area == pytest.approx(1.0, rel=1e-12)


def test_corner_w_is_reported_beside_w():
    """corner_w_max is the largest corner_w of every step, so no sample exceeds it, and the
    mouth (corners) opens less than the pilots' polygon (the risers reach outside it)."""
    run = tg.simulate(np.zeros(3), "chen2019-coarse", seed=1)
    ts = run.timeseries
    assert "corner_w" in ts.columns
    assert 0 < ts.corner_w.max() <= run.metrics["corner_w_max"]
    assert run.metrics["corner_w_max"] < run.metrics["w_max"]


def test_max_tension_phase_follows_the_runs_own_events():
    """The phase is read off the time of the peak against the run's events: rebound from the
    pilots' radial speed first halving on, opening once w reached w_open, launch before.
    chen2019's uncontrolled peak is the rebound (the pilots stopped by the net at about
    12 m); a peak forced into the first instants is a launch peak."""
    from tethernet_gym.metrics import PHASES

    run = tg.simulate(np.zeros(5), "chen2019")
    m = run.metrics
    assert m["max_tension_phase"] in PHASES
    assert m["max_tension_phase"] == "rebound"
    assert m["max_tension_time"] >= m["rebound_start_time"] > m["open_time"]
    ts = run.timeseries
    # the rebound starts where the sampled radial speed has about halved
    i = np.searchsorted(ts.t.to_numpy(), m["rebound_start_time"])
    assert ts.pilot_vr.iloc[i] <= 0.5 * ts.pilot_vr.iloc[0] + 0.5
    early = tg.simulate(np.zeros(5), "chen2019", t_max=0.3)
    assert early.metrics["max_tension_phase"] == "launch"
