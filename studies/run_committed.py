"""The committed benchmarks, ``results/benchmark/`` and ``results/benchmark-robust/``.

    python -m studies.run_committed                 # run (resumable), report, summarise
    python -m studies.run_committed --suite robust  # tethernetrobust-v0 into benchmark-robust
    python -m studies.run_committed --report-only   # rebuild report and README.md only
    python -m studies.run_committed --quick --out /tmp/rehearsal   # a 2-minute rehearsal

It is exactly::

    tethernet-bench run --problems tethernet-v0,ellipsoid-10d,rosenbrock-10d,ackley-10d,\
griewank-10d,rastrigin-10d --optimizers rbfbs,nsga2,cmaes,ppo,random,optuna-tpe \
--budgets 50,100,200 --seeds 10 --workers 2 --out results/benchmark
    tethernet-bench report results/benchmark

followed by ``results/benchmark/README.md``: the TetherNet-v0 budget table, its convergence
figure and one sentence per budget naming the winner and how sure the tests are. Killed, it
resumes where it stopped when started again (every evaluation is in the store). On a shared
machine run it in the background at low priority:
``nohup nice -n 10 python -m studies.run_committed > results/benchmark.log 2>&1 &``.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from benchmarks import cli
from benchmarks.store import write_text_atomic
from tethernet_gym.cli._common import ArgumentParser

#: Relative to the current directory (run from the checkout), never inside the package.
OUT = Path("results") / "benchmark"
PROBLEMS = ("tethernet-v0", "ellipsoid-10d", "rosenbrock-10d", "ackley-10d", "griewank-10d",
            "rastrigin-10d")
OPTIMIZERS = ("rbfbs", "nsga2", "cmaes", "ppo", "random", "optuna-tpe")
BUDGETS = (50, 100, 200)
SEEDS = 10


@dataclass(frozen=True)
class Suite:
    """One committed benchmark: where it goes, what it runs, and its README's title."""

    out: Path
    problems: tuple[str, ...]
    optimizers: tuple[str, ...]
    budgets: tuple[int, ...]
    seeds: int
    title: str


SUITES = {
    "main": Suite(OUT, PROBLEMS, OPTIMIZERS, BUDGETS, SEEDS,
                  "TetherNet-v0 and the 10-D test functions"),
    # the ensemble objective costs 8 deployments an evaluation: smaller budgets, and PPO (last
    # or near it on tethernet-v0) left out; 10 seeds, the fewest with which Holm's correction
    # over 10 pairs can still find a difference
    "robust": Suite(Path("results") / "benchmark-robust", ("tethernetrobust-v0",),
                    ("rbfbs", "nsga2", "cmaes", "random", "optuna-tpe"), (50, 100), 10,
                    "tethernetrobust-v0, the mean de over 8 launches shared by every design"),
}


def run_arguments(out: Path, workers: int, quick: bool = False,
                  suite: Suite = SUITES["main"]) -> list[str]:
    problems, budgets, seeds = suite.problems, suite.budgets, suite.seeds
    if quick:  # every optimiser and a problem of each kind, tiny: checks the pipeline
        problems, budgets, seeds = ("tethernet-v0", "ellipsoid-3d"), (15, 30), 2
    return ["run", "--problems", ",".join(problems), "--optimizers", ",".join(suite.optimizers),
            "--budgets", ",".join(map(str, budgets)), "--seeds", str(seeds),
            "--workers", str(workers), "--out", str(out)]


