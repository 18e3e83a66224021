"""``tethernet-bench``: run a benchmark, report on it, export it (``python -m benchmarks``).

    tethernet-bench run --problems P1,P2 --optimizers O1,O2 --budgets 50,100,200 --seeds N
                        --out DIR [--workers K | --dask-scheduler ADDRESS]
                        [--batch-sizes 1,4] [--plugin MODULE ...] [--json]
    tethernet-bench report DIR [--json]
    tethernet-bench export DIR [--format coco|iohprofiler|all] [--to PATH] [--json]
    tethernet-bench repair DIR [--json]
    tethernet-bench problems [--plugin MODULE ...] [--json]

Exit status: 0 success; 2 bad usage or bad input (one line naming the field or value, no
traceback); 1 any other failure (e.g. runs that still failed after their retries: the others
are kept, rerun the command to retry them). ``--json`` prints exactly one JSON object on stdout;
progress and messages go to stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage dump) and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def _json_safe(value: Any) -> Any:
    """Non-finite floats become null, numpy scalars plain numbers: strict JSON."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        try:
            value = value.item()
        except (ValueError, AttributeError):
            return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (str, int, float, bool)):
        return value
    return str(value)


def _print_json(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(_json_safe(payload), allow_nan=False) + "\n")


def _parse_options(items: list[str] | None) -> dict[str, dict[str, Any]]:
    options: dict[str, dict[str, Any]] = {}
    for item in items or []:
        name, dot, rest = item.partition(".")
        key, eq, text = rest.partition("=")
        if not dot or not eq or not name or not key:
            raise ValueError(f"option: expected OPTIMIZER.KEY=VALUE (e.g. rbfbs.n0=20), "
                             f"got {item!r}")
        try:
            value = json.loads(text)
        except ValueError:
            value = text
        options.setdefault(name, {})[key] = value
    return options


