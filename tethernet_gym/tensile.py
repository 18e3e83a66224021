"""The EDB tensile test of paper section III.B: a band pulled at constant speed.

The test machine holds one end of the band and pulls the other at ``pull_speed_m_per_s``, so
the band length is L_AB(t) = ``initial_length_m`` + v t; the force is eq. (5), evaluated by the
same stitch law the net uses (:func:`tethernet_gym.kernels.band_force_series`).

Defaults are the paper's: L0 = 6.5 mm, L_Nxi = 0.1134 m, N_xi = 16, a = 30 %,
Ks = 628.7 N/m, Cs = 0.923 N s/m. The pull speed is not given; 5 mm/s (300 mm/min, a common
tensile-test rate) is our choice, and at that speed damping adds under 0.3 % to the force.

``mean_force_N`` is the mean force over the band's working stroke L0 <= L_AB <= L_Nxi (the
absorbed energy divided by the stroke). Quasi-statically that is
N_xi Ks lsmax^2 / (2 (L_Nxi - L0)) = 17.8 N with the paper's values, not the 4.82 N the paper
reports for its simulation: eqs. (1)-(5) with the printed parameters cannot give 4.8 N over the
stroke. The paper's mean would follow if it averaged over a pull about 3.7 times longer than
the stroke (0.39 m), or if Ks were about 170 N/m; which, it does not say.
``mean_force_full_N`` is the mean over the whole pull, for comparison.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import trapezoid

from tethernet_gym.bands import BandGeometry
from tethernet_gym.config import ConfigError, reject_unknown_keys
from tethernet_gym.kernels import band_force_series
from tethernet_gym.limits import check_work


@dataclass(frozen=True)
class TensileConfig:
    """A tensile test of one band; field names match the tensile sidecar of docs/interfaces.md."""

    L0_m: float = 6.5e-3
    LN_m: float = 0.1134
    n_stitches: int = 16
    a: float = 0.30
    Ks_N_per_m: float = 628.7
    Cs_Ns_per_m: float = 0.923
    pull_speed_m_per_s: float = 5.0e-3
    initial_length_m: float = 0.0
    final_length_m: float | None = None  # default: 1.1 * LN_m
    sample_rate_hz: float = 100.0
    #: the rig's load cell: it records ``load_cell_gain`` times the band's force. 1 (a
    #: calibrated cell) unless a model fitted to data says otherwise: to a test at one pull
    #: speed a gain off by g is the same data as Ks off by g (discrepancy parameter tier)
    load_cell_gain: float = 1.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ConfigError(f"{f.name}={v!r}: must be a finite number")
        self.geometry()  # validates L0, LN, n_stitches, a
        for key in ("Ks_N_per_m", "Cs_Ns_per_m", "initial_length_m"):
            if getattr(self, key) < 0:
                raise ConfigError(f"{key}={getattr(self, key)!r}: must be >= 0")
        for key in ("pull_speed_m_per_s", "sample_rate_hz", "load_cell_gain"):
            if getattr(self, key) <= 0:
                raise ConfigError(f"{key}={getattr(self, key)!r}: must be positive")
        if self.end_length <= self.initial_length_m:
            raise ConfigError(
                f"final_length_m={self.end_length!r}: must exceed initial_length_m="
                f"{self.initial_length_m!r}"
            )

    @property
    def end_length(self) -> float:
        return 1.1 * self.LN_m if self.final_length_m is None else float(self.final_length_m)

    def geometry(self) -> BandGeometry:
        try:
            return BandGeometry(self.L0_m, self.LN_m, int(self.n_stitches), self.a)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None

    def replace(self, **overrides: Any) -> TensileConfig:
        reject_unknown_keys(self, overrides, "tensile")
        clean = {}
        for k, v in overrides.items():
            if k == "n_stitches":
                if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v:
                    raise ConfigError(f"n_stitches={v!r}: must be an integer")
                v = int(v)
            elif v is not None and not isinstance(v, bool) and isinstance(v, (int, float)):
                v = float(v)
            clean[k] = v
        return dataclasses.replace(self, **clean)

    @classmethod
    def from_sidecar(cls, sidecar: dict) -> TensileConfig:
        """From a tensile sidecar dict (``band`` and ``pull_speed_m_per_s``)."""
        band = dict(sidecar.get("band", {}))
        if "pull_speed_m_per_s" in sidecar:
            band["pull_speed_m_per_s"] = sidecar["pull_speed_m_per_s"]
        return cls().replace(**band)


@dataclass(eq=False)
class TensileResult:
    config: TensileConfig
    curve: pd.DataFrame  # time_s, elongation_m, force_N, broken_stitches, elastic_energy_J

    @property
    def summary(self) -> dict:
        c = self.curve
        L = c["elongation_m"].to_numpy()
        F = c["force_N"].to_numpy()
        energy = float(trapezoid(F, L)) if len(L) > 1 else 0.0
        cfg = self.config
        stroke = (L >= cfg.L0_m) & (L <= cfg.LN_m)
        mean_stroke = float(F[stroke].mean()) if stroke.any() else 0.0
        return {
            "mean_force_N": mean_stroke,
            "mean_force_full_N": float(F.mean()),
            "max_force_N": float(F.max()),
            "max_force_elongation_m": float(L[int(np.argmax(F))]),
            "energy_J": energy,
            "broken_stitches": int(c["broken_stitches"].iloc[-1]),
            "n_stitches": int(cfg.n_stitches),
            "max_stitch_stretch_m": cfg.geometry().max_stitch_stretch,
            "quasi_static_mean_force_N": cfg.geometry().quasi_static_energy(cfg.Ks_N_per_m)
            / (cfg.LN_m - cfg.L0_m),
        }


def stitch_arrays(cfg: TensileConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rest length, break length, stiffness and damping of each stitch, eqs. (1)-(2)."""
    geo = cfg.geometry()
    n = geo.n_stitches
    return (
        geo.stitch_rest_lengths,
        geo.stitch_break_lengths,
        np.full(n, cfg.Ks_N_per_m),
        np.full(n, cfg.Cs_Ns_per_m),
    )


