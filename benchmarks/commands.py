"""The ``tethernet-bench`` subcommands: each takes the parsed arguments, prints, returns the
exit status (``benchmarks.cli`` parses and maps errors to exit codes)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from tethernet_gym.cli._common import EXIT_FAILURE, EXIT_OK, print_json


def _parse_options(items: list[str] | None) -> dict[str, dict[str, Any]]:
    options: dict[str, dict[str, Any]] = {}
    for item in items or []:
        name, dot, rest = item.partition(".")
        key, eq, text = rest.partition("=")
        if not dot or not eq or not name or not key:
            raise ValueError(
                f"option: expected OPTIMIZER.KEY=VALUE (e.g. rbfbs.n0=20), got {item!r}"
            )
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        options.setdefault(name, {})[key] = value
    return options


def run(args: argparse.Namespace) -> int:
    from benchmarks import analysis, report
    from benchmarks.runner import BenchmarkConfig, check_out, run_benchmark

    check_out(args.out)
    config = BenchmarkConfig.create(
        problems=args.problems,
        optimizers=args.optimizers,
        budgets=args.budgets,
        seeds=args.seeds,
        master_seed=args.master_seed,
        batch_size=args.batch_size,
        batch_sizes=args.batch_sizes,
        options=_parse_options(args.option),
        heldout_k=args.heldout_k,
        plugins=args.plugin or (),
    )
    outcome = run_benchmark(
        config,
        args.out,
        workers=args.workers,
        dask_scheduler=args.dask_scheduler,
        retries=args.retries,
        progress=not args.no_progress,
    )
    table = analysis.budget_table(outcome.summary) if len(outcome.summary) else None
    files = {
        "evaluations": str(outcome.out / "evaluations.parquet"),
        "summary": str(outcome.out / "summary.csv"),
        "runs": str(outcome.out / "runs.csv"),
        "config": str(outcome.out / "config.json"),
    }
    if args.json:
        print_json(
            {
                "out": str(outcome.out),
                "fingerprint": outcome.fingerprint,
                "runs_total": outcome.runs_total,
                "runs_skipped": outcome.runs_skipped,
                "runs_done": outcome.runs_done,
                "runs_failed": len(outcome.failures),
                "failures": outcome.failures,
                "evaluations": outcome.evaluations,
                "cache_hits": outcome.cache_hits,
                "wall_seconds": round(outcome.wall_seconds, 3),
                "files": files,
                "notes": outcome.notes,
                "budget_table": table.to_dict("records") if table is not None else [],
            }
        )
    else:
        if table is not None:
            sys.stdout.write(report.budget_text(table))
        sys.stdout.write(
            f"\n{outcome.runs_done} runs done, {outcome.runs_skipped} already finished, "
            f"{len(outcome.failures)} failed; {outcome.evaluations} evaluations stored "
            f"({outcome.cache_hits} from the cache) in {outcome.out} "
            f"[{outcome.wall_seconds:.1f} s]\nsummary: {files['summary']}\n"
            f"next: tethernet-bench report {outcome.out}\n"
        )
    if outcome.failures:
        print(
            f"tethernet-bench run: {len(outcome.failures)} runs failed after their retries "
            f"({', '.join(sorted(outcome.failures)[:3])}"
            f"{', ...' if len(outcome.failures) > 3 else ''}); the other runs are stored; "
            "rerun the same command to retry them",
            file=sys.stderr,
        )
        return EXIT_FAILURE
    return EXIT_OK


def report(args: argparse.Namespace) -> int:
    from benchmarks import report

    facts = report.write_report(
        args.dir, alpha=args.alpha, baseline=args.baseline, figures=not args.no_figures
    )
    if args.exports:
        from benchmarks import exports

        facts["exports"] = exports.export(args.dir)
    if args.json:
        facts.pop("text")
        print_json(facts)
        return EXIT_OK
    sys.stdout.write(facts["text"])
    sys.stdout.write("\n" + "\n".join(facts["verdicts"]) + "\n")
    for warning in facts["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    figures = [f for f in facts["files"] if f.endswith(".png")]
    sys.stdout.write(
        f"\nwrote {len(facts['files'])} files into {facts['out']}: "
        f"index.html, report.md, tables/, "
        f"{len(figures)} figures in figures/\n"
    )
    return EXIT_OK


def export(args: argparse.Namespace) -> int:
    from benchmarks import exports

    result = exports.export(args.dir, args.format, args.to)
    if args.json:
        print_json(result)
    else:
        for name, folder in result["folders"].items():
            print(f"{name}: {folder}")
        print(f"{result['files']} files written")
    return EXIT_OK


def repair(args: argparse.Namespace) -> int:
    from benchmarks.runner import check_out
    from benchmarks.store import Store

    path = check_out(args.dir)
    store = Store(path)
    if store.read_config() is None:
        raise ValueError(f"dir: {path} holds no benchmark (no config.json)")
    with store.lock():
        done = store.repair()
        store.consolidate()
        rows = len(store.evaluations())
    message = done or f"{store.parquet_path}: sound, nothing to repair"
    if args.json:
        print_json(
            {
                "out": str(path),
                "repaired": done is not None,
                "message": message,
                "evaluations": rows,
            }
        )
    else:
        print(f"{message}; {rows} evaluations")
    return EXIT_OK


def _seconds_per_evaluation(name: str) -> float:
    """Wall time of one evaluation of ``name`` at a random point, after the warm-up call that
    compiles the kernels (median of three)."""
    import time

    import numpy as np

    from benchmarks.execute import warm_up
    from benchmarks.problems import get_spec

    spec = get_spec(name)
    problem = spec.build()
    warm_up(spec.key, problem)
    rng = np.random.default_rng(0)
    times = []
    for _ in range(3):
        x = problem.lower + rng.random(problem.dim) * (problem.upper - problem.lower)
        tic = time.perf_counter()
        problem(x[None, :])
        times.append(time.perf_counter() - tic)
    return float(np.median(times))


def problems(args: argparse.Namespace) -> int:
    import optimizers
    from benchmarks import plugins
    from benchmarks.functions import FUNCTIONS, MAX_DIM
    from benchmarks.problems import listing

    plugins.load(args.plugin or ())
    problems = listing()
    if args.measure:
        for entry in problems:
            try:
                entry["seconds"] = _seconds_per_evaluation(entry["name"])
            except ValueError as exc:  # a problem that refuses to build is listed, not fatal
                entry["refused"] = str(exc)
    payload: dict[str, Any] = {
        "problems": problems,
        "test_functions": [f"{f}-dD" for f in FUNCTIONS] + [f"noisy-{f}-dD" for f in FUNCTIONS],
        "max_dim": MAX_DIM,
        "optimizers": list(optimizers.available()),
    }
    if args.json:
        print_json(payload)
        return EXIT_OK
    width = max(len(p["name"]) for p in problems)
    print(f"{'name':<{width}}  {'dim':>4}  cost of one evaluation; held-out score")
    for p in problems:
        cost = f"{p['cost']}, {p['seconds']:.3g} s" if "seconds" in p else p["cost"]
        if "refused" in p:
            cost = f"{p['cost']}, refused: {p['refused']}"
        print(f"{p['name']:<{width}}  {p['dim']:>4}  {cost}; {p['heldout']}")
    print(
        f"\ntest functions, any dimension d from 1 to {MAX_DIM} (e.g. ellipsoid-10d): "
        + ", ".join(payload["test_functions"])
    )
    print(
        "TetherNet instances: FAMILY-PRESET-iN (e.g. tethernet-v0-i3: a launch drawn from seed 3)"
    )
    print("optimizers: " + ", ".join(payload["optimizers"]))
    return EXIT_OK
