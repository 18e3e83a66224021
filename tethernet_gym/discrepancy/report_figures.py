"""The report's figures: measured, nominal and corrected model overlaid; residuals before and
after with the disagreement windows marked; the profile of a corrected parameter; where an
unexplained disagreement lives."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tethernet_gym.discrepancy import identifiability  # noqa: E402
from tethernet_gym.discrepancy.localisation import _fit_shape, series  # noqa: E402
from tethernet_gym.discrepancy.spec import ModelSpec  # noqa: E402

COLORS = {"measured": "0.45", "nominal": "tab:red", "corrected": "tab:blue"}


def _save(fig, path: Path) -> Path:
    from tethernet_gym.plots import save_figure  # noqa: PLC0415

    out = save_figure(fig, path)
    plt.close(fig)
    return out


def _union(intervals):
    out = []
    for a, b in sorted(intervals):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return out


def _shade(ax, windows, channel_filter=None, color="tab:orange"):
    """Shade the union of the windows of the channels kept by ``channel_filter``."""
    spans = [
        (w.start, w.end) for w in windows if channel_filter is None or channel_filter(w.channel)
    ]
    for a, b in _union(spans):
        ax.axvspan(a, b, color=color, alpha=0.2, lw=0)


# -- tensile -----------------------------------------------------------------------------------
def tensile_figures(result, out: Path) -> list[Path]:
    pb, sel = result.problem, result.selection
    L = pb.L * 1e3
    nominal = pb.predict(ModelSpec())
    corrected = pb.predict(sel.spec)
    used = pb.used
    label = " + ".join(sel.spec.names) or "none added"
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(L[used], pb.F[used], ".", ms=2, color=COLORS["measured"], label="measured")
    ax.plot(L, nominal, lw=1.0, color=COLORS["nominal"], label="nominal model, eqs. (1)-(5)")
    ax.plot(L, corrected, lw=1.0, color=COLORS["corrected"], label=f"corrected: {label}")
    ax.set_xlabel("band length L_AB (mm)")
    ax.set_ylabel("force (N)")
    ax.set_title(f"{result.data.path.name}: tensile test")
    ax.legend(loc="upper right", fontsize=8)
    files = [_save(fig, out / "overlay.png")]

    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    t_used = pb.t[used]
    x = L[used]
    for ax, pred, windows, title in (
        (axes[0], nominal, sel.before.windows, "before: measured - nominal"),
        (axes[1], corrected, sel.after.windows, f"after: measured - corrected ({label})"),
    ):
        r = (pb.F - pred)[used]
        ax.plot(x, r, ".", ms=2, color="0.3")
        for a, b in _union([(w.start, w.end) for w in windows]):
            a, b = np.interp([a, b], t_used, x)
            ax.axvspan(a, b, color="tab:orange", alpha=0.2, lw=0)
        for k in (-3, 3):
            ax.axhline(k * pb.sigma, color="k", lw=0.6, ls="--")
        ax.set_ylabel("residual (N)")
        ax.set_title(f"{title}; +-3 sigma dashed, windows shaded", fontsize=9)
    axes[1].set_xlabel("band length L_AB (mm)")
    fig.tight_layout()
    files.append(_save(fig, out / "residuals.png"))
    return files


# -- deployment --------------------------------------------------------------------------------
def deployment_figures(result, out: Path) -> list[Path]:
    from tethernet_gym.discrepancy.deployment_problem import FEATURES, N_RAW  # noqa: PLC0415

    pb, sel = result.problem, result.selection
    t = pb.t
    nominal = sel.nominal_base.mean
    corrected = sel.base.mean
    spread = np.sqrt(
        pb.sigma**2 * np.array([0.25] * 4) + np.mean(sel.base.chaos[:, :, N_RAW:] ** 2, axis=0)
    )
    label = " + ".join(sel.spec.names) or "none added"
    titles = (
        "pilot centroid x",
        "pilot centroid y",
        "pilot centroid z (axial)",
        "mean opening radius",
    )
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for j, ax in enumerate(axes.ravel()):
        c = N_RAW + j
        ax.plot(t, pb.Y[:, c], ".", ms=3, color=COLORS["measured"], label="measured")
        ax.plot(t, nominal[:, c], color=COLORS["nominal"], lw=1.0, label="nominal")
        ax.plot(t, corrected[:, c], color=COLORS["corrected"], lw=1.0, label=f"corrected: {label}")
        ax.fill_between(
            t,
            corrected[:, c] - 2 * spread[:, j],
            corrected[:, c] + 2 * spread[:, j],
            color=COLORS["corrected"],
            alpha=0.15,
            lw=0,
        )
        ax.set_title(titles[j], fontsize=9)
        ax.set_ylabel("m")
    for ax in axes[1]:
        ax.set_xlabel("time since launch (s)")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(
        f"{result.data.path.name}: opening phase (0 - {pb.window[1]:.3f} s), "
        "ensemble means, band = +-2 sd of noise and chaos",
        fontsize=10,
    )
    fig.tight_layout()
    files = [_save(fig, out / "overlay.png")]

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for row, (pred, windows, name) in enumerate(
        ((nominal, sel.before.windows, "before"), (corrected, sel.after.windows, "after"))
    ):
        r = pb.Y - pred
        ax = axes[row, 0]
        for c in range(N_RAW):
            ax.plot(t, r[:, c] * 1e3, lw=0.6, alpha=0.7)
        _shade(ax, windows, lambda ch: ch.startswith("p"))
        ax.set_title(f"{name}: the 12 coordinates (mm), windows shaded", fontsize=9)
        ax = axes[row, 1]
        for j, feat in enumerate(FEATURES):
            ax.plot(t, r[:, N_RAW + j] * 1e3, lw=0.9, label=feat)
        _shade(ax, windows, lambda ch: not ch.startswith("p"))
        ax.set_title(f"{name}: centroid and radius (mm), windows shaded", fontsize=9)
        if row == 0:
            ax.legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("time since launch (s)")
    fig.tight_layout()
    files.append(_save(fig, out / "residuals.png"))
    return files


# -- report.md ---------------------------------------------------------------------------------


# -- the parameter tier: profiles ---------------------------------------------------------------
def profile_figure(result, out: Path) -> list[Path]:
    """chi^2 along each corrected parameter, alone and with its rivals re-optimised: a curve
    that the rivals flatten is a parameter the data cannot pin down on its own."""
    sel = result.selection
    panels = []
    for k, term in enumerate(sel.spec.terms):
        if term.effect.tier != "parameter" or k >= len(sel.steps):
            continue
        trials = sel.steps[k]
        cand = next((c for c in trials if c.effect == term.name), None)
        if cand is None:
            continue
        group = sel.groups.get(k)
        others = group.members[1:] if group else [identifiability.runner_up(cand, trials)]
        prof = identifiability.profile(cand, [o for o in others if o is not None])
        if prof is not None:
            panels.append((sel.display_names[k], prof))
    if not panels:
        return []
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4), squeeze=False)
    for ax, (name, prof) in zip(axes[0], panels, strict=True):
        # each curve against its own minimum: the width of its valley is what it shows
        alone = prof["alone"] - prof["alone"].min()
        ax.plot(prof["grid"], alone, color="tab:blue", label="others at nominal")
        if prof["profiled"] is not None:
            ax.plot(
                prof["grid"],
                prof["profiled"] - prof["profiled"].min(),
                color="tab:orange",
                ls="--",
                label=f"re-optimised: {', '.join(prof['over'])} (linearised)",
            )
        ax.axvline(prof["nominal"], color=COLORS["nominal"], lw=0.8, label="nominal")
        ax.axvline(prof["fitted"], color="k", lw=0.8, ls=":", label="fitted")
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(bottom=0.0)
        ax.axhline(1.0, color="0.5", lw=0.6, ls=":")  # delta chi^2 = 1: one standard error
        ax.set_xlabel(prof["parameter"])
        ax.set_ylabel("chi^2 - min")
        ax.set_title(name, fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return [_save(fig, out / "profile.png")]


# -- unexplained: where the data leave the model -----------------------------------------------
def localisation_figure(result, out: Path) -> list[Path]:
    block = result.unexplained()
    if block is None:
        return []
    pb, sel = result.problem, result.selection
    parts = pb.parts(ModelSpec(), sel.nominal_base)
    t, r, sd, y = series(parts)
    names = parts[0][0].channels
    top = block["channels"]
    fig, axes = plt.subplots(len(top), 1, figsize=(8, 2.2 * len(top) + 0.8), sharex=True)
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, top, strict=True):
        c = names.index(name)
        shape = _fit_shape(t, r[:, c], sd[:, c], y[:, c])
        ax.plot(t, r[:, c], ".", ms=2, color="0.35", label="measured - nominal")
        if shape["shape"] != "other":
            ax.plot(t, shape["curve"], color="tab:red", lw=1.2, label=f"shape: {shape['shape']}")
        ax.axvspan(block["window"]["start"], block["window"]["end"], color="tab:orange", alpha=0.2)
        ax.set_ylabel(f"{name} ({pb.channel_unit})", fontsize=8)
        ax.legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(
        f"{result.data.path.name}: unexplained, {block['shape']} in {', '.join(top)}, "
        f"{block['window']['start']:.3g}-{block['window']['end']:.3g} s (shaded)",
        fontsize=9,
    )
    fig.tight_layout()
    return [_save(fig, out / "localisation.png")]
