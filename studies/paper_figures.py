"""Figures of the paper study (Fig. 18, the optima judged two ways, robustness, layout,
sensitivity); Figs. 19-25 themselves come from ``tethernet_gym.plots``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from studies.paper_values import OPTIMUM as PAPER_XSTAR

LABELS = {
    "rbfbs": "RBFBS",
    "random": "random",
    "cmaes": "CMA-ES",
    "nsga2": "NSGA-II",
    "optuna-tpe": "Optuna TPE",
    "ppo": "PPO",
    "rbfbs-plus": "rbfbs-plus",
    "botorch-qlognei": "BoTorch qLogNEI",
    "turbo": "TuRBO",
    "pysot-dycors": "pySOT DYCORS",
    "optuna-gp": "Optuna GP",
}


def fig18(conv: pd.DataFrame, de0: float, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    study = conv[conv.part == "study"]
    for opt, g in study.groupby("optimizer", sort=False):
        wide = g.pivot(index="eval_index", columns="seed", values="best_de")
        obj = -wide.to_numpy()
        n = np.arange(1, obj.shape[0] + 1)
        med = np.median(obj, axis=1)
        lw = 2.4 if opt == "rbfbs" else 1.2
        (line,) = ax.plot(n, med, lw=lw, label=f"{LABELS.get(opt, opt)} ({obj.shape[1]} seeds)")
        ax.fill_between(
            n,
            np.quantile(obj, 0.25, axis=1),
            np.quantile(obj, 0.75, axis=1),
            color=line.get_color(),
            alpha=0.15 if opt == "rbfbs" else 0.08,
        )
    ax.axhline(
        -PAPER_XSTAR["de"],
        ls="--",
        lw=0.8,
        color="k",
        label=f"paper's optimum, -{PAPER_XSTAR['de']} m",
    )
    ax.axhline(-de0, ls=":", lw=0.8, color="k", label=f"uncontrolled net, -{de0:.1f} m")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best objective -de so far (m)")
    ax.set_title("Convergence on TetherNet-v0 (chen2019): median and quartiles over seeds")
    ax.legend(fontsize=8, ncol=2)
    save_figure(fig, path)


def fig_single_vs_ensemble(optima: pd.DataFrame, de0: float, factor: float, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    study = optima[optima.part == "study"]
    opts = list(dict.fromkeys(study.optimizer))
    fig, ax = plt.subplots(figsize=(7.5, 4.4), constrained_layout=True)
    for i, opt in enumerate(opts):
        g = study[study.optimizer == opt]
        jitter = np.linspace(-0.15, 0.15, len(g))
        for j, (_, r) in enumerate(g.iterrows()):
            ax.plot(
                [i - 0.2 + jitter[j] * 0.3, i + 0.2 + jitter[j] * 0.3],
                [r.single_de, r.noise_de_mean],
                color="0.6",
                lw=0.6,
            )
        ax.scatter(
            i - 0.2 + jitter * 0.3,
            g.single_de,
            color="C3",
            s=14,
            label="single deterministic run (the paper's way)" if i == 0 else None,
        )
        ax.scatter(
            i + 0.2 + jitter * 0.3,
            g.noise_de_mean,
            color="C0",
            s=14,
            label="mean of 0.1 mm start-noise ensemble" if i == 0 else None,
        )
    ax.axhline(
        PAPER_XSTAR["de"],
        ls="--",
        lw=0.8,
        color="k",
        label=f"paper's optimum {PAPER_XSTAR['de']} m",
    )
    ax.axhline(
        de0 * factor,
        ls=":",
        lw=0.8,
        color="C2",
        label=f"{factor:.2f} x uncontrolled, what x* reaches ({factor * de0:.1f} m)",
    )
    ax.set_xticks(range(len(opts)), [LABELS.get(o, o) for o in opts])
    ax.set_ylabel("de of the best design found (m)")
    ax.set_title("Each run's best design: as found, and re-evaluated on an ensemble")
    ax.legend(fontsize=8)
    save_figure(fig, path)


def fig_robustness(groups: dict[str, list[float]], path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.4), constrained_layout=True)
    names = list(groups)
    ax.boxplot([groups[n] for n in names], whis=(0, 100))
    for i, n in enumerate(names):
        v = np.asarray(groups[n], dtype=float)
        ax.scatter(
            np.full(v.size, i + 1) + np.linspace(-0.18, 0.18, v.size), v, s=5, color="C0", alpha=0.5
        )
    ax.set_xticks(range(1, len(names) + 1), names, fontsize=8)
    ax.set_ylabel("de under held-out launches (m)")
    ax.set_title(
        "TetherNetRobust-v0 launch scatter (speed +-10 %, angle +-5 deg, stitch stiffness +-20 %)",
        fontsize=9,
    )
    save_figure(fig, path)


def fig_layout(optima: pd.DataFrame, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    border = optima[(optima.part == "study") & (optima.optimizer == "rbfbs")]
    every = optima[optima.part == "layout"]
    panels = (
        ("single_de", "de, single run (m)"),
        ("noise_de_mean", "de, ensemble mean (m)"),
        ("noise_max_tension_mean", "peak force, ensemble mean (N)"),
        ("noise_w_max_mean", "largest w, ensemble mean"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(12, 3.6), constrained_layout=True)
    for ax, (col, label) in zip(axes, panels, strict=True):
        for i, g in enumerate((border, every)):
            v = g[col].to_numpy(dtype=float)
            ax.scatter(np.full(v.size, i) + np.linspace(-0.1, 0.1, v.size), v, s=16)
            if v.size:
                ax.hlines(np.median(v), i - 0.25, i + 0.25, color="k")
        ax.set_xticks([0, 1], ["border", "every thread"])
        ax.set_xlim(-0.6, 1.6)
        ax.set_title(label, fontsize=9)
    fig.suptitle("RBFBS optima: bands on the border (paper) against bands on every thread")
    save_figure(fig, path)


def fig_sensitivity(sweep: pd.DataFrame, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    params = [p for p in dict.fromkeys(sweep.parameter) if p != "nominal"]
    cols = 4
    rows = math.ceil(len(params) / cols)
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(3.2 * cols, 2.6 * rows),
        sharey=True,
        constrained_layout=True,
        squeeze=False,
    )
    nominal = sweep[sweep.parameter == "nominal"]
    for ax, p in zip(axes.flat, params, strict=False):
        for k, name in enumerate(dict.fromkeys(sweep.design)):
            g = pd.concat(
                [
                    nominal[nominal.design == name],
                    sweep[(sweep.parameter == p) & (sweep.design == name)],
                ]
            )
            g = g.sort_values("level")
            ax.errorbar(
                100 * g.level,
                g.de_mean,
                yerr=g.de_std,
                marker="o",
                ms=3,
                lw=1,
                capsize=2,
                color=f"C{k}",
                label=name,
            )
        ax.set_title(p + (" (+ share of stroke)" if p == "band_start_ratio" else ""), fontsize=9)
        ax.axvline(0, color="0.8", lw=0.6)
    for ax in axes.flat[len(params) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("de, ensemble mean (m)")
    for ax in axes[-1]:
        ax.set_xlabel("change of the parameter (%)")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(
        "One-at-a-time sensitivity of de to the reconstructed Table 1 values "
        "(mean +- std over start-noise runs)"
    )
    save_figure(fig, path)
