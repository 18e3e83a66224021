"""Same inputs, same bits: alone or in a batch, now or later."""

import numpy as np

import tethernet_gym as tg


def test_same_inputs_same_bits(x_star):
    a = tg.simulate(x_star)
    b = tg.simulate(x_star)
    assert a.timeseries.equals(b.timeseries)
    assert a.metrics == b.metrics


def test_batch_gives_the_bits_of_single_runs(x_star):
    designs = [x_star, np.zeros(5), np.full(5, 3.0), x_star[::-1]]
    batch = tg.simulate_batch(designs)
    for x, run in zip(designs, batch, strict=True):
        alone = tg.simulate(x)
        assert run.timeseries.equals(alone.timeseries)
        assert np.array_equal(run.final_positions, alone.final_positions)
        assert run.metrics == alone.metrics


def test_start_noise_is_seeded():
    a = tg.simulate(np.zeros(5), start_noise=1e-4, seed=3, snapshot_interval=0.0)
    b = tg.simulate(np.zeros(5), start_noise=1e-4, seed=3, snapshot_interval=0.0)
    c = tg.simulate(np.zeros(5), start_noise=1e-4, seed=4, snapshot_interval=0.0)
    assert a.metrics == b.metrics
    assert a.metrics["de"] != c.metrics["de"]


def test_runs_may_differ_in_drag_and_gravity_within_one_batch(x_star):
    from tethernet_gym.simulation import simulate_launches

    base = tg.get_preset("chen2019").replace(snapshot_interval=0.0, t_max=2.0)
    configs = [
        base,
        base.replace(air_density=1.2, pilot_drag_area=2e-3),
        base.replace(gravity_model="uniform", gravity_vector=(0.0, -9.81, 0.0)),
        base.replace(seed=7),
    ]
    batch = simulate_launches([x_star] * len(configs), configs)
    for cfg, run in zip(configs, batch, strict=True):
        alone = tg.simulate(x_star, cfg)
        assert run.timeseries.equals(alone.timeseries)
    assert len({r.metrics["de"] for r in batch}) == len(configs)


def test_snapshot_times_are_the_times_they_were_taken():
    run = tg.simulate(np.zeros(5), snapshot_interval=0.03333, dt=1e-4)
    every = round(0.03333 / 1e-4)
    t = run.snapshots.t
    np.testing.assert_allclose(t[:-1], np.arange(len(t) - 1) * every * 1e-4, rtol=1e-12)
    assert t[-1] <= run.metrics["t_end"] + 1e-12
