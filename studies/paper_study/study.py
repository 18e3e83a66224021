"""Run the study: the optimisation parts on the suite's runner, then the ensembles, then the
report; every invocation is logged in ``OUT/runs_log.json``."""

from __future__ import annotations

import json
import math
import os
import shutil
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from studies.paper_report import render_readme_section, render_report
from studies.paper_study.assessment import assess, assessment_jobs, sweep_jobs
from studies.paper_study.optimisation import run_parts
from studies.paper_study.outputs import Study, write_outputs
from studies.paper_study.settings import Settings
from studies.paper_study.tables import (
    COMMITTED_BENCHMARKS,
    _item,
    convergence_table,
    optima_table,
    sweep_table,
)
from studies.paper_values import X_STAR
from tethernet_gym.io import write_json_atomic, write_text_atomic


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_study(
    settings: Settings,
    out: Path,
    workers: int = 2,
    fresh: bool = False,
    log: Callable[[str], None] = _log,
    command: str = "python -m studies.paper_study",
    benchmarks: tuple[Path, ...] = COMMITTED_BENCHMARKS,
) -> dict[str, Any]:
    """Run (or resume) the study and write the report into ``out``; returns the summary.

    ``benchmarks`` are the committed benchmark stores the report compares RBFBS against
    (read only; those without RBFBS at the comparison budget are passed over)."""
    import tethernet_gym as tg

    d = tg.get_preset(settings.preset).design_length
    if d != len(X_STAR):
        raise ValueError(
            f"preset={settings.preset!r}: the study compares with the paper's "
            f"x* ({len(X_STAR)} entries); this preset's design has {d}"
        )
    out = Path(out)
    cache = out / "cache"
    if fresh and cache.exists():
        shutil.rmtree(cache)
    tic = time.perf_counter()
    timings: dict[str, Any] = {
        "workers": workers,
        "cpu_count": os.cpu_count(),
        "load_average_start": list(os.getloadavg()),
    }
    t = time.perf_counter()
    runs, counts = run_parts(settings, cache, workers, log)
    timings["optimisation_s"] = time.perf_counter() - t
    t = time.perf_counter()
    assessed = assess(assessment_jobs(settings, runs), cache, "assess", counts, log)
    timings["assessment_s"] = time.perf_counter() - t
    conv = convergence_table(runs)
    optima = optima_table(runs, assessed)
    rb = optima[(optima.part == "study") & (optima.optimizer == "rbfbs")]
    best_row = rb.loc[rb.noise_de_mean.idxmax()]
    best_name = f"study_rbfbs_seed{best_row.seed}"
    x_best = np.asarray(_item(assessed[best_name])["design"])
    designs = {
        "best design": x_best,
        "paper's x*": X_STAR,
        "uncontrolled": np.zeros(len(X_STAR)),
    }
    t = time.perf_counter()
    sweep_res = assess(sweep_jobs(settings, designs), cache, "sweep", counts, log)
    timings["sweep_s"] = time.perf_counter() - t
    timings["jobs_computed"] = counts["computed"]
    timings["jobs_from_cache"] = counts["reused"]
    timings["parts_skipped"] = counts["skipped_parts"]
    sweep = sweep_table(settings, list(designs), sweep_res)

    t = time.perf_counter()
    cfg = tg.get_preset(settings.preset)
    figure_runs = {
        "uncontrolled, x = 0": tg.simulate(np.zeros(len(X_STAR)), cfg),
        "paper's x*": tg.simulate(X_STAR, cfg),
        f"best design (RBFBS seed {best_row.seed})": tg.simulate(x_best, cfg),
    }
    study = Study(
        settings,
        runs,
        assessed,
        conv,
        optima,
        sweep,
        {k: list(map(float, v)) for k, v in designs.items()},
        figure_runs,
        best_name,
        command,
        timings,
    )
    summary = write_outputs(study, out, benchmarks)
    timings["figures_s"] = time.perf_counter() - t
    timings["wall_s"] = time.perf_counter() - tic
    timings["load_average_end"] = list(os.getloadavg())
    timings["job_seconds"] = float(
        sum(
            r.get("wall_seconds", 0.0)
            for part in (runs, assessed, sweep_res)
            for r in part.values()
        )
    )
    timings["command"] = command
    timings["finished"] = time.strftime("%Y-%m-%d %H:%M:%S")
    # every invocation is logged, so the cost of the last run that computed everything stays
    # on record after later runs that only re-render from the cache
    log_path = out / "runs_log.json"
    try:
        history = json.loads(log_path.read_text())
    except (OSError, ValueError):
        history = []
    history.append(_clean(timings))
    write_json_atomic(log_path, history)
    fresh_runs = [h for h in history if h.get("jobs_from_cache") == 0]
    timings["last_full_computation"] = fresh_runs[-1] if fresh_runs else None
    summary["timings"] = timings
    write_json_atomic(out / "summary.json", _clean(summary))
    write_text_atomic(out / "README.md", render_report(summary))
    write_text_atomic(out / "readme_section.md", render_readme_section(summary))
    return summary


def _clean(obj: Any) -> Any:
    """JSON without NaN (strict parsers reject it): NaN becomes null."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return None if not math.isfinite(obj) else float(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj
