"""The net's three line families as materials: length, linear density and material damping.

Families (the segments of each share one EA, one linear density and one damping time):
    ``thread``    contour and inner lines (the mesh), EA ``thread_EA``
    ``diagonal``  the diagonal lines, EA ``diagonal_EA``
    ``riser``     the four pilot risers, EA ``riser_EA``

Linear density (kg/m): a family's ``*_linear_density`` when it is > 0; the families left at 0
share what remains of ``net_mass`` in proportion to their length (all at 0: today's uniform
0.21 kg over every line). With all three given, the net's mass is their sum and ``net_mass``
is not used.

Material damping, Kelvin-Voigt: a line's tension is N = EA (eps + tau d eps / dt), so a
segment of rest length l0 has stiffness k = EA / l0 and damping c = tau EA / l0 = tau k. The
retardation time tau is a property of the material: refining the mesh changes neither it nor
any mode's damping ratio (a mode of angular frequency omega has zeta = tau omega / 2). A
family's ``*_damping_time`` >= 0 gives tau; a negative value (the default) derives it from
``thread_damping_ratio`` zeta as the damping ratio of that line's own fundamental axial mode,
the line (length L: the side for the mesh, the side times sqrt 2 for the diagonals, the
riser's length) held at both ends: omega_1 = (pi / L) sqrt(EA / rho), tau = 2 zeta / omega_1.
These functions read a config's fields and import nothing of the package, so the
configuration can use them to validate itself.
"""

from __future__ import annotations

import math
from typing import Any

FAMILIES = ("thread", "diagonal", "riser")


def family_lengths(cfg: Any) -> tuple[float, float, float]:
    """Total rest length of each family's segments (m), in the order of ``FAMILIES``."""
    n = cfg.n_knots
    h = cfg.side_length / (n - 1)
    grid = 2.0 * n * (n - 1) * h
    n_diag = {"corner": 2 * (n - 1), "cells": 2 * (n - 1) ** 2, "none": 0}.get(cfg.diagonals, 0)
    return grid, n_diag * h * math.sqrt(2.0), 4.0 * cfg.riser_length


def uses_net_mass(cfg: Any) -> bool:
    """Whether ``net_mass`` weighs anything: some family with segments takes its share of it
    (no linear density of its own). With all three densities given it is unused."""
    rho = (cfg.thread_linear_density, cfg.diagonal_linear_density, cfg.riser_linear_density)
    return any(r <= 0 < ln for r, ln in zip(rho, family_lengths(cfg), strict=True))


def given_line_mass(cfg: Any) -> float:
    """Mass of the families whose linear density is given (kg)."""
    rho = (cfg.thread_linear_density, cfg.diagonal_linear_density, cfg.riser_linear_density)
    return sum(r * ln for r, ln in zip(rho, family_lengths(cfg), strict=True) if r > 0)


def linear_densities(cfg: Any) -> tuple[float, float, float]:
    """Mass per length of each family (kg/m), by the rule of the module docstring."""
    rho = [cfg.thread_linear_density, cfg.diagonal_linear_density, cfg.riser_linear_density]
    lengths = family_lengths(cfg)
    open_length = sum(ln for r, ln in zip(rho, lengths, strict=True) if r <= 0)
    if open_length > 0:
        shared = (cfg.net_mass - given_line_mass(cfg)) / open_length
        rho = [r if r > 0 else shared for r in rho]
    return rho[0], rho[1], rho[2]


def line_mass(cfg: Any) -> float:
    """Mass of every line of the net, risers included (kg)."""
    return sum(r * ln for r, ln in zip(linear_densities(cfg), family_lengths(cfg), strict=True))


def damping_times(cfg: Any) -> tuple[float, float, float]:
    """Kelvin-Voigt retardation time tau of each family (s), c = tau k for each segment."""
    given = (cfg.thread_damping_time, cfg.diagonal_damping_time, cfg.riser_damping_time)
    ea = (cfg.thread_EA, cfg.diagonal_EA, cfg.riser_EA)
    line = (cfg.side_length, cfg.side_length * math.sqrt(2.0), cfg.riser_length)
    out = []
    for tau, stiffness, rho, length in zip(given, ea, linear_densities(cfg), line, strict=True):
        if tau >= 0:
            out.append(tau)
        else:
            omega_1 = math.pi / length * math.sqrt(stiffness / rho)
            out.append(2.0 * cfg.thread_damping_ratio / omega_1)
    return out[0], out[1], out[2]
