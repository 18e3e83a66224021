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

from tethernet_gym.discrepancy import residuals as R
from tethernet_gym.discrepancy.effects import effects_for
from tethernet_gym.discrepancy.fitting import Fit, evaluate, fit
from tethernet_gym.discrepancy.spec import ModelSpec, Term

#: An effect is added when it lowers the BIC by more than this: max(10, 5 more than the most
#: negative delta_bic seen on null data), from ``results/discrepancy/calibration/
#: calibration.json`` (null calibration with the calibrated chen2019 preset: tensile 40 cases,
#: most negative +3.5; deployment 80 cases, -2.4).
ADD_THRESHOLD = {"tensile": 10.0, "deployment": 10.0}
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

    @property
    def named_effect(self) -> str:
        if not self.after.passed:
            return "unexplained"
        return self.spec.names[0] if self.spec.terms else "none"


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


def check(problem, spec: ModelSpec, base, k: int) -> Check:
    out = _check(problem, problem.fit_residuals(spec, base), k, problem.scan(spec, base))
    held = problem.holdout(spec, base) if hasattr(problem, "holdout") else None
    if held is not None:
        r, raw = held
        out.holdout = _check(problem, r, 0, problem.scan(spec, base, raw=raw))
    return out


def select(problem, progress=None) -> Selection:
    say = progress or (lambda msg: None)
    spec = ModelSpec()
    base = problem.prepare(spec)
    nominal_base = base
    current = evaluate(problem, spec, base)
    before = check(problem, spec, base, 0)
    steps: list[list[Candidate]] = []
    remaining = list(effects_for(problem.experiment))
    while remaining:
        trials = []
        for eff in remaining:
            term = Term(eff, {p.name: p.initial for p in eff.parameters})
            f = fit(problem, spec.with_term(term), base)
            # a candidate refits the effects already added; it must beat the base refitted
            # the same way (the deployment's surrogate gives that for free)
            ref = current.bic
            if f.reference_chi2 is not None:
                ref = min(current.chi2, f.reference_chi2) + current.bic - current.chi2
            cand = Candidate(eff.name, f, f.bic - ref, rms_of(problem, f.spec, base, f.prediction))
            say(f"  {'+'.join(spec.names + [eff.name])}: delta_bic {cand.delta_bic:.1f}")
            trials.append(cand)
        steps.append(trials)
        best = min(trials, key=lambda c: c.delta_bic)
        if not best.delta_bic < -ADD_THRESHOLD[problem.experiment]:
            break
        spec = best.fit.spec
        remaining = [e for e in remaining if e.name != best.effect]
        base = (
            problem.prepare(spec, best.fit)
            if problem.experiment == "deployment"
            else (problem.prepare(spec))
        )
        current = evaluate(problem, spec, base)
        current.stderr = best.fit.stderr
    after = check(problem, spec, base, current.k)
    return Selection(spec, current, base, nominal_base, steps, before, after)


def stderr_by_effect(sel: Selection) -> dict:
    out = {}
    for i, term in enumerate(sel.spec.terms):
        if i in sel.fit.stderr:
            out[term.name] = sel.fit.stderr[i]
    return out
