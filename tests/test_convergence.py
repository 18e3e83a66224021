"""Time-step convergence, judged on ensembles: single chaotic runs never converge."""

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym.simulation import simulate_launches


def _ensemble_de(design, dt, members=16, noise=1e-4):
    base = tg.get_preset("chen2019").replace(dt=dt, snapshot_interval=0.0)
    configs = [base.replace(start_noise=noise, seed=s + 1) for s in range(members)]
    runs = simulate_launches([design] * members, configs)
    assert not any(r.metrics["diverged"] for r in runs)
    return np.array([r.metrics["de"] for r in runs])


def test_ensemble_mean_de_converges_between_dt_and_dt_over_4():
    dt = tg.get_preset("chen2019").dt
    coarse = _ensemble_de(np.zeros(5), dt)
    fine = _ensemble_de(np.zeros(5), dt / 4)
    assert abs(coarse.mean() - fine.mean()) / fine.mean() < 0.02
    # the spread across members is real (chaos), and larger than the gap of the means
    assert coarse.std() > 0


@pytest.mark.slow
def test_x_star_ensemble_mean_converges_between_dt_and_dt_over_2(x_star):
    """16-member x* ensembles at dt and dt / 2: means within 2 standard errors of their
    difference. Fails if the scheme has a dt-dependent bias larger than the chaos' spread
    (stitch breaks are located to the step, a first-order effect, which this bounds).
    Measured (seeds 1-16, mean +- sd): 34.30 +- 3.2 m at dt = 1e-4 s, 34.39 +- 3.9 at 5e-5
    (2 s.e. 2.5); with ``locate_damper_onsets=False`` the x* mean moved by 1-2.5 m with dt,
    non-monotonically, more than 2 s.e. (v1: 41.45, 44.04, 42.65 at 1e-4, 5e-5, 2.5e-5)."""
    dt = tg.get_preset("chen2019").dt
    coarse = _ensemble_de(x_star, dt)
    fine = _ensemble_de(x_star, dt / 2)
    se = np.hypot(coarse.std(ddof=1), fine.std(ddof=1)) / np.sqrt(len(fine))
    assert abs(coarse.mean() - fine.mean()) <= 2 * se, (coarse.mean(), fine.mean(), se)
