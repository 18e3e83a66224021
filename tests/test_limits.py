"""Bounded work: every case the robustness review found hanging or eating memory is refused
before anything is allocated, with the field, its value and the limit named."""

import time

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym.limits import ENV_VAR, WorkLimitError, check_work, deployment_estimate
from tethernet_gym.tensile import TensileConfig, run_tensile


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        ({"dt": 1e-9}, "dt="),
        ({"n_knots": 300}, "n_knots=300"),
        ({"n_knots": 10000}, "n_knots=10000"),
        ({"t_max": 1e9}, "t_max="),
        (
            {"sample_interval": 1e-4, "snapshot_interval": 1e-4, "t_max": 1000.0, "dt": 1e-4},
            "snapshot_interval=",
        ),
        ({"n_stitches": 10_000_000}, "n_stitches=10000000"),
    ],
)
def test_deployments_beyond_the_limits_are_refused_at_once(overrides, field):
    """Fails if the check lets one through (the call would hang or allocate GBs: the time
    bound catches it) or if the message does not name the field."""
    cfg = tg.get_preset("chen2019").replace(**overrides)
    tic = time.perf_counter()
    with pytest.raises(WorkLimitError, match=field) as err:
        tg.simulate(np.zeros(cfg.design_length if cfg.n_knots < 50 else 1), cfg)
    assert time.perf_counter() - tic < 2.0
    assert "limit" in str(err.value) and "allow_large" in str(err.value)
    assert isinstance(err.value, ValueError)


def test_batch_memory_counts_every_run():
    cfg = tg.get_preset("chen2019").replace(snapshot_interval=1e-4, t_max=20.0)
    one = deployment_estimate(cfg)["bytes"]
    assert deployment_estimate(cfg, runs=64)["bytes"] == pytest.approx(64 * one)
    with pytest.raises(WorkLimitError, match="snapshot_interval"):
        tg.simulate_batch(np.zeros((64, 5)), cfg)


def test_tensile_sample_rate_and_stitch_count_are_bounded():
    with pytest.raises(WorkLimitError, match="sample_rate_hz=1000000000.0"):
        run_tensile(TensileConfig(sample_rate_hz=1e9))
    with pytest.raises(WorkLimitError, match="n_stitches=10000000"):
        run_tensile(TensileConfig(n_stitches=10_000_000, a=0.3))


def test_the_presets_and_the_paper_tensile_test_pass():
    for name in tg.PRESETS:
        check_work(tg.get_preset(name))
    check_work(TensileConfig())


def test_allow_large_and_the_environment_variable_lift_the_limits(monkeypatch):
    """Fails if the override is ignored (the check would raise)."""
    cfg = tg.get_preset("chen2019").replace(dt=1e-9)
    check_work(cfg, allow_large=True)
    monkeypatch.setenv(ENV_VAR, "1")
    check_work(cfg)
    monkeypatch.setenv(ENV_VAR, "0")
    with pytest.raises(WorkLimitError):
        check_work(cfg)
