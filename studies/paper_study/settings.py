"""What sizes the paper study: its settings (the full and the quick form) and its constants."""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Metrics kept for every deployment assessed.
METRICS = (
    "de",
    "w_max",
    "flight_distance",
    "max_tension",
    "max_tension_distance",
    "rebound_pilot_vxy",
    "final_pilot_vz",
    "initial_pilot_vxy",
)

#: Seed of the held-out launches of TetherNetRobust-v0 (the same launches for every design
#: judged, so that designs are compared on common random numbers; never the training launches
#: of the benchmark's ``tethernetrobust-v0``, whose reset seed is 0).
HELDOUT_SEED = 20190

#: Optimisers of Fig. 18: the paper's RBFBS and the benchmark's baselines.
OPTIMIZERS = ("rbfbs", "random", "cmaes", "nsga2", "optuna-tpe", "ppo")

#: One-at-a-time sweep: the reconstructed (lost Table 1) values, each scaled by 1 + level.
#: ``band_start_ratio`` is 0 in chen2019 (the bands engage from the stowed state), so a
#: relative change does nothing; it moves instead by level x band_end_ratio (a share of the
#: stroke), upwards only. ``stitch_lag`` is capped at 1, its upper limit.
SWEEP_PARAMETERS = (
    "side_length",
    "thread_EA",
    "diagonal_EA",
    "riser_length",
    "riser_EA",
    "thread_damping_ratio",
    "band_end_ratio",
    "band_start_ratio",
    "stitch_lag",
    "stiffness_unit",
    "band_damping_time",
)


@dataclass(frozen=True)
class Settings:
    """Everything that sizes the study; the caches are keyed by these values."""

    preset: str = "chen2019"
    optimizers: tuple[str, ...] = OPTIMIZERS
    seeds: int = 10
    budget: int = 150
    compare_at: int = 100
    members: int = 16  # start-noise ensemble of every optimum
    noise: float = 1e-4  # m, the start-noise ensemble of docs/reconstruction.md section 3
    heldout_launches: int = 32  # TetherNetRobust-v0 launches judging a design
    robust_seeds: int = 3  # on the benchmark's tethernetrobust-v0 (its K launches)
    robust_budget: int = 100
    layout_seeds: int = 3
    layout_budget: int = 150
    sweep_levels: tuple[float, ...] = (-0.2, -0.1, 0.1, 0.2)
    sweep_members: int = 8
    sweep_parameters: tuple[str, ...] = SWEEP_PARAMETERS

    def __post_init__(self) -> None:
        for name in (
            "seeds",
            "budget",
            "compare_at",
            "members",
            "heldout_launches",
            "robust_budget",
            "layout_budget",
            "sweep_members",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}={v!r}: expected an integer >= 1")
        for name in ("robust_seeds", "layout_seeds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name}={v!r}: expected an integer >= 0")
        if self.compare_at > self.budget:
            raise ValueError(
                f"compare_at={self.compare_at!r}: must not exceed budget={self.budget!r}"
            )
        if "rbfbs" not in self.optimizers:
            raise ValueError(f"optimizers={self.optimizers!r}: the study needs rbfbs")
        unknown = sorted(set(self.sweep_parameters) - set(SWEEP_PARAMETERS))
        if unknown:
            raise ValueError(
                f"sweep_parameters: unknown {unknown[0]!r}; known: {', '.join(SWEEP_PARAMETERS)}"
            )
        if self.robust_seeds and self.preset != "chen2019":
            raise ValueError(
                f"robust_seeds={self.robust_seeds!r}: the benchmark's robust problem, "
                f"tethernetrobust-v0, is on chen2019, not {self.preset!r}; give 0"
            )
        if not (math.isfinite(self.noise) and self.noise > 0):
            raise ValueError(f"noise={self.noise!r}: expected a positive number (m)")


FULL = Settings()
QUICK = Settings(
    seeds=3,
    budget=30,
    compare_at=24,
    members=4,
    heldout_launches=8,
    robust_seeds=1,
    robust_budget=18,
    layout_seeds=1,
    layout_budget=18,
    sweep_levels=(-0.2, 0.2),
    sweep_members=4,
)
