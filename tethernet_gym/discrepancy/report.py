"""``report.md``: the verdict, the fitted effects and parameters, the tests, the windows, where
an unexplained disagreement lives, and the figures (:mod:`.report_figures`)."""

from __future__ import annotations

from pathlib import Path

from tethernet_gym.discrepancy import report_figures as RF
from tethernet_gym.discrepancy.model import from_result
from tethernet_gym.io import write_text_atomic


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


def _held_label(js: dict) -> str:
    h = js["holdout_window"]
    return "odd blocks" if h is None else f"{h['start']:.3g}-{h['end']:.3g} s"


def _parameter_lines(js: dict) -> list[str]:
    """The parameter tier: corrections, groups, the library stage's outcome."""
    lines = []
    if js["library_stage"] is not None:
        ls = js["library_stage"]
        lines += [
            "## The two tiers",
            "",
            f"The effect library alone ({', '.join(ls['effects']) or 'no effect added'}) did "
            f"not explain the data (RMS after {ls['rms_after']:.4g}); the nominal model's "
            "parameters were then tried with the effects, from the nominal model.",
            "",
        ]
    rows = []
    for name, block in js["parameters"].items():
        if not name.startswith("parameter:"):
            continue
        for field in name.split(":", 1)[1].split("+"):
            change = 100 * block[f"{field}_relative_change"]
            rows.append(
                f"| {name} | {field} | {block[f'{field}_nominal']:.5g} | {block[field]:.5g} | "
                f"{_fmt(block[f'{field}_stderr'])} | {change:+.2f} % |"
            )
    if rows:
        lines += [
            "## Corrected parameters",
            "",
            "| result | field | nominal | fitted | std. error | change |",
            "|---|---|---|---|---|---|",
            *rows,
            "",
        ]
    for g in js["identifiability"]:
        corr = g["correlation"][0][1:]
        lines += [
            f"**{g['group']}**: the data cannot tell {', '.join(g['fields'])} apart (delta_bic "
            + ", ".join(f"{f} {v:.1f}" for f, v in g["delta_bic"].items())
            + ", within the threshold of each other); correlation of their estimates "
            + ", ".join(f"{v:+.3f}" for v in corr)
            + f". Each row above is that parameter fitted alone; model.json applies "
            f"{g['applied_in_model']}. The profile figure shows the valley.",
            "",
        ]
    for amb in js.get("ambiguity", []):
        held = {True: "passes", False: "fails, as the correction does", None: "none"}
        alts = ", ".join(
            f"{r['name']} {r['value']:+.4g}{' s' if r['unit'] == 's' else ''} (delta_bic "
            f"{r['delta_bic']:.1f}; held-out check: {held[r['holdout_passed']]})"
            for r in amb["rivals"]
        )
        lines += [
            f"**Ambiguous**: {amb['correction']} (delta_bic {amb['delta_bic']:.1f}) fits the "
            f"data, but so does an error of the measurement itself: {alts}, within the "
            "threshold of it. The data cannot say which, so nothing is named; check the "
            "instrument's calibration.",
            "",
        ]
    u = js["unexplained"]
    if u is not None:
        size = ", ".join(f"{k} = {v:.4g}" for k, v in u["size"].items()) or "-"
        lines += [
            "## Where the data leave the model (unexplained)",
            "",
            "Neither an effect of the library nor a nominal parameter explains the data. "
            "Against the nominal model the disagreement lives in:",
            "",
            "| channel | shape | size | peak residual | windows |",
            "|---|---|---|---|---|",
            *(
                f"| {c['channel']} | {c['shape']} | "
                + (", ".join(f"{k} = {v:.4g}" for k, v in c["size"].items()) or "-")
                + f" | {c['peak_residual']:.4g} {u['unit']} | {c['windows']} |"
                for c in u["by_channel"]
            ),
            "",
            f"Window {u['window']['start']:.4g} - {u['window']['end']:.4g} s; leading shape "
            f"**{u['shape']}** ({size}). The shapes describe the residual; they were not "
            "added to the model.",
            "",
        ]
    return lines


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
    if any(not k.startswith("parameter:") for k in js["parameters"]):
        lines += [
            "## Fitted effect parameters",
            "",
            "| effect | parameter | value | std. error |",
            "|---|---|---|---|",
        ]
        for eff, pars in js["parameters"].items():
            if eff.startswith("parameter:"):
                continue  # in "Corrected parameters"
            se = js["parameter_stderr"].get(eff, {})
            for k, v in pars.items():
                lines.append(f"| {eff} | {k} | {v:.5g} | {_fmt(se.get(k, '-'))} |")
        lines.append("")
    lines += _parameter_lines(js)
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
                f"| after, held out ({_held_label(js)}) | {ca['holdout']['chi2_per_dof']:.3f} | "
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
            (
                ", in the analysis window and on the held-out frames after full opening (never "
                "fitted; predicted by an ensemble spread over the fitted parameters' uncertainty)"
                if js["holdout_window"]
                else ", and on the held-out blocks of samples (the odd ones of eight, "
                "predicted by the model refitted on the even ones)"
            )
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
    main = RF.tensile_figures if result.experiment == "tensile" else RF.deployment_figures
    figs = main(result, out) + RF.profile_figure(result, out) + RF.localisation_figure(result, out)
    model_path = from_result(result).save(out / "model.json")
    report = write_report(result, out, figs)
    return [report, model_path, *figs]
