"""Figures equivalent to the paper's: tensile curve (Fig. 10), w against flight distance
(Fig. 19), net shapes (Fig. 20), pilot trajectories (Fig. 21), pilot speeds (Figs. 22-23) and
peak internal force (Figs. 24-25). Every function returns a matplotlib Figure; ``save_all``
writes the set for some deployments into a folder.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from pathlib import Path

# No matplotlib.use() here: importing the module must not switch a user's interactive backend;
# without a display matplotlib picks Agg by itself.
import matplotlib.pyplot as plt
import numpy as np

from tethernet_gym.design import design_label
from tethernet_gym.render import draw_net
from tethernet_gym.simulation import Deployment
from tethernet_gym.tensile import TensileResult

__all__ = [
    "design_label",
    "draw_net",
    "expanded_area",
    "figure_slug",
    "net_shapes",
    "peak_tension",
    "pilot_speeds",
    "pilot_trajectories",
    "save_all",
    "save_figure",
    "tensile_curve",
]

Runs = Mapping[str, Deployment]


def tensile_curve(result: TensileResult, measured=None, ax=None):
    """Force against elongation (paper Fig. 10)."""
    fig, ax = _axes(ax)
    c = result.curve
    ax.plot(c["elongation_m"] * 1e3, c["force_N"], label="model, eqs. (1)-(5)")
    if measured is not None:
        ax.plot(
            measured["elongation_m"] * 1e3,
            measured["force_N"],
            ".",
            ms=2,
            alpha=0.6,
            label="measured",
        )
    s = result.summary
    ax.axhline(
        s["mean_force_N"],
        ls="--",
        lw=0.8,
        color="k",
        label=f"mean over the stroke {s['mean_force_N']:.2f} N",
    )
    ax.set_xlabel("band length L_AB (mm)")
    ax.set_ylabel("force (N)")
    ax.set_title("EDB tensile test")
    ax.legend()
    return fig


def expanded_area(runs: Runs, w_open: float | None = None, ax=None):
    """Expanded area ratio w against flight distance (paper Fig. 19)."""
    fig, ax = _axes(ax)
    for name, run in runs.items():
        ts = run.timeseries
        ax.plot(ts["distance"], ts["w"], label=f"{name}: de = {run.metrics['de']:.2f} m")
        w_open = w_open or run.config.w_open
    if w_open:
        ax.axhline(w_open, ls="--", lw=0.8, color="k")
    ax.set_xlabel("flight distance (m)")
    ax.set_ylabel("expanded area ratio w")
    ax.legend()
    return fig


def pilot_speeds(runs: Runs):
    """Pilot speed in the xy plane (Fig. 22) and along oz (Fig. 23) against distance."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for name, run in runs.items():
        ts = run.timeseries
        a1.plot(ts["distance"], ts["pilot_vxy"], label=name)
        a2.plot(ts["distance"], ts["pilot_vz"], label=name)
    a1.set_ylabel("pilot speed in the xy plane (m/s)")
    a2.set_ylabel("pilot speed along oz (m/s)")
    for a in (a1, a2):
        a.set_xlabel("flight distance (m)")
        a.legend()
    return fig


def peak_tension(runs: Runs, ax=None):
    """Largest thread tension at each flight distance (Figs. 24-25)."""
    fig, ax = _axes(ax)
    for name, run in runs.items():
        ts = run.timeseries
        m = run.metrics
        ax.plot(
            ts["distance"],
            ts["max_tension"],
            label=f"{name}: peak {m['max_tension']:.1f} N at {m['max_tension_distance']:.1f} m",
        )
    ax.set_xlabel("flight distance (m)")
    ax.set_ylabel("largest internal force (N)")
    ax.legend()
    return fig


def net_shapes(run: Deployment, distances: Sequence[float] | None = None, title: str = ""):
    """The net at several flight distances (paper Fig. 20)."""
    snaps = run.snapshots
    if snaps is None:
        raise ValueError("net_shapes: the deployment has no snapshots (snapshot_interval=0)")
    ts = run.timeseries
    d_snap = np.interp(snaps.t, ts["t"], ts["distance"])
    if distances is None:
        distances = np.linspace(0, d_snap[-1], 6)[1:]
    idx = [int(np.argmin(np.abs(d_snap - d))) for d in distances]
    fig = plt.figure(figsize=(3.2 * len(idx), 3.6), constrained_layout=True)
    pos = snaps.positions
    r = float(np.abs(pos[..., :2]).max())
    for q, k in enumerate(idx):
        ax = fig.add_subplot(1, len(idx), q + 1, projection="3d")
        zc = float(np.median(pos[k, :, 2]))
        draw_net(ax, run, k, offset_z=zc)
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_zlim(-r / 2, r / 2)
        ax.set_title(
            f"{d_snap[k]:.1f} m, w = {np.interp(snaps.t[k], ts['t'], ts['w']):.2f}", fontsize=9
        )
        ax.view_init(elev=20, azim=-60)
        ax.set_box_aspect((1, 1, 0.5))
    if title:
        fig.suptitle(title)
    return fig


def pilot_trajectories(runs: Runs):
    """Pilot-mass trajectories in 3-D (paper Fig. 21)."""
    fig = plt.figure(figsize=(5.5 * len(runs), 5), constrained_layout=True)
    for q, (name, run) in enumerate(runs.items()):
        ax = fig.add_subplot(1, len(runs), q + 1, projection="3d")
        p = run.snapshots.positions[:, run.topology.pilots]
        for i in range(p.shape[1]):
            ax.plot(p[:, i, 0], p[:, i, 1], p[:, i, 2], label=f"pilot mass {i + 1}")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.set_title(name)
        ax.legend(loc="upper left", fontsize=8)
    return fig


def save_all(runs: Runs, out: Path | str) -> list[Path]:
    """Write Figs. 19-25 equivalents for ``runs`` into ``out``; returns the files written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures = {
        "fig19_expanded_area.png": expanded_area(runs),
        "fig22_23_pilot_speeds.png": pilot_speeds(runs),
        "fig24_25_peak_tension.png": peak_tension(runs),
    }
    if all(r.snapshots is not None for r in runs.values()):
        figures["fig21_pilot_trajectories.png"] = pilot_trajectories(runs)
        for i, (name, run) in enumerate(runs.items(), start=1):
            figures[f"fig20_net_shapes_{figure_slug(name, i)}.png"] = net_shapes(run, title=name)
    written = []
    for fname, fig in figures.items():
        path = out / fname
        save_figure(fig, path)
        written.append(path)
    return written


def figure_slug(name: str, index: int) -> str:
    """A short file-name part for the run called ``name``: its index and its words
    (``"design [0.5, 2.29]"`` -> ``"2_design"``, ``"uncontrolled"`` -> ``"1_uncontrolled"``);
    the numbers stay in the figure's title, out of the file name."""
    words = re.findall(r"[a-z]+", name.lower())
    slug = "_".join(words)[:24].strip("_")
    return f"{index}_{slug}" if slug else str(index)


def save_figure(fig, path: Path | str, dpi: int = 110) -> Path:
    """Save atomically (write to a temporary name, then rename) and close the figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=dpi)
    plt.close(fig)
    tmp.replace(path)
    return path


def _axes(ax):
    if ax is None:
        fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
        return fig, ax
    return ax.figure, ax
