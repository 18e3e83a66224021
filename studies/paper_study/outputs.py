"""The study's outputs: CSV tables, figures, and the summary the report is written from."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.problems import ROBUST_LAUNCHES
from studies.paper_figures import (
    fig18,
    fig_layout,
    fig_robustness,
    fig_sensitivity,
    fig_single_vs_ensemble,
)
from studies.paper_study.optimisation import nominal_problem
from studies.paper_study.settings import METRICS, Settings
from studies.paper_study.tables import (
    COMMITTED_BENCHMARKS,
    _item,
    _noise_floor,
    _stats,
    committed_benchmark,
    compare_at,
    compare_ensembles,
    proposal_diagnostics,
)
from tethernet_gym.io import write_csv_atomic


@dataclass
class Study:
    """What one invocation computed: every table the report is written from."""

    settings: Settings
    runs: dict[str, dict]
    assessed: dict[str, dict]
    conv: pd.DataFrame
    optima: pd.DataFrame
    sweep: pd.DataFrame
    sweep_designs: dict[str, list[float]]
    figure_runs: dict[str, Any]
    best_run: str
    command: str
    timings: dict[str, Any] = field(default_factory=dict)


def _single(study: Study, name: str) -> dict:
    return _item(study.assessed[name])["single"]


def _noise(study: Study, name: str, key: str = "de") -> dict:
    return _stats(_item(study.assessed[name])["noise"][key])


def _launch(study: Study, name: str) -> dict:
    return _stats(_item(study.assessed[name])["launches"]["de"])


def _series_facts(run) -> dict[str, float | str]:
    """Numbers the paper reads off Figs. 22-23 (the xy speed's dip before the rebound), and
    where the peak force comes: its phase and the largest force of the rebound window, so
    that a design whose bands tame the rebound pulse is told from one whose lines are soft."""
    ts = run.timeseries
    vxy = ts["pilot_vxy"].to_numpy()
    m = run.metrics
    t_open = m.get("open_time", math.nan)
    k_min = int(np.argmin(vxy))
    t = ts["t"].to_numpy()
    tension = ts["max_tension"].to_numpy()
    t_rebound = m.get("rebound_start_time", math.nan)
    in_rebound = t >= t_rebound
    # metrics.tension_phase's launch: before w first reaches w_open and before the rebound
    in_launch = ~in_rebound & ~(t >= t_open)
    return {
        "initial_pilot_vxy": float(vxy[0]),
        "min_pilot_vxy": float(vxy[k_min]),
        "min_pilot_vxy_distance": float(ts["distance"].iloc[k_min]),
        "open_time": float(t_open),
        "max_tension_phase": str(m["max_tension_phase"]),
        "launch_peak": float(tension[in_launch].max()) if in_launch.any() else math.nan,
        "rebound_window_peak": float(tension[in_rebound].max()) if in_rebound.any() else math.nan,
    }


def write_outputs(
    study: Study, out: Path, benchmarks: tuple[Path, ...] = COMMITTED_BENCHMARKS
) -> dict[str, Any]:
    """Tables and figures; returns the summary the report is written from."""
    import tethernet_gym as tg
    from tethernet_gym.plots import save_all
    from tethernet_gym.tensile import run_tensile

    s = study.settings
    figs = out / "figures"
    write_csv_atomic(study.conv, out / "convergence.csv")
    write_csv_atomic(study.optima.round(5), out / "optima.csv")
    write_csv_atomic(study.sweep.round(5), out / "sensitivity.csv")

    de0_single = _single(study, "ref_x0")["de"]
    de0_noise = _noise(study, "ref_x0")["mean"]
    fig18(study.conv, de0_single, figs / "fig18_convergence.png")
    # issue 7's bar: the factor the paper's x* reaches over x = 0 in our model, single runs
    # (results/chen2019/targets.md gives the ensemble ratio)
    factor = _single(study, "ref_xstar")["de"] / de0_single
    fig_single_vs_ensemble(study.optima, de0_single, factor, figs / "optima_single_vs_ensemble.png")
    save_all(study.figure_runs, figs)

    rb = study.optima[(study.optima.part == "study") & (study.optima.optimizer == "rbfbs")]
    robust = study.optima[study.optima.part == "robust"]
    layout = study.optima[study.optima.part == "layout"]
    best = study.best_run
    groups = {
        "x = 0": _item(study.assessed["ref_x0"])["launches"]["de"],
        "paper's x*": _item(study.assessed["ref_xstar"])["launches"]["de"],
        "best design": _item(study.assessed[best])["launches"]["de"],
    }
    groups["RBFBS optima\n(all seeds)"] = [
        v
        for n in rb.itertuples()
        for v in _item(study.assessed[f"study_rbfbs_seed{n.seed}"])["launches"]["de"]
    ]
    if len(robust):
        groups["robust RBFBS\noptima"] = [
            v
            for n in robust.itertuples()
            for v in _item(study.assessed[f"robust_rbfbs_seed{n.seed}"])["launches"]["de"]
        ]
    fig_robustness(groups, figs / "robustness.png")
    if len(layout):
        fig_layout(study.optima, figs / "layout_all_threads.png")
    fig_sensitivity(study.sweep, figs / "sensitivity.png")

    # ---- numbers ----
    per_opt = {}
    study_opt = study.optima[study.optima.part == "study"]
    for opt, g in study_opt.groupby("optimizer", sort=False):
        kept = (g.noise_de_mean - de0_noise) / (g.single_de - de0_single)
        per_opt[opt] = {
            "median_best_de_single": float(g.single_de.median()),
            "median_best_de_noise_mean": float(g.noise_de_mean.median()),
            "median_gain_kept": float(kept.median()),
            "median_factor_single": float(g.single_de.median() / de0_single),
            "median_factor_noise": float(g.noise_de_mean.median() / de0_noise),
            "best_noise_mean": float(g.noise_de_mean.max()),
            "n": int(len(g)),
        }
    at = compare_at(study.conv, s.compare_at)
    at_budget = compare_at(study.conv, s.budget)
    ens = compare_ensembles(study_opt)
    proposals = proposal_diagnostics(study.runs, s.preset)

    facts = {
        name: {
            **{k: float(run.metrics[k]) for k in (*METRICS, "open_distance", "close_distance")},
            **_series_facts(run),
        }
        for name, run in study.figure_runs.items()
    }
    names = list(study.figure_runs)
    tensile = run_tensile().summary

    def ref(name):
        return {
            "single": _single(study, name),
            "noise": {k: _noise(study, name, k) for k in METRICS},
            "launches": _launch(study, name),
        }

    refs = {"x0": ref("ref_x0"), "xstar": ref("ref_xstar"), "best": ref(best)}
    robust_rows = []
    for kind, g in (("nominal", rb), ("robust", robust)):
        for r in g.itertuples():
            robust_rows.append(
                {
                    "objective": kind,
                    "seed": r.seed,
                    "design": r.design,
                    "single_de": r.single_de,
                    "noise_de_mean": r.noise_de_mean,
                    "launch_de_mean": r.launch_de_mean,
                    "launch_de_std": r.launch_de_std,
                    "launch_de_min": r.launch_de_min,
                }
            )
    for key, label in (("x0", "x = 0"), ("xstar", "paper's x*")):
        robust_rows.append(
            {
                "objective": label,
                "seed": -1,
                "design": "",
                "single_de": refs[key]["single"]["de"],
                "noise_de_mean": refs[key]["noise"]["de"]["mean"],
                "launch_de_mean": refs[key]["launches"]["mean"],
                "launch_de_std": refs[key]["launches"]["std"],
                "launch_de_min": refs[key]["launches"]["min"],
            }
        )
    write_csv_atomic(pd.DataFrame(robust_rows).round(4), out / "robustness.csv")

    def med(g, col):
        return float(g[col].median()) if len(g) else math.nan

    sens = {}
    nominal = study.sweep[study.sweep.parameter == "nominal"].set_index("design")
    for (p, name), g in study.sweep[study.sweep.parameter != "nominal"].groupby(
        ["parameter", "design"], sort=False
    ):
        row = {}
        for k in ("de", "flight_distance", "max_tension", "rebound_pilot_vxy", "w_max"):
            base = nominal.loc[name, f"{k}_mean"]
            row[k] = {
                f"{lv:+.2f}": float(v / base - 1) if base else math.nan
                for lv, v in zip(g.level, g[f"{k}_mean"], strict=True)
            }
        sens.setdefault(p, {})[name] = row

    return {
        "settings": {**asdict(s), "robust_launches": ROBUST_LAUNCHES},
        "command": study.command,
        "uncontrolled": {"single_de": de0_single, "noise_de_mean": de0_noise},
        "factor_target": factor,
        "optimizers": per_opt,
        "compare_at": at,
        "compare_at_budget": at_budget,
        "compare_ensembles": ens,
        "proposals": proposals,
        "best": {
            "run": best,
            "design": study.sweep_designs["best design"],
            **{k: v for k, v in refs["best"].items()},
        },
        "references": refs,
        "figure_runs": {"names": names, "facts": facts},
        "robust": {
            "nominal": {
                "median_single_de": med(rb, "single_de"),
                "median_noise_de_mean": med(rb, "noise_de_mean"),
                "median_launch_de_mean": med(rb, "launch_de_mean"),
                "median_launch_de_std": med(rb, "launch_de_std"),
                "median_launch_de_min": med(rb, "launch_de_min"),
            },
            "robust": {
                "median_single_de": med(robust, "single_de"),
                "median_noise_de_mean": med(robust, "noise_de_mean"),
                "median_launch_de_mean": med(robust, "launch_de_mean"),
                "median_launch_de_std": med(robust, "launch_de_std"),
                "median_launch_de_min": med(robust, "launch_de_min"),
                "median_objective": med(robust, "objective_best"),
                "n": int(len(robust)),
            },
            "rows": robust_rows,
        },
        "layout": {
            "border": {
                "median_single_de": med(rb, "single_de"),
                "median_noise_de_mean": med(rb, "noise_de_mean"),
                "median_max_tension": med(rb, "noise_max_tension_mean"),
                "median_w_max": med(rb, "noise_w_max_mean"),
                "median_launch_de_mean": med(rb, "launch_de_mean"),
                "budget": s.budget,
                "n": int(len(rb)),
            },
            "all": {
                "median_single_de": med(layout, "single_de"),
                "median_noise_de_mean": med(layout, "noise_de_mean"),
                "median_max_tension": med(layout, "noise_max_tension_mean"),
                "median_w_max": med(layout, "noise_w_max_mean"),
                "median_launch_de_mean": med(layout, "launch_de_mean"),
                "budget": s.layout_budget,
                "n": int(len(layout)),
                "designs": layout.design.tolist(),
            },
        },
        "sensitivity": sens,
        "sensitivity_noise_floor": _noise_floor(study.sweep, s.sweep_members),
        "committed_benchmark": committed_benchmark(
            at["evaluations"], benchmarks, nominal_problem(s.preset)
        ),
        "tensile": {
            k: tensile[k]
            for k in ("mean_force_N", "quasi_static_mean_force_N", "max_force_N", "energy_J")
        },
        "total_mass_kg": float(tg.get_preset(s.preset).total_mass),
    }