# -- commands ---------------------------------------------------------------------------------
def _cmd_run(args: argparse.Namespace) -> int:
    from benchmarks import analysis, report
    from benchmarks.runner import BenchmarkConfig, check_out, run_benchmark

    check_out(args.out)
    config = BenchmarkConfig.create(
        problems=args.problems, optimizers=args.optimizers, budgets=args.budgets,
        seeds=args.seeds, master_seed=args.master_seed, batch_size=args.batch_size,
        batch_sizes=args.batch_sizes, options=_parse_options(args.option),
        heldout_k=args.heldout_k, plugins=args.plugin or ())
    outcome = run_benchmark(config, args.out, workers=args.workers,
                            dask_scheduler=args.dask_scheduler, retries=args.retries,
                            progress=not args.no_progress)
    table = analysis.budget_table(outcome.summary) if len(outcome.summary) else None
    files = {"evaluations": str(outcome.out / "evaluations.parquet"),
             "summary": str(outcome.out / "summary.csv"), "runs": str(outcome.out / "runs.csv"),
             "config": str(outcome.out / "config.json")}
    if args.json:
        _print_json({
            "out": str(outcome.out), "fingerprint": outcome.fingerprint,
            "runs_total": outcome.runs_total, "runs_skipped": outcome.runs_skipped,
            "runs_done": outcome.runs_done, "runs_failed": len(outcome.failures),
            "failures": outcome.failures, "evaluations": outcome.evaluations,
            "cache_hits": outcome.cache_hits, "wall_seconds": round(outcome.wall_seconds, 3),
            "files": files, "notes": outcome.notes,
            "budget_table": table.to_dict("records") if table is not None else [],
        })
    else:
        if table is not None:
            sys.stdout.write(report.budget_text(table))
        sys.stdout.write(
            f"\n{outcome.runs_done} runs done, {outcome.runs_skipped} already finished, "
            f"{len(outcome.failures)} failed; {outcome.evaluations} evaluations stored "
            f"({outcome.cache_hits} from the cache) in {outcome.out} "
            f"[{outcome.wall_seconds:.1f} s]\nsummary: {files['summary']}\n"
            f"next: tethernet-bench report {outcome.out}\n")
    if outcome.failures:
        print(f"tethernet-bench run: {len(outcome.failures)} runs failed after their retries "
              f"({', '.join(sorted(outcome.failures)[:3])}"
              f"{', ...' if len(outcome.failures) > 3 else ''}); the other runs are stored; "
              "rerun the same command to retry them", file=sys.stderr)
        return EXIT_FAILURE
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    from benchmarks import report

    facts = report.write_report(args.dir, alpha=args.alpha, baseline=args.baseline,
                                figures=not args.no_figures)
    if args.exports:
        from benchmarks import exports

        facts["exports"] = exports.export(args.dir)
    if args.json:
        facts.pop("text")
        _print_json(facts)
        return EXIT_OK
    sys.stdout.write(facts["text"])
    sys.stdout.write("\n" + "\n".join(facts["verdicts"]) + "\n")
    for warning in facts["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    figures = [f for f in facts["files"] if f.endswith(".png")]
    sys.stdout.write(f"\nwrote {len(facts['files'])} files into {facts['out']}: "
                     f"index.html, report.md, tables/, "
                     f"{len(figures)} figures in figures/\n")
    return EXIT_OK


def _cmd_export(args: argparse.Namespace) -> int:
    from benchmarks import exports

    result = exports.export(args.dir, args.format, args.to)
    if args.json:
        _print_json(result)
    else:
        for name, folder in result["folders"].items():
            print(f"{name}: {folder}")
        print(f"{result['files']} files written")
    return EXIT_OK


def _cmd_repair(args: argparse.Namespace) -> int:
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
        _print_json({"out": str(path), "repaired": done is not None, "message": message,
                     "evaluations": rows})
    else:
        print(f"{message}; {rows} evaluations")
    return EXIT_OK


def _cmd_problems(args: argparse.Namespace) -> int:
    import optimizers
    from benchmarks import plugins
    from benchmarks.functions import FUNCTIONS, MAX_DIM
    from benchmarks.problems import listing

    plugins.load(args.plugin or ())
    problems = listing()
    payload = {"problems": problems,
               "test_functions": [f"{f}-dD" for f in FUNCTIONS]
               + [f"noisy-{f}-dD" for f in FUNCTIONS],
               "max_dim": MAX_DIM, "optimizers": list(optimizers.available())}
    if args.json:
        _print_json(payload)
        return EXIT_OK
    width = max(len(p["name"]) for p in problems)
    print(f"{'name':<{width}}  {'dim':>4}  cost of one evaluation; held-out score")
    for p in problems:
        print(f"{p['name']:<{width}}  {p['dim']:>4}  {p['cost']}; {p['heldout']}")
    print(f"\ntest functions, any dimension d from 1 to {MAX_DIM} (e.g. ellipsoid-10d): "
          + ", ".join(payload["test_functions"]))
    print("TetherNet instances: FAMILY-PRESET-iN (e.g. tethernet-v0-i3: a launch drawn from "
          "seed 3)")
    print("optimizers: " + ", ".join(payload["optimizers"]))
    return EXIT_OK


# -- parser ----------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="tethernet-bench", description=(
        "Benchmark optimisers on TetherNet-v0 and test functions: every evaluation stored, "
        "resumable, in parallel or on a Dask cluster; reports with the statistics of "
        "COCO, IOHprofiler and Bayesmark."))
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    run = sub.add_parser("run", help="run (or resume) a benchmark", description=(
        "One run per (problem, optimizer, seed) at the largest budget; smaller budgets are read "
        "off its best-so-far curve. Rerunning the same command resumes: finished runs are "
        "skipped, unfinished ones restart and reuse their stored evaluations."))
    run.add_argument("--problems", required=True,
                     help="comma-separated: tethernet-v0, tethernet-PRESET, NAME-dD "
                          "(ellipsoid, rosenbrock, ackley, griewank, rastrigin, sphere)")
    run.add_argument("--optimizers", required=True,
                     help="comma-separated optimizer names (tethernet-bench problems lists them)")
    run.add_argument("--budgets", required=True,
                     help="comma-separated evaluation budgets, increasing, e.g. 50,100,200")
    run.add_argument("--seeds", type=int, default=10, help="seeds per optimizer (default 10)")
    run.add_argument("--out", required=True,
                     help="benchmark directory (created if missing; an existing benchmark "
                          "there is resumed or extended)")
    run.add_argument("--master-seed", type=int, default=0,
                     help="the one seed all run seeds derive from (default 0)")
    batch = run.add_mutually_exclusive_group()
    batch.add_argument("--batch-size", type=int, default=None,
                       help="points per ask for every optimizer (default: each optimizer's own)")
    batch.add_argument("--batch-sizes", default=None, metavar="Q1,Q2",
                       help="batch tracks: every optimizer runs at each q (e.g. 1,4; 0 = each "
                            "optimizer's own); results are keyed by batch_size")
    run.add_argument("--plugin", action="append", metavar="MODULE",
                     help="module that registers optimizers/problems, imported here and in "
                          "every worker (repeatable)")
    run.add_argument("--heldout-k", type=int, default=32, metavar="K",
                     help="held-out scenarios scoring each recommendation (default 32)")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=1,
                       help="local processes running runs in parallel (default 1: here)")
    where.add_argument("--dask-scheduler", default=None, metavar="ADDRESS",
                       help="run on a Dask cluster (e.g. tcp://host:8786); DIR must be on a "
                            "filesystem the workers share")
    run.add_argument("--option", action="append", metavar="OPTIMIZER.KEY=VALUE",
                     help="optimizer constructor option, repeatable (e.g. rbfbs.n0=20)")
    run.add_argument("--retries", type=int, default=3,
                     help="retries of a run that fails or whose worker dies (default 3)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    run.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    run.set_defaults(func=_cmd_run)

    rep = sub.add_parser("report", help="tables, figures and DIR/index.html", description=(
        "Median and IQR of the held-out score per budget and batch track, fixed-target tables "
        "and ECDFs, normalised scores, pairwise Mann-Whitney U with Holm correction, A12 and "
        "the difference detectable at 80 % power, convergence plots, data profiles; written "
        "into DIR (tables/, figures/, report.md, index.html)."))
    rep.add_argument("dir", metavar="DIR", help="benchmark directory")
    rep.add_argument("--alpha", type=float, default=0.05,
                     help="significance level of the tests (default 0.05)")
    rep.add_argument("--baseline", default="random",
                     help="optimizer the normalised score is relative to (default random)")
    rep.add_argument("--no-figures", action="store_true", help="tables only")
    rep.add_argument("--exports", action="store_true",
                     help="also write the COCO and IOHprofiler exports (DIR/exports)")
    rep.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    rep.set_defaults(func=_cmd_report)

    exp = sub.add_parser("export", help="write COCO / IOHprofiler analyser files",
                         description="Export every evaluation to the formats read by COCO's "
                                     "cocopp and by IOHanalyzer.")
    exp.add_argument("dir", metavar="DIR", help="benchmark directory")
    exp.add_argument("--format", default="all", help="coco, iohprofiler or all (default)")
    exp.add_argument("--to", default=None, help="destination (default DIR/exports)")
    exp.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    exp.set_defaults(func=_cmd_export)

    fix = sub.add_parser("repair", help="rebuild a damaged evaluations.parquet from the "
                                        "run journals")
    fix.add_argument("dir", metavar="DIR", help="benchmark directory")
    fix.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    fix.set_defaults(func=_cmd_repair)

    prob = sub.add_parser("problems", help="list problems (dimension, cost of one "
                                           "evaluation, held-out score) and optimizers")
    prob.add_argument("--plugin", action="append", metavar="MODULE",
                      help="also list what MODULE registers (repeatable)")
    prob.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    prob.set_defaults(func=_cmd_problems)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = f"tethernet-bench {args.command}"
    try:
        return args.func(args)
    except ValueError as exc:
        message = " ".join(str(exc).split())
        print(f"{prog}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; what was stored is kept, rerun the same command to "
              "resume", file=sys.stderr)
        return 130
    except Exception as exc:  # noqa: BLE001 - one line, not a traceback, for users
        text = " ".join(str(exc).split())
        print(f"{prog}: failed: {type(exc).__name__}: {text}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    raise SystemExit(main())
