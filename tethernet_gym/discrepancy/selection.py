"""Stepwise selection of effects and the verdict: a name, ``"none"`` or ``"unexplained"``.

Stepwise. Start from the nominal model. Each round fits every remaining candidate together
with the effects already added (warm start), and scores it by

    delta_bic = BIC(base + candidate) - BIC(base)        (negative favours the candidate)

The best candidate is added when ``delta_bic < -ADD_THRESHOLD``; then the base changes (for
the deployment its chaos ensemble is rerun at the new model) and the next round starts, until
no candidate is left or none improves enough.

Verdict. After the last round the model is checked against the noise it claims:

* goodness of fit: chi^2 of the whitened residuals against its degrees of freedom,
  z = (chi^2 / dof - 1) / sqrt(2 / dof + v), v the relative variance of sigma^2 when sigma
  was estimated from the data (0 when the sidecar gives it); one-sided p-value;
* the window scan of :mod:`tethernet_gym.discrepancy.residuals` finds no window left;
* deployment: both again on the held-out frames (the rebound after full opening, which no fit
  has seen), the model's ensemble predicting them.

If both pass, the added effects explain the data: ``named_effect`` is the first one added, or
``"none"`` when none was needed. If either fails, a disagreement remains that no candidate
explains: ``"unexplained"`` (the effects that helped stay listed in ``effects``).

The thresholds were set on data with no hidden effect only (``benchmarks/
discrepancy_eval.py --calibrate``, seeds apart from the evaluation's; see
``docs/discrepancy.md``) and then fixed before any test with a hidden effect was run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import stats

from tethernet_gym.discrepancy import artefacts, identifiability
from tethernet_gym.discrepancy import parameters as P
from tethernet_gym.discrepancy import residuals as R
from tethernet_gym.discrepancy.effects import effects_for
from tethernet_gym.discrepancy.fitting import Fit, evaluate, fit
from tethernet_gym.discrepancy.spec import ModelSpec, Term

#: An effect is added when it lowers the BIC by more than this: max(10, 5 more than the most
#: negative delta_bic seen on null data), from ``results/discrepancy/calibration/
#: calibration.json`` (null calibration with the calibrated chen2019 preset: tensile 40 cases,
#: most negative +3.5; deployment 80 cases, -2.4).
ADD_THRESHOLD = {"tensile": 10.0, "deployment": 10.0}
#: The same for a nominal parameter (the second tier), by the same rule on the same null data.
PARAMETER_THRESHOLD = {"tensile": 10.0, "deployment": 10.0}
#: Rounds of the second tier (effects and parameters together, from the nominal model).
MAX_ROUNDS_PARAMETER = 3
#: The deployment's parameter screen refits this many of its strongest candidates in full
#: (each costs an ensemble fit).
SCREEN_KEEP = 4
#: The second tier's later rounds try the candidates that improved the fit alone: for the
#: deployment only the strongest five (each costs an ensemble fit); a tensile fit costs
#: milliseconds, so it keeps them all (with five, stitch friction never met an LN_m error).
LATER_ROUNDS_KEEP: dict[str, int | None] = {"tensile": None, "deployment": SCREEN_KEEP + 1}
#: Goodness-of-fit level: a model whose chi^2 is this improbable does not explain the data.
FIT_ALPHA = 0.001


@dataclass
class Candidate:
    effect: str
    fit: Fit
    delta_bic: float
    rms: float

    def to_json(self) -> dict:
        return {
            "effect": self.effect,
            "parameters": dict(self.fit.spec.terms[-1].values),
            "rms": self.rms,
            "delta_bic": self.delta_bic,
        }


@dataclass
class Check:
    chi2: float
    dof: int
    z: float
    p_value: float
    windows: list
    ljung_box_q: float
    ljung_box_p: float
    ljung_box_lags: int
    holdout: Check | None = None  # deployment: the rebound frames no fit has seen

    @property
    def passed(self) -> bool:
        own = self.p_value >= FIT_ALPHA and not self.windows
        return own and (self.holdout is None or self.holdout.passed)

    def to_json(self) -> dict:
        return {
            "chi2": self.chi2,
            "dof": self.dof,
            "chi2_per_dof": self.chi2 / max(self.dof, 1),
            "z": self.z,
            "p_value": self.p_value,
            "windows": len(self.windows),
            "ljung_box": {
                "q": self.ljung_box_q,
                "p_value": self.ljung_box_p,
                "lags": self.ljung_box_lags,
            },
            "passed": self.passed,
            "holdout": None if self.holdout is None else self.holdout.to_json(),
        }


@dataclass
class Selection:
    spec: ModelSpec
    fit: Fit
    base: object
    nominal_base: object
    steps: list[list[Candidate]] = field(default_factory=list)
    before: Check | None = None
    after: Check | None = None
    #: term index -> the parameters the data cannot tell from that term's (identifiability)
    groups: dict = field(default_factory=dict)
    #: "library" or, when no library effect explained the data, "parameter"
    tier: str = "library"
    #: the library stage's selection, when the parameter tier ran after it
    library: Selection | None = None
    #: the parameter candidates at the nominal model (when asked for: calibration)
    parameter_screen: list[Candidate] = field(default_factory=list)
    #: term index -> the measurement artefacts the data cannot tell from that term's
    #: correction (artefacts.py): such a correction is never named
    ambiguities: dict = field(default_factory=dict)

    @property
    def display_names(self) -> list[str]:
        """The terms' names, a group's (``parameter:A+B``) for a term the data cannot tell
        from other parameters."""
        return [
            self.groups[i].name if i in self.groups else t.name
            for i, t in enumerate(self.spec.terms)
        ]

    @property
    def named_effect(self) -> str:
        if not self.after.passed or self.ambiguities:
            return "unexplained"
        return self.display_names[0] if self.spec.terms else "none"


def rms_of(problem, spec: ModelSpec, base, prediction=None) -> float:
    raw = problem.raw(spec, base, prediction)
    n_meas = 1 if problem.experiment == "tensile" else 12
    return R.rms(raw.residual[:, :n_meas])


def _check(problem, r: np.ndarray, k: int, windows: list) -> Check:
    chi2 = float(r @ r)
    dof = max(int(r.size) - k, 1)
    var = 2.0 / dof + problem.noise.rel_var
    z = (chi2 / dof - 1.0) / math.sqrt(var)
    p = float(stats.norm.sf(z))
    q, lb_p, lags = R.ljung_box(r)
    return Check(chi2, dof, z, p, windows, q, lb_p, lags)


def check(problem, spec: ModelSpec, base, k: int, *, holdout_always: bool = False) -> Check:
    """The verdict's checks; ``holdout_always``: the tensile test's held-out blocks also for
    library effects alone (what a measurement artefact's rivalry is judged by)."""
    out = _check(problem, problem.fit_residuals(spec, base), k, problem.scan(spec, base))
    held = None
    if problem.experiment == "tensile":
        held = problem.holdout(spec, base, always=holdout_always)
    elif hasattr(problem, "holdout"):
        held = problem.holdout(spec, base)
    if held is not None:
        r, raw = held
        out.holdout = _check(problem, r, 0, problem.scan(spec, base, raw=raw))
    return out


def held_out_judge(problem, spec: ModelSpec, base):
    """(whitened, raw residuals of a held-out part) -> whether they pass the verdict's
    goodness-of-fit test and window scan (what a measurement artefact's rival must pass)."""

    def passes(r: np.ndarray, raw) -> bool:
        chk = _check(problem, r, 0, problem.scan(spec, base, raw=raw))
        return chk.p_value >= FIT_ALPHA and not chk.windows

    return passes


def _touches(problem, eff) -> set:
    """The configuration fields a candidate sets (two candidates on one field conflict)."""
    if problem.experiment == "deployment":
        return set(eff.overrides(eff.defaults(), problem.cfg0))
    return set(eff.config_overrides(eff.defaults()))


def _stepwise(
    problem, pool, spec, base, say, *, first=None, max_rounds=None, screen=False, quick=False
):
    """Add candidates of ``pool`` one at a time while one lowers the BIC by more than its
    tier's threshold. ``first``: candidates already fitted at ``spec`` (by name), reused in
    the first round. ``screen``: after the first round only candidates that improved alone
    are tried again; ``quick``: screening fits (:func:`fitting.fit`). Returns (spec,
    evaluation, base, steps, groups, ambiguities)."""
    current = evaluate(problem, spec, base)
    steps: list[list[Candidate]] = []
    groups: dict = {}
    ambiguities: dict = {}
    remaining = list(pool)
    first = dict(first or {})
    while remaining and (max_rounds is None or len(steps) < max_rounds):
        taken = set().union(*(_touches(problem, t.effect) for t in spec.terms))
        trials = []
        for eff in remaining:
            if _touches(problem, eff) & taken:
                continue
            if not steps and eff.name in first:
                trials.append(first[eff.name])
                continue
            term = Term(eff, {p.name: p.initial for p in eff.parameters})
            f = fit(problem, spec.with_term(term), base, screen=quick)
            # a candidate refits the effects already added; it must beat the base refitted
            # the same way (the deployment's surrogate gives that for free)
            ref = current.bic
            if f.reference_chi2 is not None:
                ref = min(current.chi2, f.reference_chi2) + current.bic - current.chi2
            cand = Candidate(eff.name, f, f.bic - ref, rms_of(problem, f.spec, base, f.prediction))
            say(f"  {'+'.join(spec.names + [eff.name])}: delta_bic {cand.delta_bic:.1f}")
            trials.append(cand)
        if not trials:
            break
        steps.append(trials)
        best = min(trials, key=lambda c: threshold_for(problem, c) + c.delta_bic)
        if not best.delta_bic < -threshold_for(problem, best):
            break
        group = identifiability.group_of(best, trials, threshold_for(problem, best))
        # at the round's own base
        rivals = artefacts.fit_rivals(
            problem,
            spec,
            base,
            held_out_judge(problem, spec, base),
            skip=artefacts.represented(problem, _fields(best, group)),
        )
        spec = best.fit.spec
        if group is not None:
            groups[len(spec.terms) - 1] = group
            say(f"  {group.name}: the data cannot tell these apart ({group.describe()})")
        # a group's other members are the same correction to these data: not tried again,
        # and they take no place among the few a screened round keeps
        twins = {m.effect for m in group.members} if group is not None else set()
        remaining = [e for e in remaining if e.name != best.effect and e.name not in twins]
        if screen:  # later rounds try the first round's strongest few that improved alone
            helped = sorted(
                (
                    c
                    for c in trials
                    if c.delta_bic < -threshold_for(problem, c) and c.effect not in twins
                ),
                key=lambda c: c.delta_bic,
            )
            keep = {c.effect for c in helped[: LATER_ROUNDS_KEEP[problem.experiment]]}
            remaining = [e for e in remaining if e.name in keep]
        base = (
            problem.prepare(spec, best.fit)
            if problem.experiment == "deployment"
            else problem.prepare(spec)
        )
        current = evaluate(problem, spec, base)
        current.stderr = best.fit.stderr
        # the rivals face the held-out part as the correction does at this round
        held = check(problem, spec, base, current.k, holdout_always=True).holdout
        amb = artefacts.rivals_of(
            best, rivals, threshold_for(problem, best), None if held is None else held.passed
        )
        if amb is not None:
            amb.term = group.name if group is not None else best.effect
            ambiguities[len(spec.terms) - 1] = amb
            say(f"  ambiguous with a measurement artefact: {amb.describe()}")
    return spec, current, base, steps, groups, ambiguities


def _fields(best: Candidate, group) -> list[str]:
    """The configuration fields a correction stands for: its group's, or its own."""
    if group is not None:
        return list(group.fields)
    eff = best.fit.spec.terms[-1].effect
    return [eff.field_name] if eff.tier == "parameter" else []


def _threshold_of(problem, term: Term) -> float:
    table = PARAMETER_THRESHOLD if term.effect.tier == "parameter" else ADD_THRESHOLD
    return table[problem.experiment]


def threshold_for(problem, cand: Candidate) -> float:
    return _threshold_of(problem, cand.fit.spec.terms[-1])


def _parameter_screen(problem, spec, base, say) -> list[Candidate]:
    """Every parameter candidate at the nominal model: a screening fit each (one ensemble,
    for the deployment), then a full fit of the ``SCREEN_KEEP`` that improved most; the
    others keep their screening fit (marked ``message == "screen"``)."""
    say("  the nominal model's parameters at the nominal model (screen):")
    pool = _parameter_pool(problem)
    quick = problem.experiment == "deployment"
    steps = _stepwise(problem, pool, spec, base, say, max_rounds=1, quick=quick)[3]
    cands = sorted(steps[0] if steps else [], key=lambda c: c.delta_bic)
    if not quick:
        return cands
    for c in cands:
        c.fit.message = "screen"
    top = {c.effect for c in cands[:SCREEN_KEEP]}
    say("  full fits of the strongest:")
    full = _stepwise(problem, [e for e in pool if e.name in top], spec, base, say, max_rounds=1)[3]
    return sorted((full[0] if full else []) + cands[SCREEN_KEEP:], key=lambda c: c.delta_bic)


def _parameter_pool(problem) -> tuple:
    return P.candidates(problem.experiment, problem.context, getattr(problem, "design", None))


def select(problem, progress=None, *, parameter_tier=True, screen_parameters=False) -> Selection:
    """Library effects first; when they leave the data unexplained (and ``parameter_tier``),
    stepwise again from the nominal model over the effects and the nominal parameters.
    ``screen_parameters`` also fits every parameter candidate at the nominal model (what the
    null calibration of their threshold needs)."""
    say = progress or (lambda msg: None)
    spec = ModelSpec()
    base = problem.prepare(spec)
    before = check(problem, spec, base, 0)
    library = list(effects_for(problem.experiment))
    spec1, cur1, base1, steps1, _, amb1 = _stepwise(problem, library, spec, base, say)
    artefacts.rejudge(problem, spec1, cur1, amb1, _threshold_of, held_out_judge)
    after1 = check(problem, spec1, base1, cur1.k)
    lib = Selection(spec1, cur1, base1, base, steps1, before, after1, ambiguities=amb1)
    first = {c.effect: c for c in steps1[0]} if steps1 else {}
    if screen_parameters or (parameter_tier and not after1.passed):
        lib.parameter_screen = _parameter_screen(problem, spec, base, say)
        first |= {c.effect: c for c in lib.parameter_screen if c.fit.message != "screen"}
    if after1.passed or not parameter_tier:
        return lib
    say("no library effect explains the data: the effects and the nominal parameters together")
    # the parameters the screen ranked highest, with the library's effects
    keep = {c.effect for c in lib.parameter_screen if c.fit.message != "screen"}
    pool = library + [e for e in _parameter_pool(problem) if e.name in keep]
    spec2, cur2, base2, steps2, groups, amb2 = _stepwise(
        problem, pool, spec, base, say, first=first, max_rounds=MAX_ROUNDS_PARAMETER, screen=True
    )
    identifiability.regroup(
        problem, spec2, cur2, base, steps2, groups, amb2, threshold_for, Candidate, say
    )
    artefacts.rejudge(problem, spec2, cur2, amb2, _threshold_of, held_out_judge)
    after2 = check(problem, spec2, base2, cur2.k)
    sel = Selection(spec2, cur2, base2, base, steps2, before, after2, groups, "parameter", lib)
    sel.ambiguities = amb2
    sel.parameter_screen = lib.parameter_screen
    return sel


def stderr_by_effect(sel: Selection) -> dict:
    out = {}
    for i, term in enumerate(sel.spec.terms):
        if i in sel.fit.stderr:
            out[term.name] = sel.fit.stderr[i]
    return out
