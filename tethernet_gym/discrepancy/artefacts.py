"""Measurement artefacts as rivals of a correction: when the data cannot say which it is.

A correction of the model (a library effect or a nominal parameter) and an error of the
measurement itself can change the record the same way: to a tensile test at one pull speed
a load cell reading 5 % high *is* stitches 5 % stiffer; to a film of the opening phase a
camera whose length scale is 3 % off looks like launch speed and riser length 3 % larger
(dynamic similarity). Neither tier has measurement errors among its candidates (they are
not properties of the net), so without a rival the workflow would name the correction with
full confidence, and be wrong whenever the camera was at fault.

The rule applies the selection's own discipline to the simplest measurement artefacts, the
one-parameter ones that act on every recorded channel at once and need no physics:

    gain   measured = (1 + g) x true              a calibration factor, a length scale
    delay  measured(t) = true(t - tau)            a clock or trigger offset

Each is fitted to the base model of the round in which a correction is added: the base's
prediction y, transformed exactly ((1 + g) y, or y(t - tau) interpolated), against the
data in the fit's own whitened metric, the factor found on a grid then by a bounded 1-D
search, and scored by the same ``delta_bic`` as a candidate (chi^2 + 1 ln n). It is a
*rival* of the correction when

1. it is itself a significant improvement (``delta_bic < -threshold``),
2. the correction does not beat it by the threshold (``delta_bic_rival - delta_bic_best <
   threshold``: the margin that makes two parameters a group, identifiability.group_of), and
3. the held-out part does not refute it where it does not refute the correction (the
   deployment's rebound frames, or the tensile test's odd blocks with the factor fitted on
   the even ones; the correction judged at the same round, with what was added before it):
   a rival that fails there while the correction passes has been told apart by the data.

A correction with a rival is not named: the verdict is ``"unexplained"`` and the JSON's
``ambiguity`` lists the correction (with its fit) and the rival artefacts (their factor and
``delta_bic``), so the experimentalist knows which calibration to check. No threshold here is
new: the margin is the tier's calibrated one and the held-out check is the verdict's.

A rival is judged at its round, while what later rounds add is still missing from both it
and the correction (stitch friction with hardening: the hardening is within the margin of a
gain until friction is added). Where the fit's metric does not depend on the base model
(white noise of known sd: the tensile test, ``fixed_metric``), :func:`rejudge` asks again on
the completed model: the correction taken out, the rest refitted, the rival fitted on top,
against the completed model by the same margin. The deployment's metric is its base
ensemble's, so BICs of two bases do not compare and its rivals stay judged at their round
(a false ambiguity there is possible, a wrong name is not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tethernet_gym.discrepancy.fitting import fit
from tethernet_gym.discrepancy.spec import ModelSpec

#: The measurement artefacts tried as rivals (see the module docstring).
ARTEFACTS = ("gain", "delay")
UNITS = {"gain": "1", "delay": "s"}


@dataclass
class Rival:
    """A measurement artefact fitted at one round's base."""

    shape: str
    value: float
    stderr: float
    delta_bic: float
    holdout_passed: bool | None = None  # None: no held-out part to check it on

    @property
    def name(self) -> str:
        return f"measurement:{self.shape}"

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "shape": self.shape,
            "value": self.value,
            "unit": UNITS[self.shape],
            "stderr": self.stderr,
            "delta_bic": self.delta_bic,
            "holdout_passed": self.holdout_passed,
        }


@dataclass
class Ambiguity:
    """A correction the data cannot tell from a measurement artefact."""

    term: str  # the correction's displayed name (a group's for a group)
    delta_bic: float
    rivals: list[Rival]

    def to_json(self) -> dict:
        return {
            "correction": self.term,
            "delta_bic": self.delta_bic,
            "rivals": [r.to_json() for r in self.rivals],
        }

    def describe(self) -> str:
        alts = ", ".join(f"{r.name} {r.value:+.4g} ({r.delta_bic:.1f})" for r in self.rivals)
        return f"{self.term} ({self.delta_bic:.1f}) or {alts}"


#: A gain is looked for within +-50 %, a delay within +-5 % of the fitted record's span.
GAIN_BOUND = 0.5
DELAY_SHARE = 0.05
#: Grid of factors scanned before the bounded refinement (chi^2 of a delay has a local
#: minimum at each force drop of a tensile test).
GRID = 101


def measured(shape: str, t: np.ndarray, pred: np.ndarray, c: float) -> np.ndarray:
    """What the instrument would record of the predicted outputs ``pred`` (n, k) at times
    ``t`` with the artefact's factor ``c``: exact, not linearised (a delay moves a tensile
    test's force drops, which a first-order -tau dF/dt cannot)."""
    if shape == "gain":
        return (1.0 + c) * pred
    return np.column_stack([np.interp(t - c, t, pred[:, k]) for k in range(pred.shape[1])])


