"""The committed benchmarks under ``results/``, on the benchmark's second protocol.

    python -m studies.run_committed                      # tethernet-v0: results/benchmark
    python -m studies.run_committed --suite functions    # results/benchmark-functions
    python -m studies.run_committed --suite robust       # results/benchmark-robust
    python -m studies.run_committed --suite main-100     # results/benchmark-100
    python -m studies.run_committed --suite robust-q4    # results/benchmark-robust-q4
    python -m studies.run_committed --suite robust-q1    # results/benchmark-robust-q1
    python -m studies.run_committed --suite main-200     # results/benchmark-200
    python -m studies.run_committed --suite main-200-q1  # results/benchmark-200-q1
    python -m studies.run_committed --report-only        # rebuild report and README.md only
    python -m studies.run_committed --publish STORE      # a finished run made with --out
    python -m studies.run_committed --quick --out /tmp/rehearsal   # a few-minute rehearsal

Each suite is one ``tethernet-bench run`` (the exact command is printed into the suite's
README.md) followed by ``tethernet-bench report``: every optimiser at the same batch size in
each track (q = 1 and q = 4), 20 seeds, each run's recommendation scored on a held-out set of
start-noise seeds shared by every optimiser (common random numbers), Holm-corrected Mann-Whitney
tests and the power line. The library versions the runs used go to ``versions.json``.

The cost sets the scope (the protocol says: cut budgets or problems, never seeds, when a suite
would pass two hours on the 2-core reference machine). A TetherNet-v0 evaluation costs about
0.1 s, a GP optimiser's ask 0.5-1 s at q = 1; measured on a 1-seed pilot of every optimiser,
the tethernet-v0 suite at 50 evaluations costs about 70 minutes with two workers on a quiet
machine (the committed run took 99 on a shared one), each further budget (100, 200) would
double it, and tethernetrobust-v0 costs 4.4 times as much per
evaluation. So the main suite is tethernet-v0 at 50 evaluations with K = 16 held-out seeds,
the test functions run at q = 4 only, and the robust suite is defined but not part of the
committed results (run it with ``--suite robust``: about four hours here). The 100-evaluation
budget is its own suite, ``main-100``: the q = 4 track only (the q = 1 track at 100 would
take about four hours more: it is ``main-100-q1``), budgets 50 and 100 read off the same runs;
``main-200`` runs the q = 4 track to 200 evaluations (measured 146 minutes on v3 with two
workers; 50 and 100 are then checkpoints of 200-evaluation runs, unlike ``main`` and
``main-100``, whose runs plan for their own budget); ``main-200-q1`` is its q = 1 track
(measured about 4 hours with two workers: 475 minutes of run time summed over its 220 runs).
``robust-q4`` is the robust suite's q = 4 track alone (about two hours, measured 228
minutes), ``robust-q1`` its q = 1 track alone. Killed, a suite resumes where it stopped
when started again; on a shared machine run it at low priority:
``nohup nice -n 5 python -m studies.run_committed > benchmark.log 2>&1 &``.
"""

from __future__ import annotations

import json
import shlex
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks import cli
from benchmarks.provenance import machine_numerics
from benchmarks.store import write_text_atomic
from benchmarks.tables import budget_pivot, markdown_table
from tethernet_gym.cli._common import ArgumentParser, positive_int

#: every optimiser of the optimiser issue (the paper's RBFBS, its peers, the project's own)
OPTIMIZERS = (
    "rbfbs",
    "rbfbs-plus",
    "botorch-qlognei",
    "turbo",
    "pysot-dycors",
    "optuna-gp",
    "optuna-tpe",
    "nsga2",
    "cmaes",
    "ppo",
    "random",
)
SEEDS = 20


@dataclass(frozen=True)
class Suite:
    """One committed benchmark: where it goes, what it runs, and its README's title."""

    out: Path
    problems: tuple[str, ...]
    budgets: tuple[int, ...]
    batch_sizes: tuple[int, ...]
    heldout_k: int
    title: str
    optimizers: tuple[str, ...] = OPTIMIZERS
    seeds: int = SEEDS


