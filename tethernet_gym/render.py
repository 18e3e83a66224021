"""Pictures of a deployment: RGB frames for the envs' ``render()``, a window for
``render_mode="human"``, and animations of a whole flight (``tethernet animate``).

Every frame is a 3-D view of the net drawn by :func:`tethernet_gym.plots.draw_net`: threads
coloured by tension, pilot masses as black dots, bands with broken stitches as red crosses.
The view follows the net along oz (the z axis is centred on the knots' mean height), so a
flight of 100 m stays in the picture. Frames are drawn on a private Agg figure, never through
pyplot, so rendering does not touch the user's figures or backend.
"""

from __future__ import annotations

import logging
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from mpl_toolkits.mplot3d.art3d import Line3DCollection
from tqdm import tqdm

from tethernet_gym import kernels as K
from tethernet_gym.config import NetConfig
from tethernet_gym.design import design_label
from tethernet_gym.simulation import Deployment, Snapshots, launch_state
from tethernet_gym.topology import RISER, build_topology

_log = logging.getLogger(__name__)

#: Frame size in pixels (width, height) and resolution.
FRAME_SIZE = (640, 480)
FRAME_DPI = 100
ANIMATION_SUFFIXES = (".gif", ".webp")


# -- which snapshot ---------------------------------------------------------------------------
def snapshot_index(run: Deployment, at: str | float = "w_max") -> int:
    """The snapshot of ``run`` to show: ``"w_max"`` (net most open), ``"max_tension"``,
    ``"end"``, or the one nearest a time in seconds."""
    snaps = _require_snapshots(run)
    if at == "end":
        return len(snaps.t) - 1
    if at == "w_max":
        ts = run.timeseries
        if len(ts) == 0:
            return 0
        return int(np.argmax(np.interp(snaps.t, ts["t"], ts["w"])))
    if at == "max_tension":
        at = run.metrics.get("max_tension_time", 0.0)
    if isinstance(at, str):
        raise ValueError(f"at={at!r}: expected a time (s), 'w_max', 'max_tension' or 'end'")
    return int(np.argmin(np.abs(snaps.t - float(at))))


def _require_snapshots(run: Deployment) -> Snapshots:
    if run.snapshots is None or len(run.snapshots.t) == 0:
        raise ValueError(
            "snapshot_interval=0: the deployment stored no net shapes to draw; "
            "simulate it with snapshot_interval > 0 (e.g. 0.05)"
        )
    return run.snapshots


def launch_deployment(cfg: NetConfig, design: Any | None = None) -> Deployment:
    """The net at launch as a one-snapshot ``Deployment`` (what ``render()`` shows after
    ``reset()``, before the step has flown the net)."""
    topo = build_topology(cfg)
    pos, _ = launch_state(cfg, topo)
    snaps = Snapshots(
        t=np.zeros(1),
        positions=pos[None].copy(),
        tensions=np.zeros((1, topo.n_elements)),
        broken_stitches=np.zeros((1, topo.n_bands), dtype=np.int64),
    )
    x = np.zeros(cfg.design_length) if design is None else np.asarray(design, dtype=float)
    return Deployment(
        design=x, config=cfg, metrics={}, samples=np.empty((0, K.N_COLUMNS)), snapshots=snaps
    )


# -- drawing ----------------------------------------------------------------------------------
def _view_radius(run: Deployment) -> float:
    """Half-width of the view: the opened net with its risers, or wider if the net overshoots."""
    cfg = run.config
    r = cfg.side_length / math.sqrt(2.0) + cfg.riser_length
    return max(r, float(np.abs(run.snapshots.positions[..., :2]).max()))


def tension_scale(run: Deployment, quantile: float = 99.0) -> float:
    """The top of the tension colour scale: the ``quantile`` per cent point of the positive
    thread tensions over every snapshot (at least 1 N, so that a slack net keeps a scale).
    Not the maximum: the peak lasts a few milliseconds, and scaled to it nearly every thread
    of nearly every frame would be the bottom colour."""
    t = run.snapshots.tensions
    positive = t[t > 0]
    if positive.size == 0:
        return 1.0
    return max(float(np.percentile(positive, quantile)), 1.0)


def _segments(run: Deployment, k: int) -> tuple[np.ndarray, np.ndarray]:
    topo = run.topology
    pos = run.snapshots.positions[k]
    nodes = topo.element_nodes
    return np.stack([pos[nodes[:, 0]], pos[nodes[:, 1]]], axis=1), run.snapshots.tensions[k]


