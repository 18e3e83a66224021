"""A model variant: the nominal model plus an ordered list of effects with their values."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from tethernet_gym.discrepancy.effects import Effect, get_effect
from tethernet_gym.discrepancy.parameters import fields_of, is_parameter, parameter_effect


@dataclass(frozen=True)
class Term:
    """One effect switched on: its parameter values and, for non-least-squares effects
    (stitch scatter), its fitted state."""

    effect: Effect
    values: dict
    state: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.effect.name


@dataclass(frozen=True)
class ModelSpec:
    terms: tuple[Term, ...] = ()

    @property
    def names(self) -> list[str]:
        return [t.name for t in self.terms]

    def with_term(self, term: Term) -> ModelSpec:
        return ModelSpec(self.terms + (term,))

    def parameters(self) -> dict[str, dict]:
        return {t.name: dict(t.values) for t in self.terms}

    def law_kwargs(self) -> dict:
        kw: dict = {}
        for t in self.terms:
            kw.update(t.effect.law_terms(t.values, t.state))
        return kw

    def config_overrides(self) -> dict:
        """Tensile: the TensileConfig fields the parameter terms correct."""
        ov: dict = {}
        for t in self.terms:
            ov.update(t.effect.config_overrides(t.values))
        return ov

    def overrides(self, cfg) -> dict:
        ov: dict = {}
        for t in self.terms:
            ov.update(t.effect.overrides(t.values, cfg))
        return ov

    def to_json(self) -> list[dict]:
        out = []
        for t in self.terms:
            item = {"name": t.name, "parameters": dict(t.values)}
            if t.effect.tier == "parameter":
                item["nominal"] = t.effect.nominal
            if t.state:
                item["state"] = {
                    k: list(v) if isinstance(v, tuple) else v for k, v in t.state.items()
                }
            out.append(item)
        return out

    @classmethod
    def from_json(cls, items: list[dict], experiment: str) -> ModelSpec:
        """Terms from a model.json's ``effects``; every value checked (a number, finite, within
        the parameter's bounds), errors naming the effect and the parameter."""
        if not isinstance(items, list):
            raise ValueError(f"must be a list of effects, got {type(items).__name__}")
        terms = []
        for item in items:
            if not isinstance(item, dict) or not isinstance(item.get("name"), str):
                raise ValueError(f"{item!r}: each effect is an object with a name")
            name = item["name"]
            if is_parameter(name):
                field = fields_of(name)[0]
                nominal = _number(item.get("nominal"), f"{name}.nominal")
                eff = parameter_effect(experiment, field, nominal)
            else:
                eff = get_effect(name, experiment)
            pars = item.get("parameters")
            if not isinstance(pars, dict):
                raise ValueError(f"{name}.parameters: must be an object")
            values = {}
            for p in eff.parameters:
                if p.name not in pars:
                    raise ValueError(f"{name}.{p.name}: missing")
                v = _number(pars[p.name], f"{name}.{p.name}")
                if not p.lower <= v <= p.upper:
                    raise ValueError(
                        f"{name}.{p.name}={v:g}: outside [{p.lower:g}, {p.upper:g}] {p.unit}"
                    )
                values[p.name] = v
            state = item.get("state") or {}
            if not isinstance(state, dict):
                raise ValueError(f"{name}.state: must be an object")
            state = dict(state)
            if "break_factors" in state:
                bf = state["break_factors"]
                if not isinstance(bf, list):
                    raise ValueError(f"{name}.state.break_factors: must be a list of numbers")
                lo, hi = eff.extra.get("factor_bounds", (0.0, math.inf))
                vals = tuple(_number(v, f"{name}.state.break_factors") for v in bf)
                if any(not lo <= v <= hi for v in vals):
                    raise ValueError(f"{name}.state.break_factors: each must lie in [{lo}, {hi}]")
                state["break_factors"] = vals
            terms.append(Term(eff, values, state))
        return cls(tuple(terms))


def _number(v, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where}={v!r}: must be a finite number")
    return float(v)
