"""The second tier: the nominal model's own parameters as candidates (``parameter:FIELD``).

When no library effect explains the data, the next question is whether a parameter of the
nominal model is simply wrong: a heavier net, softer lines, another launch angle, a band
sewn differently. Each parameter the experiment exercises becomes a one-parameter candidate
whose value is the configuration field itself (``NetConfig`` for the deployment,
``TensileConfig`` for the tensile test), fitted within bounds around the nominal value,
scored by the same information criterion as the effects (:mod:`.selection`).

Which fields: those that move what the experiment measures.

deployment  masses (``pilot_mass``; ``net_mass`` only when some line family takes its share
            of it, lines.uses_net_mass), line stiffnesses and damping
            (``thread_EA``, ``diagonal_EA``, ``riser_EA``, ``thread_damping_ratio``), the
            launch (``launch_speed`` upwards only: a slower launch is the library's
            ``launch_speed_loss``; ``launch_angle_deg``), the risers' length; with a
            non-zero design also the bands (``stiffness_unit``, ``band_damping_time``,
            ``stitch_lag``, ``band_end_ratio``). The configuration has one launch speed and
            angle for all four pilots, so per-pilot launch conditions cannot be candidates.
tensile     the band's constants (``Ks_N_per_m``, ``Cs_Ns_per_m``, ``a``, ``L0_m``,
            ``LN_m``) and the rig's load cell (``load_cell_gain``: it records that factor
            times the band's force). The rig's other numbers (pull speed, sample rate) are
            not candidates because the model replays the measured length history and time
            stamps. At one pull speed a gain and Ks move the force alike (only the tiny Cs v
            share tells them apart), so an error of either comes out as the group
            ``parameter:Ks_N_per_m+load_cell_gain`` (:mod:`.identifiability`), which is the
            answer those data allow; a test at two speeds, or a calibrated cell, separates them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tethernet_gym.discrepancy.effects import Effect, Parameter
from tethernet_gym.lines import uses_net_mass

PREFIX = "parameter:"


@dataclass(frozen=True)
class FieldRange:
    """How far a field may move from its nominal value, and the ensemble's first probe."""

    field: str
    unit: str
    doc: str
    low: float = 0.5  # bounds: nominal * low .. nominal * high (relative fields)
    high: float = 2.0
    probe: float = 0.05  # relative half-width of the first ensemble's spread
    absolute: float | None = None  # angle-like fields: nominal +- absolute, probe in units
    cap: float | None = None  # a hard upper limit of the field (a lag fraction <= 1)


_DEPLOYMENT = (
    FieldRange("pilot_mass", "kg", "each pilot mass"),
    FieldRange("net_mass", "kg", "the net's threads and knots"),
    FieldRange("thread_EA", "N", "axial stiffness of the net's threads", probe=0.1),
    FieldRange("diagonal_EA", "N", "axial stiffness of the diagonal lines", probe=0.1),
    FieldRange("riser_EA", "N", "axial stiffness of the risers", probe=0.1),
    FieldRange("thread_damping_ratio", "1", "damping ratio of every line", probe=0.2),
    FieldRange("launch_speed", "m/s", "launch speed (upwards)", low=1.0, high=1.5, probe=0.02),
    FieldRange("launch_angle_deg", "deg", "launch angle from oz", absolute=15.0, probe=1.0),
    FieldRange("riser_length", "m", "rest length of the risers", probe=0.05),
)
_DEPLOYMENT_BANDS = (
    FieldRange("stiffness_unit", "N/m", "stitch stiffness per design unit", probe=0.1),
    FieldRange("band_damping_time", "s", "stitch damping Cs / Ks", probe=0.2),
    FieldRange("stitch_lag", "1", "stitch lag a", low=0.5, high=1.1, probe=0.05, cap=1.0),
    FieldRange("band_end_ratio", "1", "band length at the last break", low=0.5, high=1.2, cap=1.0),
)
_TENSILE = (
    FieldRange("Ks_N_per_m", "N/m", "stitch stiffness Ks", probe=0.05),
    FieldRange("Cs_Ns_per_m", "N s/m", "stitch damping Cs", low=0.0, high=5.0, probe=0.2),
    FieldRange("a", "1", "stitch lag a", low=0.5, high=1.5, probe=0.05, cap=1.0),
    FieldRange("L0_m", "m", "band length where the first stitch starts", probe=0.05),
    FieldRange("LN_m", "m", "band length where the last stitch breaks", low=0.7, high=1.3),
    FieldRange("load_cell_gain", "1", "gain of the rig's load cell", low=0.5, high=1.5),
)
_DEPLOYMENT_ALL = _DEPLOYMENT + _DEPLOYMENT_BANDS
RANGES = {f.field: f for f in _DEPLOYMENT + _DEPLOYMENT_BANDS + _TENSILE}


