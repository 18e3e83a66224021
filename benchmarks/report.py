"""``tethernet-bench report DIR``: tables, figures and one self-contained HTML page.

Writes into ``DIR``:

- ``tables/NAME.csv`` and ``tables/NAME.md`` for ``budget_table`` (median and IQR of the
  held-out score per problem, optimiser, batch track and budget; TetherNet in de, metres,
  larger is better), ``winners`` (who has the best median and how sure the tests are),
  ``pairwise_tests`` (Mann-Whitney U, Holm, A12, the smallest difference detectable at 80 %
  power), ``fixed_target`` (success rates and aRT), ``targets``, ``scores`` (normalised
  against random search);
- ``figures/`` per problem and batch track: ``convergence_*`` (best-so-far against evaluations
  and against batch rounds), ``final_*`` (held-out scores at each budget), ``ecdf_*`` (runtime
  ECDF); ``data_profile*.png``, ``scores*.png``;
- ``report.md`` (every table and the verdicts), ``summary.csv`` (refreshed) and ``index.html``:
  all of the above on one page, figures inlined as base64, that opens without a server.

``write_report`` returns what the command prints (``--json``: exactly that dict).
"""

from __future__ import annotations

import base64
import dataclasses
import html
import os
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks import analysis, plugins, problems
from benchmarks.config import BenchmarkConfig
from benchmarks.figures import (
    plot_convergence,
    plot_data_profile,
    plot_ecdf,
    plot_final,
    plot_scores,
)
from benchmarks.growth import changed_problems
from benchmarks.store import load_finished, write_csv_atomic, write_text_atomic
from benchmarks.tables import (
    _fmt,
    budget_pivot,
    budget_text,
    caption,
    markdown_table,
    track_name,
)

__all__ = ["budget_text", "markdown_table", "write_report"]
TABLES = ("budget_table", "winners", "pairwise_tests", "fixed_target", "targets", "scores")


def _heldout_text(c: dict[str, Any]) -> str:
    h = c.get("heldout")
    if not h:
        return "none (first store format: scores are the best values seen)"
    return f"K = {h['k']} scenarios drawn from seed {h['seed']}, the same for every run"


def changed_configurations(payload: dict[str, Any]) -> list[str]:
    """The problems of a store's configuration whose recorded configuration is not today's."""
    stored = payload.get("problem_configurations") or {}
    current = {}
    for name in stored:
        try:
            current[name] = dict(problems.describe(name).configuration)
        except ValueError:
            continue
    return changed_problems(stored, current)


def recorded_specs(payload: dict[str, Any]) -> dict[str, Any]:
    """Today's spec of each problem of a store's configuration, carrying the configuration
    its runs recorded: the held-out scores are filed under that configuration's key, so a
    store of a since-recalibrated preset keeps its held-out scores (its record of the problem
    its runs saw) instead of falling back to the best values seen."""
    stored = payload.get("problem_configurations") or {}
    changed = set(changed_configurations(payload))
    specs = {}
    for name in payload["problems"]:
        try:
            spec = problems.describe(name)
        except ValueError:
            continue
        if name in changed:
            spec = dataclasses.replace(spec, configuration=stored[name])
        specs[name] = spec
    return specs


def configuration_warnings(payload: dict[str, Any]) -> list[str]:
    """One line per problem whose recorded configuration is not today's."""
    stored = payload.get("problem_configurations") or {}
    return [
        f"the configuration of {name} differs from today's (recorded preset "
        f"{stored[name].get('preset')!r}): this directory is the record of the problem its "
        "runs saw, not of today's; rerun it to judge today's"
        for name in changed_configurations(payload)
    ]


def load_summary(out: Path) -> tuple[Any, dict[str, Any], pd.DataFrame, pd.DataFrame]:
    """The store, config.json, evaluations and summary (held-out scores from the store's
    cache) of benchmark directory ``out``."""
    store, config, evaluations = load_finished(out)
    payload = config["config"]
    with_plugins = BenchmarkConfig.from_payload(payload)
    try:
        plugins.load(with_plugins.plugins)
    except ValueError:
        pass  # a plugin's problems then keep f, not de, labels
    specs = recorded_specs(payload)
    summary = analysis.summarize(
        evaluations,
        with_plugins.budgets,
        store=store,
        specs=specs,
        k=with_plugins.heldout_k,
        seed=with_plugins.heldout_seed,
    )
    return store, config, evaluations, summary


