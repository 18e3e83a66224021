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