def _fit_factor(shape, t, pred, span, residual, part) -> tuple[float, float, float]:
    """(factor, stderr, chi2) minimising chi^2 on ``part``: a grid, then a bounded search."""
    from scipy.optimize import minimize_scalar  # noqa: PLC0415

    bound = GAIN_BOUND if shape == "gain" else DELAY_SHARE * span

    def chi2(c: float) -> float:
        r = residual(part, measured(shape, t, pred, c))
        return float(r @ r)

    grid = np.linspace(-bound, bound, GRID)
    k = int(np.argmin([chi2(c) for c in grid]))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, GRID - 1)]
    res = minimize_scalar(chi2, bounds=(lo, hi), method="bounded", options={"xatol": bound * 1e-7})
    c, best = float(res.x), float(res.fun)
    h = bound * 1e-3
    curv = (chi2(c + h) - 2.0 * best + chi2(c - h)) / (h * h)
    return c, math.sqrt(2.0 / curv) if curv > 0 else math.inf, best


def represented(problem, fields: list[str]) -> set[str]:
    """The artefacts among a correction's parameter ``fields`` (its own, or its group's): a
    problem whose configuration has an artefact as a field (the tensile rig's
    ``load_cell_gain``: ``artefact_fields``) fits it as a parameter candidate, and a group
    holding that field already says the data cannot tell it from the rest. Such an artefact
    is no rival of the correction."""
    shapes = getattr(problem, "artefact_fields", {})
    return {shape for shape, f in shapes.items() if f in fields}


def fit_rivals(problem, spec, base, held_out_passes, skip=frozenset()) -> list[Rival]:
    """Every artefact of ARTEFACTS but ``skip`` fitted at (spec, base), with its held-out
    check: ``held_out_passes(whitened residuals, raw residuals)``, the verdict's own test
    (selection.held_out_judge)."""
    t, pred, span, residual = problem.artefact_parts(spec, base)
    r0 = residual("fit", pred)
    n = max(int(r0.size), 2)
    chi2_0 = float(r0 @ r0)
    out = []
    for shape in (s for s in ARTEFACTS if s not in skip):
        c, se, chi2 = _fit_factor(shape, t, pred, span, residual, "fit")
        rival = Rival(shape, c, se, chi2 - chi2_0 + math.log(n))
        c_fit = _fit_factor(shape, t, pred, span, residual, "holdout_fit")[0]
        seen = measured(shape, t, pred, c_fit)
        r_test = residual("holdout_test", seen)
        if r_test is not None:
            rival.holdout_passed = bool(held_out_passes(r_test, residual("holdout_raw", seen)))
        out.append(rival)
    return out


def rivals_of(best, rivals: list[Rival], threshold: float, correction_holdout: bool | None):
    """The ambiguity of the round's ``best`` candidate against the ``rivals`` fitted at the
    round's base, or None when the data single the correction out. ``correction_holdout``:
    whether the model with the correction passes the held-out check (None: no held-out
    part); a rival is refuted by the held-out part only where the correction is not."""
    kept = [
        r
        for r in rivals
        if r.delta_bic < -threshold
        and r.delta_bic - best.delta_bic < threshold
        and not (r.holdout_passed is False and correction_holdout is not False)
    ]
    if not kept:
        return None
    return Ambiguity(best.effect, best.delta_bic, sorted(kept, key=lambda r: r.delta_bic))


def rejudge(problem, spec, current, ambiguities: dict, threshold_of, held_out_judge) -> None:
    """The ambiguities of terms before the last judged again on the completed model ``spec``
    (``current`` its evaluation), for problems with a fixed metric: each such correction is
    taken out, the other terms refitted, every rival fitted on top of them, and a rival stays
    only while that model is within the threshold of the completed one and its held-out check
    does not fail. ``threshold_of(problem, term)`` is the tier's threshold of a term."""
    if not getattr(problem, "fixed_metric", False):
        return
    for i in sorted(k for k in ambiguities if k < len(spec.terms) - 1):
        amb = ambiguities[i]
        rest = fit(problem, ModelSpec(tuple(t for k, t in enumerate(spec.terms) if k != i)), None)
        base = problem.prepare(rest.spec)
        shapes = {r.shape for r in amb.rivals}
        skip = frozenset(ARTEFACTS) - shapes
        again = fit_rivals(problem, rest.spec, base, held_out_judge(problem, rest.spec, base), skip)
        threshold = threshold_of(problem, spec.terms[i])
        amb.rivals = [
            r
            for r in again
            if rest.bic + r.delta_bic - current.bic < threshold and r.holdout_passed is not False
        ]
        if not amb.rivals:
            del ambiguities[i]
