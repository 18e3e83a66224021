"""``tethernet-bench report DIR``: tables, figures and one self-contained HTML page.

Writes into ``DIR``:

- ``tables/NAME.csv`` and ``tables/NAME.md`` for ``budget_table`` (median and IQR of the best
  value per problem, optimiser and budget), ``winners`` (who has the lowest median and how sure
  the tests are), ``pairwise_tests`` (Mann-Whitney U, Holm, A12), ``fixed_target`` (success
  rates and aRT), ``targets``, ``scores`` (normalised against random search);
- ``figures/convergence_PROBLEM.png`` (best-so-far against evaluations and against batch
  rounds, median and quartile band), ``figures/final_PROBLEM.png`` (best values at each budget),
  ``figures/ecdf_PROBLEM.png`` (runtime ECDF), ``figures/data_profile.png``,
  ``figures/scores.png``;
- ``report.md`` (every table and the verdict), ``summary.csv`` (refreshed) and ``index.html``:
  all of the above on one page, figures inlined as base64, that opens without a server.

``write_report`` returns what the command prints (``--json``: exactly that dict).
"""

from __future__ import annotations

import base64
import html
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks import analysis
from benchmarks.store import load_finished, write_csv_atomic, write_text_atomic

TABLES = ("budget_table", "winners", "pairwise_tests", "fixed_target", "targets", "scores")


# -- formatting ------------------------------------------------------------------------------
def _fmt(value: Any, digits: int = 4) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}g}"
    return str(value)


