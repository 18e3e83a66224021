"""The paper's study end to end, and past it where the paper points (issue 7).

    python -m studies.paper_study --out results/paper          # full study, 15-30 min, 2 cores
    python -m studies.paper_study --quick --out /tmp/paper     # the same pipeline, small
    python -m studies.paper_study --fresh                      # forget the caches first

Parts, in the order of issue 7:

1. **The study** (Fig. 18): RBFBS with the paper's settings and the baselines (random, CMA-ES,
   NSGA-II, Optuna TPE, PPO) on TetherNet-v0 (chen2019), ``seeds`` seeds each, ``budget``
   evaluations; then Figs. 19-25 for the uncontrolled net, the paper's x* and the best design.
2. **Side by side**: every number the paper reports (docs/reconstruction.md, section 2)
   beside ours.
3. **Robustness**: each optimum re-evaluated on an ensemble of 0.1 mm start-noise runs (the
   deployment is chaotic in the design, so a single run's de can be a lucky outlier) and under
   TetherNetRobust-v0's launch perturbations; RBFBS on the benchmark's robust objective
   ``tethernetrobust-v0`` (mean de over its K launches, the same for every design and seed:
   common random numbers) with its optimum judged on held-out launches.
4. **Bands on every thread** (``band_layout="all"``, 25-D, the benchmark's ``tethernet25-v0``)
   optimised by RBFBS; skipped, with a line in the log, while the installed suite lacks it.
5. **Sensitivity** of de to the reconstructed Table 1 unknowns, one at a time, +-10/20 %,
   ensemble means.

The optimisation runs are benchmark configurations on the suite's runner and store
(``optimisation``: one store per part under ``OUT/cache/runs/``, resumed by the runner, run on
``--workers`` processes). The ensembles that judge the optima and the sweep points are
``assessment`` jobs, each cached atomically in ``OUT/cache/``, keyed by the job and the code
hash (``benchmarks.runner.code_hash``), so a rerun reuses every finished one; ``--fresh``
deletes the caches. Everything is written under ``--out``: ``README.md`` (the report),
``summary.json``, compact CSV tables and PNG figures; ``OUT/cache/`` is not committed.

Modules: ``settings`` (what sizes the study), ``optimisation``, ``assessment``, ``tables``
(the numbers), ``outputs`` (tables, figures, the summary), ``study`` (``run_study``), ``cli``;
``studies.paper_figures`` draws the figures, ``studies.paper_report`` writes the report from
the summary alone, ``studies.paper_values`` holds the paper's published numbers.
"""

from studies.paper_study.assessment import _read_cache, run_assessment, sweep_values
from studies.paper_study.cli import main
from studies.paper_study.optimisation import LAYOUT_PROBLEM, known_problem, parts
from studies.paper_study.settings import FULL, HELDOUT_SEED, METRICS, QUICK, Settings
from studies.paper_study.study import run_study
from studies.paper_study.tables import _holm, _noise_floor, committed_benchmark

__all__ = [
    "FULL",
    "HELDOUT_SEED",
    "LAYOUT_PROBLEM",
    "METRICS",
    "QUICK",
    "Settings",
    "_holm",
    "_noise_floor",
    "_read_cache",
    "committed_benchmark",
    "known_problem",
    "main",
    "parts",
    "run_assessment",
    "run_study",
    "sweep_values",
]
