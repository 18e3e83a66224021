"""The study's optimisation runs, as benchmark configurations on the suite's runner and store.

Each part of the study is one ``benchmarks.runner.BenchmarkConfig`` (problem, optimisers,
budgets, seeds) run by ``benchmarks.runner.run_benchmark`` into its own store under
``CACHE/runs/PART-FINGERPRINT/``: the store's fingerprint is the configuration's, so a changed
setting gets a fresh store and an unchanged one resumes (finished runs are skipped, a killed
run replays its cached evaluations: the runner's resume, not a second one here).

| part | problem (benchmark name) | optimisers |
|---|---|---|
| ``study`` | ``tethernet-v0`` (``tethernet-PRESET`` for another preset) | ``Settings.optimizers`` |
| ``robust`` | ``tethernetrobust-v0`` (mean de over its K launches) | RBFBS |
| ``layout`` | ``tethernet25-v0`` (bands on every thread, 25-D), when the suite has it | RBFBS |

The runs come back in the form the tables read: ``{name: {"key", "rows", "best_x", "best_f",
"wall_seconds"}}`` with names ``PART_OPTIMIZER_seedS``.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.problems import parse_problems
from benchmarks.runner import BenchmarkConfig, run_benchmark
from benchmarks.store import Store, fingerprint
from studies.paper_study.settings import Settings

#: The benchmark's name of the 25-D layout (bands on every thread); parts whose problem the
#: installed suite does not know are skipped, and the report says so.
LAYOUT_PROBLEM = "tethernet25-v0"
ROBUST_PROBLEM = "tethernetrobust-v0"


def nominal_problem(preset: str) -> str:
    return "tethernet-v0" if preset == "chen2019" else f"tethernet-{preset}"


def known_problem(name: str) -> bool:
    """Whether the installed benchmark suite knows ``name``."""
    try:
        parse_problems([name])
    except ValueError:
        return False
    return True


def parts(s: Settings) -> dict[str, dict[str, Any]]:
    """The study's parts: problem, optimisers, budgets, seeds, and the objective recorded."""
    budgets = sorted({s.compare_at, s.budget})
    out = {
        "layout": {
            "problem": LAYOUT_PROBLEM,
            "optimizers": ("rbfbs",),
            "budgets": [s.layout_budget],
            "seeds": s.layout_seeds,
            "objective": {"type": "nominal", "overrides": {"band_layout": "all"}},
        },
        "robust": {
            "problem": ROBUST_PROBLEM,
            "optimizers": ("rbfbs",),
            "budgets": [s.robust_budget],
            "seeds": s.robust_seeds,
            "objective": {"type": "robust", "overrides": {}},
        },
        "study": {
            "problem": nominal_problem(s.preset),
            "optimizers": s.optimizers,
            "budgets": budgets,
            "seeds": s.seeds,
            "objective": {"type": "nominal", "overrides": {}},
        },
    }
    return {name: part for name, part in out.items() if part["seeds"] > 0}


def run_parts(
    s: Settings, cache: Path, workers: int, log: Callable[[str], None]
) -> tuple[dict[str, dict], dict[str, int]]:
    """Run (or resume) every part; returns the runs and the counts of runs done and reused."""
    runs: dict[str, dict] = {}
    counts = {"computed": 0, "reused": 0, "skipped_parts": 0}
    for part, spec in parts(s).items():
        if not known_problem(spec["problem"]):
            log(f"{part}: skipped, the benchmark suite has no problem {spec['problem']!r}")
            counts["skipped_parts"] += 1
            continue
        config = BenchmarkConfig.create(
            [spec["problem"]], spec["optimizers"], spec["budgets"], spec["seeds"]
        )
        store_dir = cache / "runs" / f"{part}-{fingerprint(config.payload())[:12]}"
        outcome = run_benchmark(config, store_dir, workers=workers, progress=False)
        if not outcome.ok:
            raise RuntimeError(f"{part}: runs failed: {outcome.failures}")
        log(f"{part}: {outcome.runs_done} runs done, {outcome.runs_skipped} from the store")
        counts["computed"] += outcome.runs_done
        counts["reused"] += outcome.runs_skipped
        runs.update(read_runs(store_dir, part, spec))
    return runs, counts


def read_runs(store_dir: Path, part: str, spec: dict[str, Any]) -> dict[str, dict]:
    """The finished runs of one part's store, one entry per (optimiser, seed)."""
    store = Store(store_dir)
    evaluations = store.evaluations()
    out = {}
    for marker in store.runs().sort_values(["optimizer", "seed"]).to_dict("records"):
        rows = evaluations[evaluations.run_id == marker["run_id"]].sort_values("eval_index")
        name = f"{part}_{marker['optimizer']}_seed{int(marker['seed'])}"
        out[name] = {
            "key": {
                "optimizer": marker["optimizer"],
                "seed": int(marker["seed"]),
                "optimizer_seed": int(marker["optimizer_seed"]),
                "budget": int(marker["budget"]),
                "problem": spec["problem"],
                "objective": spec["objective"],
            },
            "rows": [
                {"x": list(map(float, x)), "f": float(f)}
                for x, f in zip(rows.x, rows.f, strict=True)
            ],
            "best_x": json.loads(marker["best_x"]),
            "best_f": float(marker["best_f"]),
            "wall_seconds": float(marker["wall_seconds"]),
        }
    return out