@dataclass(frozen=True)
class ParameterEffect(Effect):
    """A configuration field as a candidate: its one parameter is the field's value."""

    field_name: str = ""
    nominal: float = 0.0
    tier: str = "parameter"

    def bounds(self, context: Any) -> list[tuple[float, float]]:
        return [(p.lower, p.upper) for p in self.parameters]

    def dof(self, context: Any) -> int:
        return 1

    def law_terms(self, values: dict, state: dict | None) -> dict:
        return {}

    def overrides(self, values: dict, cfg: Any) -> dict:
        return {self.field_name: float(values[self.field_name])}

    def config_overrides(self, values: dict) -> dict:
        return {self.field_name: float(values[self.field_name])}


def parameter_effect(
    experiment: str, field: str, nominal: float, limits: tuple[float, float] | None = None
) -> ParameterEffect:
    """The candidate for ``field`` around its nominal value (``limits``: what the rest of
    the configuration allows, e.g. L0 below LN)."""
    if field not in RANGES:
        known = ", ".join(sorted(RANGES))
        raise ValueError(f"parameter:{field}: not a parameter candidate; known: {known}")
    rng = RANGES[field]
    nominal = float(nominal)
    if rng.absolute is not None:
        lo, hi, probe = nominal - rng.absolute, nominal + rng.absolute, rng.probe
    else:
        scale = abs(nominal) if nominal else 1.0
        lo, hi, probe = nominal * rng.low, nominal * rng.high, rng.probe * scale
        if rng.low == 0.0:  # a field whose nominal may be far too small (damping)
            hi = max(hi, 5.0 * scale)
    if rng.cap is not None:
        hi = min(hi, rng.cap)
    if limits is not None:
        lo, hi = max(lo, limits[0]), min(hi, limits[1])
    par = Parameter(field, rng.unit, lo, hi, nominal, rng.doc, initial=nominal, probe=probe)
    return ParameterEffect(
        f"{PREFIX}{field}",
        experiment,
        f"the nominal {rng.doc} is off",
        f"{field} of the nominal model refitted ({rng.doc}), nominal {nominal:g} {rng.unit}",
        (par,),
        field_name=field,
        nominal=nominal,
    )


def candidates(experiment: str, context: Any, design=None) -> tuple[ParameterEffect, ...]:
    """The parameter candidates of an experiment, around the nominal config ``context``."""
    if experiment == "tensile":
        fields = _TENSILE
    else:
        bands = design is not None and any(float(v) != 0.0 for v in design)
        fields = _DEPLOYMENT + (_DEPLOYMENT_BANDS if bands else ())
    out = []
    for rng in fields:
        if rng.field == "net_mass" and not uses_net_mass(context):
            continue  # every line family has its own density: the net's mass is their sum
        nominal = float(getattr(context, rng.field))
        if nominal == 0.0 and rng.absolute is None and rng.low != 0.0:
            continue  # a relative range around zero is no range
        limits = None
        if rng.field == "L0_m":  # the band's first stitch starts before its last breaks
            limits = (0.0, 0.5 * (context.L0_m + context.LN_m))
        elif rng.field == "LN_m":
            limits = (0.5 * (context.L0_m + context.LN_m), float("inf"))
        eff = parameter_effect(experiment, rng.field, nominal, limits)
        if eff.parameters[0].upper > eff.parameters[0].lower:
            out.append(eff)
    return tuple(out)


def is_parameter(name: str) -> bool:
    return name.startswith(PREFIX)


def fields_of(name: str) -> list[str]:
    """``parameter:A+B`` -> ``["A", "B"]``."""
    return name[len(PREFIX) :].split("+")
