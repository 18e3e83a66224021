"""The tensile test as a fitting problem: the measured band length is imposed, the force is
compared sample by sample.

The band law is replayed along the CSV's own elongation history (dL/dt from its own time
stamps), so dropped samples and any pull profile are handled alike. Noise is white with
the sidecar's (or the estimated) standard deviation: residuals are divided by it and the
information criterion is chi^2 + k ln n.

Transition samples: when a stitch tears between two load-cell samples the force drops by a
stitch's full load from one sample to the next; a real load cell may catch it mid-drop and a
band length read one micrometre off moves the drop by a sample. The two samples on either
side of each drop seen in the data (a fall larger than both 10 noise sigmas and a quarter of
one stitch's peak load Ks lsmax) are left out of every fit and test, for every model alike.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np

from tethernet_gym.discrepancy import residuals as R
from tethernet_gym.discrepancy.effects import scatter_of
from tethernet_gym.discrepancy.fitting import fit
from tethernet_gym.discrepancy.noise import noise_floor
from tethernet_gym.discrepancy.spec import ModelSpec, Term
from tethernet_gym.discrepancy.tensile_model import (
    BandLaw,
    band_force,
    stitch_geometry,
    tearing_mask,
)
from tethernet_gym.tensile import length_rate


@dataclass(frozen=True)
class RawResiduals:
    x: np.ndarray  # abscissa of every sample used (time, s)
    residual: np.ndarray  # (n, c) measured - model
    sd: np.ndarray  # (n, c) noise sd
    channels: tuple[str, ...]
    chaos: np.ndarray | None = None  # (M, n, c) ensemble deviations, deployment only


#: Blocks of consecutive samples for the held-out check (fit on the even, test on the odd).
HOLDOUT_BLOCKS = 8


class TensileProblem:
    experiment = "tensile"
    channel_unit = "N"
    #: a load cell's gain is a field of the rig (a parameter candidate), not only an artefact
    artefact_fields = {"gain": "load_cell_gain"}
    #: white noise of known sd: chi^2 of any two models compare (artefacts.rejudge)
    fixed_metric = True

    def __init__(self, data):
        self.data = data
        self.cfg = data.config
        self.context = data.config
        self.t = data.time_s
        self.L = data.elongation_m
        self.F = data.force_N
        self.rate = length_rate(self.t, self.L)
        self.noise = noise_floor("tensile", self.t, self.F, data.noise_std)
        self.sigma = self.noise.sigma
        self.used = ~self._transition_samples()
        self.idx = np.flatnonzero(self.used)
        self.n_fit = int(self.idx.size)
        self.window = (float(self.t[0]), float(self.t[-1]))

    def _transition_samples(self) -> np.ndarray:
        _, lsmax = stitch_geometry(self.cfg)
        drop = -np.diff(self.F)
        thr = max(10.0 * self.sigma, 0.25 * self.cfg.Ks_N_per_m * lsmax)
        at = np.flatnonzero(drop > thr)
        mask = np.zeros(self.F.size, dtype=bool)
        mask[at] = True
        mask[at + 1] = True
        return mask

    # -- the model ----------------------------------------------------------------------------
    def config_of(self, spec: ModelSpec):
        """The band of ``spec``: the nominal one with its parameter corrections."""
        ov = spec.config_overrides()
        return self.cfg.replace(**ov) if ov else self.cfg

    def predict(self, spec: ModelSpec) -> np.ndarray:
        return band_force(self.config_of(spec), self.L, self.rate, BandLaw(**spec.law_kwargs()))[0]

    def prepare(self, spec: ModelSpec):
        return None  # white noise of known sd: nothing depends on the base model

    def fit_residuals(self, spec: ModelSpec, base=None) -> np.ndarray:
        return (self.predict(spec)[self.idx] - self.F[self.idx]) / self.sigma

    def raw(self, spec: ModelSpec, base=None, prediction=None) -> RawResiduals:
        r = (self.F - self.predict(spec))[self.idx]
        return RawResiduals(
            self.t[self.idx], r[:, None], np.full((r.size, 1), self.sigma), ("force_N",)
        )

    def parts(self, spec: ModelSpec, base=None) -> list:
        """(raw residuals, prediction) of the record, for localisation."""
        return [(self.raw(spec), self.predict(spec)[self.idx][:, None])]

    def curves(self, spec: ModelSpec, base=None) -> dict:
        return {"x": self.L, "y": self.predict(spec)}

    def noise_floor_value(self, spec: ModelSpec, base=None) -> float:
        return self.sigma

    # -- stitch scatter: one break at a time, exactly ---------------------------------------
    def refine(self, spec: ModelSpec, base=None, sweeps: int = 4) -> ModelSpec:
        """Fit the break factors of a ``stitch_strength_scatter`` term by coordinate descent.

        Stitch k only adds its own force g_k(t) while unbroken, i.e. before the first sample
        j at which the running maximum of L reaches its break length; the sum of squares as a
        function of j is a cumulative sum, so each 1-D step is an exact search over samples.
        """
        pos = [i for i, t in enumerate(spec.terms) if t.name == "stitch_strength_scatter"]
        if not pos:
            return spec
        i_sc = pos[0]
        term = spec.terms[i_sc]
        cfg = self.config_of(spec)
        rest, lsmax = stitch_geometry(cfg)
        n_st = rest.size
        lo, hi = term.effect.extra["factor_bounds"]
        factors = np.array(term.state.get("break_factors") or np.ones(n_st), dtype=float)
        others = ModelSpec(spec.terms[:i_sc] + spec.terms[i_sc + 1 :])
        kw = others.law_kwargs()
        w = self.used.astype(float)
        M = np.maximum.accumulate(self.L)
        never = BandLaw(**{**kw, "break_factors": tuple(np.full(n_st, 1e9))})
        g_all = self._per_stitch(never, cfg)
        for _ in range(sweeps):
            changed = False
            for k in range(n_st):
                law = BandLaw(**{**kw, "break_factors": tuple(factors)})
                model = band_force(cfg, self.L, self.rate, law)[0]
                brk = rest[k] + lsmax * factors[k]
                g = g_all[:, k]
                alive = M < brk
                e = self.F - (model - g * alive)
                gain = np.concatenate([[0.0], np.cumsum(w * (g * g - 2.0 * e * g))])
                # candidate j: the stitch breaks at sample j (alive for t < j); its break
                # length lies between M[j-1] and M[j]
                j = np.arange(1, self.L.size + 1)
                m_hi = np.append(M, np.inf)[j]
                m_lo = M[j - 1]
                distinct = m_hi > m_lo
                b_mid = np.where(np.isfinite(m_hi), 0.5 * (m_lo + m_hi), m_lo + 1e-9)
                f_mid = (b_mid - rest[k]) / lsmax
                ok = distinct & (f_mid >= lo) & (f_mid <= hi)
                if not ok.any():
                    continue
                best = int(j[ok][int(np.argmin(gain[j[ok]]))])
                cur = min(max(int(np.searchsorted(M, brk, side="left")), 1), self.L.size)
                if gain[best] < gain[cur] - 1e-9:
                    factors[k] = float(np.clip(f_mid[best - 1], lo, hi))
                    changed = True
            changed |= self._swap_pass(cfg, factors, kw, rest, lsmax, lo, hi)
            if not changed:
                break
        new_term = Term(
            term.effect,
            {"break_scatter": scatter_of(factors)},
            {"break_factors": tuple(float(f) for f in factors)},
        )
        terms = list(spec.terms)
        terms[i_sc] = new_term
        return ModelSpec(tuple(terms))

    def _sse(self, cfg, law: BandLaw) -> float:
        r = (band_force(cfg, self.L, self.rate, law)[0] - self.F)[self.idx]
        return float(r @ r)

    def _swap_pass(self, cfg, factors, kw, rest, lsmax, lo, hi) -> bool:
        """Try exchanging the break lengths of neighbouring stitches: one stitch at a time
        cannot undo two stitches that took each other's force drop."""
        changed = False
        n_st = rest.size
        best = self._sse(cfg, BandLaw(**{**kw, "break_factors": tuple(factors)}))
        for k in range(n_st):
            for j in range(k + 1, min(k + 4, n_st)):
                bk, bj = rest[k] + lsmax * factors[k], rest[j] + lsmax * factors[j]
                fk, fj = (bj - rest[k]) / lsmax, (bk - rest[j]) / lsmax
                if not (lo <= fk <= hi and lo <= fj <= hi):
                    continue
                trial = factors.copy()
                trial[k], trial[j] = fk, fj
                sse = self._sse(cfg, BandLaw(**{**kw, "break_factors": tuple(trial)}))
                if sse < best - 1e-9:
                    factors[:] = trial
                    best = sse
                    changed = True
        return changed

    def _per_stitch(self, law: BandLaw, cfg) -> np.ndarray:
        """Each stitch's force as if it never broke, (n, N_xi)."""
        rest, lsmax = stitch_geometry(cfg)
        stretch = self.L[:, None] - rest[None, :]
        s = np.where(stretch > 0, stretch, 0.0)
        f = cfg.Ks_N_per_m * law.stitch_stiffness_factor * s
        if law.hardening:
            f = f * (1.0 + law.hardening * (s / lsmax) ** 2)
        cs = cfg.Cs_Ns_per_m + law.extra_Cs_Ns_per_m
        return np.where(stretch > 0, np.maximum(f + cs * self.rate[:, None], 0.0), 0.0)

    def tearing(self, spec: ModelSpec) -> np.ndarray:
        cfg = self.config_of(spec)
        rest, lsmax = stitch_geometry(cfg)
        f = spec.law_kwargs().get("break_factors")
        brk = rest + lsmax * (np.ones(rest.size) if f is None else np.asarray(f))
        return tearing_mask(cfg, self.L, self.rate, brk)

    # -- held out: interleaved blocks, for the parameter tier --------------------------------
    def restricted(self, keep: np.ndarray) -> TensileProblem:
        """The same problem seeing only the samples ``self.idx[keep]``."""
        sub = copy.copy(self)
        sub.idx = self.idx[keep]
        sub.n_fit = int(sub.idx.size)
        sub.used = np.zeros_like(self.used)
        sub.used[sub.idx] = True
        return sub

    def _even_blocks(self) -> np.ndarray:
        """Of the used samples, those in the even ones of ``HOLDOUT_BLOCKS`` consecutive
        blocks (the held-out check fits these and tests the others)."""
        block = np.arange(self.idx.size) * HOLDOUT_BLOCKS // max(self.idx.size, 1)
        return block % 2 == 0

    def holdout(self, spec: ModelSpec, base=None, *, always: bool = False):
        """A model with a corrected parameter is refitted on the even ones of
        ``HOLDOUT_BLOCKS`` consecutive blocks of samples and must predict the odd ones, which
        that fit never saw (whitened residuals, raw residuals); None for library effects
        alone, whose selection was calibrated without it (unless ``always``)."""
        if not always and not any(t.effect.tier == "parameter" for t in spec.terms):
            return None
        even = self._even_blocks()
        train, test = self.restricted(even), self.restricted(~even)
        refit = fit(train, spec, None).spec
        return test.fit_residuals(refit), test.raw(refit)

    # -- measurement artefacts as rivals (artefacts.py) ----------------------------------------
    def artefact_parts(self, spec: ModelSpec, base=None):
        """Times and the predicted force (n, 1) of the record, and a function (part,
        measured force) -> whitened residuals (or raw ones, ``holdout_raw``); the held-out
        split is the parameter tier's (even blocks fitted, odd ones tested)."""
        pred = self.predict(spec)[:, None]
        even = self._even_blocks()
        rows = {"fit": self.idx, "holdout_fit": self.idx[even], "holdout_test": self.idx[~even]}

        def residual(part: str, measured: np.ndarray):
            if part == "holdout_raw":
                i = rows["holdout_test"]
                r = self.F[i] - measured[i, 0]
                return RawResiduals(
                    self.t[i], r[:, None], np.full((i.size, 1), self.sigma), ("force_N",)
                )
            i = rows[part]
            return (measured[i, 0] - self.F[i]) / self.sigma

        return self.t, pred, float(self.t[-1] - self.t[0]), residual

    def scan(self, spec: ModelSpec, base=None, alpha: float = R.WINDOW_ALPHA, raw=None) -> list:
        raw = self.raw(spec, base) if raw is None else raw
        n_tests = R.count_tests(raw.x.size, chi2_test=True)
        return R.scan(
            "force_N",
            raw.x,
            raw.residual[:, 0],
            raw.sd[:, 0],
            chi2_test=True,
            n_tests=n_tests,
            alpha=alpha,
        )

    def x_label(self) -> str:
        return "time_s"