SUITES = {
    "main": Suite(
        Path("results") / "benchmark",
        ("tethernet-v0",),
        (50,),
        (1, 4),
        16,
        "TetherNet-v0, the paper's problem (one deployment an evaluation)",
    ),
    "functions": Suite(
        Path("results") / "benchmark-functions",
        ("ellipsoid-10d", "noisy-ellipsoid-10d"),
        (50,),
        (4,),
        16,
        "a noiseless and a noisy 10-D test function",
    ),
    "main-100": Suite(
        Path("results") / "benchmark-100",
        ("tethernet-v0",),
        (50, 100),
        (4,),
        16,
        "TetherNet-v0 at 50 and 100 evaluations, the q = 4 track",
    ),
    "main-100-q1": Suite(
        Path("results") / "benchmark-100-q1",
        ("tethernet-v0",),
        (50, 100),
        (1,),
        16,
        "TetherNet-v0 at 50 and 100 evaluations, the q = 1 track",
    ),
    "main-200": Suite(
        Path("results") / "benchmark-200",
        ("tethernet-v0",),
        (50, 100, 200),
        (4,),
        16,
        "TetherNet-v0 at 200 evaluations (50 and 100 read off the same runs), the q = 4 track",
    ),
    "main-200-q1": Suite(
        Path("results") / "benchmark-200-q1",
        ("tethernet-v0",),
        (50, 100, 200),
        (1,),
        16,
        "TetherNet-v0 at 200 evaluations (50 and 100 read off the same runs), the q = 1 track",
    ),
    "robust-q4": Suite(
        Path("results") / "benchmark-robust-q4",
        ("tethernetrobust-v0",),
        (50,),
        (4,),
        16,
        "tethernetrobust-v0, the q = 4 track",
    ),
    "robust-q1": Suite(
        Path("results") / "benchmark-robust-q1",
        ("tethernetrobust-v0",),
        (50,),
        (1,),
        16,
        "tethernetrobust-v0, the q = 1 track",
    ),
    "robust": Suite(
        Path("results") / "benchmark-robust",
        ("tethernetrobust-v0",),
        (50,),
        (1, 4),
        16,
        "tethernetrobust-v0, the mean de over 8 launches shared by every design",
    ),
}


def run_arguments(out: Path, workers: int, suite: Suite, quick: bool = False) -> list[str]:
    problems, budgets, seeds, opts = suite.problems, suite.budgets, suite.seeds, suite.optimizers
    if quick:  # a problem of the suite, tiny: checks the pipeline, not the optimisers
        problems, budgets, seeds = problems[:1], (12,), 2
        opts = ("rbfbs", "random", "cmaes")
    return [
        "run",
        "--problems",
        ",".join(problems),
        "--optimizers",
        ",".join(opts),
        "--budgets",
        ",".join(map(str, budgets)),
        "--batch-sizes",
        ",".join(map(str, suite.batch_sizes)),
        "--seeds",
        str(seeds),
        "--heldout-k",
        str(suite.heldout_k),
        "--workers",
        str(workers),
        "--no-progress",
        "--out",
        str(out),
    ]


def write_versions(out: Path) -> dict[str, Any]:
    """``out/versions.json``: the library versions of the optimisers this process imports and,
    under ``machine``, the vectorised math of the machine the suite finished on (runs made on
    a machine with other numpy dispatch differ in the last bits: ``studies.ask_replay``)."""
    import optimizers

    versions = {
        "python": sys.version.split()[0],
        **optimizers.versions(),
        "machine": machine_numerics(),
    }
    write_text_atomic(out / "versions.json", json.dumps(versions, indent=2) + "\n")
    return versions


