"""The deployment as a fitting problem, made robust to its chaos.

Which data. The deployment is chaotic (docs/reconstruction.md section 3). Measured, a
1e-9 change of any parameter (or a 1e-12 m nudge of the folded net) grows to millimetres by
0.35 s and saturates at about a centimetre of the pilots' positions by 0.45 s; a millimetre of
folding imperfection saturates by 0.3 s. After the net is fully open (the peak of the expanded-area
ratio w) the pilots rebound, threads go slack and taut again and the spread keeps growing.
The analysis therefore uses the *opening phase*: the frames from launch to the moment the
nominal model's w peaks, no later. Within it, the quantities that carry the library's
effects are symmetric averages over the four pilot masses, which chaos disturbs least and
every candidate changes most directly:

* the pilots' centroid (x, y, z): gravity moves it as g t^2 / 2 and nothing else does
  sideways, drag and a launch speed loss hold back its z;
* their mean distance from the centroid in the xy plane (the opening radius), which drag and a
  launch speed loss hold back in different ways (drag grows with the net's speed and spread,
  a speed loss is there from the first frame).

The predictor is an ensemble mean. Because a single run (even from the exactly symmetric
start) is one draw of that chaos, and a different draw for any parameter change, a single run
is a rough function of the parameters and finite differences on it are meaningless after
0.3 s. The model's prediction is therefore the *expected* trajectory over folding
imperfections: the mean of runs whose folded nets are perturbed by ``start_noise`` (the
sidecar's, or ``DEFAULT_START_NOISE``), which is smooth in the parameters. What the mean
cannot predict, the chaos of the one folding that was filmed, is the ensemble's covariance
of the four features over the window (shrunk towards its diagonal, because a few dozen runs
cannot span every direction), added to the measurement noise. The fit minimises the
generalised least-squares misfit (residuals whitened by the Cholesky factor of that
covariance): a model error that looks like chaos weighs little, one that does not weighs
fully. That is the Kennedy-O'Hagan discrepancy covariance, taken from the model's own chaos
instead of a fitted Gaussian process. Parameters are fitted by an ensemble Gauss-Newton
method (:mod:`tethernet_gym.discrepancy.ensemble_fit`).

The raw channels (the 12 coordinates) are compared too: their residual RMS is the headline
number, and the window scan tests them against noise plus the ensemble's spread.

Held out: the frames after full opening (up to ``HOLDOUT_FACTOR`` times the opening time)
are never fitted. The corrected model must predict them too, within its ensemble's spread:
the rebound depends on the pilots' momentum against the net in ways the opening phase alone
cannot always tell apart (lighter pilots and a little drag with a little speed loss, say),
so a model that merely mimics the opening fails there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from tethernet_gym.discrepancy import residuals as R
from tethernet_gym.discrepancy.ensemble_fit import MAX_ITERATIONS, fit_ensemble
from tethernet_gym.discrepancy.fitting import Fit, _layout, _with, free_parameters
from tethernet_gym.discrepancy.noise import noise_floor
from tethernet_gym.discrepancy.spec import ModelSpec
from tethernet_gym.discrepancy.tensile_problem import RawResiduals

#: Folding imperfection assumed when the sidecar's overrides give no ``start_noise`` (m).
DEFAULT_START_NOISE = 1.0e-3
#: Runs in the ensemble that gives a base model's mean and chaotic covariance.
BASE_ENSEMBLE = 24
#: Seeds of the folded nets (far from any a user would pick; common to every ensemble).
ENSEMBLE_SEED = 2_000_000_000
#: Weight of the ensemble covariance's diagonal added back to it (shrinkage).
SHRINKAGE = 0.5
#: Spacing of the stored net shapes the frame times are interpolated from (s).
SNAPSHOT_SPACING = 1.0e-3
#: Fewest frames the opening phase must hold.
MIN_WINDOW_FRAMES = 10
#: The held-out check uses the frames after full opening up to this many times its time.
HOLDOUT_FACTOR = 1.35
#: Fewest held-out frames for a held-out check (fewer: none is made, and the JSON says so).
MIN_HOLDOUT_FRAMES = 5

FEATURES = ("centroid_x_m", "centroid_y_m", "centroid_z_m", "mean_radius_m")
CHANNELS = tuple(f"p{i}_{a}_m" for i in range(1, 5) for a in ("x", "y", "z"))
N_RAW = 12
N_OUT = N_RAW + len(FEATURES)


def features(P: np.ndarray) -> np.ndarray:
    """(..., n, 4, 3) pilot positions -> (..., n, 4): centroid xyz and mean xy radius."""
    c = P.mean(axis=-2)
    rel = P[..., :2] - c[..., None, :2]
    r = np.sqrt((rel**2).sum(axis=-1)).mean(axis=-1)
    return np.concatenate([c, r[..., None]], axis=-1)


def outputs(P: np.ndarray) -> np.ndarray:
    """(..., n, 4, 3) -> (..., n, 16): the 12 coordinates, then the 4 features."""
    shape = P.shape[:-2]
    return np.concatenate([P.reshape(*shape, N_RAW), features(P)], axis=-1)


@dataclass(eq=False)
class Whitener:
    """W with W^T W = Sigma^-1 for Sigma = D + U U^T (D diagonal, U of low rank M).

    With V = D^-1/2 U = Q S R^T (thin SVD), Sigma = D^1/2 (I + Q S^2 Q^T) D^1/2 and
    W = (I + Q (diag((1 + s^2)^-1/2) - I) Q^T) D^-1/2: applying it costs O(n M), no dense
    factorisation of the (4n, 4n) covariance."""

    dinv_sqrt: np.ndarray  # (d,)
    q: np.ndarray  # (d, r)
    c: np.ndarray  # (r,)

    @classmethod
    def of(cls, diag: np.ndarray, u: np.ndarray) -> Whitener:
        dinv_sqrt = 1.0 / np.sqrt(diag)
        q, s, _ = np.linalg.svd(dinv_sqrt[:, None] * u, full_matrices=False)
        return cls(dinv_sqrt, q, 1.0 / np.sqrt(1.0 + s * s) - 1.0)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """W x for a vector (d,) or the columns of a matrix (d, k)."""
        y = self.dinv_sqrt * x if x.ndim == 1 else self.dinv_sqrt[:, None] * x
        if x.ndim == 1:
            return y + self.q @ (self.c * (self.q.T @ y))
        return y + self.q @ (self.c[:, None] * (self.q.T @ y))


@dataclass(eq=False)
class Base:
    """A base model's ensemble: its mean outputs, the members' deviations, the whitening."""

    spec: ModelSpec
    mean: np.ndarray  # (n, 16)
    chaos: np.ndarray  # (M, n, 16) deviations from the mean, scaled to count (1 + 1/M)
    white: Whitener  # x -> W x with W^T W the inverse of the feature covariance
    members: np.ndarray  # (M, n, 16) the runs themselves
    hold: Base | None = None  # the same for the held-out frames (rebound phase)


class DeploymentProblem:
    experiment = "deployment"
    channel_unit = "m"
    n_measured = N_RAW
    ensemble_seed = ENSEMBLE_SEED

    def __init__(self, data, *, base_ensemble: int = BASE_ENSEMBLE):
        from tethernet_gym.presets import resolve_config  # noqa: PLC0415

        self.data = data
        self.cfg0 = resolve_config(data.preset, data.overrides)
        self.context = self.cfg0
        self.design = np.asarray(data.design, dtype=float)
        self.base_ensemble = int(base_ensemble)
        # the fold of a real net: the sidecar may state it; the preset's own default (a tenth
        # of a millimetre, there to keep round-off out of single runs) is not a statement
        # about the test's folding
        self.start_noise = float(data.overrides.get("start_noise") or DEFAULT_START_NOISE)
        self.t_all = data.time_s
        self.noise = noise_floor("deployment", self.t_all, data.channels(), data.noise_std)
        self.sigma = self.noise.sigma
        self.every = max(1, int(round(SNAPSHOT_SPACING / self.cfg0.dt)))
        self.sims = 0
        # the opening phase of the nominal model, within the data's span
        horizon = float(self.t_all[-1])
        run = self._run_one(self._config({}, horizon + 2 * self.every * self.cfg0.dt))
        ts = run.timeseries
        inside = ts["t"].to_numpy() <= horizon
        self.t_open = float(ts["t"].to_numpy()[inside][int(np.argmax(ts["w"].to_numpy()[inside]))])
        sel = np.flatnonzero(self.t_all <= self.t_open + 1e-12)
        if sel.size < MIN_WINDOW_FRAMES:
            raise ValueError(
                f"{data.path}: column time_s: only {sel.size} frames between launch and the "
                f"net's full opening at {self.t_open:.3f} s (the model's); the analysis needs "
                f"{MIN_WINDOW_FRAMES}: film faster or longer"
            )
        self.idx = sel
        self.t = self.t_all[sel]
        self.Y = outputs(data.positions[sel])
        self.f_data = self.Y[:, N_RAW:]
        self.n_fit = int(self.f_data.size)
        self.window = (float(self.t[0]), float(self.t[-1]))
        margin = 2 * self.every * self.cfg0.dt
        self.t_sim = float(self.t[-1]) + margin
        # held out: the rebound after full opening, never fitted, only predicted
        hold = np.flatnonzero(
            (self.t_all > self.t_open + 1e-12) & (self.t_all <= HOLDOUT_FACTOR * self.t_open)
        )
        self.has_holdout = hold.size >= MIN_HOLDOUT_FRAMES
        self.idx_hold = hold if self.has_holdout else hold[:0]
        self.t_hold = self.t_all[self.idx_hold]
        self.Y_hold = outputs(data.positions[self.idx_hold])
        self.holdout_window = (
            (float(self.t_hold[0]), float(self.t_hold[-1])) if self.has_holdout else None
        )
        self.t_sim_hold = float(self.t_hold[-1]) + margin if self.has_holdout else self.t_sim

    # -- simulation ---------------------------------------------------------------------------
    def _config(self, overrides: dict, t_max: float | None = None, seed: int | None = None):
        return self.cfg0.replace(
            **overrides,
            w_end=1e-9,  # never end early: the window is set by time, not by w
            t_max=self.t_sim if t_max is None else t_max,
            snapshot_interval=self.every * self.cfg0.dt,
            start_noise=0.0 if seed is None else self.start_noise,
            seed=0 if seed is None else seed,
        )

    def _run_one(self, cfg):
        from tethernet_gym.simulation import simulate  # noqa: PLC0415

        self.sims += 1
        return simulate(self.design, cfg)

    def _pilots(self, run, t: np.ndarray | None = None) -> np.ndarray:
        """Pilot positions at frames ``t`` (the window's), (n, 4, 3), from the stored shapes."""
        t = self.t if t is None else t
        snaps = run.snapshots
        step = self.every * run.config.dt
        n_grid = min(snaps.positions.shape[0], int(round(run.metrics["steps"] / self.every)) + 1)
        ts = np.arange(n_grid) * step
        P = snaps.positions[:n_grid][:, run.topology.pilots].reshape(n_grid, N_RAW)
        if n_grid < 4:
            return np.repeat(P[-1:], t.size, axis=0).reshape(t.size, 4, 3)
        out = CubicSpline(ts, P, axis=0)(np.clip(t, 0.0, ts[-1]))
        return out.reshape(t.size, 4, 3)

    def member_outputs(self, specs: list[ModelSpec], seeds: list[int], *, holdout=False):
        """Outputs (M, n, 16) of runs of ``specs`` from folded nets of ``seeds``; with
        ``holdout`` also those at the held-out frames, (M, n_hold, 16)."""
        from tethernet_gym.simulation import simulate_launches  # noqa: PLC0415

        t_max = self.t_sim_hold if holdout else self.t_sim
        cfgs = [
            self._config(s.overrides(self.cfg0), t_max=t_max, seed=seed)
            for s, seed in zip(specs, seeds, strict=True)
        ]
        self.sims += len(cfgs)
        ref = cfgs[0]
        same_net = all(c.replace(launch_speed=ref.launch_speed, seed=ref.seed) == ref for c in cfgs)
        if same_net:  # one batch across the cores (only launch and fold differ)
            runs = simulate_launches([self.design] * len(cfgs), cfgs)
        else:
            from tethernet_gym.simulation import simulate  # noqa: PLC0415

            runs = [simulate(self.design, c) for c in cfgs]
        out = np.array([outputs(self._pilots(r)) for r in runs])
        if not holdout:
            return out
        return out, np.array([outputs(self._pilots(r, self.t_hold)) for r in runs])

    # -- the fitting problem ------------------------------------------------------------------
    def prepare(self, spec: ModelSpec, fit=None) -> Base:
        """The base ensemble of ``spec``. With the ``fit`` that found its parameters, the runs
        spread over their uncertainty (a fixed normal design through the parameters'
        covariance, clipped to the bounds): the ensemble is then the posterior predictive,
        chaos and parameter error together, which is what the held-out frames, predicted
        beyond the window the parameters were fitted in, must be judged against."""
        m = self.base_ensemble
        seeds = [ENSEMBLE_SEED + i for i in range(m)]
        specs = [spec] * m
        if fit is not None and fit.covariance is not None and spec.terms:
            specs = self._posterior_specs(spec, fit.covariance, m)
        if not self.has_holdout:
            return self.base_from(spec, self.member_outputs(specs, seeds))
        out, hold = self.member_outputs(specs, seeds, holdout=True)
        base = self.base_from(spec, out)
        base.hold = self.base_from(spec, hold)
        return base

    def _posterior_specs(self, spec: ModelSpec, covariance, m: int) -> list[ModelSpec]:
        slots, cov = covariance
        own, lo, hi, theta = _layout(self, spec)
        if [s for s in own] != list(slots):
            return [spec] * m
        w, v = np.linalg.eigh(0.5 * (cov + cov.T))
        root = v * np.sqrt(np.clip(w, 0.0, None))
        z = np.random.default_rng(ENSEMBLE_SEED).standard_normal((m, len(slots)))
        z -= z.mean(axis=0)  # the design's mean is the fitted point
        thetas = np.clip(theta + z @ root.T, lo, hi)
        return [_with(spec, slots, th) for th in thetas]

    def base_from(self, spec: ModelSpec, members: np.ndarray) -> Base:
        """A base from an ensemble of runs of one model.

        The data differ from the ensemble mean by one draw of the chaos plus the mean's own
        sampling error (1 / M of it): the deviations are scaled to carry both."""
        m = members.shape[0]
        mean = members.mean(axis=0)
        dev = members - mean
        dof = m - 1
        chaos = dev * np.sqrt((1.0 + 1.0 / m) * m / max(dof, 1))
        u = chaos[:, :, N_RAW:].reshape(m, -1).T / np.sqrt(m)  # covariance U U^T
        diag = SHRINKAGE * np.sum(u * u, axis=1) + 0.25 * self.sigma**2
        return Base(spec, mean, chaos, Whitener.of(diag, u), members)

    def whiten(self, f: np.ndarray, base: Base, data: np.ndarray | None = None) -> np.ndarray:
        """Whitened feature residuals of predicted features ``f`` (n, 4)."""
        data = self.f_data if data is None else data
        return base.white((f - data).ravel())

    def whiten_columns(self, J: np.ndarray, base: Base) -> np.ndarray:
        """Whitened feature sensitivities: ``J`` (p, n, 4) -> (4n, p)."""
        return base.white(J.reshape(J.shape[0], -1).T)

    def evaluate(self, spec: ModelSpec, base: Base) -> Fit:
        r = self.whiten(base.mean[:, N_RAW:], base)
        return Fit(
            spec, float(r @ r), free_parameters(self, spec), int(r.size), prediction=base.mean
        )

    def fit_residuals(self, spec: ModelSpec, base: Base) -> np.ndarray:
        if spec is not base.spec and spec != base.spec:
            raise ValueError("deployment residuals exist only for a base model's ensemble")
        return self.whiten(base.mean[:, N_RAW:], base)

    def fit_model(self, spec: ModelSpec, base: Base, screen: bool = False) -> Fit:
        return fit_ensemble(self, spec, base, iterations=1 if screen else MAX_ITERATIONS)

    def raw(
        self, spec: ModelSpec, base: Base, prediction: np.ndarray | None = None
    ) -> RawResiduals:
        pred = base.mean if prediction is None else prediction
        n = self.t.size
        sd = np.concatenate(
            [np.full((n, N_RAW), self.sigma), np.full((n, len(FEATURES)), 0.5 * self.sigma)],
            axis=1,
        )
        return RawResiduals(self.t, self.Y - pred, sd, CHANNELS + FEATURES, base.chaos)

    def curves(self, spec: ModelSpec, base: Base, prediction=None) -> np.ndarray:
        return base.mean if prediction is None else prediction

    def holdout(self, spec: ModelSpec, base: Base):
        """Whitened feature residuals and raw residuals of the held-out frames (the rebound
        after full opening, which no fit has seen), or None without enough such frames."""
        if base.hold is None:
            return None
        h = base.hold
        r = self.whiten(h.mean[:, N_RAW:], h, self.Y_hold[:, N_RAW:])
        n = self.t_hold.size
        sd = np.concatenate(
            [np.full((n, N_RAW), self.sigma), np.full((n, len(FEATURES)), 0.5 * self.sigma)],
            axis=1,
        )
        raw = RawResiduals(self.t_hold, self.Y_hold - h.mean, sd, CHANNELS + FEATURES, h.chaos)
        return r, raw

    # -- measurement artefacts as rivals (artefacts.py) ----------------------------------------
    def artefact_parts(self, spec: ModelSpec, base: Base):
        """Times and predicted outputs (window then held-out frames, one ensemble) and a
        function (part, measured outputs) -> whitened residuals or raw residuals."""
        h = base.hold
        t = self.t if h is None else np.concatenate([self.t, self.t_hold])
        pred = base.mean if h is None else np.concatenate([base.mean, h.mean])
        n = self.t.size

        def residual(part: str, measured: np.ndarray):
            if part in ("fit", "holdout_fit"):
                return self.whiten(measured[:n, N_RAW:], base)
            if h is None:
                return None
            m = measured[n:]
            if part == "holdout_test":
                return self.whiten(m[:, N_RAW:], h, self.Y_hold[:, N_RAW:])
            _, raw0 = self.holdout(spec, base)  # "holdout_raw": measured minus prediction
            return RawResiduals(raw0.x, self.Y_hold - m, raw0.sd, raw0.channels, raw0.chaos)

        return t, pred, float(self.t[-1] - self.t[0]), residual

    def parts(self, spec: ModelSpec, base: Base) -> list:
        """(raw residuals, prediction) of the window and the held-out frames."""
        out = [(self.raw(spec, base), base.mean)]
        held = self.holdout(spec, base)
        if held is not None:
            out.append((held[1], base.hold.mean))
        return out

    def noise_floor_value(self, spec: ModelSpec, base: Base) -> float:
        """Measurement noise and the ensemble's chaotic spread, RMS over the 12 coordinates."""
        return float(np.sqrt(self.sigma**2 + np.mean(base.chaos[:, :, :N_RAW] ** 2)))

    def scan(self, spec: ModelSpec, base: Base, alpha: float = R.WINDOW_ALPHA, raw=None) -> list:
        raw = self.raw(spec, base) if raw is None else raw
        n_ch = len(raw.channels)
        n_tests = R.count_tests(raw.x.size, chi2_test=False) * n_ch
        out = []
        for c, name in enumerate(raw.channels):
            out += R.scan(
                name,
                raw.x,
                raw.residual[:, c],
                raw.sd[:, c],
                chaos=raw.chaos[:, :, c],
                n_tests=n_tests,
                alpha=alpha,
            )
        return out
