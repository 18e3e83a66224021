"""The report's figures (matplotlib, Agg), each written atomically as PNG."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks import analysis
from benchmarks.summary import sense


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _value_label(problem: str) -> str:
    return "-de (m), minimised" if sense(problem) == "-de" else "f, minimised"


def _use_log(values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    return bool(len(values)) and values.min() > 0 and values.max() / values.min() > 50


def _colors(optimizers: list[str]) -> dict[str, Any]:
    plt = _pyplot()
    cmap = plt.get_cmap("tab10")
    return {o: cmap(i % 10) for i, o in enumerate(sorted(optimizers))}


def plot_convergence(
    evaluations: pd.DataFrame, problem: str, budgets: list[int], path: Path
) -> Path:
    """Best-so-far against evaluations and against batch rounds: median line, quartile band."""
    plt = _pyplot()
    data = evaluations[evaluations["problem"] == problem]
    colors = _colors(list(data["optimizer"].unique()))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, by, xlabel in (
        (axes[0], "evaluations", "evaluations"),
        (axes[1], "rounds", "batch rounds (ask/tell)"),
    ):
        curve = analysis.convergence(data, by=by)
        for optimizer, part in curve.groupby("optimizer", sort=True):
            ax.plot(part["step"], part["median"], color=colors[optimizer], label=optimizer, lw=1.6)
            ax.fill_between(
                part["step"], part["q25"], part["q75"], color=colors[optimizer], alpha=0.18, lw=0
            )
        if _use_log(curve[["q25", "median"]].to_numpy().ravel()):
            ax.set_yscale("log")
        if by == "rounds" and len(curve):
            lengths = curve.groupby("optimizer")["step"].max()
            if lengths.max() > 5 * lengths.min():  # batch sizes differ a lot: show them all
                ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    for budget in budgets:
        axes[0].axvline(budget, color="0.5", ls=":", lw=1)
    axes[0].set_ylabel(f"best so far: {_value_label(problem)}")
    runs = data.groupby("optimizer")["run_id"].nunique()
    axes[0].set_title(
        f"{problem}: median and quartiles over {runs.min()} seeds"
        if runs.min() == runs.max()
        else f"{problem}: median and quartiles"
    )
    axes[1].set_title("against rounds (parallel time)")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, path)


def plot_final(summary: pd.DataFrame, problem: str, path: Path, value: str = "heldout_f") -> Path:
    """Box plots of the seeds' scores (``value``), per optimiser, at each budget; TetherNet in
    de (m), larger is better."""
    plt = _pyplot()
    data = summary[summary["problem"] == problem].copy()
    flip = -1.0 if sense(problem) == "-de" else 1.0
    data["shown"] = flip * data[value].to_numpy(dtype=float)
    budgets = sorted(data["budget"].unique())
    optimizers = sorted(data["optimizer"].unique())
    colors = _colors(optimizers)
    fig, axes = plt.subplots(
        1, len(budgets), figsize=(3.6 * len(budgets) + 1, 3.8), sharey=True, squeeze=False
    )
    values = data["shown"].to_numpy(dtype=float)
    for ax, budget in zip(axes[0], budgets, strict=True):
        part = data[data["budget"] == budget]
        samples = [part[part["optimizer"] == o]["shown"].to_numpy(dtype=float) for o in optimizers]
        samples = [s[np.isfinite(s)] for s in samples]
        box = ax.boxplot(samples, patch_artist=True, widths=0.6)
        for patch, o in zip(box["boxes"], optimizers, strict=True):
            patch.set_facecolor(colors[o])
            patch.set_alpha(0.5)
        ax.set_xticks(
            range(1, len(optimizers) + 1), optimizers, rotation=35, ha="right", fontsize=8
        )
        ax.set_title(f"{budget} evaluations", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    if _use_log(values):
        axes[0][0].set_yscale("log")
    what = "held-out" if value == "heldout_f" else "best seen"
    axes[0][0].set_ylabel(
        f"{what}: de (m), larger is better" if flip < 0 else f"{what}: f, minimised"
    )
    fig.suptitle(problem, fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def _staircase(ax: Any, x: Any, fraction: Any, color: Any, label: str) -> None:
    """One optimiser's fraction solved as a staircase (the ECDF and the data profile)."""
    ax.step(x, fraction, where="post", color=color, label=label, lw=1.6)


def plot_ecdf(ecdf: pd.DataFrame, problem: str, path: Path) -> Path:
    """Runtime ECDF (fraction of (run, target) pairs solved) against evaluations."""
    plt = _pyplot()
    data = ecdf[ecdf["problem"] == problem]
    colors = _colors(list(data["optimizer"].unique()))
    fig, ax = plt.subplots(figsize=(6, 4))
    for optimizer, part in data.groupby("optimizer", sort=True):
        _staircase(ax, part["evaluations"], part["fraction"], colors[optimizer], optimizer)
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("fraction of (run, target) pairs reached")
    ax.set_title(f"{problem}: runtime ECDF over {len(analysis.ECDF_LEVELS)} targets", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return _save(fig, path)


def plot_data_profile(profile: pd.DataFrame, path: Path) -> Path:
    plt = _pyplot()
    taus = sorted(profile["tau"].unique(), reverse=True)
    colors = _colors(list(profile["optimizer"].unique()))
    fig, axes = plt.subplots(1, len(taus), figsize=(5.2 * len(taus), 3.9), squeeze=False)
    for ax, tau in zip(axes[0], taus, strict=True):
        for optimizer, part in profile[profile["tau"] == tau].groupby("optimizer", sort=True):
            _staircase(ax, part["kappa"], part["fraction"], colors[optimizer], optimizer)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("budget in simplex gradients, evaluations / (d + 1)")
        ax.set_title(f"data profile, tau = {tau:g}", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("fraction of runs solved")
    axes[0][0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return _save(fig, path)


def plot_scores(score_frame: pd.DataFrame, path: Path) -> Path:
    plt = _pyplot()
    data = score_frame[score_frame["problem"] == "all problems"]
    colors = _colors(list(data["optimizer"].unique()))
    fig, ax = plt.subplots(figsize=(6, 4))
    for optimizer, part in data.groupby("optimizer", sort=True):
        ax.plot(
            part["budget"], part["mean_score"], marker="o", color=colors[optimizer], label=optimizer
        )
    ax.axhline(0, color="0.4", lw=1, ls="--")
    ax.set_xlabel("budget (evaluations)")
    ax.set_ylabel("score: 0 = random median, 100 = ref.")
    ax.set_title("mean normalised held-out score over problems", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    import io

    from tethernet_gym.io import write_bytes_atomic

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    _pyplot().close(fig)
    return write_bytes_atomic(path, buffer.getvalue())
