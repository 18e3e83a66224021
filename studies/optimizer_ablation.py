"""Ablations of the optimisers: variants run on noisy test functions and on TetherNet, each
judged by the *noise-free* value of what it recommends (``recommend()``), never by the luckiest
observation.

Problems (strings):

- ``NAME-dD``: a test function of ``benchmarks.functions``, noiseless;
- ``NAME-dD~S``: the same plus Gaussian noise of standard deviation ``S`` times the standard
  deviation of the function over the box (estimated once on 4096 Sobol points), drawn
  afresh at every evaluation from the run's seed; scored by the noise-free value;
- ``tethernet-v0``: the design problem (-de, start noise seed 0), scored by the mean -de of the
  recommendation over ``HELDOUT`` start-noise seeds 1..K that the optimiser never sees.

A study is a list of variants ``(label, optimizer, options)``; every variant runs every
problem for every seed, at one batch size, and its recommendation is scored at each budget
checkpoint. The result is a JSON of every run and a Markdown table (median and IQR of the
score per problem, variant and budget), written atomically to ``--out``.

    python -m studies.optimizer_ablation --study rbfbs-form --seeds 5 --out results/ablations

Studies: see ``STUDIES``. Common random numbers: seed s of every variant sees the same noise
stream (the noise generator is seeded from the problem and the seed, not from the variant).
"""

from __future__ import annotations

import json
import re
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc, wilcoxon

import optimizers
import tethernet_gym
from benchmarks.functions import get_function
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_text_atomic

HELDOUT = 8
_NOISY = re.compile(r"^([a-z]+-\d+d)~([0-9.]+)$")
Variant = tuple[str, str, dict[str, Any]]


class NoisyObjective:
    """``f(X) + sd * N(0, 1)``, the noise drawn from its own seeded generator, call by call."""

    def __init__(self, fun: Any, sd: float, seed: int) -> None:
        self.fun, self.sd = fun, float(sd)
        self.rng = np.random.default_rng(np.random.SeedSequence([7919, seed]))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        v = np.asarray(self.fun(X), dtype=float)
        return v + self.sd * self.rng.standard_normal(v.shape)


def box_sd(fun: Any) -> float:
    """The standard deviation of ``fun`` over its box (4096 scrambled Sobol points, seed 0)."""
    U = qmc.Sobol(fun.dim, rng=np.random.default_rng(0)).random(4096)
    return float(np.std(fun(fun.lower + U * (fun.upper - fun.lower))))


class TetherNetHeldout:
    """-de of ``tethernet-v0`` (start noise seed 0) and its held-out score over seeds 1..K."""

    def __init__(self, k: int = HELDOUT) -> None:
        self.k = k
        self.bounds = tethernet_gym.design_bounds()

    def __call__(self, X: np.ndarray) -> np.ndarray:
        runs = tethernet_gym.simulate_batch(np.asarray(X, dtype=float))
        return np.array([-float(r.metrics["de"]) for r in runs])

    def score(self, x: np.ndarray) -> float:
        x = np.asarray(x, dtype=float)
        runs = [tethernet_gym.simulate(x, seed=s + 1) for s in range(self.k)]
        return float(-np.mean([r.metrics["de"] for r in runs]))


def make_problem(spec: str, seed: int) -> tuple[Any, tuple[np.ndarray, np.ndarray], Any]:
    """``(objective, bounds, score)`` for a problem string (see the module docstring)."""
    if spec == "tethernet-v0":
        tn = TetherNetHeldout()
        return tn, tn.bounds, tn.score
    m = _NOISY.match(spec)
    fun = get_function(m.group(1) if m else spec)
    # the benchmark's own noisy track (noisy-NAME-dD) is scored on its noise-free function
    clean = get_function(spec.removeprefix("noisy-")) if m is None else fun

    def score(x: np.ndarray) -> float:
        return float(clean(x)[0])

    if m is None:
        return fun, fun.bounds, score
    return NoisyObjective(fun, float(m.group(2)) * box_sd(fun), seed), fun.bounds, score