def length_rate(time_s: np.ndarray, elongation: np.ndarray) -> np.ndarray:
    """dL/dt from a length history (second-order differences, uneven spacing allowed)."""
    if len(time_s) < 2:
        return np.zeros_like(elongation)
    return np.gradient(elongation, time_s)


def pull_history(
    cfg: TensileConfig,
    *,
    elongation: np.ndarray | None = None,
    time_s: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time_s, band length, dL/dt) of a pull: by default at ``pull_speed_m_per_s`` from
    ``initial_length_m`` to ``end_length``, sampled at ``sample_rate_hz``; or the imposed
    ``elongation`` history with its ``time_s``."""
    if elongation is None:
        duration = (cfg.end_length - cfg.initial_length_m) / cfg.pull_speed_m_per_s
        n = int(math.floor(duration * cfg.sample_rate_hz)) + 1
        time_s = np.arange(n) / cfg.sample_rate_hz
        elongation = cfg.initial_length_m + cfg.pull_speed_m_per_s * time_s
        return time_s, elongation, np.full(n, cfg.pull_speed_m_per_s)
    if time_s is None:
        raise ValueError("time_s: required with an imposed elongation history")
    elongation = np.ascontiguousarray(elongation, dtype=float)
    time_s = np.ascontiguousarray(time_s, dtype=float)
    return time_s, elongation, length_rate(time_s, elongation)


def run_tensile(
    cfg: TensileConfig | None = None,
    *,
    elongation: np.ndarray | None = None,
    time_s: np.ndarray | None = None,
) -> TensileResult:
    """Pull a band; by default at constant speed over ``initial_length_m`` -> ``end_length``.

    ``elongation`` (with ``time_s``) imposes any measured length history instead, so the model
    can be replayed along an experiment's own samples.
    """
    cfg = cfg or TensileConfig()
    if elongation is None:
        check_work(cfg)  # an imposed history is already in memory: its cost is its length
    time_s, elongation, rate = pull_history(cfg, elongation=elongation, time_s=time_s)
    s_rest, s_break, s_k, s_c = stitch_arrays(cfg)
    force = np.empty_like(elongation)
    broken = np.empty(elongation.shape[0], dtype=np.int64)
    elastic = np.empty_like(elongation)
    band_force_series(
        elongation, np.ascontiguousarray(rate), s_rest, s_break, s_k, s_c, force, broken, elastic
    )
    force *= cfg.load_cell_gain  # what the load cell records (1: exactly the band's force)
    curve = pd.DataFrame(
        {
            "time_s": time_s,
            "elongation_m": elongation,
            "force_N": force,
            "broken_stitches": broken,
            "elastic_energy_J": elastic,
        }
    )
    return TensileResult(cfg, curve)
