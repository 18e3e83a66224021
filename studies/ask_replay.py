"""Does this machine reproduce a benchmark store's runs bit for bit? Replays every run's asks.

    python -m studies.ask_replay --store results/benchmark-100-q1
        [--optimizers rbfbs-plus,optuna-tpe] [--seeds 5] [--max-evals 20]
        [--out results/reproducibility/benchmark-100-q1]

No objective is evaluated, so a store of hours replays in minutes (the optimisers' own time;
the GP methods' asks dominate). Each run's optimiser is rebuilt as the runner built it (the
store's ``config.json`` through ``BenchmarkConfig.runs``: registry name, derived seed, batch
track, budget, options) and driven by the runner's loop (``optimizers.minimize``, with
``recommend()`` after every round, as ``benchmarks.execute`` calls it), and each point it asks
is answered with the value the store recorded for that evaluation, provided the asked point
equals the stored one to the last bit. The first evaluation where they differ ends the run's
replay and is reported with the largest coordinate difference; so are recommendations that
differ from the stored ``recommended_x``.

Why it matters: TetherNet's de is chaotic in the design (docs/model.md), so a difference in
the last bit of one proposal becomes metres a few evaluations later. The optimisers are
deterministic per seed and the runner's results depend neither on the number of workers nor
(since PPO computes with one torch thread) on the threads, but
numpy dispatches its vectorised math (exp, log, ...) by the CPU's instruction set: a store
made on a machine without AVX-512 is reproduced here only with that dispatch turned off
(``NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL"`` in the environment; docs/benchmarks.md,
"Reproducing a store on another machine"). The report records this machine's numpy SIMD
features (``benchmarks.provenance.machine_numerics``), so the two are read side by side.

Writes ``replay.csv`` (one row per replayed run) and ``replay.md`` (per optimiser: runs, runs
reproduced to the last replayed evaluation, the earliest and median first difference) into
``--out`` (default ``results/reproducibility/<store name>``), atomically.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.config import BenchmarkConfig
from benchmarks.provenance import machine_numerics
from studies.recommendation_check import store_dir
from tethernet_gym.cli._common import ArgumentParser, output_dir, positive_int
from tethernet_gym.io import write_text_atomic

NO_DIFFERENCE = -1  # ``first_difference`` of a run reproduced as far as it was replayed


class _Diverged(Exception):
    """The optimiser asked a point other than the stored one."""


class _StoredObjective:
    """Answers the stored values for the stored points, evaluation by evaluation."""

    def __init__(self, X: np.ndarray, f: np.ndarray) -> None:
        self.X, self.f = X, f
        self.next = 0
        self.first_difference = NO_DIFFERENCE
        self.difference = 0.0

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        start, stop = self.next, self.next + len(X)
        if stop > len(self.X):
            raise _Diverged  # asked past the stored run (its budget or its last batch differ)
        stored = self.X[start:stop]
        rows = np.flatnonzero(np.any(X != stored, axis=1))
        if rows.size:
            self.first_difference = start + int(rows[0])
            self.difference = float(np.max(np.abs(X[rows[0]] - stored[rows[0]])))
            raise _Diverged
        self.next = stop
        return self.f[start:stop].copy()


def replay_run(spec: Any, run: pd.DataFrame, bounds: Any, max_evals: int | None) -> dict:
    """Replay one stored run (its rows sorted by ``eval_index``); the row of ``replay.csv``."""
    import optimizers

    run = run.sort_values("eval_index")
    X = np.stack(run["x"].to_numpy()).astype(float)
    f = run["f"].to_numpy(float)
    recommended = np.stack(run["recommended_x"].to_numpy()).astype(float)
    limit = len(run) if max_evals is None else min(max_evals, len(run))
    objective = _StoredObjective(X, f)
    recommendation_differences: list[int] = []

    def callback(rows: pd.DataFrame) -> bool:
        last = int(rows["eval_index"].iloc[-1])
        if np.any(np.asarray(opt.recommend().x, dtype=float) != recommended[last]):
            recommendation_differences.append(last)
        return objective.next >= limit

    opt = optimizers.get(
        spec.optimizer,
        bounds=bounds,
        seed=spec.optimizer_seed,
        batch_size=spec.batch_size or None,
        budget=spec.budget,
        **dict(spec.options),
    )
    try:
        optimizers.minimize(objective, bounds, spec.budget, optimizer=opt, callback=callback)
    except _Diverged:
        pass
    return {
        "run_id": spec.run_id,
        "problem": spec.problem.name,
        "optimizer": spec.optimizer,
        "batch_size": spec.batch_size,
        "seed": spec.seed,
        "stored_evals": len(run),
        "replayed_evals": objective.next,
        "first_difference": objective.first_difference,
        "difference": objective.difference,
        "first_recommendation_difference": (
            recommendation_differences[0] if recommendation_differences else NO_DIFFERENCE
        ),
    }


def replay(
    store: Path,
    names: list[str] | None = None,
    seeds: int | None = None,
    max_evals: int | None = None,
) -> pd.DataFrame:
    """One row per replayed run of ``store`` (optimisers ``names``, the first ``seeds``)."""
    payload = json.loads((store / "config.json").read_text())
    config = BenchmarkConfig.from_payload(payload["config"])
    if names:
        unknown = sorted(set(names) - set(config.optimizers))
        if unknown:
            raise ValueError(f"--optimizers: {', '.join(unknown)} not in {store}")
    evals = pd.read_parquet(store / "evaluations.parquet")
    runs = dict(tuple(evals.groupby("run_id", sort=False)))
    problems = payload["config"].get("problem_configurations") or {}
    rows = []
    for spec in config.runs(payload.get("fingerprint", "")):
        if (names and spec.optimizer not in names) or (seeds is not None and spec.seed >= seeds):
            continue
        if spec.run_id not in runs:
            continue  # not run yet (a partial store): nothing to reproduce
        stored = problems.get(spec.problem.name, {}).get("bounds")
        bounds = stored if stored is not None else spec.problem.build().bounds
        rows.append(replay_run(spec, runs[spec.run_id], bounds, max_evals))
    if not rows:
        raise ValueError(f"--store: no finished runs of the optimisers asked for in {store}")
    return pd.DataFrame(rows)


def markdown(df: pd.DataFrame, command: str, store: Path, info: dict[str, str]) -> str:
    lines = [
        f"# Does this machine reproduce `{store}`'s asks?",
        "",
        f"Written by `{command}`. Each run's optimiser was rebuilt from the store's "
        "configuration and answered with the stored values; a run is *reproduced* when every "
        "point it asked, to the last replayed evaluation, equals the stored one to the last "
        "bit. `first difference`: the evaluation index (from 0) of the first point that "
        "differs; `largest coordinate difference` there, in the problem's units.",
        "",
        "Machine: " + ", ".join(f"{k} `{v}`" for k, v in info.items()) + ".",
        "",
        "| optimizer | q | runs | evaluations replayed | reproduced | earliest first difference "
        "| median first difference | largest coordinate difference | recommendations differ |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for (name, q), g in df.groupby(["optimizer", "batch_size"], sort=True):
        differ = g[g["first_difference"] != NO_DIFFERENCE]
        lines.append(
            f"| {name} | {q} | {len(g)} | {int(g['replayed_evals'].sum())} | "
            f"{len(g) - len(differ)} | "
            + (
                f"{int(differ['first_difference'].min())} | "
                f"{float(differ['first_difference'].median()):g} | "
                f"{float(differ['difference'].max()):.3g} |"
                if len(differ)
                else "- | - | - |"
            )
            + f" {int((g['first_recommendation_difference'] != NO_DIFFERENCE).sum())} |"
        )
    total = int((df["first_difference"] == NO_DIFFERENCE).sum())
    lines += ["", f"{total} of {len(df)} runs reproduced bit for bit.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(prog="python -m studies.ask_replay", description=__doc__.split("\n")[0])
    ap.add_argument("--store", type=store_dir, required=True, help="a benchmark store")
    ap.add_argument(
        "--optimizers",
        type=lambda s: [n.strip() for n in s.split(",") if n.strip()],
        default=None,
        help="comma-separated optimiser names (default: all of the store's)",
    )
    ap.add_argument(
        "--seeds", type=positive_int, default=None, help="replay seeds 0..N-1 (default all)"
    )
    ap.add_argument(
        "--max-evals",
        type=positive_int,
        default=None,
        help="stop each run's replay after N evaluations (default the whole run)",
    )
    ap.add_argument("--out", type=output_dir, default=None)
    args = ap.parse_args(argv)
    out = args.out or Path("results") / "reproducibility" / args.store.name
    try:
        df = replay(args.store, args.optimizers, args.seeds, args.max_evals)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    info = machine_numerics()
    command = "python -m studies.ask_replay " + " ".join(argv if argv is not None else sys.argv[1:])
    if info["NPY_DISABLE_CPU_FEATURES"]:
        command = f'NPY_DISABLE_CPU_FEATURES="{info["NPY_DISABLE_CPU_FEATURES"]}" {command}'

    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "replay.csv", df.to_csv(index=False))
    text = markdown(df, command, args.store, info)
    write_text_atomic(out / "replay.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