def run_one(
    spec: str, variant: Variant, seed: int, budgets: Sequence[int], batch_size: int
) -> dict[str, Any]:
    """One run of ``variant`` on ``spec``: its recommendation scored at every budget."""
    label, name, options = variant
    objective, bounds, score = make_problem(spec, seed)
    budgets = sorted(budgets)
    opt = optimizers.get(
        name, bounds=bounds, seed=seed, batch_size=batch_size, budget=budgets[-1], **options
    )
    scores, seen, opt_seconds = {}, {}, 0.0
    n = 0
    for b in budgets:
        while n < b:
            t0 = time.perf_counter()
            X = opt.ask()[: b - n]
            opt_seconds += time.perf_counter() - t0
            y = objective(X)
            t0 = time.perf_counter()
            opt.tell(X, y)
            opt_seconds += time.perf_counter() - t0
            n += len(X)
        t0 = time.perf_counter()
        rec = opt.recommend()
        opt_seconds += time.perf_counter() - t0
        scores[b] = score(rec.x) if np.all(np.isfinite(rec.x)) else float("inf")
        seen[b] = score(opt.best_seen().x)
    return {
        "problem": spec,
        "variant": label,
        "optimizer": name,
        "options": options,
        "seed": seed,
        "batch_size": batch_size,
        "scores": scores,
        "best_seen": seen,
        "optimizer_seconds": opt_seconds,
    }


def summarise(runs: list[dict[str, Any]], budgets: Sequence[int]) -> str:
    """Markdown: per problem and budget, median [IQR] of the recommendation's score."""
    problems = list(dict.fromkeys(r["problem"] for r in runs))
    variants = list(dict.fromkeys(r["variant"] for r in runs))
    lines = []
    for p in problems:
        lines.append(
            f"\n**{p}** (score of `recommend()`, median [IQR] over seeds; lower is better)\n"
        )
        lines.append("| variant | " + " | ".join(f"{b} evals" for b in budgets) + " | opt s/run |")
        lines.append("|---|" + "---|" * (len(budgets) + 1))
        for v in variants:
            rs = [r for r in runs if r["problem"] == p and r["variant"] == v]
            if not rs:
                continue
            cells = []
            for b in budgets:
                s = np.array([r["scores"][b] for r in rs])
                q1, med, q3 = np.percentile(s, [25, 50, 75])
                cells.append(f"{med:.4g} [{q1:.3g}, {q3:.3g}]")
            secs = np.median([r["optimizer_seconds"] for r in rs])
            lines.append(f"| {v} | " + " | ".join(cells) + f" | {secs:.1f} |")
        lines.extend(paired_lines([r for r in runs if r["problem"] == p], variants, budgets))
    return "\n".join(lines) + "\n"


def paired_lines(
    runs: list[dict[str, Any]], variants: list[str], budgets: Sequence[int]
) -> list[str]:
    """Markdown rows: each variant against the first on the seeds both ran (the same seed is
    the same initial design and the same noise draws, so the pairs share their luck): median
    of the per-seed differences, how many seeds it won and lost, and the two-sided Wilcoxon
    signed-rank p (None below 6 pairs or when every difference is zero)."""
    if len(variants) < 2:
        return []
    base = {r["seed"]: r for r in runs if r["variant"] == variants[0]}
    lines = [
        f"\nPaired by seed against `{variants[0]}` (difference = variant - it; lower is better):\n",
        "| variant | " + " | ".join(f"{b} evals: median diff, won/lost, p" for b in budgets) + " |",
        "|---|" + "---|" * len(budgets),
    ]
    for v in variants[1:]:
        pairs = [(r, base[r["seed"]]) for r in runs if r["variant"] == v and r["seed"] in base]
        if not pairs:
            continue
        cells = []
        for b in budgets:
            d = np.array([r["scores"][b] - q["scores"][b] for r, q in pairs])
            p_value = f"{wilcoxon(d).pvalue:.3g}" if len(d) >= 6 and np.any(d != 0.0) else "None"
            won, lost = int(np.sum(d < 0)), int(np.sum(d > 0))
            cells.append(f"{np.median(d):+.4g}, {won}/{lost} of {len(d)}, {p_value}")
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return lines


