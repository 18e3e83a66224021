"""Line families as materials: linear density per family and mesh-independent damping."""

import math

import numpy as np
import pytest

import tethernet_gym as tg
from tethernet_gym.config import ConfigError
from tethernet_gym.lines import damping_times, family_lengths, linear_densities
from tethernet_gym.topology import DIAGONAL, RISER, build_topology


def _family_mass(topo, kind_mask):
    return float((topo.element_rest[kind_mask]).sum())


def test_default_spreads_net_mass_uniformly_and_masses_add_up():
    """Fails if lumping loses or invents mass, or the default stops being uniform."""
    cfg = tg.get_preset("chen2019")
    topo = build_topology(cfg)
    rho = linear_densities(cfg)
    assert rho[0] == rho[1] == rho[2] == pytest.approx(cfg.net_mass / topo.element_rest.sum())
    assert topo.masses.sum() == pytest.approx(cfg.total_mass, rel=1e-12)
    assert sum(family_lengths(cfg)) == pytest.approx(topo.element_rest.sum(), rel=1e-12)


def test_given_densities_set_each_familys_mass():
    """Each family weighs rho * its length; the families left at 0 share the rest."""
    cfg = tg.get_preset("chen2019").replace(diagonal_linear_density=3e-3)
    topo = build_topology(cfg)
    lengths = family_lengths(cfg)
    rho = linear_densities(cfg)
    assert rho[1] == 3e-3
    assert (
        rho[0]
        == rho[2]
        == pytest.approx((cfg.net_mass - 3e-3 * lengths[1]) / (lengths[0] + lengths[2]))
    )
    assert topo.masses.sum() == pytest.approx(cfg.net_mass + 4 * cfg.pilot_mass, rel=1e-12)
    full = cfg.replace(thread_linear_density=1e-3, riser_linear_density=2e-3)
    expect = 1e-3 * lengths[0] + 3e-3 * lengths[1] + 2e-3 * lengths[2]
    assert full.total_mass == pytest.approx(expect + 4 * full.pilot_mass, rel=1e-12)
    assert build_topology(full).masses.sum() == pytest.approx(full.total_mass, rel=1e-12)


def test_given_densities_heavier_than_net_mass_is_a_config_error():
    with pytest.raises(ConfigError, match="net_mass"):
        tg.get_preset("chen2019").replace(diagonal_linear_density=1.0)


def test_damping_is_tau_times_stiffness_and_ignores_the_mesh():
    """c = tau k per segment; the same line refined keeps tau, so c l0 = tau EA is fixed.

    Fails if damping goes back to the end knots' masses (c would change with n_knots at a
    rate that is not 1 / l0)."""
    base = tg.get_preset("chen2019")
    for n in (6, 10, 19):
        topo = build_topology(base.replace(n_knots=n))
        tau = topo.element_damping / topo.element_stiffness
        riser = topo.element_kind == RISER
        diag = topo.element_kind == DIAGONAL
        assert np.allclose(tau[riser], base.riser_damping_time, rtol=1e-12)
        assert np.allclose(tau[diag], base.diagonal_damping_time, rtol=1e-12)
        assert np.allclose(tau[~(riser | diag)], base.thread_damping_time, rtol=1e-12)


def test_damping_ratio_is_that_of_the_lines_fundamental_mode():
    """Derived tau = 2 zeta / omega_1 with omega_1 = (pi / L) sqrt(EA / rho), from the line,
    not the mesh: the same for any n_knots."""
    cfg = tg.get_preset("chen2019").replace(
        thread_damping_time=-1.0,
        diagonal_damping_time=-1.0,
        riser_damping_time=-1.0,
        thread_linear_density=7e-4,
        diagonal_linear_density=2e-3,
        riser_linear_density=1e-3,
    )
    rho = linear_densities(cfg)[0]
    omega = math.pi / cfg.side_length * math.sqrt(cfg.thread_EA / rho)
    assert damping_times(cfg)[0] == pytest.approx(2 * cfg.thread_damping_ratio / omega)
    assert damping_times(cfg.replace(n_knots=19)) == pytest.approx(damping_times(cfg))
