"""What is recorded does not change what is computed: the output sampling is only output."""

import numpy as np

import tethernet_gym as tg


def test_metrics_do_not_depend_on_the_sampling(x_star):
    """sample_interval and snapshot_interval change the time series and the stored shapes,
    never the run: every metric is equal (to round-off; here bit for bit). Fails if the
    external field, the divergence check or any metric follows the sampling clock (the field
    held over sample_interval moved the uncontrolled peak from 205 to 200 N)."""
    base = tg.simulate(x_star, sample_interval=0.01, snapshot_interval=0.05)
    for sample, snapshot in ((0.0037, 0.0), (0.05, 0.01), (0.001, 0.1)):
        other = tg.simulate(x_star, sample_interval=sample, snapshot_interval=snapshot)
        for key, value in base.metrics.items():
            if isinstance(value, float):
                assert np.isclose(
                    other.metrics[key], value, rtol=1e-12, atol=1e-12, equal_nan=True
                ), key
            else:
                assert other.metrics[key] == value, key
        assert len(other.timeseries) != len(base.timeseries)
        np.testing.assert_array_equal(other.final_positions, base.final_positions)