#: name -> (problems, variants, budgets)
STUDIES: dict[str, tuple[list[str], list[Variant], list[int]]] = {
    "rbfbs-form": (
        ["ellipsoid-5d", "ackley-5d", "rosenbrock-5d", "ellipsoid-5d~0.02", "tethernet-v0"],
        [
            ("paper form, unit c", "rbfbs", {}),
            ("constant form, unit c", "rbfbs", {"rbf_form": "constant"}),
            ("paper form, raw c", "rbfbs", {"c_scale": "raw"}),
        ],
        [50, 100],
    ),
    "plus-design": (
        ["ellipsoid-5d~0.02", "ackley-5d~0.02", "rosenbrock-5d~0.02", "ellipsoid-5d"],
        [
            ("default", "rbfbs-plus", {}),
            ("warp none", "rbfbs-plus", {"warp": "none"}),
            ("warp rank", "rbfbs-plus", {"warp": "rank"}),
            ("warp yeojohnson", "rbfbs-plus", {"warp": "yeojohnson"}),
            ("no trust region", "rbfbs-plus", {"trust_region": False}),
            ("length_max 0.4", "rbfbs-plus", {"length_max": 0.4}),
            ("best-seen output", "rbfbs-plus", {"recommend": "best_seen"}),
            # the sixth session: a region abandoned while the noise is as large as the
            # spread of the predictions, and the GP's warp chosen by leave-one-out likelihood
            ("noise 1", "rbfbs-plus", {"noise_threshold": 1.0}),
            ("noise 1 widen", "rbfbs-plus", {"noise_threshold": 1.0, "noise_region": "widen"}),
            ("noise 1 hold", "rbfbs-plus", {"noise_threshold": 1.0, "noise_region": "hold"}),
            ("noise 0.5", "rbfbs-plus", {"noise_threshold": 0.5}),
            ("warp auto", "rbfbs-plus", {"warp": "auto"}),
            ("warp noise", "rbfbs-plus", {"warp": "noise"}),
            ("warp noise, noise 1", "rbfbs-plus", {"warp": "noise", "noise_threshold": 1.0}),
            ("surrogate noise", "rbfbs-plus", {"surrogate": "noise"}),
            (
                "surrogate noise, noise 1",
                "rbfbs-plus",
                {"surrogate": "noise", "noise_threshold": 1.0},
            ),
            ("noise 1, warp auto", "rbfbs-plus", {"noise_threshold": 1.0, "warp": "auto"}),
            ("rbfbs", "rbfbs", {}),
        ],
        [40, 80],
    ),
    "plus-peers": (
        [
            "ellipsoid-5d~0.02",
            "ackley-5d~0.02",
            "rosenbrock-5d~0.02",
            "ellipsoid-10d",
            "tethernet-v0",
        ],
        [
            ("rbfbs-plus", "rbfbs-plus", {}),
            ("rbfbs", "rbfbs", {}),
            ("optuna-tpe", "optuna-tpe", {}),
            ("cmaes", "cmaes", {}),
            ("nsga2", "nsga2", {}),
            ("random", "random", {}),
            ("pysot-dycors", "pysot-dycors", {}),
            ("turbo", "turbo", {}),
            ("botorch-qlognei", "botorch-qlognei", {}),
        ],
        [40, 80],
    ),
}


def run_study(
    problems: Sequence[str],
    variants: Sequence[Variant],
    budgets: Sequence[int],
    seeds: Sequence[int],
    batch_size: int,
    progress: bool = True,
    done: Sequence[dict] = (),
    save: Callable[[list[dict]], None] | None = None,
) -> list[dict]:
    """Every (problem, variant, seed) run; those in ``done`` (same options, budgets and batch
    size) are kept, not rerun, and ``save`` gets the list after each new run (resumable)."""
    finished = {_run_key(r): r for r in done}
    runs = []
    for p in problems:
        for v in variants:
            for s in seeds:
                key = _key(p, v[0], v[1], v[2], s, batch_size, budgets)
                if key in finished:
                    runs.append(finished[key])
                    continue
                t0 = time.perf_counter()
                try:
                    runs.append(run_one(p, v, s, budgets, batch_size))
                except ValueError as exc:  # an optimiser refusing the settings: say so, go on
                    print(f"{p} | {v[0]} | seed {s}: not run: {exc}", file=sys.stderr)
                    continue
                if save is not None:
                    save(runs)
                if progress:
                    print(
                        f"{p} | {v[0]} | seed {s}: {runs[-1]['scores']} "
                        f"({time.perf_counter() - t0:.1f} s)",
                        file=sys.stderr,
                        flush=True,
                    )
    return runs


