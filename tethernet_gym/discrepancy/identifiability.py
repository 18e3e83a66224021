"""Parameters the data cannot tell apart: reported as a group with their correlation.

Two nominal parameters that move the measured channels the same way (a mass and a stiffness
that shift the same modes, a band's length and its stitch lag that move the same force
drops) fit the data about equally well. Naming either would be a confident guess, so when
the best parameter candidate of a round beats another parameter candidate, itself a
significant improvement on the base, by less than the tier's threshold (the same BIC margin
that decides whether a candidate is added at all), the two are one result: a group
``parameter:A+B``. The model applies the best of them (every member's own fit is reported);
the JSON gives the members' fitted values and the correlation of their estimates.

Correlation. Each member's fit ends with the whitened sensitivity of the residuals to its
parameter, j_i (the Jacobian of the least-squares fit, or of the deployment's ensemble
surrogate). A joint linearised fit of the members has covariance (J^T J)^-1, J = [j_1 ..
j_k]; its correlation matrix is what is reported (close to -1 or +1: the data see only one
combination of them).

Profile. chi^2 of the fit along one parameter's value, (a) the others at nominal and (b) the
others re-optimised (linearised in them about their own fits): a curve that stays flat under
(b) is a parameter the data cannot pin down on its own. ``report.profile_figure`` draws it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tethernet_gym.discrepancy.artefacts import represented
from tethernet_gym.discrepancy.fitting import fit
from tethernet_gym.discrepancy.spec import ModelSpec

#: Sensitivities this collinear make two parameters one combination to the data: their
#: group is judged again on the completed model (:func:`regroup`).
COLLINEAR = 0.999


@dataclass
class Group:
    """Parameter candidates of one round that the data do not tell apart."""

    fields: list[str]
    correlation: np.ndarray  # (k, k) of the estimates in a joint linearised fit
    members: list = field(default_factory=list)  # the members' Candidates, best first

    @property
    def name(self) -> str:
        return "parameter:" + "+".join(self.fields)

    def describe(self) -> str:
        r = self.correlation[0, 1:]
        bic = ", ".join(f"{c.effect} {c.delta_bic:.1f}" for c in self.members)
        return f"correlation {', '.join(f'{v:+.3f}' for v in r)}; delta_bic {bic}"

    def to_json(self) -> dict:
        return {
            "group": self.name,
            "fields": list(self.fields),
            "correlation": [[float(v) for v in row] for row in self.correlation],
            "delta_bic": {
                f: float(c.delta_bic) for f, c in zip(self.fields, self.members, strict=True)
            },
            "applied_in_model": self.fields[0],
        }


def sensitivity(cand) -> np.ndarray | None:
    """Whitened sensitivity of the residuals to the candidate's own (last) parameter."""
    J = cand.fit.jacobian
    return None if J is None else np.asarray(J)[:, -1]


def correlation(columns: list[np.ndarray]) -> np.ndarray:
    J = np.column_stack(columns)
    cov = np.linalg.pinv(J.T @ J)
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    return np.clip(cov / np.outer(sd, sd), -1.0, 1.0)


def group_of(best, trials: list, threshold: float) -> Group | None:
    """The group of ``best`` among this round's ``trials``, or None when the data single it
    out (or it is not a parameter)."""
    if best.fit.spec.terms[-1].effect.tier != "parameter":
        return None
    rivals = [
        c
        for c in trials
        if c is not best
        and c.fit.spec.terms[-1].effect.tier == "parameter"
        and c.delta_bic < -threshold
        and c.delta_bic - best.delta_bic < threshold
    ]
    if not rivals:
        return None
    members = [best] + sorted(rivals, key=lambda c: c.delta_bic)
    cols = [sensitivity(c) for c in members]
    if any(c is None for c in cols):
        corr = np.full((len(members), len(members)), np.nan)
    else:
        corr = correlation(cols)
    return Group([m.fit.spec.terms[-1].effect.field_name for m in members], corr, members)


def runner_up(best, trials: list):
    """The best other parameter candidate of the round (what the profile optimises over)."""
    others = [
        c for c in trials if c is not best and c.fit.spec.terms[-1].effect.tier == "parameter"
    ]
    return min(others, key=lambda c: c.delta_bic) if others else None