def write_summary(out: Path, suite: Suite, command: str) -> str:
    """``out/README.md``: per problem and batch track the held-out table, the verdicts and the
    power line, from the report's tables (``tethernet-bench report`` writes them)."""
    tables = out / "tables"
    budget = pd.read_csv(tables / "budget_table.csv")
    winners = pd.read_csv(tables / "winners.csv")
    runs = pd.read_csv(out / "runs.csv")
    config = json.loads((out / "config.json").read_text())
    versions_file = out / "versions.json"
    versions = json.loads(versions_file.read_text()) if versions_file.exists() else {}
    cfg = config.get("config", {})
    lines = [
        f"# Committed benchmark: {suite.title}",
        "",
        f"Produced by `{command}`, which runs `tethernet-bench "
        + shlex.join(run_arguments(Path(str(out)), 2, suite))
        + f"` and `tethernet-bench report {out}`. tethernet-gym "
        f"{config.get('package_version', '')}, configuration fingerprint "
        f"`{config['fingerprint'][:16]}`; every evaluation is in `evaluations.parquet`, every "
        "table and figure in `index.html` and `report.md`; `summary.csv` has one row per "
        "(problem, optimizer, batch_size, seed, budget) with `best_seen_f` (the best value the "
        "run saw) and `heldout_f` (its recommendation on the held-out set), both the value "
        "minimised.",
        "",
        f"Protocol: {len(cfg.get('optimizers', []))} optimisers, {cfg.get('seeds')} seeds, "
        f"budgets {cfg.get('budgets')}, batch tracks q = {cfg.get('batch_sizes')} (every "
        "optimiser at the same q; TPE proposes q points with the constant liar, the GP "
        "methods with their q-acquisition), held-out K = "
        f"{cfg.get('heldout', {}).get('k')} start-noise seeds (seed "
        f"{cfg.get('heldout', {}).get('seed')}) shared by every run. Tables rank the held-out "
        "score; significance is a two-sided Mann-Whitney U test per pair with Holm's "
        "correction over all pairs of a (problem, track, budget) cell.",
        "",
    ]
    for (problem, q), part in budget.groupby(["problem", "batch_size"], sort=True):
        quantity = str(part["quantity"].iloc[0])
        lines += [f"## {problem}, batch size {int(q)}: {quantity}, median [q25, q75]", ""]
        lines += [markdown_table(budget_pivot(budget, problem, int(q))), ""]
        cell = winners[(winners["problem"] == problem) & (winners["batch_size"] == q)]
        lines += [f"- {s}" for s in cell.sort_values("budget")["sentence"]]
        lines += [""]
        figure = out / "figures" / f"convergence_{problem}_q{int(q)}.png"
        if figure.exists():
            lines += [f"![convergence on {problem}](figures/{figure.name})", ""]
    seconds = runs[["eval_seconds", "optimizer_seconds", "heldout_seconds"]].sum()
    extra = runs["recommend_seconds"].sum() if "recommend_seconds" in runs else float("nan")
    times = pd.read_parquet(out / "evaluations.parquet", columns=["started_at", "finished_at"])
    first, last = (
        pd.Timestamp(times["started_at"].min()),
        pd.Timestamp(times["finished_at"].max()),
    )
    lines += [
        "## Cost",
        "",
        f"{len(runs)} runs, {int(runs['n_evals'].sum())} evaluations. Summed over the runs: "
        f"evaluations {seconds['eval_seconds'] / 60:.0f} min, the optimisers' own time "
        f"{seconds['optimizer_seconds'] / 60:.0f} min, their recommend() "
        f"{extra / 60:.0f} min, held-out scoring {seconds['heldout_seconds'] / 60:.0f} min. "
        f"From the first evaluation to the last: {(last - first).total_seconds() / 60:.0f} "
        f"min of wall time ({first:%Y-%m-%d %H:%M} to {last:%H:%M} UTC, two workers on a "
        "2-core machine shared with other work, so the times are upper bounds).",
        "",
        "Median optimiser time of a run (s), by optimiser and track:",
        "",
        markdown_table(
            runs.pivot_table(
                index="optimizer",
                columns="track_batch_size",
                values="optimizer_seconds",
                aggfunc="median",
            )
            .rename(columns=lambda q: f"q = {q}")
            .reset_index()
        ),
        "",
    ]
    machine = versions.pop("machine", None)
    if versions:
        lines += [
            "## Library versions (`versions.json`)",
            "",
            ", ".join(f"{k} {v}" for k, v in versions.items()),
            "",
        ]
    if machine:
        lines += [
            "The machine the suite finished on (a store resumed across machines may hold runs "
            "of others; `python -m studies.ask_replay --store DIR` tells which runs this "
            "machine reproduces): " + ", ".join(f"{k} `{v}`" for k, v in machine.items()) + ".",
            "",
        ]
    text = "\n".join(lines)
    write_text_atomic(out / "README.md", text)
    return text


#: What a finished store keeps in ``results/``. The rest (``segments/``, the run markers in
#: ``runs/``, the evaluation ``cache/``) is the runner's working state: ``runs.csv`` and
#: ``evaluations.parquet`` hold what the report reads, and the raw files would only bloat the
#: repository.
PUBLISHED = (
    "config.json",
    "evaluations.parquet",
    "evaluations.parquet.sha256",
    "heldout",
    "runs.csv",
    "versions.json",
)