def _key(
    problem: str,
    label: str,
    name: str,
    options: dict,
    seed: int,
    batch_size: int,
    budgets: Sequence[int],
) -> tuple:
    """What makes two runs the same run."""
    opts = json.dumps(options, sort_keys=True)
    return (problem, label, name, opts, seed, batch_size, tuple(sorted(budgets)))


def _run_key(r: dict[str, Any]) -> tuple:
    return _key(
        r["problem"],
        r["variant"],
        r["optimizer"],
        r["options"],
        r["seed"],
        r["batch_size"],
        r["scores"],
    )


def load_runs(path: Path) -> list[dict[str, Any]]:
    """The runs of an earlier invocation's JSON (budgets back to int keys); [] if none."""
    if not path.exists():
        return []
    runs = json.loads(path.read_text())
    for r in runs:
        r["scores"] = {int(k): v for k, v in r["scores"].items()}
        r["best_seen"] = {int(k): v for k, v in r["best_seen"].items()}
    return runs


def main(argv: Sequence[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--study", required=True, choices=sorted(STUDIES))
    ap.add_argument("--seeds", type=positive_int, default=5)
    ap.add_argument(
        "--first-seed", type=int, default=0, help="seeds first..first+N-1 (to extend a run)"
    )
    ap.add_argument("--batch-size", type=positive_int, default=3)
    ap.add_argument("--problems", nargs="*", help="override the study's problems")
    ap.add_argument("--variants", nargs="*", help="run only these variants (labels)")
    ap.add_argument(
        "--budgets",
        nargs="*",
        type=positive_int,
        help="override the study's budgets (checkpoints of one run, the last its budget)",
    )
    ap.add_argument("--out", type=Path, default=Path("results/optimizers/ablations"))
    ap.add_argument("--tag", default="", help="suffix of the output files")
    args = ap.parse_args(argv)
    problems, variants, budgets = STUDIES[args.study]
    problems = args.problems or problems
    budgets = sorted(args.budgets) if args.budgets else budgets
    if args.variants:
        variants = [v for v in variants if v[0] in args.variants]
    if args.first_seed < 0:
        ap.error(f"--first-seed: expected a non-negative integer, got {args.first_seed}")
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    json_path = args.out / f"{args.study}{args.tag}.json"
    previous = load_runs(json_path)

    def save(runs: list[dict]) -> None:
        # the file keeps every earlier run, also those this invocation did not ask for (other
        # seeds of the same tag): a run once finished is never lost by a later invocation
        mine = {_run_key(r) for r in runs}
        kept = [r for r in previous if _run_key(r) not in mine]
        write_text_atomic(json_path, json.dumps(runs + kept, indent=1, default=float))

    # an interrupted invocation's finished runs are kept (same arguments: same file)
    runs = run_study(problems, variants, budgets, seeds, args.batch_size, done=previous, save=save)
    given = "".join(
        [
            f" --first-seed {args.first_seed}" if args.first_seed else "",
            f" --problems {' '.join(args.problems)}" if args.problems else "",
            " --variants " + " ".join(f"'{v}'" for v in args.variants) if args.variants else "",
            f" --budgets {' '.join(map(str, budgets))}" if args.budgets else "",
            f" --tag={args.tag}" if args.tag else "",
        ]
    )
    header = (
        f"# Ablation `{args.study}`\n\n`python -m studies.optimizer_ablation --study "
        f"{args.study} --seeds {args.seeds} --batch-size {args.batch_size}{given}`\n"
    )
    write_text_atomic(args.out / f"{args.study}{args.tag}.md", header + summarise(runs, budgets))
    save(runs)
    print(summarise(runs, budgets))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