def profile(cand, others: list, n: int = 41) -> dict | None:
    """chi^2 along the candidate's parameter: alone, and with ``others`` re-optimised
    (linearised about their own fits). None when the fit keeps no surrogate."""
    fit = cand.fit
    if fit.surrogate is None:
        return None
    theta = np.asarray(fit.theta, dtype=float)
    term = fit.spec.terms[-1]
    name = term.effect.parameters[-1].name
    nominal = term.effect.nominal
    lo, hi = fit.box
    v_hat = theta[-1]
    se = fit.stderr.get(len(fit.spec.terms) - 1, {}).get(name, 0.0)
    half = max(abs(v_hat - nominal) * 1.5, 4.0 * se, 1e-12)
    grid = np.linspace(max(lo[-1], v_hat - half), min(hi[-1], v_hat + half), n)
    cols = [sensitivity(c) for c in others]
    Jo = np.column_stack([c for c in cols if c is not None]) if others else None
    alone, prof = [], []
    for v in grid:
        th = theta.copy()
        th[-1] = v
        r = fit.surrogate(th)
        alone.append(float(r @ r))
        if Jo is not None and Jo.size:
            beta, *_ = np.linalg.lstsq(Jo, -r, rcond=None)
            rr = r + Jo @ beta
            prof.append(float(rr @ rr))
    return {
        "parameter": name,
        "grid": grid,
        "alone": np.array(alone),
        "profiled": np.array(prof) if prof else None,
        "over": [c.fit.spec.terms[-1].effect.field_name for c in others],
        "nominal": nominal,
        "fitted": v_hat,
    }


def regroup(
    problem, spec, current, base, steps, groups, ambiguities, threshold_for, candidate, say
) -> None:
    """Groups judged again on the completed model.

    A round's BIC margin between two parameters is taken while later terms are still
    missing; when those leave a large misfit, a part in a million of it exceeds the margin
    and two parameters the data cannot tell apart (a tensile test's Ks and load-cell gain,
    with friction not yet added) look different. So each parameter term without a group is
    tried again against the other significant parameters of its round whose sensitivities
    are collinear with it (|correlation| >= COLLINEAR): the completed model with the term
    swapped for the other, refitted whole. Within the tier's threshold they are a group,
    and an ambiguity with a measurement artefact the group now holds is dropped.
    ``threshold_for(problem, candidate)`` and ``candidate(effect, fit, delta_bic, rms)`` are
    the selection's (it imports this module)."""
    for i, term in enumerate(spec.terms):
        if term.effect.tier != "parameter" or i in groups or i >= len(steps):
            continue
        best = next((c for c in steps[i] if c.effect == term.name), None)
        j0 = None if best is None else sensitivity(best)
        if j0 is None:
            continue
        thr = threshold_for(problem, best)
        members, cols = [best], [j0]
        for c in sorted(steps[i], key=lambda c: c.delta_bic):
            j = sensitivity(c)
            if c is best or c.fit.spec.terms[-1].effect.tier != "parameter" or j is None:
                continue
            collinear = abs(correlation([j0, j])[0, 1]) >= COLLINEAR
            if not (c.delta_bic < -thr and collinear):
                continue
            rest = tuple(t for k, t in enumerate(spec.terms) if k != i)
            f = fit(problem, ModelSpec(rest + (c.fit.spec.terms[-1],)), base)
            gap = f.bic - current.bic
            if gap < thr:
                members.append(candidate(c.effect, f, best.delta_bic + gap, c.rms))
                cols.append(j)
        if len(members) == 1:
            continue
        group = Group(
            [m.fit.spec.terms[-1].effect.field_name for m in members],
            correlation(cols),
            members,
        )
        groups[i] = group
        say(f"  {group.name}: the data cannot tell these apart on the completed model")
        amb = ambiguities.get(i)
        if amb is not None:
            held = represented(problem, group.fields)
            amb.rivals = [r for r in amb.rivals if r.shape not in held]
            amb.term = group.name
            if not amb.rivals:
                del ambiguities[i]
