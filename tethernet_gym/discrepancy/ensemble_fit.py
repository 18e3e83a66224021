"""Ensemble Gauss-Newton: fitting parameters of a chaotic model through its expected output.

One run of the deployment is one draw of its chaos, and a different draw for every parameter
value, so a finite-difference Jacobian of single runs is noise. Instead, around a centre
theta_c, an ensemble of runs is spread over a box theta_c +- delta (a fixed Latin-hypercube
design, mirrored at the bounds), each from its own folded net; a regression of their outputs
on [1, d, d^2] (d = theta - theta_c, per parameter) averages the chaos out and gives the
expected outputs and their sensitivities as a smooth surrogate. The generalised least-squares
misfit of the surrogate is minimised within the bounds, the box moves to the minimum (a trust
region: at most twice its half-width per step) and shrinks once the minimum lies inside it,
until the step is small against the box. When the centre is the base model itself (the new
effect at its no-effect value) the base ensemble joins the regression as the d = 0 points.

The misfit is measured against the base's covariance (measurement noise plus the base
model's chaos), so that candidates and the base are compared on the same footing.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from tethernet_gym.discrepancy.fitting import Fit, _layout, _with, free_parameters
from tethernet_gym.discrepancy.spec import ModelSpec

MAX_ITERATIONS = 6
SEED_OFFSET = 0  # candidate ensembles share the base's folded nets (common random numbers)


def members_for(p: int, reuse_base: bool) -> int:
    return (5 if reuse_base else 7) + 2 * p


def design(p: int, m: int) -> np.ndarray:
    """A fixed Latin-hypercube design of ``m`` points in [-1, 1]^p."""
    if p == 1:
        return np.linspace(-1.0, 1.0, m)[:, None]
    u = qmc.LatinHypercube(d=p, seed=7 + p).random(m)
    return 2.0 * u - 1.0


def _mirror(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    x = np.where(x < lo, 2 * lo - x, x)
    x = np.where(x > hi, 2 * hi - x, x)
    return np.clip(x, lo, hi)


def _basis(d: np.ndarray, scale: np.ndarray, quadratic: bool) -> np.ndarray:
    z = d / scale
    cols = [np.ones((z.shape[0], 1)), z]
    if quadratic:
        cols.append(z * z)
    return np.concatenate(cols, axis=1)


def _basis_grad(z: np.ndarray, quadratic: bool) -> np.ndarray:
    """d basis / d z at one point z (p,): shape (n_basis, p)."""
    p = z.size
    g = [np.zeros((1, p)), np.eye(p)]
    if quadratic:
        g.append(np.diag(2.0 * z))
    return np.concatenate(g, axis=0)


def fit_ensemble(problem, spec: ModelSpec, base, *, iterations: int = MAX_ITERATIONS) -> Fit:
    """Fit ``spec``'s parameters; ``iterations=1`` is a screen: one ensemble, one surrogate
    minimised within twice its box."""
    slots, lo, hi, theta = _layout(problem, spec)
    p = len(slots)
    probe = np.array(
        [
            next(q.probe for q in spec.terms[i].effect.parameters if q.name == name)
            for i, name in slots
        ]
    )
    delta = probe.copy()
    n, n_out = base.mean.shape
    # every run made so far (and the base's, when the start is the base model): a regression
    # uses those inside its trust region
    pool_theta: list[np.ndarray] = []
    pool_y: list[np.ndarray] = []
    base_cfg = problem._config(base.spec.overrides(problem.cfg0))
    if problem._config(_with(spec, slots, theta).overrides(problem.cfg0)) == base_cfg:
        pool_theta += [theta.copy()] * base.members.shape[0]
        pool_y += list(base.members.reshape(base.members.shape[0], -1))
    sims = 0
    result = None
    # the effects already in the base: refitting them on the first surrogate with the new
    # effect held at "no effect" gives the reference the candidate must beat (the candidate
    # refits them too, against the new base's covariance)
    last = len(spec.terms) - 1
    old = np.array([k for k, (i, _) in enumerate(slots) if i != last], dtype=int)
    reference = None
    for it in range(iterations):
        near = [k for k, th in enumerate(pool_theta) if np.all(np.abs(th - theta) <= 2 * delta)]
        m = members_for(p, len(near) >= 8)
        thetas = _mirror(theta + delta * design(p, m), lo, hi)
        specs = [_with(spec, slots, th) for th in thetas]
        seeds = [problem.ensemble_seed + SEED_OFFSET + k for k in range(m)]
        Y_new = problem.member_outputs(specs, seeds).reshape(m, -1)
        sims += m
        Y = np.concatenate(
            [np.array([pool_y[k] for k in near]).reshape(len(near), Y_new.shape[1]), Y_new]
        )
        d = (
            np.concatenate([np.array([pool_theta[k] for k in near]).reshape(len(near), p), thetas])
            - theta
        )
        pool_theta += list(thetas)
        pool_y += list(Y_new)
        distinct = np.unique(np.round(d / delta, 9), axis=0).shape[0]
        quadratic = distinct - (1 + 2 * p) >= 3
        X = _basis(d, delta, quadratic)
        coef = np.linalg.pinv(X) @ Y  # X is small (runs x basis): one pseudo-inverse
        coef_all = coef.reshape(coef.shape[0], n, n_out)
        coef_f = coef_all[:, :, problem.n_measured :]

        # the surrogate is linear in its coefficients: whiten them once, then every
        # evaluation is a small matrix product
        wcoef = problem.whiten_columns(coef_f, base)  # (4n, n_basis)
        wdata = problem.whiten(np.zeros_like(problem.f_data), base)  # = -W data

        def resid(th, theta=theta, delta=delta, wcoef=wcoef, wdata=wdata, quadratic=quadratic):
            x = _basis((th - theta)[None, :], delta, quadratic)[0]
            return wcoef @ x + wdata

        def jac(th, theta=theta, delta=delta, wcoef=wcoef, quadratic=quadratic):
            g = _basis_grad((th - theta) / delta, quadratic) / delta[None, :]
            return wcoef @ g

        # the surrogate is only trusted near its box: search within twice its half-width
        a = np.maximum(lo, theta - 2.0 * delta)
        b = np.minimum(hi, theta + 2.0 * delta)
        # the surrogate costs microseconds: start from the centre and a few points of the
        # region (trust-region reflective can stall when it starts on a bound)
        sol = None
        for x0 in [theta] + list(a + (b - a) * (0.5 + 0.45 * design(p, 4))):
            x0 = np.clip(x0, a + 1e-3 * (b - a), b - 1e-3 * (b - a))
            s = least_squares(
                resid,
                x0,
                jac=jac,
                bounds=(a, b),
                method="trf",
                x_scale=delta,
                ftol=1e-12,
                xtol=1e-12,
                gtol=1e-12,
            )
            if sol is None or s.cost < sol.cost:
                sol = s
        if it == 0 and old.size:
            reference = _reference(resid, jac, theta, old, a, b, delta)
        step = sol.x - theta
        x_best = _basis(step[None, :], delta, quadratic)[0]
        result = (
            sol.x.copy(),
            float(2.0 * sol.cost),
            np.tensordot(x_best, coef_all, axes=1),
            jac(sol.x),
            resid,
            (a, b),
        )
        inside = np.all(np.abs(step) <= delta * (1.0 + 1e-9))
        theta = sol.x
        # done when the step is small against the finest box (absolute, not relative to a box
        # that may have been widened for a large effect) and the box itself is that fine (a
        # quadratic over a wide box is not accurate enough to stop on)
        fine = np.all(delta <= probe * (1.0 + 1e-9))
        if inside and np.all(np.abs(step) <= 0.25 * probe) and fine:
            break
        if it == iterations - 1:
            break
        if inside:  # shrink around the minimum
            delta = np.maximum(0.5 * probe, np.minimum(0.5 * delta, 4.0 * np.abs(step)))
        else:  # the minimum lies beyond the box: the effect is large, widen the box
            delta = np.where(np.abs(step) > delta, 2.0 * delta, delta)
    theta_best, chi2, prediction, J, surrogate, box = result
    final = _with(spec, slots, theta_best)
    cov = np.linalg.pinv(J.T @ J)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    stderr: dict = {}
    for (i, name), s in zip(slots, se, strict=True):
        stderr.setdefault(i, {})[name] = float(s)
    return Fit(
        final,
        chi2,
        free_parameters(problem, final),
        problem.n_fit,
        stderr=stderr,
        nfev=sims,
        message=f"ensemble Gauss-Newton, {sims} runs",
        prediction=prediction,
        reference_chi2=reference,
        covariance=(slots, cov),
        jacobian=J,
        surrogate=surrogate,
        theta=theta_best,
        box=box,
    )


def _reference(resid, jac, theta, old, a, b, delta) -> float:
    def r_old(v):
        th = theta.copy()
        th[old] = v
        return resid(th)

    def j_old(v):
        th = theta.copy()
        th[old] = v
        return jac(th)[:, old]

    x0 = np.clip(theta[old], a[old] + 1e-3 * (b[old] - a[old]), b[old] - 1e-3 * (b[old] - a[old]))
    s = least_squares(
        r_old,
        x0,
        jac=j_old,
        bounds=(a[old], b[old]),
        method="trf",
        x_scale=delta[old],
        ftol=1e-12,
        xtol=1e-12,
        gtol=1e-12,
    )
    return float(2.0 * s.cost)