def draw_net(
    ax, run: Deployment, k: int, *, cmap="viridis", vmax: float | None = None, offset_z: float = 0.0
):
    """Draw snapshot ``k`` of ``run`` on a 3-D axis: threads coloured by tension (scale
    ``vmax``, default :func:`tension_scale`), pilots as dots, bands with broken stitches in
    red."""
    segs, tension = _segments(run, k)
    segs = segs.copy()
    segs[..., 2] -= offset_z
    vmax = vmax or tension_scale(run)
    colors = matplotlib.colormaps[cmap](np.clip(tension / vmax, 0, 1))
    kind = run.topology.element_kind
    colors[kind == RISER] = (0.4, 0.4, 0.4, 1.0)
    ax.add_collection3d(Line3DCollection(segs, colors=colors, linewidths=0.8))
    topo = run.topology
    pos = run.snapshots.positions[k]
    p = pos[topo.pilots]
    ax.scatter(p[:, 0], p[:, 1], p[:, 2] - offset_z, color="k", s=12)
    broken = run.snapshots.broken_stitches[k] > 0
    if broken.any():
        b = topo.band_nodes[broken]
        mid = 0.5 * (pos[b[:, 0]] + pos[b[:, 1]])
        ax.scatter(mid[:, 0], mid[:, 1], mid[:, 2] - offset_z, color="red", s=6, marker="x")
    return ax


def _compose(
    fig: Figure, run: Deployment, k: int, *, radius: float, vmax: float, title: str | None
) -> None:
    fig.clear()
    ax = fig.add_axes((-0.07, -0.06, 0.92, 1.02), projection="3d")
    snaps = run.snapshots
    n_knots = run.config.n_knots**2
    zc = float(snaps.positions[k, :n_knots, 2].mean())
    draw_net(ax, run, k, vmax=vmax, offset_z=zc)
    ax.set_xlim(-radius, radius)
    ax.set_ylim(-radius, radius)
    ax.set_zlim(-radius / 2, radius / 2)
    ax.set_box_aspect((1, 1, 0.5))
    ax.view_init(elev=22, azim=-60)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z - net centre (m)")
    ax.scatter([], [], [], color="red", marker="x", s=12, label="band with broken stitches")
    ax.scatter([], [], [], color="k", s=12, label="pilot mass")
    ax.legend(loc="upper left", fontsize=7, frameon=False, bbox_to_anchor=(0.08, 0.92))
    bar = fig.colorbar(
        ScalarMappable(Normalize(0.0, vmax), cmap="viridis"),
        cax=fig.add_axes((0.89, 0.25, 0.022, 0.5)),
        extend="max",
    )
    bar.set_label("thread tension (N)")
    t = float(snaps.t[k])
    ts = run.timeseries
    if len(ts):
        dist = float(np.interp(t, ts["t"], ts["distance"]))
        w = float(np.interp(t, ts["t"], ts["w"]))
        state = f"t = {t:.2f} s, flight {dist:.1f} m (net centre z = {zc:.1f} m), w = {w:.2f}"
    else:
        state = "at launch"
    broken = int(snaps.broken_stitches[k].sum())
    total = run.topology.n_bands * run.config.n_stitches
    lines = [state + f", broken stitches {broken}/{total}"]
    if title:
        lines.insert(0, title)
    fig.suptitle("\n".join(lines), fontsize=9)


def _figure(size: tuple[int, int], dpi: int) -> Figure:
    fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def _rgb(fig: Figure) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def design_title(run: Deployment) -> str:
    """``design [0.5, 2.29, ...], de = 45.12 m (one run)``: plain numbers, never a numpy repr.

    The deployment is chaotic in its start noise, so a frame's de is marked as one run: a
    design is judged by an ensemble's mean +- sd, which one frame does not show."""
    de = run.metrics.get("de")
    if de is None:
        return design_label(run.design)
    return design_label(run.design) + (
        f", de = {de:.2f} m (one run)" if math.isfinite(de) else ", diverged"
    )


def frame(
    run: Deployment,
    k: int | None = None,
    *,
    at: str | float = "w_max",
    title: str | None = None,
    size: tuple[int, int] = FRAME_SIZE,
    dpi: int = FRAME_DPI,
) -> np.ndarray:
    """An RGB frame (height, width, 3; uint8) of snapshot ``k`` of ``run`` (default: the one
    ``at`` picks)."""
    snaps = _require_snapshots(run)
    k = snapshot_index(run, at) if k is None else int(k)
    if not 0 <= k < len(snaps.t):
        raise ValueError(f"k={k}: the deployment has {len(snaps.t)} snapshots")
    fig = _figure(size, dpi)
    _compose(
        fig,
        run,
        k,
        radius=_view_radius(run),
        vmax=tension_scale(run),
        title=design_title(run) if title is None else title,
    )
    return _rgb(fig)


