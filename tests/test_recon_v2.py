"""chen2019-v2: its materials and mass budget, and the studies' energy ledger and phase peaks."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tethernet_gym as tg
from studies.band_ledger import energy_ledger
from studies.ensembles import phase_peaks
from tethernet_gym import kernels as K
from tethernet_gym.lines import line_mass, linear_densities
from tethernet_gym.presets import MESH_MATERIAL, ROPE_MATERIAL


def test_v2_mass_budget_and_materials():
    """The paper's 1.85 kg total and each family's mass from its EA through one material.

    Fails if a preset edit changes an EA without the linear density following, or lets the
    pilots' share drift from the total."""
    cfg = tg.get_preset("chen2019-v2")
    assert cfg.total_mass == pytest.approx(1.85, abs=1e-12)
    expected = (
        MESH_MATERIAL.density * cfg.thread_EA / MESH_MATERIAL.modulus,
        ROPE_MATERIAL.density * cfg.diagonal_EA / ROPE_MATERIAL.modulus,
        ROPE_MATERIAL.density * cfg.riser_EA / ROPE_MATERIAL.modulus,
    )
    assert linear_densities(cfg) == pytest.approx(expected, rel=1e-12)
    assert 4 * cfg.pilot_mass + line_mass(cfg) == pytest.approx(1.85, abs=1e-12)
    # the tested band's lag and damping time (section III.B)
    assert cfg.stitch_lag == 0.30
    assert cfg.band_damping_time == pytest.approx(0.923 / 628.7, rel=1e-12)


def test_v1_keeps_the_first_reconstruction():
    """chen2019-v1 holds the first reconstruction's calibrated values (docs/parameters.md)."""
    cfg = tg.get_preset("chen2019-v1")
    assert (cfg.side_length, cfg.riser_length, cfg.thread_EA, cfg.diagonal_EA) == (
        12.0,
        3.55,
        1.07e3,
        5.2e4,
    )
    assert (cfg.stitch_lag, cfg.band_end_ratio, cfg.stiffness_unit) == (0.894, 0.81, 4.52)
    assert cfg.band_damping_time == 0.0304


def test_v3_is_v2_with_its_two_band_values_and_is_the_default():
    """chen2019-v3 differs from v2 in the unit of x and LN alone, so it keeps v2's materials,
    mass budget and tested stitches; chen2019 is v3 under another name; v2 keeps the values
    its published numbers were computed with (docs/parameters.md)."""
    v2, v3 = tg.get_preset("chen2019-v2"), tg.get_preset("chen2019-v3")
    assert (v2.stiffness_unit, v2.band_end_ratio) == (4.54, 0.413)
    assert (v3.stiffness_unit, v3.band_end_ratio) == (1.5, 0.9)
    assert v3.replace(name=v2.name, stiffness_unit=4.54, band_end_ratio=0.413) == v2
    assert tg.get_preset("chen2019") == v3.replace(name="chen2019")


@pytest.mark.slow
def test_the_papers_x_star_is_a_local_optimum_of_the_default(x_star):
    """The paper presents x* as its optimiser's optimum; on the default no single-coordinate
    move of one stiffness unit raises the 16-member ensemble-mean de by more than 2 standard
    errors (results/chen2019/targets.md: largest z -0.1; chen2019-v2 fails it, z 4.0). A
    kernel or preset change that moves x* off the optimum fails here."""
    from studies.ensembles import local_optimality

    result = local_optimality(tg.get_preset("chen2019"), x_star, members=16)
    assert result["locally_optimal"], result["best_move"]


