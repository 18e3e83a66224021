"""Calibrating effects to the data: bounded least squares and the information criterion.

Every problem returns whitened residuals (residual over its standard deviation, or through
the Cholesky factor of the deployment's noise-plus-chaos covariance), so chi^2 = sum r^2 is
-2 log-likelihood up to a constant and

    BIC = chi^2 + k ln n

with k the effect's free parameters (n_stitches for the stitch scatter) and n the residuals
fitted. Parameters with a physical meaning and bounds are fitted by
``scipy.optimize.least_squares`` (trust-region reflective, finite-difference Jacobian);
effects whose state is discrete (the stitches' break samples) are refined by their problem's
``refine`` in turn with the continuous parameters until chi^2 stops falling.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from tethernet_gym.discrepancy.spec import ModelSpec, Term

LSQ_OPTIONS = {
    "tensile": {"max_nfev": 400, "ftol": 1e-10, "xtol": 1e-10, "gtol": 1e-10},
    # each evaluation is a deployment: fewer, larger steps (finite differences must step over
    # round-off, which the symmetric start keeps small but not zero)
    "deployment": {"max_nfev": 60, "ftol": 1e-6, "xtol": 1e-6, "gtol": 1e-8, "diff_step": 1e-3},
}


@dataclass
class Fit:
    spec: ModelSpec
    chi2: float
    k: int
    n: int
    stderr: dict = field(default_factory=dict)
    nfev: int = 0
    message: str = ""
    prediction: object = None  # the deployment's predicted outputs, when not recomputable
    reference_chi2: float | None = None  # the base refitted on the candidate's own surrogate
    covariance: tuple | None = None  # (slots, cov) of the fitted parameters, deployment
    #: for profiles and identifiability: whitened residual sensitivities at the optimum
    #: (n, slots), the residuals as a function of the slots' values (the model itself or the
    #: deployment's surrogate), the optimum and the box in which that function holds
    jacobian: np.ndarray | None = None
    surrogate: object = None
    theta: np.ndarray | None = None
    box: tuple | None = None

    @property
    def bic(self) -> float:
        return self.chi2 + self.k * math.log(max(self.n, 2))


def free_parameters(problem, spec: ModelSpec) -> int:
    return sum(t.effect.dof(problem.context) for t in spec.terms)


def evaluate(problem, spec: ModelSpec, base) -> Fit:
    if hasattr(problem, "evaluate"):
        return problem.evaluate(spec, base)
    r = problem.fit_residuals(spec, base)
    return Fit(spec, float(r @ r), free_parameters(problem, spec), int(r.size))


def _layout(problem, spec: ModelSpec):
    slots, lo, hi, x0 = [], [], [], []
    for i, term in enumerate(spec.terms):
        if not term.effect.fitted:
            continue
        for p, (a, b) in zip(
            term.effect.parameters, term.effect.bounds(problem.context), strict=True
        ):
            slots.append((i, p.name))
            lo.append(a)
            hi.append(b)
            x0.append(min(max(float(term.values.get(p.name, p.initial)), a), b))
    return slots, np.array(lo), np.array(hi), np.array(x0)


def _with(spec: ModelSpec, slots, x) -> ModelSpec:
    values = [dict(t.values) for t in spec.terms]
    for (i, name), v in zip(slots, x, strict=True):
        values[i][name] = float(v)
    return ModelSpec(tuple(Term(t.effect, values[i], t.state) for i, t in enumerate(spec.terms)))


def fit(problem, spec: ModelSpec, base, *, max_rounds: int = 4, screen: bool = False) -> Fit:
    """Fit every term of ``spec`` (its values are the starting point) against ``base``;
    ``screen``: a cheaper first look where the problem has one (the deployment's single
    ensemble), the full fit elsewhere."""
    if hasattr(problem, "fit_model"):
        return problem.fit_model(spec, base, screen=screen)
    slots, lo, hi, x = _layout(problem, spec)
    has_state = any(not t.effect.fitted for t in spec.terms)
    opts = dict(LSQ_OPTIONS[problem.experiment])
    nfev = 0
    message = ""
    jac = None
    if slots and spec.terms[-1].effect.tier == "parameter":
        x = _grid_start(problem, spec, base, slots, lo, hi, x)
    current = _with(spec, slots, x) if slots else spec
    chi2_prev = math.inf
    for _ in range(max_rounds):
        if has_state:
            current = problem.refine(current, base)
        if slots:
            frozen = current

            def fun(v, frozen=frozen):
                return problem.fit_residuals(_with(frozen, slots, v), base)

            # strictly inside the box, as the trust-region method wants
            span = hi - lo
            x = np.clip(x, lo + 1e-9 * span, hi - 1e-9 * span)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = least_squares(fun, x, bounds=(lo, hi), method="trf", x_scale="jac", **opts)
            x, nfev, message, jac = res.x, nfev + res.nfev, res.message, res.jac
            current = _with(current, slots, x)
            chi2 = float(2.0 * res.cost)
        else:
            r = problem.fit_residuals(current, base)
            chi2 = float(r @ r)
        if not has_state or chi2 > chi2_prev - 1e-6 * max(chi2_prev, 1.0):
            break
        chi2_prev = chi2
    out = evaluate(problem, current, base)
    out.nfev, out.message = nfev, message
    if jac is not None:
        out.stderr = _stderr(slots, jac)
        frozen = current
        out.jacobian, out.theta, out.box = jac, np.asarray(x, dtype=float), (lo, hi)
        out.surrogate = lambda v: problem.fit_residuals(_with(frozen, slots, v), base)
    return out


#: Points of the 1-D scan a parameter candidate starts from.
GRID_POINTS = 61


def _grid_start(problem, spec, base, slots, lo, hi, x) -> np.ndarray:
    """The best start for a nominal parameter on a grid over its bounds (the new, last
    slot; the others held). A band's lengths and lag move whole force drops: chi^2 is then
    a staircase in the parameter whose gradient a local method cannot follow from the
    nominal value, while the model costs a millisecond."""
    best, x = math.inf, np.array(x, dtype=float)
    start = x.copy()
    for v in np.linspace(lo[-1], hi[-1], GRID_POINTS):
        trial = start.copy()
        trial[-1] = v
        r = problem.fit_residuals(_with(spec, slots, trial), base)
        chi2 = float(r @ r)
        if chi2 < best:
            best, x = chi2, trial
    return x


def _stderr(slots, jac: np.ndarray) -> dict:
    """Standard errors from the Gauss-Newton curvature J^T J of the whitened residuals."""
    jtj = jac.T @ jac
    cov = np.linalg.pinv(jtj)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    out: dict = {}
    for (i, name), s in zip(slots, se, strict=True):
        out.setdefault(i, {})[name] = float(s)
    return out