# -- a window for render_mode="human" ---------------------------------------------------------
@dataclass(eq=False)
class Viewer:
    """The pyplot window of ``render_mode="human"``; ``fig`` is None when nothing can show."""

    fig: Any = None
    image: Any = None


def _has_display() -> bool:
    return sys.platform in ("darwin", "win32") or bool(
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    )


def _interactive_pyplot():
    """pyplot on an interactive backend, or None (headless). Importing
    ``tethernet_gym.plots`` selects Agg, so switch to a GUI backend when a display exists."""
    import matplotlib.pyplot as plt  # noqa: PLC0415 - a window only: pyplot picks a GUI backend
    from matplotlib.backends import BackendFilter, backend_registry  # noqa: PLC0415 - as above

    interactive = set(backend_registry.list_builtin(BackendFilter.INTERACTIVE))
    if plt.get_backend().lower() in interactive:
        return plt
    if not _has_display():
        return None
    for name in ("macosx", "qtagg", "gtk4agg", "gtk3agg", "tkagg", "wxagg"):
        try:
            plt.switch_backend(name)
            return plt
        except Exception:  # noqa: BLE001, S112 - a missing GUI toolkit: try the next one
            continue
    return None


def show(rgb: np.ndarray, viewer: Viewer | None, *, fps: float = 4) -> Viewer:
    """Show ``rgb`` in a window (``render_mode="human"``). Headless, it logs once and shows
    nothing, so that tests and batch jobs never fail on a missing display."""
    if viewer is None:
        viewer = Viewer()
        plt = _interactive_pyplot()
        if plt is None:
            _log.info(
                "render_mode='human': no interactive matplotlib backend (no display?); "
                "frames are not shown; use render_mode='rgb_array'"
            )
            return viewer
        viewer.fig = plt.figure("TetherNet", figsize=(rgb.shape[1] / 100, rgb.shape[0] / 100))
        ax = viewer.fig.add_axes((0, 0, 1, 1))
        ax.set_axis_off()
        viewer.image = ax.imshow(rgb)
        plt.show(block=False)
    elif viewer.fig is None:
        return viewer
    else:
        import matplotlib.pyplot as plt  # noqa: PLC0415 - a window only: pyplot picks a GUI backend

        if not plt.fignum_exists(viewer.fig.number):  # the user closed the window
            return show(rgb, None, fps=fps)
        viewer.image.set_data(rgb)
        viewer.fig.canvas.draw_idle()
    plt.pause(1.0 / fps)
    return viewer


def close_viewer(viewer: Viewer) -> None:
    if viewer.fig is not None:
        import matplotlib.pyplot as plt  # noqa: PLC0415 - a window only: pyplot picks a GUI backend

        plt.close(viewer.fig)
        viewer.fig = None


# -- animations -------------------------------------------------------------------------------
def animate(
    run: Deployment,
    path: str | os.PathLike,
    *,
    fps: float = 10,
    every: int = 1,
    title: str | None = None,
    size: tuple[int, int] = FRAME_SIZE,
    dpi: int = FRAME_DPI,
    progress: bool = False,
) -> tuple[Path, int]:
    """Write every ``every``-th snapshot of ``run`` as an animated GIF (or WebP) with
    matplotlib's Pillow writer; returns the path and the number of frames. The file appears
    whole or not at all (written under a temporary name, then renamed). ``progress`` shows a
    bar on stderr (drawing takes about a second a frame)."""
    from matplotlib.animation import PillowWriter  # noqa: PLC0415 - Pillow: the render extra

    path = Path(path)
    if path.suffix.lower() not in ANIMATION_SUFFIXES:
        raise ValueError(
            f"out={str(path)!r}: expected a file ending in {' or '.join(ANIMATION_SUFFIXES)}"
        )
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        raise ValueError(f"every={every!r}: expected an integer >= 1")
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps={fps!r}: expected a number > 0")
    snaps = _require_snapshots(run)
    indices = list(range(0, len(snaps.t), every))
    if indices[-1] != len(snaps.t) - 1:
        indices.append(len(snaps.t) - 1)
    fig = _figure(size, dpi)
    radius = _view_radius(run)
    vmax = tension_scale(run)
    title = design_title(run) if title is None else title
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = PillowWriter(fps=fps)
    try:
        with writer.saving(fig, str(tmp), dpi):
            for k in tqdm(indices, desc="frames", unit="frame", disable=not progress):
                _compose(fig, run, k, radius=radius, vmax=vmax, title=title)
                writer.grab_frame()
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path, len(indices)