def markdown_table(frame: pd.DataFrame, digits: int = 4) -> str:
    """``frame`` as a GitHub Markdown table (numbers to ``digits`` significant digits)."""
    columns = [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in frame.itertuples(index=False):
        cells = [_fmt(v, digits).replace("|", "\\|") for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def budget_pivot(table: pd.DataFrame, problem: str) -> pd.DataFrame:
    """One problem's budget table as optimisers x budgets, cells ``median [q25, q75]``."""
    part = table[table["problem"] == problem]
    cells = {}
    for row in part.itertuples(index=False):
        mark = " *" if row.rank == 1 else ""
        cells.setdefault(row.optimizer, {})[f"{row.budget} evals"] = (
            f"{_fmt(row.median)} [{_fmt(row.q25)}, {_fmt(row.q75)}]{mark}")
    frame = pd.DataFrame.from_dict(cells, orient="index")
    frame = frame.reindex(columns=[f"{b} evals" for b in sorted(part["budget"].unique())])
    return frame.rename_axis("optimizer").reset_index()


def budget_text(table: pd.DataFrame) -> str:
    """Every problem's pivot as Markdown, with a line saying what the cells are."""
    parts = []
    for problem in sorted(table["problem"].unique()):
        runs = table[table["problem"] == problem]["runs"]
        parts.append(f"{problem}: median [q25, q75] of the best value minimised over "
                     f"{int(runs.min())}-{int(runs.max())} seeds; * = lowest median"
                     if runs.min() != runs.max() else
                     f"{problem}: median [q25, q75] of the best value minimised over "
                     f"{int(runs.min())} seeds; * = lowest median")
        parts.append(markdown_table(budget_pivot(table, problem)))
        parts.append("")
    return "\n".join(parts).rstrip() + "\n"


# -- figures ---------------------------------------------------------------------------------
def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _value_label(problem: str) -> str:
    return "-de (m), minimised" if problem.startswith("tethernet") else "f, minimised"


def _use_log(values: np.ndarray) -> bool:
    values = values[np.isfinite(values)]
    return bool(len(values)) and values.min() > 0 and values.max() / values.min() > 50


def _colors(optimizers: list[str]) -> dict[str, Any]:
    plt = _pyplot()
    cmap = plt.get_cmap("tab10")
    return {o: cmap(i % 10) for i, o in enumerate(sorted(optimizers))}


def plot_convergence(evaluations: pd.DataFrame, problem: str, budgets: list[int],
                     path: Path) -> Path:
    """Best-so-far against evaluations and against batch rounds: median line, quartile band."""
    plt = _pyplot()
    data = evaluations[evaluations["problem"] == problem]
    colors = _colors(list(data["optimizer"].unique()))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, by, xlabel in ((axes[0], "evaluations", "evaluations"),
                           (axes[1], "rounds", "batch rounds (ask/tell)")):
        curve = analysis.convergence(data, by=by)
        for optimizer, part in curve.groupby("optimizer", sort=True):
            ax.plot(part["step"], part["median"], color=colors[optimizer], label=optimizer,
                    lw=1.6)
            ax.fill_between(part["step"], part["q25"], part["q75"], color=colors[optimizer],
                            alpha=0.18, lw=0)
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
    axes[0].set_title(f"{problem}: median and quartiles over {runs.min()} seeds"
                      if runs.min() == runs.max() else f"{problem}: median and quartiles")
    axes[1].set_title("against rounds (parallel time)")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, path)


def plot_final(summary: pd.DataFrame, problem: str, path: Path) -> Path:
    """Box plots of the best values of the seeds, per optimiser, at each budget."""
    plt = _pyplot()
    data = summary[summary["problem"] == problem]
    budgets = sorted(data["budget"].unique())
    optimizers = sorted(data["optimizer"].unique())
    colors = _colors(optimizers)
    fig, axes = plt.subplots(1, len(budgets), figsize=(3.6 * len(budgets) + 1, 3.8),
                             sharey=True, squeeze=False)
    values = data["best_f"].to_numpy(dtype=float)
    for ax, budget in zip(axes[0], budgets, strict=True):
        part = data[data["budget"] == budget]
        samples = [part[part["optimizer"] == o]["best_f"].to_numpy(dtype=float)
                   for o in optimizers]
        samples = [s[np.isfinite(s)] for s in samples]
        box = ax.boxplot(samples, patch_artist=True, widths=0.6)
        for patch, o in zip(box["boxes"], optimizers, strict=True):
            patch.set_facecolor(colors[o])
            patch.set_alpha(0.5)
        ax.set_xticks(range(1, len(optimizers) + 1), optimizers, rotation=35, ha="right",
                      fontsize=8)
        ax.set_title(f"{budget} evaluations", fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    if _use_log(values):
        axes[0][0].set_yscale("log")
    axes[0][0].set_ylabel(f"best value: {_value_label(problem)}")
    fig.suptitle(problem, fontsize=11)
    fig.tight_layout()
    return _save(fig, path)


def plot_ecdf(ecdf: pd.DataFrame, problem: str, path: Path) -> Path:
    """Runtime ECDF (fraction of (run, target) pairs solved) against evaluations."""
    plt = _pyplot()
    data = ecdf[ecdf["problem"] == problem]
    colors = _colors(list(data["optimizer"].unique()))
    fig, ax = plt.subplots(figsize=(6, 4))
    for optimizer, part in data.groupby("optimizer", sort=True):
        ax.step(part["evaluations"], part["fraction"], where="post", color=colors[optimizer],
                label=optimizer, lw=1.6)
    ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("evaluations")
    ax.set_ylabel("fraction of (run, target) pairs reached")
    ax.set_title(f"{problem}: runtime ECDF over {len(analysis.ECDF_LEVELS)} targets",
                 fontsize=10)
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
            ax.step(part["kappa"], part["fraction"], where="post", color=colors[optimizer],
                    label=optimizer, lw=1.6)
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
        ax.plot(part["budget"], part["mean_score"], marker="o", color=colors[optimizer],
                label=optimizer)
    ax.axhline(0, color="0.4", lw=1, ls="--")
    ax.set_xlabel("budget (evaluations)")
    ax.set_ylabel("score: 0 = random median, 100 = ref.")
    ax.set_title("mean normalised score over problems", fontsize=10)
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


# -- the report ------------------------------------------------------------------------------
def write_report(out: str | os.PathLike, *, alpha: float = 0.05, baseline: str = "random",
                 figures: bool = True) -> dict[str, Any]:
    """Write every table and figure and ``index.html`` into ``out``; return the facts."""
    if not (0 < alpha < 1):
        raise ValueError(f"alpha: expected a number in (0, 1), got {alpha!r}")
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"out: {out} is not a directory")
    store, config, evaluations = load_finished(out)
    budgets = [int(b) for b in config["config"]["budgets"]]
    summary = analysis.summarize(evaluations, budgets)
    write_csv_atomic(summary, out / "summary.csv")

    target_table = analysis.targets(evaluations, analysis.TABLE_LEVELS)
    runtime_table = analysis.runtimes(evaluations, target_table)
    ecdf_targets = analysis.targets(evaluations, analysis.ECDF_LEVELS)
    ecdf = analysis.runtime_ecdf(analysis.runtimes(evaluations, ecdf_targets))
    tests = analysis.pairwise_tests(summary, alpha)
    tables = {
        "budget_table": analysis.budget_table(summary),
        "winners": analysis.winners(summary, tests, alpha),
        "pairwise_tests": tests,
        "fixed_target": analysis.fixed_target_table(runtime_table),
        "targets": target_table,
        "scores": analysis.score_table(analysis.normalized_scores(summary, baseline)),
    }
    warnings_ = analysis.significance_warnings(summary, alpha)
    codes = store.runs()["code_hash"].dropna().unique()
    if len(codes) > 1:
        warnings_.append(f"the runs were made by {len(codes)} different versions of the code "
                         f"(code_hash {', '.join(sorted(map(str, codes)))} in runs.csv): their "
                         "results may not be comparable")
    if tables["scores"].empty:
        warnings_.append(f"no normalised scores: the baseline {baseline!r} was not run")
    files: list[Path] = [out / "summary.csv"]
    for name, frame in tables.items():
        files.append(write_csv_atomic(frame, out / "tables" / f"{name}.csv"))
        files.append(write_text_atomic(out / "tables" / f"{name}.md",
                                       markdown_table(frame) + "\n"))

    images: list[tuple[str, Path]] = []
    if figures:
        fig_dir = out / "figures"
        problems = sorted(summary["problem"].unique())
        for problem in problems:
            name = problem.replace("/", "_")
            images.append((f"{problem}: convergence", plot_convergence(
                evaluations, problem, budgets, fig_dir / f"convergence_{name}.png")))
            images.append((f"{problem}: best values at each budget", plot_final(
                summary, problem, fig_dir / f"final_{name}.png")))
            if not ecdf.empty and problem in set(ecdf["problem"]):
                images.append((f"{problem}: runtime ECDF", plot_ecdf(
                    ecdf, problem, fig_dir / f"ecdf_{name}.png")))
        profile = analysis.data_profile(evaluations)
        if not profile.empty:
            images.append(("data profiles across problems",
                           plot_data_profile(profile, fig_dir / "data_profile.png")))
        if not tables["scores"].empty:
            images.append(("normalised score", plot_scores(tables["scores"],
                                                           fig_dir / "scores.png")))
        files += [p for _, p in images]

    verdicts = list(tables["winners"]["sentence"])
    md = _report_markdown(config, summary, tables, warnings_, verdicts, images, out)
    files.append(write_text_atomic(out / "report.md", md))
    files.append(write_text_atomic(out / "index.html",
                                   _report_html(config, summary, tables, warnings_, verdicts,
                                                images)))
    return {
        "out": str(out), "fingerprint": config["fingerprint"],
        "runs": int(summary["run_id"].nunique()), "evaluations": int(len(evaluations)),
        "warnings": warnings_, "verdicts": verdicts,
        "budget_table": tables["budget_table"].to_dict("records"),
        "winners": tables["winners"].drop(columns="sentence").to_dict("records"),
        "files": [str(p.relative_to(out)) for p in files],
        "text": budget_text(tables["budget_table"]),
    }


def _header(config: dict[str, Any], summary: pd.DataFrame) -> list[tuple[str, str]]:
    c = config["config"]
    return [("problems", ", ".join(c["problems"])), ("optimizers", ", ".join(c["optimizers"])),
            ("budgets", ", ".join(map(str, c["budgets"]))), ("seeds", str(c["seeds"])),
            ("master seed", str(c["master_seed"])),
            ("batch size", str(c["batch_size"] or "each optimiser's default")),
            ("finished runs", str(summary["run_id"].nunique())),
            ("fingerprint", config["fingerprint"][:16]),
            ("package version", str(config.get("package_version", "")))]


def _report_markdown(config, summary, tables, warnings_, verdicts, images, out: Path) -> str:
    lines = ["# Benchmark report", ""]
    lines += [f"- {k}: {v}" for k, v in _header(config, summary)]
    lines += ["", "## Verdict", ""] + [f"- {v}" for v in verdicts]
    if warnings_:
        lines += ["", "## Warnings", ""] + [f"- {w}" for w in warnings_]
    lines += ["", "## Best value at each budget", "", budget_text(tables["budget_table"])]
    for title, path in images:
        lines += [f"![{title}]({path.relative_to(out).as_posix()})", ""]
    for name in ("winners", "scores", "fixed_target", "pairwise_tests"):
        frame = tables[name]
        if name == "winners":
            frame = frame.drop(columns="sentence")
        lines += [f"## {name.replace('_', ' ')}", "", markdown_table(frame), ""]
    return "\n".join(lines)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,sans-serif;margin:2em auto;max-width:1200px;
color:#222;padding:0 1em}h1,h2{border-bottom:1px solid #ddd;padding-bottom:.2em}
table{border-collapse:collapse;font-size:13px;margin:.5em 0 1.5em}
td,th{border:1px solid #ccc;padding:3px 7px;text-align:right}th{background:#f3f3f3}
td:first-child,th:first-child{text-align:left}.warn{background:#fff4e0;border-left:4px solid
#f0a020;padding:.5em 1em}figure{margin:1em 0}img{max-width:100%}figcaption{color:#555;
font-size:13px}details{margin:.5em 0 1em}
"""


def _html_table(frame: pd.DataFrame) -> str:
    shown = frame.copy()
    for column in shown.columns:
        shown[column] = [_fmt(v) for v in shown[column]]
    return shown.to_html(index=False, escape=True, border=0)


def _report_html(config, summary, tables, warnings_, verdicts, images) -> str:
    esc = html.escape
    parts = ["<!DOCTYPE html><html><head><meta charset='utf-8'>",
             "<title>tethernet-bench report</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>Benchmark report</h1><table>"]
    parts += [f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>"
              for k, v in _header(config, summary)]
    parts.append("</table><h2>Verdict</h2><ul>")
    parts += [f"<li>{esc(v)}</li>" for v in verdicts]
    parts.append("</ul>")
    if warnings_:
        parts.append("<div class='warn'><b>Warnings</b><ul>")
        parts += [f"<li>{esc(w)}</li>" for w in warnings_]
        parts.append("</ul></div>")
    parts.append("<h2>Best value at each budget</h2>")
    table = tables["budget_table"]
    for problem in sorted(table["problem"].unique()):
        parts.append(f"<h3>{esc(problem)}</h3><p>median [q25, q75] of the best value "
                     "minimised over the seeds; * = lowest median</p>")
        parts.append(_html_table(budget_pivot(table, problem)))
    parts.append("<h2>Figures</h2>")
    for title, path in images:
        data = base64.b64encode(path.read_bytes()).decode()
        parts.append(f"<figure><img alt='{esc(title)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{esc(title)}</figcaption></figure>")
    for name, title in (("winners", "Winners"), ("scores", "Normalised score (Bayesmark)"),
                        ("fixed_target", "Fixed-target: success rate and aRT"),
                        ("targets", "Targets"),
                        ("pairwise_tests", "Pairwise Mann-Whitney U, Holm, A12"),
                        ("budget_table", "Budget table (all columns)")):
        frame = tables[name]
        if name == "winners":
            frame = frame.drop(columns="sentence")
        parts.append(f"<h2>{esc(title)}</h2><details open><summary>{len(frame)} rows"
                     f"</summary>{_html_table(frame)}</details>")
    parts.append("</body></html>")
    return "\n".join(parts)
