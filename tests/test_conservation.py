"""Conservation laws of the net: momentum, angular momentum, energy and the energy ledger."""

import numpy as np
import pytest

import tethernet_gym as tg

FREE = dict(gravity_model="none", snapshot_interval=0.0)


def _momenta(run):
    topo = run.topology
    from tethernet_gym.simulation import launch_state

    p0, v0 = launch_state(run.config, topo)
    m = topo.masses[:, None]
    return (
        (m * v0).sum(0),
        (m * run.final_velocities).sum(0),
        (m * np.cross(p0, v0)).sum(0),
        (m * np.cross(run.final_positions, run.final_velocities)).sum(0),
    )


@pytest.mark.parametrize("design", ["zeros", "xstar"])
def test_momentum_and_angular_momentum_conserved_to_round_off(design, x_star):
    x = np.zeros(5) if design == "zeros" else x_star
    run = tg.simulate(x, **FREE)
    P0, P1, L0, L1 = _momenta(run)
    scale = np.abs(P0).max()
    np.testing.assert_allclose(P1, P0, rtol=0, atol=1e-11 * scale * run.metrics["steps"] ** 0.5)
    # central pair forces conserve angular momentum too
    lscale = np.abs(run.topology.masses[:, None] * run.final_positions).sum() * 20.0
    np.testing.assert_allclose(L1, L0, rtol=0, atol=1e-10 * lscale)


def test_centre_of_mass_moves_at_the_launch_momentum_speed():
    run = tg.simulate(np.zeros(5), **FREE)  # distance_reference="system", the default
    cfg, topo = run.config, run.topology
    # the launched mass is each pilot plus the half of its riser lumped into it
    launched = topo.masses[topo.pilots].sum()
    v_com = launched * cfg.launch_speed * np.cos(np.radians(cfg.launch_angle_deg))
    v_com /= topo.masses.sum()
    assert topo.masses.sum() == pytest.approx(cfg.total_mass, rel=1e-12)
    ts = run.timeseries
    d0 = ts["distance"].iloc[0]  # the start noise moves the centre by a micrometre or so
    np.testing.assert_allclose(ts["distance"] - d0, v_com * ts["t"], rtol=1e-9, atol=1e-9)


def _ledger(run):
    ts = run.timeseries
    total = (
        ts.kinetic_energy
        + ts.elastic_energy
        + ts.dissipated_energy
        + ts.released_energy
        - ts.external_work
    )
    return total.to_numpy()


def _undamped_energy_errors(dt_factor=1.0, members=6):
    """End-of-run drift and largest excursion of the undamped net, over noisy starts."""
    from tethernet_gym.simulation import simulate_launches

    base = tg.get_preset("chen2019")
    base = base.replace(
        thread_damping_ratio=0.0,
        thread_damping_time=0.0,
        diagonal_damping_time=0.0,
        riser_damping_time=0.0,
        dt=base.dt * dt_factor,
        **FREE,
    )
    configs = [base.replace(start_noise=1e-4 if s else 0.0, seed=s) for s in range(members)]
    drift, excursion = [], []
    for run in simulate_launches([np.zeros(5)] * members, configs):
        e = _ledger(run)
        assert run.timeseries.elastic_energy.max() > 0.01 * e[0]  # threads really were loaded
        drift.append(abs(e[-1] - e[0]) / e[0])
        excursion.append(np.abs(e - e[0]).max() / e[0])
    return np.array(drift), np.array(excursion)


def test_energy_conserved_without_damping_and_bands():
    """Drift under 0.5 % over the run at the preset's time step, for every start; the error
    is the integrator's (it falls as dt^2), not the bookkeeping's."""
    drift, excursion = _undamped_energy_errors()
    assert drift.max() < 5e-3
    assert np.median(excursion) < 5e-3
    _, finer = _undamped_energy_errors(dt_factor=0.5)
    # dt^2 gives 4x; the members are chaotic, so the median ratio scatters about it
    assert np.median(finer) < np.median(excursion) / 2.5


def test_energy_ledger_balances_with_damping_and_bands(x_star):
    run = tg.simulate(x_star, **FREE)
    ts = run.timeseries
    e = _ledger(run)
    assert ts.released_energy.iloc[-1] > 0 and ts.dissipated_energy.iloc[-1] > 0
    assert np.abs(e - e[0]).max() / e[0] < 1e-2


def test_released_energy_is_what_the_broken_stitches_held(x_star):
    """Each stitch breaks holding Ks lsmax^2 / 2 of its own band's Ks, plus at most one
    step's overshoot: the released energy lies between the sum over the broken stitches of
    their own Ks lsmax^2 / 2 and 5 % above it. Fails if a break loses or invents energy, or
    is booked with another band's stiffness (the classes span 15.6x)."""
    run = tg.simulate(x_star, gravity_model="none", snapshot_interval=0.05)
    cfg, topo = run.config, run.topology
    from tethernet_gym.bands import BandGeometry

    lsmax = BandGeometry(
        cfg.band_start_ratio * cfg.mesh_length,
        cfg.band_end_ratio * cfg.mesh_length,
        cfg.n_stitches,
        cfg.stitch_lag,
    ).max_stitch_stretch
    ks = x_star[topo.band_class] * cfg.stiffness_unit
    broken = run.snapshots.broken_stitches[-1]  # per band, at the end of the run
    assert broken.sum() == round(run.metrics["broken_fraction"] * cfg.n_stitches * topo.n_bands)
    held = float((broken * 0.5 * ks * lsmax**2).sum())
    released = run.timeseries.released_energy.iloc[-1]
    assert held > 0
    assert held <= released <= 1.05 * held, (released, held)


def test_zero_design_is_a_net_without_bands():
    with_zero_bands = tg.simulate(np.zeros(5), snapshot_interval=0.0)
    r = with_zero_bands.timeseries
    assert r.released_energy.iloc[-1] == 0.0
    assert with_zero_bands.metrics["broken_fraction"] == 0.0
    # identical to a run whose stitches are infinitely far from ever engaging
    far = tg.simulate(
        np.full(5, 1.0), band_start_ratio=50.0, band_end_ratio=60.0, snapshot_interval=0.0
    )
    pd_equal = (
        far.timeseries[["w", "distance", "max_tension"]].to_numpy()
        == r[["w", "distance", "max_tension"]].to_numpy()
    )
    assert pd_equal.all()


def test_ledger_balances_under_ground_gravity_and_drag(x_star):
    """A ground test: 1 g across the launch axis and air drag; their work enters the ledger."""
    run = tg.simulate(
        x_star,
        gravity_model="uniform",
        gravity_vector=(0.0, -9.81, 0.0),
        air_density=1.2,
        pilot_drag_area=2e-3,
        snapshot_interval=0.0,
    )
    ts = run.timeseries
    e = _ledger(run)
    assert abs(ts.external_work.iloc[-1]) > 0.05 * e[0]  # gravity and drag really worked
    assert np.abs(e - e[0]).max() / e[0] < 1e-2
