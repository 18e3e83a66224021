"""A model variant: the nominal model plus an ordered list of effects with their values."""

from __future__ import annotations

from dataclasses import dataclass, field

from tethernet_gym.discrepancy.effects import Effect, get_effect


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

    def overrides(self, cfg) -> dict:
        ov: dict = {}
        for t in self.terms:
            ov.update(t.effect.overrides(t.values, cfg))
        return ov

    def to_json(self) -> list[dict]:
        out = []
        for t in self.terms:
            item = {"name": t.name, "parameters": dict(t.values)}
            if t.state:
                item["state"] = {
                    k: list(v) if isinstance(v, tuple) else v for k, v in t.state.items()
                }
            out.append(item)
        return out

    @classmethod
    def from_json(cls, items: list[dict], experiment: str) -> ModelSpec:
        terms = []
        for item in items:
            eff = get_effect(item["name"], experiment)
            values = {p.name: float(item["parameters"][p.name]) for p in eff.parameters}
            state = dict(item.get("state") or {})
            if "break_factors" in state:
                state["break_factors"] = tuple(float(v) for v in state["break_factors"])
            terms.append(Term(eff, values, state))
        return cls(tuple(terms))
