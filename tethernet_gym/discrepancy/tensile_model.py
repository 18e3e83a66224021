"""The band law of eqs. (1)-(5) in vectorised NumPy, with the tensile-test effects switched in.

A second implementation of :func:`tethernet_gym.tensile.run_tensile`: stitch k is broken at
sample t exactly when the running maximum of the band length has reached its break length
(breaking depends on nothing else), so the whole force history is a few array operations
instead of a time loop. With every effect off it gives the simulator's numbers to round-off
(``tests/test_discrepancy_tensile.py`` checks it).

The effects (parameters in :mod:`tethernet_gym.discrepancy.effects`):

stitch_friction         a Coulomb force ``friction_N`` while the band is tearing: from the
                        first stitch going taut until the last stitch breaks, while the band
                        lengthens (threads sliding through the fabric);
stiffness_hardening     f_k = Ks s (1 + h (s / lsmax)^2): a stitch stiffens as it nears its
                        break, its force at the break (1 + h) times the linear law's;
stitch_strength_scatter stitch k breaks at stretch ``lsmax * factor_k`` instead of lsmax;
extra_damping           the stitch damping is Cs + ``extra_Cs`` per taut stitch.

``stitch_stiffness_factor`` and ``stick_slip_N`` exist only so that
:mod:`tethernet_gym.discrepancy.synth` can hide effects outside the library; no candidate
uses them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from tethernet_gym.tensile import pull_history


@dataclass(frozen=True)
class BandLaw:
    """The knobs of the band law beyond eqs. (1)-(5); the defaults are the paper's law."""

    friction_N: float = 0.0
    hardening: float = 0.0
    break_factors: tuple[float, ...] | None = None
    extra_Cs_Ns_per_m: float = 0.0
    stitch_stiffness_factor: float = 1.0
    stick_slip_N: float = 0.0
    stick_slip_period_m: float = 2e-3


def stitch_geometry(cfg) -> tuple[np.ndarray, float]:
    geo = cfg.geometry()
    return geo.stitch_rest_lengths, geo.max_stitch_stretch


def band_force(
    cfg, elongation: np.ndarray, rate: np.ndarray, law: BandLaw = BandLaw()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Force (N, as the load cell records it), broken-stitch count and elastic energy (J)
    along a band-length history.

    ``cfg`` is a :class:`~tethernet_gym.tensile.TensileConfig` (band constants); ``rate`` is
    dL/dt at each sample.
    """
    L = np.asarray(elongation, dtype=float)
    v = np.asarray(rate, dtype=float)
    rest, lsmax = stitch_geometry(cfg)
    n = rest.shape[0]
    factors = np.ones(n) if law.break_factors is None else np.asarray(law.break_factors, float)
    if factors.shape != (n,):
        raise ValueError(f"break_factors: expected {n} values (n_stitches), got {factors.shape}")
    brk = rest + lsmax * factors
    running_max = np.maximum.accumulate(L)
    unbroken = running_max[:, None] < brk[None, :]
    stretch = L[:, None] - rest[None, :]
    taut = unbroken & (stretch > 0.0)
    ks = cfg.Ks_N_per_m * law.stitch_stiffness_factor
    s = np.where(taut, stretch, 0.0)
    elastic_force = ks * s
    energy = 0.5 * ks * s * s
    if law.hardening:
        u2 = (s / lsmax) ** 2
        elastic_force = elastic_force * (1.0 + law.hardening * u2)
        energy = energy * (1.0 + 0.5 * law.hardening * u2)
    cs = cfg.Cs_Ns_per_m + law.extra_Cs_Ns_per_m
    per_stitch = np.where(taut, np.maximum(elastic_force + cs * v[:, None], 0.0), 0.0)
    force = per_stitch.sum(axis=1)
    if law.friction_N or law.stick_slip_N:
        tearing = tearing_mask(cfg, L, v, brk)
        slide = law.friction_N
        if law.stick_slip_N:
            # stick-slip: the tearing force pulses as each stitch hole catches and lets go
            phase = 2.0 * np.pi * (L - rest[0]) / law.stick_slip_period_m
            slide = slide + law.stick_slip_N * 0.5 * (1.0 + np.sin(phase))
        force = force + np.where(tearing, slide, 0.0)
    broken = (~unbroken).sum(axis=1)
    return force * cfg.load_cell_gain, broken, (energy * taut).sum(axis=1)


def tearing_mask(cfg, L: np.ndarray, v: np.ndarray, brk: np.ndarray) -> np.ndarray:
    """Samples at which the band is tearing: lengthening, longer than L0, stitches left."""
    rest, _ = stitch_geometry(cfg)
    running_max = np.maximum.accumulate(L)
    return (L > rest[0]) & (running_max < brk.max()) & (v > 0.0)


def tensile_curve(cfg, law: BandLaw = BandLaw(), *, elongation=None, time_s=None) -> pd.DataFrame:
    """The curve ``run_tensile`` gives (same columns), for the band law ``law``.

    Without ``elongation`` the band is pulled at ``cfg.pull_speed_m_per_s`` from
    ``initial_length_m`` to ``end_length``, sampled at ``sample_rate_hz``, as in
    :func:`tethernet_gym.tensile.run_tensile`.
    """
    time_s, elongation, rate = pull_history(cfg, elongation=elongation, time_s=time_s)
    force, broken, energy = band_force(cfg, elongation, rate, law)
    return pd.DataFrame(
        {
            "time_s": time_s,
            "elongation_m": elongation,
            "force_N": force,
            "broken_stitches": broken,
            "elastic_energy_J": energy,
        }
    )
