"""Recommendation rules replayed on a committed benchmark's runs, scored on fresh launches.

    python -m studies.recommendation_check [--store results/benchmark-robust-q4]
        [--optimizers rbfbs-plus,botorch-qlognei,pysot-dycors,random] [--rules ...]
        [--validation-k 32] [--validation-seed 31013] [--out results/optimizers/recommendation]

A run's score is the held-out value of what it recommends; the search that produced its
evaluations and the rule that picks the recommendation from them are two things. This study
keeps each stored run's evaluations (``evaluations.parquet``, the full budget; a store of one
batch track, and of one problem: ``--problem`` names it when the store holds several) and
applies every rule of ``--rules`` to them:

- ``stored``: the run's own recommendation (``summary.csv``);
- ``best_seen``: the evaluated point of the best observed value;
- ``mean``: rbfbs-plus's rule, the evaluated point of the best surrogate value (its default
  surrogate, ``fit_surrogate(..., "yeojohnson", "auto")``, refitted from its default starts,
  so for rbfbs-plus's own runs it can differ from ``stored``, which was warm-started);
- ``mean+sd``: the evaluated point of the best pessimistic value, posterior mean plus one
  latent standard deviation (warped units; the multiquadric has no sd and falls back to
  ``mean``): a point the model is sure of beats a lucky one it is not;
- ``gp_mean``, ``gp_mean+sd``: the same with the nugget GP forced (``surrogate="gp"``). On
  ``tethernetrobust`` the objective is deterministic (8 launches shared by every design), so
  cross-validation picks the interpolating multiquadric and ``mean`` is ``best_seen``; the
  GP's nugget treats the chaotic roughness between designs as noise instead.

Each recommended point is scored on ``--validation-k`` scenarios drawn from
``--validation-seed``, which must be neither the store's held-out seed nor an instance's
(it is above ``benchmarks.tethernet_problems.MAX_INSTANCE``): a rule chosen on this score is
not chosen on the benchmark's own. Reported per optimiser and rule: median and mean of the
validation value (de, m, for TetherNet), and against ``stored`` the median paired
difference, wins and losses over the seeds and the Wilcoxon signed-rank p. Writes
``recommendation.json`` and ``recommendation.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import wilcoxon

from benchmarks.growth import changed_problems
from benchmarks.problems import describe, get_spec
from benchmarks.tethernet_problems import MAX_INSTANCE
from optimizers.gp_nugget import NuggetGP
from optimizers.rbfbs_plus_surrogate import fit_surrogate
from tethernet_gym.cli._common import ArgumentParser, output_dir, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic

RULES = ("stored", "best_seen", "mean", "mean+sd", "gp_mean", "gp_mean+sd")
STORE_FILES = ("config.json", "evaluations.parquet", "summary.csv")


def store_dir(text: str) -> Path:
    """A finished benchmark store: a folder with its config, evaluations and summary."""
    path = Path(text)
    if not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a directory")
    missing = [name for name in STORE_FILES if not (path / name).is_file()]
    if missing:
        raise argparse.ArgumentTypeError(f"{text!r} has no {', '.join(missing)}")
    return path


def pick(rule: str, X: np.ndarray, f: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> int:
    """Index into ``X`` of the point ``rule`` recommends (values ``f`` minimised, finite)."""
    if rule == "best_seen":
        return int(np.argmin(f))
    U = (X - lower) / (upper - lower)
    model, _, _ = fit_surrogate(U, f, "yeojohnson", "gp" if rule.startswith("gp_") else "auto")
    if rule.endswith("mean+sd") and isinstance(model, NuggetGP):
        mu, sd = model.predict(U, return_std=True)
        return int(np.argmin(mu + sd))
    return int(np.argmin(model.predict(U)))


def replay(
    store: Path,
    names: list[str],
    rules: list[str],
    k: int,
    seed: int,
    problem: str | None = None,
) -> dict:
    config = json.loads((store / "config.json").read_text())["config"]
    if seed == int(config["heldout"]["seed"]) or seed <= MAX_INSTANCE:
        raise ValueError(
            f"--validation-seed: {seed} is the store's held-out seed or an instance's "
            f"(<= {MAX_INSTANCE}); pick another above {MAX_INSTANCE}"
        )
    evals = pd.read_parquet(store / "evaluations.parquet")
    summary = pd.read_csv(store / "summary.csv")
    missing = sorted(set(names) - set(evals["optimizer"]))
    if missing:
        raise ValueError(f"--optimizers: {', '.join(missing)} not in {store}")
    problems = sorted(set(evals["problem"]))
    if problem is None and len(problems) > 1:
        raise ValueError(f"--problem: {store} holds {', '.join(problems)}; name the one to replay")
    if problem is not None and problem not in problems:
        raise ValueError(f"--problem: {problem!r} not in {store} ({', '.join(problems)})")
    problem = problem or problems[0]
    evals = evals[evals["problem"] == problem]
    summary = summary[summary["problem"] == problem]
    tracks = sorted(set(evals["track_batch_size"].astype(int)))
    if len(tracks) > 1:  # one track a table: q = 1 and q = 4 runs are not the same search
        raise ValueError(
            f"--store: {store} holds the batch tracks q = {tracks}; this study reads a store "
            "of one track"
        )
    stored = (config.get("problem_configurations") or {}).get(problem)
    current = dict(describe(problem).configuration)
    if stored is None or changed_problems({problem: stored}, {problem: current}):
        # rescoring would judge the runs' recommendations on another problem than they saw
        raise ValueError(
            f"--store: the configuration of {problem} in {store} differs from today's "
            f"(stored preset {stored.get('preset') if stored else None!r}, fields changed "
            "since its runs, e.g. a recalibrated preset); replay it from a checkout of the "
            "code its runs were made with"
        )
    budget = int(summary["budget"].max())
    final = summary[summary["budget"] == budget].set_index("run_id")
    spec = get_spec(problem)
    lower, upper = (np.asarray(b, dtype=float) for b in spec.build().bounds)
    scorer = spec.heldout(k, seed)
    rows: list[dict[str, Any]] = []
    for run_id, run in evals[evals["optimizer"].isin(names)].groupby("run_id", sort=True):
        run = run.sort_values("eval_index")
        ok = ~run["failed"].to_numpy(bool) & np.isfinite(run["f"].to_numpy(float))
        X = np.stack(run["x"].to_numpy())[ok].astype(float)
        f = run["f"].to_numpy(float)[ok]
        points = {"stored": np.asarray(json.loads(final.loc[run_id, "recommended_x"]), float)}
        for rule in rules:
            if rule != "stored":
                points[rule] = X[pick(rule, X, f, lower, upper)]
        unique = {tuple(p): p for p in points.values()}
        values = dict(
            zip(
                unique,
                np.asarray(scorer(np.array(list(unique.values()))), float),
                strict=True,
            )
        )
        for rule in rules:
            rows.append(
                {
                    "run_id": run_id,
                    "optimizer": str(run["optimizer"].iloc[0]),
                    "seed": int(run["seed"].iloc[0]),
                    "rule": rule,
                    "x": points[rule].tolist(),
                    "validation_f": float(values[tuple(points[rule])]),
                    "heldout_f": float(final.loc[run_id, "heldout_f"]),
                }
            )
    df = pd.DataFrame(rows)
    own = df[df["rule"] == "stored"]
    agreement = {
        "correlation": float(np.corrcoef(own["heldout_f"], own["validation_f"])[0, 1]),
        "difference_sd": float((own["validation_f"] - own["heldout_f"]).std(ddof=1)),
    }
    return {"budget": budget, "rows": rows, "table": table(df, rules), "agreement": agreement}


def table(df: pd.DataFrame, rules: list[str]) -> list[dict[str, Any]]:
    """Per optimiser and rule: the validation value (sign flipped to de for TetherNet,
    larger is better) and the paired comparison with ``stored``."""
    out = []
    for (opt, rule), g in df.groupby(["optimizer", "rule"], sort=True):
        de = -g.set_index("seed")["validation_f"]
        base = -df[(df["optimizer"] == opt) & (df["rule"] == "stored")].set_index("seed")[
            "validation_f"
        ]
        diff = (de - base.reindex(de.index)).to_numpy()
        nonzero = diff[diff != 0]
        p = float(wilcoxon(nonzero).pvalue) if len(nonzero) >= 5 else float("nan")
        out.append(
            {
                "optimizer": opt,
                "rule": rule,
                "runs": len(g),
                "median": float(de.median()),
                "mean": float(de.mean()),
                "median_difference": float(np.median(diff)),
                "stored_heldout_median": float(-g["heldout_f"].median()),
                "wins": int((diff > 0).sum()),
                "losses": int((diff < 0).sum()),
                "wilcoxon_p": p,
            }
        )
    order = {r: i for i, r in enumerate(rules)}
    return sorted(out, key=lambda r: (r["optimizer"], order[r["rule"]]))


def markdown(res: dict, command: str, k: int, seed: int, tethernet: bool = True) -> str:
    """The table; for a test function the score is -f, the noise-free value negated, which is
    also the benchmark's held-out score."""
    if tethernet:
        name, scored = (
            "de",
            (
                f"on {k} validation scenarios drawn from seed {seed} (neither the benchmark's "
                "held-out seed nor an instance's). de in metres"
            ),
        )
    else:
        name, scored = "-f", "by the noise-free function (the benchmark's own held-out score)"
    lines = [
        "# Recommendation rules replayed on stored runs",
        "",
        f"Written by `{command}`. Each run's evaluations up to its full budget "
        f"({res['budget']}); every rule's point scored {scored}, larger is better; against "
        "`stored` (the run's own recommendation): median paired difference, wins / losses "
        "over the seeds, Wilcoxon signed-rank p.",
        "",
        f"| optimizer | rule | runs | median {name} | mean {name} | vs stored | wins / losses "
        "| p | benchmark's held-out median of stored |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in res["table"]:
        lines.append(
            f"| {r['optimizer']} | {r['rule']} | {r['runs']} | {r['median']:.2f} | "
            f"{r['mean']:.2f} | {r['median_difference']:+.2f} | {r['wins']} / {r['losses']} | "
            f"{r['wilcoxon_p']:.3g} | {r['stored_heldout_median']:.2f} |"
        )
    if tethernet:
        a = res["agreement"]
        lines += [
            "",
            "The two scores of the runs' own recommendations, the benchmark's held-out one and "
            f"this validation one, per run: correlation {a['correlation']:.2f}, their "
            f"difference's sd {a['difference_sd']:.2f} (the launch sets' share of a run's "
            "score).",
        ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--store", type=store_dir, default=Path("results/benchmark-robust-q4"))
    ap.add_argument(
        "--problem",
        default=None,
        help="the store's problem to replay (needed when it holds several)",
    )
    ap.add_argument("--optimizers", default="rbfbs-plus,botorch-qlognei,pysot-dycors,random")
    ap.add_argument("--rules", default=",".join(RULES))
    ap.add_argument("--validation-k", type=positive_int, default=32)
    ap.add_argument("--validation-seed", type=positive_int, default=31013)
    ap.add_argument("--out", type=output_dir, default=Path("results/optimizers/recommendation"))
    args = ap.parse_args(argv)
    rules = [r.strip() for r in args.rules.split(",") if r.strip()]
    bad = [r for r in rules if r not in RULES]
    if bad or "stored" not in rules:
        ap.error(f"--rules: expected names among {RULES}, 'stored' included, got {args.rules!r}")
    names = [o.strip() for o in args.optimizers.split(",") if o.strip()]
    try:
        res = replay(
            args.store, names, rules, args.validation_k, args.validation_seed, args.problem
        )
    except ValueError as exc:
        ap.error(str(exc))
    command = (
        "python -m studies.recommendation_check "
        + " ".join(argv if argv is not None else sys.argv[1:])
    ).strip()
    write_json_atomic(args.out / "recommendation.json", {"command": command, **res})
    problems = json.loads((args.store / "config.json").read_text())["config"]["problems"]
    tethernet = str(args.problem or problems[0]).startswith("tethernet")
    text = markdown(res, command, args.validation_k, args.validation_seed, tethernet)
    write_text_atomic(args.out / "recommendation.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