def _figures(
    out: Path,
    evaluations: pd.DataFrame,
    summary: pd.DataFrame,
    budgets: list[int],
    scores: pd.DataFrame,
) -> list[tuple[str, Path]]:
    images: list[tuple[str, Path]] = []
    fig_dir = out / "figures"
    value = analysis.value_column(summary)
    for (problem, q), part in summary.groupby(["problem", "batch_size"], sort=True):
        name = f"{problem.replace('/', '_')}" + (f"_q{int(q)}" if q else "")
        label = f"{problem}, {track_name(int(q))}"
        data = evaluations[
            (evaluations["problem"] == problem) & (evaluations["track_batch_size"] == q)
        ]
        images.append(
            (
                f"{label}: convergence",
                plot_convergence(data, problem, budgets, fig_dir / f"convergence_{name}.png"),
            )
        )
        images.append(
            (
                f"{label}: scores at each budget",
                plot_final(part, problem, fig_dir / f"final_{name}.png", value),
            )
        )
        ecdf = analysis.runtime_ecdf(
            analysis.runtimes(data, analysis.targets(data, analysis.ECDF_LEVELS))
        )
        if not ecdf.empty:
            images.append(
                (f"{label}: runtime ECDF", plot_ecdf(ecdf, problem, fig_dir / f"ecdf_{name}.png"))
            )
    for q, data in evaluations.groupby("track_batch_size", sort=True):
        suffix = f"_q{int(q)}" if q else ""
        profile = analysis.data_profile(data)
        if not profile.empty:
            images.append(
                (
                    f"data profiles across problems, {track_name(int(q))}",
                    plot_data_profile(profile, fig_dir / f"data_profile{suffix}.png"),
                )
            )
        part = scores[scores["batch_size"] == q] if len(scores) else scores
        if len(part):
            images.append(
                (
                    f"normalised score, {track_name(int(q))}",
                    plot_scores(part, fig_dir / f"scores{suffix}.png"),
                )
            )
    return images


def write_report(
    out: str | os.PathLike, *, alpha: float = 0.05, baseline: str = "random", figures: bool = True
) -> dict[str, Any]:
    """Write every table and figure and ``index.html`` into ``out``; return the facts."""
    if not (0 < alpha < 1):
        raise ValueError(f"alpha: expected a number in (0, 1), got {alpha!r}")
    out = Path(out)
    if not out.is_dir():
        raise ValueError(f"out: {out} is not a directory")
    store, config, evaluations, summary = load_summary(out)
    budgets = [int(b) for b in config["config"]["budgets"]]
    write_csv_atomic(summary, out / "summary.csv")
    value = analysis.value_column(summary)

    frames = [(q, part) for q, part in evaluations.groupby("track_batch_size", sort=True)]
    target_table = analysis.targets(evaluations, analysis.TABLE_LEVELS)
    runtime_table = pd.concat(
        [
            analysis.fixed_target_table(analysis.runtimes(part, target_table)).assign(
                batch_size=int(q)
            )
            for q, part in frames
        ],
        ignore_index=True,
    )
    tests = analysis.pairwise_tests(summary, alpha, value)
    tables = {
        "budget_table": analysis.budget_table(summary, value),
        "winners": analysis.winners(summary, tests, alpha, value),
        "pairwise_tests": tests,
        "fixed_target": runtime_table,
        "targets": target_table,
        "scores": analysis.score_table(analysis.normalized_scores(summary, baseline, value=value)),
    }
    warnings_ = analysis.significance_warnings(summary, alpha)
    warnings_ += configuration_warnings(config["config"])
    if value != "heldout_f":
        warnings_.append(
            "no held-out scores in this directory (first store format): tables "
            "and verdicts use the best value seen"
        )
    runs = store.runs()
    for column, made, why in (
        (
            "code_hash",
            "by {n} different versions of the code",
            "their results may not be comparable",
        ),
        (
            "numpy_simd",
            "under {n} numpy SIMD dispatch settings",
            "they round exp, log, ... differently in the last bit, so on a chaotic objective a "
            "seed's run is reproduced only under its own setting (docs/benchmarks.md, "
            "'Reproducing a store on another machine')",
        ),
    ):
        values = sorted(map(str, runs[column].dropna().unique()))
        if len(values) > 1:
            warnings_.append(
                f"the runs were made {made.format(n=len(values))} ({column} "
                f"{'; '.join(values)} in runs.csv): {why}"
            )
    if tables["scores"].empty:
        warnings_.append(f"no normalised scores: the baseline {baseline!r} was not run")
    files: list[Path] = [out / "summary.csv"]
    for name, frame in tables.items():
        files.append(write_csv_atomic(frame, out / "tables" / f"{name}.csv"))
        files.append(write_text_atomic(out / "tables" / f"{name}.md", markdown_table(frame) + "\n"))
    images = _figures(out, evaluations, summary, budgets, tables["scores"]) if figures else []
    files += [p for _, p in images]

    verdicts = list(tables["winners"]["sentence"])
    md = _report_markdown(config, summary, tables, warnings_, verdicts, images, out)
    files.append(write_text_atomic(out / "report.md", md))
    files.append(
        write_text_atomic(
            out / "index.html", _report_html(config, summary, tables, warnings_, verdicts, images)
        )
    )
    return {
        "out": str(out),
        "fingerprint": config["fingerprint"],
        "runs": int(summary["run_id"].nunique()),
        "evaluations": int(len(evaluations)),
        "value": value,
        "warnings": warnings_,
        "verdicts": verdicts,
        "budget_table": tables["budget_table"].to_dict("records"),
        "winners": tables["winners"].drop(columns="sentence").to_dict("records"),
        "power": tests[
            [
                "problem",
                "batch_size",
                "budget",
                "optimizer_a",
                "optimizer_b",
                "detectable_difference",
                "detectable_a12",
            ]
        ].to_dict("records"),
        "files": [str(p.relative_to(out)) for p in files],
        "text": budget_text(tables["budget_table"]),
    }


