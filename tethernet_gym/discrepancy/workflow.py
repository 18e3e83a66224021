"""The whole workflow for one data set: load, compare, select, verdict; JSON, report, model.

>>> from tethernet_gym.discrepancy import analyse
>>> result = analyse("run.csv")                 # doctest: +SKIP
>>> result.to_json()["named_effect"]            # doctest: +SKIP
'stitch_friction'
>>> result.write("out")           # out/report.md, figures, model.json  # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from tethernet_gym.discrepancy import data as D
from tethernet_gym.discrepancy import selection as S
from tethernet_gym.discrepancy.localisation import localise
from tethernet_gym.discrepancy.residuals import WINDOW_ALPHA


def make_problem(dataset):
    if dataset.experiment == "tensile":
        from tethernet_gym.discrepancy.tensile_problem import TensileProblem  # noqa: PLC0415

        return TensileProblem(dataset)
    from tethernet_gym.discrepancy.deployment_problem import DeploymentProblem  # noqa: PLC0415

    return DeploymentProblem(dataset)


@dataclass(eq=False)
class Result:
    data: object
    problem: object
    selection: S.Selection
    wall_time_s: float

    @property
    def experiment(self) -> str:
        return self.data.experiment

    def summary(self) -> dict:
        """``to_json()``, computed once."""
        if not hasattr(self, "_summary"):
            self._summary = self.to_json()
        return self._summary

    def write(self, out) -> list:
        """``out/report.md``, the figures and ``out/model.json``."""
        from tethernet_gym.discrepancy.report import write_all  # noqa: PLC0415

        return write_all(self, out)

    def model(self):
        from tethernet_gym.discrepancy.model import from_result  # noqa: PLC0415

        return from_result(self)

    def unexplained(self) -> dict | None:
        """Where the disagreement the final model leaves lives (None when it explains)."""
        sel = self.selection
        if sel.named_effect != "unexplained":
            return None
        if not hasattr(self, "_unexplained"):
            # against the nominal model: the corrections did not explain the data, so what
            # the data show against the model as given is what to localise
            parts = self.problem.parts(S.ModelSpec(), sel.nominal_base)
            self._unexplained = localise(self.problem, sel.before, parts, [])
            self._unexplained["windows_left_after_corrections"] = len(sel.after.windows) + (
                len(sel.after.holdout.windows) if sel.after.holdout else 0
            )
            # a correction that fits but that the data cannot tell from a measurement error
            self._unexplained["ambiguous_between"] = [
                [a.term] + [r.name for r in a.rivals] for a in sel.ambiguities.values()
            ]
        return self._unexplained

    def to_json(self) -> dict:
        sel, pb = self.selection, self.problem
        nominal = S.ModelSpec()
        rms_before = S.rms_of(pb, nominal, sel.nominal_base)
        rms_after = S.rms_of(pb, sel.spec, sel.base)
        first = sel.steps[0] if sel.steps else []
        return {
            "experiment": self.experiment,
            "effects": sel.display_names,
            "named_effect": sel.named_effect,
            "parameters": parameters_json(sel),
            "rms_before": rms_before,
            "rms_after": rms_after,
            "noise_floor": pb.noise_floor_value(sel.spec, sel.base),
            "candidates": [c.to_json() for c in sorted(first, key=lambda c: c.delta_bic)],
            "disagreement": [w.to_json() for w in sel.before.windows],
            # beyond the interface's first round
            "tier": sel.tier,
            "identifiability": [g.to_json() for g in sel.groups.values()],
            "ambiguity": [a.to_json() for a in sel.ambiguities.values()],
            "library_stage": None
            if sel.library is None
            else {
                "effects": sel.library.display_names,
                "explained": sel.library.after.passed,
                "rms_after": S.rms_of(pb, sel.library.spec, sel.library.base),
            },
            "parameter_candidates": [c.to_json() for c in sel.parameter_screen],
            "unexplained": self.unexplained(),
            "parameter_stderr": S.stderr_by_effect(sel),
            "measurement_noise": {
                "sigma": pb.sigma,
                "unit": pb.channel_unit,
                "source": pb.noise.source,
                "method": pb.noise.method,
                "estimate_from_data": pb.noise.estimate,
            },
            "analysis_window": {
                "start": pb.window[0],
                "end": pb.window[1],
                "unit": "s",
                "samples": int(pb.idx.size),
            },
            "disagreement_after": [w.to_json() for w in sel.after.windows],
            "holdout_window": (
                None
                if getattr(pb, "holdout_window", None) is None
                else {
                    "start": pb.holdout_window[0],
                    "end": pb.holdout_window[1],
                    "unit": "s",
                    "samples": int(pb.idx_hold.size),
                }
            ),
            "disagreement_holdout_after": (
                []
                if sel.after.holdout is None
                else [w.to_json() for w in sel.after.holdout.windows]
            ),
            "check_before": sel.before.to_json(),
            "check_after": sel.after.to_json(),
            "steps": [
                [c.to_json() | {"model": "+".join(c.fit.spec.names)} for c in step]
                for step in sel.steps
            ],
            "tests": {
                "information_criterion": "BIC = chi2 + k ln n; delta_bic = BIC(with) - "
                "BIC(without), an effect is added when delta_bic < -threshold",
                "add_threshold": S.ADD_THRESHOLD[self.experiment],
                "parameter_threshold": S.PARAMETER_THRESHOLD[self.experiment],
                "goodness_of_fit": "z-test of chi2/dof of the whitened residuals, one-sided",
                "fit_alpha": S.FIT_ALPHA,
                "windows": "window-mean z-test (and chi2 for the tensile test) over dyadic "
                "windows, Bonferroni-corrected",
                "window_alpha": WINDOW_ALPHA,
                "whiteness": "Ljung-Box on the whitened residuals",
            },
            "data": str(self.data.path),
            "decimation": self.data.decimation,
            "wall_time_s": self.wall_time_s,
        }


def parameters_json(sel: S.Selection) -> dict:
    """``parameters`` by effect; a corrected parameter also with its standard error, its
    nominal value and the relative change (``FIELD_stderr``, ``FIELD_nominal``,
    ``FIELD_relative_change``); a group with the applied member's value in the completed
    model and each other member's own fit."""
    out: dict = {}
    stderr = S.stderr_by_effect(sel)
    for i, (term, shown) in enumerate(zip(sel.spec.terms, sel.display_names, strict=True)):
        if term.effect.tier != "parameter":
            out[shown] = dict(term.values)
            continue
        # the applied member as the completed model has it (model.json's value), the others
        # as their own fits
        others = sel.groups[i].members[1:] if i in sel.groups else []
        fits = [(term, stderr.get(term.name, {}))] + [
            (m.fit.spec.terms[-1], m.fit.stderr.get(len(m.fit.spec.terms) - 1, {})) for m in others
        ]
        block: dict = {}
        for t, se in fits:
            f, v, nom = t.effect.field_name, t.values[t.effect.field_name], t.effect.nominal
            block |= {
                f: v,
                f"{f}_stderr": se.get(f, float("nan")),
                f"{f}_nominal": nom,
                f"{f}_relative_change": (v - nom) / nom if nom else float("nan"),
            }
        out[shown] = block
    return out


def analyse(csv_path: str | Path, progress=None, *, screen_parameters: bool = False) -> Result:
    tic = time.perf_counter()
    dataset = D.load(csv_path)
    problem = make_problem(dataset)
    if progress:
        progress(
            f"{dataset.path}: {dataset.experiment}, {dataset.n_samples} samples, noise sigma "
            f"{problem.sigma:.3g} {problem.channel_unit} ({problem.noise.source}); window "
            f"{problem.window[0]:.3g}-{problem.window[1]:.3g} s"
        )
    sel = S.select(problem, progress, screen_parameters=screen_parameters)
    return Result(dataset, problem, sel, time.perf_counter() - tic)
