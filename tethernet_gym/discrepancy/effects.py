"""The library of candidate effects: named, documented extensions of the two models.

Each effect has physical parameters with units, bounds and a default magnitude (what
``tethernet synth`` hides when no ``--param`` is given). Tensile effects change the band law
(:class:`~tethernet_gym.discrepancy.tensile_model.BandLaw`); deployment effects are overrides
of the simulator's own :class:`~tethernet_gym.config.NetConfig`, so a corrected deployment
model is an ordinary preset plus overrides that ``tethernet simulate`` runs unchanged.

Canonical names (docs/interfaces.md): tensile ``stitch_friction``, ``stiffness_hardening``,
``stitch_strength_scatter``, ``extra_damping``; deployment ``aero_drag``, ``gravity``,
``launch_speed_loss``.

Identifiability, stated once here and in ``docs/discrepancy.md``: a tensile test at one pull
speed separates extra damping (a force per taut stitch, so it follows the 3-4 taut stitches
of the stroke) from friction (one force for the whole band) only through that count; a test
at two speeds would separate them for good. In the deployment, drag and a launch-speed loss
both slow the pilots, but a speed loss does so from the first frame (a deficit growing like
t) and drag only once the net is pulled out and fast (growing like t^2 and faster).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    lower: float
    upper: float
    default: float  # what synth hides when no --param is given
    doc: str
    initial: float = 0.0  # where the fit starts: no effect
    #: deployment: half-width of the first ensemble's spread in this parameter (a size the
    #: trajectories answer to clearly above their chaotic spread, small enough to be linear)
    probe: float = 1.0


@dataclass(frozen=True)
class Effect:
    """One candidate effect. ``fitted`` parameters are found by bounded least squares;
    an effect with ``fitted=False`` (stitch scatter) has a state fitted its own way and
    parameters that summarise it."""

    name: str
    experiment: str
    summary: str
    doc: str
    parameters: tuple[Parameter, ...]
    fitted: bool = True
    extra: dict = field(default_factory=dict)
    #: "library" (a physical effect the nominal model lacks) or "parameter" (a nominal
    #: parameter refitted, :mod:`tethernet_gym.discrepancy.parameters`)
    tier: str = "library"

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def bounds(self, context: Any) -> list[tuple[float, float]]:
        """(lower, upper) of each parameter for this experiment's nominal config."""
        out = []
        for p in self.parameters:
            hi = p.upper
            if self.name == "launch_speed_loss":
                hi = 0.5 * float(context.launch_speed)
            out.append((p.lower, hi))
        return out

    def dof(self, context: Any) -> int:
        """Free parameters, for the information criterion."""
        if self.name == "stitch_strength_scatter":
            return int(context.n_stitches)
        return len(self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    # -- how the effect enters the model --------------------------------------------------
    def config_overrides(self, values: dict) -> dict:
        """Tensile: TensileConfig fields the term changes (library effects change none)."""
        return {}

    def law_terms(self, values: dict, state: dict | None) -> dict:
        """Tensile: keyword arguments of BandLaw."""
        if self.name == "stitch_friction":
            return {"friction_N": values["friction_N"]}
        if self.name == "stiffness_hardening":
            return {"hardening": values["hardening"]}
        if self.name == "extra_damping":
            return {"extra_Cs_Ns_per_m": values["extra_Cs_Ns_per_m"]}
        if self.name == "stitch_strength_scatter":
            factors = (state or {}).get("break_factors")
            return {} if factors is None else {"break_factors": tuple(factors)}
        raise KeyError(self.name)

    def overrides(self, values: dict, cfg: Any) -> dict:
        """Deployment: NetConfig overrides (``cfg`` the nominal config)."""
        if self.name == "aero_drag":
            return {"air_density": float(values["air_density_kg_per_m3"])}
        if self.name == "gravity":
            g = (values["g_x_m_per_s2"], values["g_y_m_per_s2"], values["g_z_m_per_s2"])
            if not any(g):  # no uniform field: the nominal one (orbit: tidal, 1e-6 m/s^2)
                return {}
            return {"gravity_model": "uniform", "gravity_vector": tuple(float(v) for v in g)}
        if self.name == "launch_speed_loss":
            return {"launch_speed": float(cfg.launch_speed) - float(values["speed_loss_m_per_s"])}
        raise KeyError(self.name)


def scatter_of(factors) -> float:
    """break_scatter: RMS relative deviation of the stitches' break stretch from lsmax."""
    f = np.asarray(factors, dtype=float)
    return float(np.sqrt(np.mean((f - 1.0) ** 2)))


_TENSILE = (
    Effect(
        "stitch_friction",
        "tensile",
        "a tearing force while stitches slide",
        "A Coulomb force friction_N adds to the band force while the band tears: from the "
        "first stitch going taut (L > L0) until the last stitch breaks, while the band "
        "lengthens. Threads dragged through the fabric as the stitches give.",
        (Parameter("friction_N", "N", 0.0, 50.0, 1.0, "sliding (tearing) force of the band"),),
    ),
    Effect(
        "stiffness_hardening",
        "tensile",
        "stitch force growing faster than linear near its break",
        "Each stitch pulls Ks s (1 + hardening (s / lsmax)^2) instead of Ks s (s its stretch, "
        "lsmax of eq. (1)): at its break a stitch carries (1 + hardening) times the force of "
        "the linear law. Yarn stiffening as its fibres straighten.",
        (Parameter("hardening", "1", 0.0, 5.0, 0.3, "relative extra force at the break"),),
    ),
    Effect(
        "stitch_strength_scatter",
        "tensile",
        "stitches breaking at scattered extensions",
        "Stitch k breaks at stretch lsmax * f_k instead of lsmax (f_k in [0.2, 2]). The f_k "
        "are fitted one by one (each moves one force drop; exact 1-D search on the samples, "
        "a few sweeps); break_scatter = sqrt(mean((f_k - 1)^2)) summarises them and counts "
        "n_stitches free parameters in the information criterion. model.json keeps every f_k.",
        (
            Parameter(
                "break_scatter", "1", 0.0, 0.5, 0.1, "RMS relative scatter of the break stretch"
            ),
        ),
        fitted=False,
        extra={"factor_bounds": (0.2, 2.0)},
    ),
    Effect(
        "extra_damping",
        "tensile",
        "more stitch damping than Cs",
        "Each taut stitch damps with Cs + extra_Cs_Ns_per_m (eq. (4)). At one pull speed v it "
        "adds v * extra_Cs per taut stitch, so it is told from friction only by the count of "
        "taut stitches along the stroke.",
        (
            Parameter(
                "extra_Cs_Ns_per_m", "N s/m", 0.0, 2000.0, 40.0, "extra damping of each stitch"
            ),
        ),
    ),
)

_DEPLOYMENT = (
    Effect(
        "aero_drag",
        "deployment",
        "air drag on threads and pilot masses (ground or parabolic-flight test)",
        "Air of density air_density_kg_per_m3 around the net: quadratic drag on the threads "
        "(thread_diameter, thread_drag_coefficient, lumped into the knots) and on the pilot "
        "masses (pilot_drag_area), the simulator's own drag law. Sets the override "
        "air_density.",
        (
            Parameter(
                "air_density_kg_per_m3",
                "kg/m^3",
                0.0,
                2.0,
                1.225,
                "air density (sea level 1.225)",
                probe=0.2,
            ),
        ),
    ),
    Effect(
        "gravity",
        "deployment",
        "a uniform gravity field (a ground test's 1 g, or residual g)",
        "A uniform acceleration (g_x, g_y, g_z) in the o-xyz frame on every mass, replacing "
        "the orbit's tidal field (overrides gravity_model='uniform', gravity_vector). A "
        "ground test with the deployment axis horizontal has |g| = 9.81 m/s^2 across oz.",
        (
            Parameter("g_x_m_per_s2", "m/s^2", -20.0, 20.0, 0.0, "gravity along x", probe=1.0),
            Parameter("g_y_m_per_s2", "m/s^2", -20.0, 20.0, -9.81, "gravity along y", probe=1.0),
            Parameter("g_z_m_per_s2", "m/s^2", -20.0, 20.0, 0.0, "gravity along z", probe=1.0),
        ),
    ),
    Effect(
        "launch_speed_loss",
        "deployment",
        "pilot masses leaving slower than nominal",
        "All four pilot masses leave at launch_speed - speed_loss_m_per_s (launcher losses, "
        "friction in the barrels). Bounded by half the nominal launch speed.",
        (
            Parameter(
                "speed_loss_m_per_s",
                "m/s",
                0.0,
                1.0e3,
                1.0,
                "launch speed deficit (all pilots)",
                probe=0.3,
            ),
        ),
    ),
)

#: Every candidate effect, by name.
EFFECTS: dict[str, Effect] = {e.name: e for e in _TENSILE + _DEPLOYMENT}


def effects_for(experiment: str) -> tuple[Effect, ...]:
    return tuple(e for e in EFFECTS.values() if e.experiment == experiment)


def get_effect(name: str, experiment: str | None = None) -> Effect:
    if name not in EFFECTS:
        raise ValueError(f"effect {name!r}: unknown; candidates: {', '.join(EFFECTS)}")
    effect = EFFECTS[name]
    if experiment is not None and effect.experiment != experiment:
        names = ", ".join(e.name for e in effects_for(experiment))
        raise ValueError(
            f"effect {name!r} belongs to the {effect.experiment} experiment; "
            f"{experiment} effects: {names}"
        )
    return effect


def describe(context: dict | None = None) -> list[dict]:
    """The library as plain data (``tethernet effects --json``)."""
    out = []
    for e in EFFECTS.values():
        ctx = (context or {}).get(e.experiment)
        bounds = e.bounds(ctx) if ctx is not None else [(p.lower, p.upper) for p in e.parameters]
        out.append(
            {
                "name": e.name,
                "experiment": e.experiment,
                "summary": e.summary,
                "description": e.doc,
                "parameters": [
                    {
                        "name": p.name,
                        "unit": p.unit,
                        "lower": lo,
                        "upper": hi,
                        "default": p.default,
                        "description": p.doc,
                    }
                    for p, (lo, hi) in zip(e.parameters, bounds, strict=True)
                ],
                "free_parameters": "n_stitches" if not e.fitted else len(e.parameters),
            }
        )
    return out