def _header(config: dict[str, Any], summary: pd.DataFrame) -> list[tuple[str, str]]:
    c = config["config"]
    return [
        ("problems", ", ".join(c["problems"])),
        ("optimizers", ", ".join(c["optimizers"])),
        ("budgets", ", ".join(map(str, c["budgets"]))),
        ("seeds", str(c["seeds"])),
        ("master seed", str(c["master_seed"])),
        (
            "batch tracks",
            ", ".join(track_name(int(q)) for q in c.get("batch_sizes", [c.get("batch_size") or 0])),
        ),
        ("held-out set", _heldout_text(c)),
        ("finished runs", str(summary["run_id"].nunique())),
        ("fingerprint", config["fingerprint"][:16]),
        ("package version", str(config.get("package_version", ""))),
    ]


def _report_markdown(config, summary, tables, warnings_, verdicts, images, out: Path) -> str:
    lines = ["# Benchmark report", ""]
    lines += [f"- {k}: {v}" for k, v in _header(config, summary)]
    lines += ["", "## Verdict", ""] + [f"- {v}" for v in verdicts]
    if warnings_:
        lines += ["", "## Warnings", ""] + [f"- {w}" for w in warnings_]
    lines += ["", "## Held-out score at each budget", "", budget_text(tables["budget_table"])]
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
    parts = [
        "<!DOCTYPE html><html><head><meta charset='utf-8'>",
        "<title>tethernet-bench report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>Benchmark report</h1><table>",
    ]
    parts += [f"<tr><th>{esc(k)}</th><td>{esc(v)}</td></tr>" for k, v in _header(config, summary)]
    parts.append("</table><h2>Verdict</h2><ul>")
    parts += [f"<li>{esc(v)}</li>" for v in verdicts]
    parts.append("</ul>")
    if warnings_:
        parts.append("<div class='warn'><b>Warnings</b><ul>")
        parts += [f"<li>{esc(w)}</li>" for w in warnings_]
        parts.append("</ul></div>")
    parts.append("<h2>Held-out score at each budget</h2>")
    table = tables["budget_table"]
    for (problem, q), part in table.groupby(["problem", "batch_size"], sort=True):
        parts.append(
            f"<h3>{esc(problem)}, {esc(track_name(int(q)))}</h3><p>"
            f"{esc(caption(problem, int(q), part['quantity'].iloc[0]))} over the "
            "seeds; * = best median</p>"
        )
        parts.append(_html_table(budget_pivot(table, problem, int(q))))
    parts.append("<h2>Figures</h2>")
    for title, path in images:
        data = base64.b64encode(path.read_bytes()).decode()
        parts.append(
            f"<figure><img alt='{esc(title)}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{esc(title)}</figcaption></figure>"
        )
    for name, title in (
        ("winners", "Winners"),
        ("scores", "Normalised score (Bayesmark)"),
        ("fixed_target", "Fixed-target: success rate and aRT"),
        ("targets", "Targets"),
        ("pairwise_tests", "Pairwise Mann-Whitney U, Holm, A12, power"),
        ("budget_table", "Budget table (all columns)"),
    ):
        frame = tables[name]
        if name == "winners":
            frame = frame.drop(columns="sentence")
        parts.append(
            f"<h2>{esc(title)}</h2><details open><summary>{len(frame)} rows"
            f"</summary>{_html_table(frame)}</details>"
        )
    parts.append("</body></html>")
    return "\n".join(parts)
