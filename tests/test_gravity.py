"""External fields against analytic expectations."""

import math

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym.config import EARTH_MU
from tethernet_gym.simulation import field_terms


def test_centre_of_mass_falls_freely_under_uniform_gravity(x_star):
    """Internal forces cancel: the system's centre of mass follows v t + g t^2 / 2 exactly."""
    g = -9.81
    run = tg.simulate(
        x_star,
        gravity_model="uniform",
        gravity_vector=(0.0, 0.0, g),
        distance_reference="system",
        snapshot_interval=0.0,
        t_max=1.5,
    )
    topo = run.topology
    v_com = (
        topo.masses[topo.pilots].sum()
        * run.config.launch_speed
        * math.cos(math.radians(run.config.launch_angle_deg))
        / topo.masses.sum()
    )
    ts = run.timeseries
    expected = ts["distance"].iloc[0] + v_com * ts["t"] + 0.5 * g * ts["t"] ** 2
    np.testing.assert_allclose(ts["distance"], expected, rtol=0, atol=1e-9)


def test_tidal_field_matches_eq8_to_first_order():
    """T r equals eq. (8) minus the frame's own acceleration, to O(|r| / R)."""
    cfg = tg.get_preset("chen2019")
    matrix, accel = field_terms(cfg)
    assert not accel.any()
    direction = np.asarray(cfg.radial_direction)
    R = cfg.orbit_radius * direction / np.linalg.norm(direction)
    for r in (np.array([100.0, 0, 0]), np.array([0, 50.0, 30.0]), np.array([-20.0, 10, 80])):
        exact = (
            -EARTH_MU * (R + r) / np.linalg.norm(R + r) ** 3 + EARTH_MU * R / np.linalg.norm(R) ** 3
        )
        # the neglected terms are of relative order |r| / R (about 2e-6 here)
        assert np.linalg.norm(matrix @ r - exact) < 1e-5 * np.linalg.norm(exact)


def test_tidal_gravity_moves_the_net_by_less_than_its_analytic_bound():
    """On a geostationary orbit the tidal term is a fraction of a millimetre over a run."""
    common = dict(
        distance_reference="system", snapshot_interval=0.0, t_max=1.5, w_end=0.01, w_arm=10.0
    )  # both runs end at t_max, sampled at the same times
    with_tide = tg.simulate(np.zeros(5), **common)
    without = tg.simulate(np.zeros(5), gravity_model="none", **common)
    t = with_tide.timeseries["t"].to_numpy()
    r_max = np.abs(with_tide.final_positions).max() * 1.5
    bound = 0.5 * 3 * EARTH_MU / with_tide.config.orbit_radius**3 * r_max * t**2
    assert bound.max() < 1e-5
    # the centre of mass feels the field at its own position (internal forces cancel), so
    # chaos inside the net does not move it; the tide shifts it by the bound at most
    gap = np.abs(with_tide.timeseries["distance"].to_numpy() - without.timeseries["distance"])
    assert (gap <= bound + 1e-12).all()
    assert with_tide.timeseries["external_work"].abs().max() < 1e-3


@pytest.mark.parametrize("layout", ["corner", "cells", "none"])
def test_every_diagonal_layout_conserves_momentum(layout):
    run = tg.simulate(
        np.full(5, 2.0), diagonals=layout, gravity_model="none", snapshot_interval=0.0, t_max=1.0
    )
    from tethernet_gym.simulation import launch_state

    _, v0 = launch_state(run.config, run.topology)
    m = run.topology.masses[:, None]
    np.testing.assert_allclose((m * run.final_velocities).sum(0), (m * v0).sum(0), atol=1e-9)