def test_band_damping_from_snapshots_matches_the_kernel():
    """With every thread undamped, the kernel's dissipation column is the stitches' damping
    alone: the ledger's band damping, integrated from snapshot band lengths, must agree.

    Fails if the ledger's stitch bookkeeping (which stitches act, the clamp, the rate) differs
    from the kernel's, or if the snapshot spacing is too coarse for the stitch dynamics."""
    cfg = tg.get_preset("chen2019-coarse").replace(
        thread_damping_time=0.0,
        diagonal_damping_time=0.0,
        riser_damping_time=0.0,
        band_damping_time=0.02,
        stitch_lag=0.3,
        band_start_ratio=0.0,
        band_end_ratio=0.4,
        t_max=1.5,
        seed=3,
    )
    ledger = energy_ledger(cfg, [2.0, 4.0, 6.0], every=1)
    kernel = tg.simulate([2.0, 4.0, 6.0], cfg).samples[-1, K.C_DISSIPATED]
    assert kernel > 1.0  # the bands did work: the check is not vacuous
    assert ledger["band_damping_J"] == pytest.approx(kernel, rel=0.03)
    assert abs(ledger["thread_damping_J"]) < 0.03 * kernel


def test_phase_peaks_reads_the_rebound_window():
    """A synthetic time series: the window opens when the radial speed halves, not before.

    Fails if the window opens at the first inward motion (missing the pulse's rising edge)
    or takes the whole run."""
    n = 100
    samples = np.zeros((n, K.N_COLUMNS))
    samples[:, K.C_T] = np.arange(n) * 0.01
    samples[:, K.C_DISTANCE] = np.arange(n) * 0.125
    samples[:, K.C_PILOT_VR] = np.linspace(14.0, -6.0, n)  # halves at sample 35
    samples[:, K.C_MAX_TENSION] = 10.0
    samples[10, K.C_MAX_TENSION] = 300.0  # the launch snap
    samples[40, K.C_MAX_TENSION] = 500.0  # the rebound pulse, while still moving outwards
    peaks = phase_peaks(samples)
    assert peaks["opening_peak"] == 300.0
    assert peaks["rebound_peak"] == 500.0
    assert peaks["rebound_peak_distance"] == pytest.approx(5.0)
    assert peaks["peak_phase"] == "rebound"


def test_tradeoff_keeps_measured_cells_when_its_grid_grows(tmp_path, monkeypatch):
    from studies import chen2019_v2_tradeoff as study

    calls = []
    real_cell = study.cell

    def counting_cell(cfg, *args):
        calls.append((cfg.stiffness_unit, cfg.band_end_ratio))
        return real_cell(cfg, *args)

    monkeypatch.setattr(study, "cell", counting_cell)
    common = ["--members", "2", "--optimality-members", "0", "--end-ratios", "0.413"]
    assert study.main([*common, "--units", "4.54", "--out", str(tmp_path)]) == 0
    first = json.loads((tmp_path / "tradeoff.json").read_text())["cells"]
    assert study.main([*common, "--units", "4.54,8", "--out", str(tmp_path)]) == 0
    assert calls == [(4.54, 0.413), (8.0, 0.413)]  # the first cell was not run again
    cells = json.loads((tmp_path / "tradeoff.json").read_text())["cells"]
    assert cells[0] == first[0] and len(cells) == 2
    # a larger unit at the same LN holds the band's stitches longer: fewer break
    assert cells[1]["broken"] < cells[0]["broken"]
    report = (tmp_path / "tradeoff.md").read_text()
    assert "| 4.54 (chen2019-v2) | 0.413 |" in report and "| 8 | 0.413 |" in report
    assert (tmp_path / "tradeoff.png").stat().st_size > 0


def test_tradeoff_rechecks_the_presets_cell_on_disjoint_members(tmp_path):
    from studies import chen2019_v2_tradeoff as study

    argv = ["--units", "4.54", "--end-ratios", "0.413", "--members", "2"]
    argv += ["--optimality-members", "2", "--recheck-seed", "5", "--recheck-members", "3"]
    assert study.main([*argv, "--out", str(tmp_path)]) == 0
    (c,) = json.loads((tmp_path / "tradeoff.json").read_text())["cells"]
    assert c["recheck"]["seed0"] == 5 and c["recheck"]["members"] == 3
    # other members, so other numbers: the recheck is not the first check read twice
    assert c["recheck"]["de_mean"] != c["de"]["mean"]
    assert "3 members, seeds 5..7" in (tmp_path / "tradeoff.md").read_text()
