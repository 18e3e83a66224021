"""The statistics: window scan, Ljung-Box, noise floor, the effects list."""

import json

import numpy as np

from tethernet_gym.cli import main
from tethernet_gym.discrepancy import residuals as R
from tethernet_gym.discrepancy.effects import EFFECTS


def test_window_scan_false_alarms_are_rare():
    rng = np.random.default_rng(1)
    n = 500
    x = np.arange(n) * 0.01
    hits = 0
    for _ in range(200):
        r = rng.normal(0, 1.0, n)
        hits += bool(R.scan("c", x, r, np.ones(n), chi2_test=True, n_tests=R.count_tests(n, True)))
    assert hits <= 8  # family-wise alpha 0.01: about 2 in 200


def test_window_scan_finds_and_places_a_bump():
    rng = np.random.default_rng(2)
    n = 1000
    x = np.arange(n) * 0.01
    r = rng.normal(0, 1.0, n)
    r[400:450] += 1.5
    w = R.scan("c", x, r, np.ones(n), n_tests=R.count_tests(n, False))
    assert len(w) == 1
    assert 3.6 <= w[0].start <= 4.1 and 4.3 <= w[0].end <= 4.6


def test_chaos_widens_the_window_test():
    rng = np.random.default_rng(3)
    n = 200
    x = np.arange(n) * 0.01
    drift = np.cumsum(rng.normal(0, 0.3, n))  # a smooth excursion like a chaotic one
    r = drift + rng.normal(0, 1.0, n)
    ens = np.cumsum(rng.normal(0, 0.3, (64, n)), axis=1)
    assert R.scan("c", x, r, np.ones(n), n_tests=R.count_tests(n, False))
    assert not R.scan("c", x, r, np.ones(n), chaos=ens, n_tests=R.count_tests(n, False))


def test_ljung_box():
    rng = np.random.default_rng(4)
    white = rng.normal(size=2000)
    ar = np.zeros(2000)
    for i in range(1, 2000):
        ar[i] = 0.5 * ar[i - 1] + white[i]
    assert R.ljung_box(white)[1] > 0.01
    assert R.ljung_box(ar)[1] < 1e-6


def test_effects_command_lists_the_canonical_names(capsys):
    assert main(["effects", "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    names = {e["name"] for e in js["effects"]}
    assert names == {
        "stitch_friction",
        "stiffness_hardening",
        "stitch_strength_scatter",
        "extra_damping",
        "aero_drag",
        "gravity",
        "launch_speed_loss",
    }
    for e in js["effects"]:
        for p in e["parameters"]:
            assert p["unit"] and p["lower"] < p["upper"]
    assert set(EFFECTS) == names
    assert main(["effects", "--all", "--json"]) == 0
    assert "off_library" in json.loads(capsys.readouterr().out)