def write_summary(out: Path, suite: Suite = SUITES["main"], command: str = "") -> str:
    """``out/README.md``: the TetherNet result in a few lines, with its figure."""
    from benchmarks import report

    tables = out / "tables"
    budget = pd.read_csv(tables / "budget_table.csv")
    winners = pd.read_csv(tables / "winners.csv")
    runs = pd.read_csv(out / "runs.csv")
    config = json.loads((out / "config.json").read_text())
    run_config = config.get("config", {})
    problems = run_config.get("problems", list(suite.problems))
    tn = next((p for p in problems if p.startswith("tethernet")), "tethernet-v0")
    lines = [f"# Committed benchmark: {suite.title}", "",
             f"Produced by `{command or 'python -m studies.run_committed'}` "
             "(see docs/benchmarks.md), "
             f"tethernet-gym {config.get('package_version', '')}, fingerprint "
             f"`{config['fingerprint'][:16]}`. Every evaluation is in `evaluations.parquet`; "
             "`index.html` has every table and figure.", ""]
    if tn in set(budget["problem"]):
        part = runs[runs["problem"] == tn]
        lines += [f"## {tn}: best -de (m) found, median [q25, q75] over the seeds", "",
                  report.markdown_table(report.budget_pivot(budget, tn)), "",
                  "(The value minimised is -de, so lower is better; * marks the lowest "
                  "median.)", "", f"![convergence on {tn}](figures/convergence_{tn}.png)", "",
                  "## Who wins, and how sure the tests are", ""]
        mine = winners[winners["problem"] == tn].sort_values("budget")
        lines += [one_sentence(mine, len(run_config.get("optimizers", suite.optimizers)),
                               int(run_config.get("seeds", suite.seeds))), ""]
        lines += [f"- {s}" for s in mine["sentence"]]
        lines += ["", f"{len(part)} runs, {int(part['n_evals'].sum())} evaluations; median "
                  f"wall time of a run {part['wall_seconds'].median():.0f} s, of which the "
                  f"optimiser's own time {part['optimizer_seconds'].median():.1f} s.", ""]
    others = winners[winners["problem"] != tn]
    if len(others):
        lines += ["## The 10-D test functions", "",
                  report.markdown_table(others[["problem", "budget", "best", "median", "beats",
                                                "not_beaten"]]), ""]
    text = "\n".join(lines)
    write_text_atomic(out / "README.md", text)
    return text


def one_sentence(winners: pd.DataFrame, n_optimizers: int = len(OPTIMIZERS),
                 seeds: int = SEEDS) -> str:
    """Who has the lowest median at each budget and whom it beats, in one sentence."""
    parts = []
    for row in winners.itertuples(index=False):
        beats = str(row.beats) if isinstance(row.beats, str) else ""
        tied = str(row.not_beaten) if isinstance(row.not_beaten, str) else ""
        if tied and beats:
            sure = f"significantly better than {beats}, not than {tied}"
        elif beats:
            sure = "significantly better than every other optimiser"
        else:
            sure = f"not significantly better than any other ({tied})"
        parts.append(f"{row.best} at {row.budget} evaluations ({sure})")
    pairs = n_optimizers * (n_optimizers - 1) // 2
    return ("Lowest median: " + "; ".join(parts) + ". Significant means p < 0.05 after Holm's "
            f"correction over the {pairs} pairs of a two-sided Mann-Whitney U test on {seeds} "
            "seeds each.")


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="python -m studies.run_committed",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--suite", choices=sorted(SUITES), default="main",
                        help="main: results/benchmark; robust: results/benchmark-robust")
    parser.add_argument("--out", type=Path, default=None, help="default: the suite's folder")
    parser.add_argument("--workers", type=int, default=2, help="process pool size (default 2)")
    parser.add_argument("--report-only", action="store_true",
                        help="do not run anything; rebuild the report and README.md")
    parser.add_argument("--quick", action="store_true",
                        help="a rehearsal: tethernet-v0 and ellipsoid-3d, budgets 15,30, 2 "
                             "seeds (give --out: not the committed results)")
    args = parser.parse_args(argv)
    suite = SUITES[args.suite]
    out = args.out or suite.out
    if args.quick and out.resolve() in {s.out.resolve() for s in SUITES.values()}:
        parser.error("--quick needs --out elsewhere than the committed results")
    if not args.report_only:
        code = cli.main(run_arguments(out, args.workers, args.quick, suite))
        if code != 0:
            return code
    code = cli.main(["report", str(out)])
    if code != 0:
        return code
    command = "python -m studies.run_committed" + (
        f" --suite {args.suite}" if args.suite != "main" else "")
    print(write_summary(out, suite, command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
