"""``report.md`` and its figures: measured, nominal and corrected model overlaid; residuals
before and after with the disagreement windows marked."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tethernet_gym.discrepancy.spec import ModelSpec  # noqa: E402
from tethernet_gym.io import write_text_atomic  # noqa: E402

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
def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _windows_table(windows, unit: str, limit: int = 25) -> list[str]:
    if not windows:
        return ["(none)"]
    rows = ["| channel | start (s) | end (s) | peak residual |", "|---|---|---|---|"]
    for w in windows[:limit]:
        rows.append(
            f"| {w['channel']} | {w['start']:.4g} | {w['end']:.4g} | "
            f"{w['peak_residual']:.4g} {unit} |"
        )
    if len(windows) > limit:
        rows.append(f"| ... {len(windows) - limit} more | | | |")
    return rows


def write_report(result, out: Path, figures: list[Path]) -> Path:
    js = result.summary()
    pb = result.problem
    unit = pb.channel_unit
    lines = [
        f"# Discrepancy report: {result.data.path.name}",
        "",
        f"Experiment: **{js['experiment']}**. Verdict: **{js['named_effect']}**.",
        "",
        "| | |",
        "|---|---|",
        f"| effects added (in order) | {', '.join(js['effects']) or '(none)'} |",
        f"| RMS before (nominal model) | {js['rms_before']:.4g} {unit} |",
        f"| RMS after (corrected model) | {js['rms_after']:.4g} {unit} |",
        f"| noise floor | {js['noise_floor']:.4g} {unit} |",
        f"| measurement noise sigma | {js['measurement_noise']['sigma']:.4g} {unit} "
        f"({js['measurement_noise']['source']}) |",
        f"| analysis window | {js['analysis_window']['start']:.4g} - "
        f"{js['analysis_window']['end']:.4g} s, {js['analysis_window']['samples']} samples |",
        f"| wall time | {js['wall_time_s']:.1f} s |",
        "",
    ]
    if js["parameters"]:
        lines += [
            "## Fitted parameters",
            "",
            "| effect | parameter | value | std. error |",
            "|---|---|---|---|",
        ]
        for eff, pars in js["parameters"].items():
            se = js["parameter_stderr"].get(eff, {})
            for k, v in pars.items():
                lines.append(f"| {eff} | {k} | {v:.5g} | {_fmt(se.get(k, '-'))} |")
        lines.append("")
    nm = js["measurement_noise"]
    lines += [
        "## Noise floor",
        "",
        f"Measurement noise sigma = {nm['sigma']:.4g} {unit}, from the {nm['source']}"
        + (f" ({nm['method']})" if nm["source"] == "estimated" else "")
        + f"; the data's own estimate is {nm['estimate_from_data']:.4g} {unit}.",
    ]
    if result.experiment == "deployment":
        lines += [
            "The deployment's noise floor adds the chaotic spread an ensemble of runs "
            "from imperfectly folded nets shows over the window (no model can predict the "
            "one folding that was filmed); see docs/discrepancy.md."
        ]
    lines += [
        "",
        "## Candidates (first round, each alone against the nominal model)",
        "",
        "delta_bic = BIC(with the effect) - BIC(without); negative favours the effect; "
        f"an effect is added when delta_bic < -{js['tests']['add_threshold']:g}.",
        "",
        "| effect | delta_bic | RMS | parameters |",
        "|---|---|---|---|",
    ]
    for c in js["candidates"]:
        pars = ", ".join(f"{k}={v:.4g}" for k, v in c["parameters"].items())
        lines.append(f"| {c['effect']} | {c['delta_bic']:.1f} | {c['rms']:.4g} | {pars} |")
    if len(js["steps"]) > 1:
        lines += ["", "Later rounds (stepwise, against the model with the effects so far):", ""]
        for i, step in enumerate(js["steps"][1:], start=2):
            for c in step:
                lines.append(f"- round {i}: {c['model']}: delta_bic {c['delta_bic']:.1f}")
    cb, ca = js["check_before"], js["check_after"]
    lines += [
        "",
        "## Where model and data disagree",
        "",
        f"Test: {js['tests']['windows']}, family-wise alpha = {js['tests']['window_alpha']}.",
        "",
        "Before (nominal model):",
        "",
        *_windows_table(js["disagreement"], unit),
        "",
        "After (corrected model):",
        "",
        *_windows_table(js["disagreement_after"], unit),
        "",
        "## Goodness of fit and whiteness",
        "",
        "| | chi2/dof | z | p | windows | Ljung-Box p |",
        "|---|---|---|---|---|---|",
        f"| before | {cb['chi2_per_dof']:.3f} | {cb['z']:.2f} | {cb['p_value']:.3g} | "
        f"{cb['windows']} | {cb['ljung_box']['p_value']:.3g} |",
        f"| after | {ca['chi2_per_dof']:.3f} | {ca['z']:.2f} | {ca['p_value']:.3g} | "
        f"{ca['windows']} | {ca['ljung_box']['p_value']:.3g} |",
        *(
            [
                f"| after, held out ({js['holdout_window']['start']:.3g}-"
                f"{js['holdout_window']['end']:.3g} s) | {ca['holdout']['chi2_per_dof']:.3f} | "
                f"{ca['holdout']['z']:.2f} | {ca['holdout']['p_value']:.3g} | "
                f"{ca['holdout']['windows']} | {ca['holdout']['ljung_box']['p_value']:.3g} |"
            ]
            if ca.get("holdout")
            else []
        ),
        "",
        f"The corrected model explains the data when p >= {js['tests']['fit_alpha']} and no "
        "window remains"
        + (
            ", in the analysis window and on the held-out frames after full opening (never "
            "fitted; predicted by an ensemble spread over the fitted parameters' uncertainty)"
            if ca.get("holdout")
            else ""
        )
        + ". Ljung-Box (on the whitened residuals) is reported, not used in the verdict.",
        *(
            [
                "",
                "Windows left on the held-out frames:",
                "",
                *_windows_table(js["disagreement_holdout_after"], unit),
            ]
            if ca.get("holdout")
            else []
        ),
        "",
        "## Figures",
        "",
    ]
    for f in figures:
        lines.append(f"![{f.stem}]({f.name})")
        lines.append("")
    lines += [
        "## The corrected model",
        "",
        "`model.json` in this folder holds it: "
        + (
            "`tethernet simulate --model model.json` deploys it."
            if result.experiment == "deployment"
            else "`tethernet tensile --model model.json` pulls the corrected band."
        ),
        "",
    ]
    return write_text_atomic(out / "report.md", "\n".join(lines) + "\n")


def write_all(result, out: str | Path) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from tethernet_gym.discrepancy.model import from_result  # noqa: PLC0415

    figs = (tensile_figures if result.experiment == "tensile" else deployment_figures)(result, out)
    model_path = from_result(result).save(out / "model.json")
    report = write_report(result, out, figs)
    return [report, model_path, *figs]