def publish(store: Path, suite: Suite, out: Path) -> None:
    """Copy a finished run of ``suite`` made elsewhere (``--out`` on scratch space, e.g. from a
    snapshot worktree so that every run has one code hash) into ``out``, its committed folder.

    Refused (``ValueError`` naming ``--publish``, ``out`` untouched) unless the store is this
    suite's (problems, optimisers, budgets, batch tracks, seeds, held-out K), of today's problem
    configuration (a store of a recalibrated preset is another problem's record), and complete:
    a partial suite would publish a verdict on the optimisers that happened to finish. ``out``
    is replaced as a whole (its ``.gitignore`` kept): the copy is made beside it and swapped
    in.
    """
    from benchmarks.config import BenchmarkConfig  # noqa: PLC0415
    from benchmarks.report import changed_configurations  # noqa: PLC0415

    def refuse(why: str) -> ValueError:
        return ValueError(f"--publish {store}: {why}")

    try:
        config = json.loads((store / "config.json").read_text())
        runs = pd.read_csv(store / "runs.csv")
    except (OSError, ValueError) as exc:
        raise refuse(f"not a benchmark store ({exc})") from None
    cfg = config.get("config", {})
    want = {
        "problems": sorted(suite.problems),
        "optimizers": sorted(suite.optimizers),
        "budgets": list(suite.budgets),
        "batch_sizes": list(suite.batch_sizes),
        "seeds": suite.seeds,
        "heldout_k": suite.heldout_k,
    }
    have = {
        "problems": sorted(cfg.get("problem_configurations") or {}),
        "optimizers": sorted(cfg.get("optimizers") or []),
        "budgets": cfg.get("budgets"),
        "batch_sizes": cfg.get("batch_sizes"),
        "seeds": cfg.get("seeds"),
        "heldout_k": (cfg.get("heldout") or {}).get("k"),
    }
    differ = [f"{k} {have[k]} (the suite's: {want[k]})" for k in want if have[k] != want[k]]
    if differ:
        raise refuse("not a run of this suite: " + "; ".join(differ))
    changed = changed_configurations(cfg)
    if changed:
        raise refuse(
            f"the configuration of {', '.join(changed)} differs from today's (its runs are "
            "another problem's record, e.g. of a recalibrated preset)"
        )
    expected = {spec.run_id for spec in BenchmarkConfig.from_payload(cfg).runs()}
    finished = expected & set(runs["run_id"])
    if finished != expected:
        raise refuse(
            f"{len(finished)} of the suite's {len(expected)} runs finished: resume it first"
        )
    missing = [name for name in PUBLISHED if not (store / name).exists()]
    if missing:
        raise refuse(f"missing {', '.join(missing)}")
    staging = out.with_name(f".{out.name}.publishing")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    for name in PUBLISHED:
        source = store / name
        if source.is_dir():
            shutil.copytree(source, staging / name)
        else:
            shutil.copy2(source, staging / name)
    if (out / ".gitignore").exists():  # the folder's own rule, not the store's
        shutil.copy2(out / ".gitignore", staging / ".gitignore")
    retired = out.with_name(f".{out.name}.retired")
    shutil.rmtree(retired, ignore_errors=True)
    if out.exists():
        out.rename(retired)
    staging.rename(out)
    shutil.rmtree(retired, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(
        prog="python -m studies.run_committed", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--suite",
        choices=sorted(SUITES),
        default="main",
        help="main: results/benchmark; main-100: results/benchmark-100; main-100-q1: "
        "results/benchmark-100-q1; main-200: results/benchmark-200; main-200-q1: "
        "results/benchmark-200-q1; functions: "
        "results/benchmark-functions; robust: results/benchmark-robust; robust-q4: "
        "results/benchmark-robust-q4; robust-q1: results/benchmark-robust-q1",
    )
    parser.add_argument("--out", type=Path, default=None, help="default: the suite's folder")
    parser.add_argument(
        "--workers", type=positive_int, default=2, help="process pool size (default 2)"
    )
    parser.add_argument(
        "--report-only",
        action="store_true",
        help="do not run anything; rebuild the report and README.md",
    )
    parser.add_argument(
        "--publish",
        type=Path,
        default=None,
        metavar="STORE",
        help="do not run anything; copy the finished suite run in STORE (made with --out "
        "elsewhere) into the suite's folder without the runner's working files, then rebuild "
        "the report and README.md",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a rehearsal: the suite's first problem, 3 optimisers, budget 12, 2 seeds "
        "(give --out: not the committed results)",
    )
    args = parser.parse_args(argv)
    suite = SUITES[args.suite]
    out = args.out or suite.out
    if args.quick and out.resolve() in {s.out.resolve() for s in SUITES.values()}:
        parser.error("--quick needs --out elsewhere than the committed results")
    if args.publish is not None:
        if args.quick or args.report_only:
            parser.error("--publish runs nothing: not with --quick or --report-only")
        try:
            publish(args.publish, suite, out)
        except ValueError as exc:
            parser.error(str(exc))
    elif not args.report_only:
        code = cli.main(run_arguments(out, args.workers, suite, args.quick))
        if code != 0:
            return code
        write_versions(out)
    code = cli.main(["report", str(out)])
    if code != 0:
        return code
    command = "python -m studies.run_committed" + (
        f" --suite {args.suite}" if args.suite != "main" else ""
    )
    print(write_summary(out, suite, command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
