"""The paper's study end to end, and past it where the paper points (issue 7).

    python -m benchmarks.paper_study                 # full study, about 15-30 min on 2 cores
    python -m benchmarks.paper_study --quick         # the same pipeline, small, under 5 min
    python -m benchmarks.paper_study --fresh         # forget the caches first

Parts, in the order of issue 7:

1. **The study** (Fig. 18): RBFBS with the paper's settings and the baselines (random, CMA-ES,
   NSGA-II, Optuna TPE, PPO) on TetherNet-v0 (chen2019), ``seeds`` seeds each, ``budget``
   evaluations; then Figs. 19-25 for the uncontrolled net, the paper's x* and the best design.
2. **Side by side**: every number the paper reports (DESIGN.md section 2) beside ours.
3. **Robustness**: each optimum re-evaluated on an ensemble of 0.1 mm start-noise runs (the
   deployment is chaotic in the design, so a single run's de can be a lucky outlier) and under
   TetherNetRobust-v0's launch perturbations; RBFBS on the robust objective (mean de over K
   launches, the same K launches for every design of a run: common random numbers) with its
   optimum judged on held-out launches.
4. **Bands on every thread** (``band_layout="all"``, 25-D) optimised by RBFBS.
5. **Sensitivity** of de to the reconstructed Table 1 unknowns, one at a time, +-10/20 %,
   ensemble means.

Every unit of work (one optimisation run, one assessment of a design, one sweep point) is a
job whose result goes atomically to ``OUT/cache/<folder>/<name>.json`` with the job's settings
as its key; a rerun reuses every finished job whose key matches, and an optimisation run that
was killed resumes by replaying its cached evaluations (the optimisers are deterministic given
their seed, so the replayed run asks the same points and is told the cached values). The key
also holds a hash of the code that computes the jobs (``benchmarks.runner.code_hash``: the
simulator, the optimisers, the benchmark's problems), so a cache made by other code is never
reused; ``--fresh`` deletes the caches. Jobs run on ``--workers`` processes (default: the
cores), each with one numba thread. Outputs: ``OUT/README.md`` (the report),
``summary.json``, compact CSV tables and PNG figures; ``OUT/cache/`` is not committed.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import os
import shutil
import sys
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.paper_values import OPTIMUM as PAPER_XSTAR
from benchmarks.paper_values import RATIOS as PAPER_RATIOS
from benchmarks.paper_values import UNCONTROLLED as PAPER_X0
from benchmarks.paper_values import X_STAR
from tethernet_gym.io import write_csv_atomic, write_json_atomic, write_text_atomic

ROOT = Path(__file__).resolve().parents[1]

#: Metrics kept for every deployment assessed.
METRICS = (
    "de",
    "w_max",
    "flight_distance",
    "max_tension",
    "max_tension_distance",
    "rebound_pilot_vxy",
    "final_pilot_vz",
    "initial_pilot_vxy",
)

#: Seed of the held-out launches of TetherNetRobust-v0 (the same launches for every design
#: judged, so that designs are compared on common random numbers).
HELDOUT_SEED = 20190
#: Training launches of robust run s are drawn with reset seed ROBUST_TRAIN_SEED + s.
ROBUST_TRAIN_SEED = 10_000

#: Optimisers of Fig. 18: the paper's RBFBS and the benchmark's baselines.
OPTIMIZERS = ("rbfbs", "random", "cmaes", "nsga2", "optuna-tpe", "ppo")

#: One-at-a-time sweep: the reconstructed (lost Table 1) values, each scaled by 1 + level.
#: ``band_start_ratio`` is 0 in chen2019 (the bands engage from the stowed state), so a
#: relative change does nothing; it moves instead by level x band_end_ratio (a share of the
#: stroke), upwards only. ``stitch_lag`` is capped at 1, its upper limit.
SWEEP_PARAMETERS = (
    "side_length",
    "thread_EA",
    "diagonal_EA",
    "riser_length",
    "riser_EA",
    "thread_damping_ratio",
    "band_end_ratio",
    "band_start_ratio",
    "stitch_lag",
    "stiffness_unit",
    "band_damping_time",
)


@dataclass(frozen=True)
class Settings:
    """Everything that sizes the study; the caches are keyed by these values."""

    preset: str = "chen2019"
    optimizers: tuple[str, ...] = OPTIMIZERS
    seeds: int = 10
    budget: int = 150
    compare_at: int = 100
    members: int = 16  # start-noise ensemble of every optimum
    noise: float = 1e-4  # m, the ensemble noise of DESIGN.md section 3
    heldout_launches: int = 32  # TetherNetRobust-v0 launches judging a design
    robust_seeds: int = 3
    robust_launches: int = 8  # K of the robust objective while optimising
    robust_budget: int = 100
    layout_seeds: int = 3
    layout_budget: int = 150
    sweep_levels: tuple[float, ...] = (-0.2, -0.1, 0.1, 0.2)
    sweep_members: int = 8
    sweep_parameters: tuple[str, ...] = SWEEP_PARAMETERS

    def __post_init__(self) -> None:
        for name in (
            "seeds",
            "budget",
            "compare_at",
            "members",
            "heldout_launches",
            "robust_launches",
            "robust_budget",
            "layout_budget",
            "sweep_members",
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name}={v!r}: expected an integer >= 1")
        for name in ("robust_seeds", "layout_seeds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name}={v!r}: expected an integer >= 0")
        if self.compare_at > self.budget:
            raise ValueError(
                f"compare_at={self.compare_at!r}: must not exceed budget={self.budget!r}"
            )
        if "rbfbs" not in self.optimizers:
            raise ValueError(f"optimizers={self.optimizers!r}: the study needs rbfbs")
        unknown = sorted(set(self.sweep_parameters) - set(SWEEP_PARAMETERS))
        if unknown:
            raise ValueError(
                f"sweep_parameters: unknown {unknown[0]!r}; known: {', '.join(SWEEP_PARAMETERS)}"
            )
        if not (math.isfinite(self.noise) and self.noise > 0):
            raise ValueError(f"noise={self.noise!r}: expected a positive number (m)")


FULL = Settings()
QUICK = Settings(
    seeds=3,
    budget=30,
    compare_at=24,
    members=4,
    heldout_launches=8,
    robust_seeds=1,
    robust_launches=4,
    robust_budget=18,
    layout_seeds=1,
    layout_budget=18,
    sweep_levels=(-0.2, 0.2),
    sweep_members=4,
)


# -- jobs ------------------------------------------------------------------------------------
def _normal(obj: Any) -> Any:
    """The JSON form of a job (tuples become lists), so that a cached key compares equal."""
    return json.loads(json.dumps(obj))


def _read_cache(path: Path, key: Any) -> dict | None:
    try:
        payload = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return payload if payload.get("key") == key else None


def _init_worker(threads: int) -> None:
    # one numba (and torch) thread per worker: the workers already fill the cores
    os.environ["OMP_NUM_THREADS"] = str(threads)
    os.environ["MKL_NUM_THREADS"] = str(threads)
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def _problem(objective: dict):
    from optimizers.problems import env_problem, tethernet_problem

    overrides = dict(objective.get("overrides", {}))
    if objective["type"] == "nominal":
        # TetherNet-v0's reward for a float64 design is exactly this simulator call
        return tethernet_problem(objective["preset"], snapshot_interval=0.0, **overrides)
    if objective["type"] == "robust":
        return env_problem(
            "TetherNetRobust-v0",
            reset_seed=objective["reset_seed"],
            preset=objective["preset"],
            n_launches=objective["n_launches"],
            disable_env_checker=True,
            **overrides,
        )
    raise ValueError(f"objective.type={objective['type']!r}: expected 'nominal' or 'robust'")


def run_optimisation(job: dict, path: str) -> dict:
    """One optimisation run; resumable: evaluations already in ``path`` are not repeated."""
    import optimizers

    path = Path(path)
    tic = time.perf_counter()
    previous = _read_cache(path, job) or {}
    if previous.get("done"):
        return previous
    known = {tuple(r["x"]): r for r in previous.get("rows", [])}
    problem = _problem(job["objective"])
    rows: list[dict] = []
    replayed = [0]

    def fun(X: np.ndarray) -> np.ndarray:
        out = np.empty(len(X))
        todo = []
        for i, x in enumerate(X):
            hit = known.get(tuple(map(float, x)))
            if hit is None:
                todo.append(i)
            else:
                out[i] = hit["f"]
                replayed[0] += 1
        if todo:
            out[todo] = problem(X[todo])
        return out

    last = [time.monotonic()]

    def save(done: bool, extra: dict | None = None) -> dict:
        payload = {
            "key": job,
            "done": done,
            "rows": rows,
            "replayed": replayed[0],
            "wall_seconds": previous.get("wall_seconds", 0.0) + time.perf_counter() - tic,
            **(extra or {}),
        }
        write_json_atomic(path, payload)
        return payload

    def callback(batch: pd.DataFrame) -> None:
        for r in batch.to_dict("records"):
            hit = known.get(tuple(r["x"]))
            rows.append(
                hit
                if hit is not None
                else {
                    "x": [float(v) for v in r["x"]],
                    "f": float(r["f"]),
                    "eval_seconds": float(r["eval_seconds"]),
                    "optimizer_seconds": float(r["optimizer_seconds"]),
                    "origin": str(r["origin"]),
                }
            )
        if time.monotonic() - last[0] > 5.0:
            save(False)
            last[0] = time.monotonic()

    res = optimizers.minimize(
        fun,
        problem.bounds,
        job["budget"],
        optimizer=job["optimizer"],
        seed=job["seed"],
        callback=callback,
        **job.get("options", {}),
    )
    return save(True, {"best_x": [float(v) for v in res.x], "best_f": float(res.fun)})


def _metrics(m: dict) -> dict:
    return {k: (float(m[k]) if m.get(k) is not None else math.nan) for k in METRICS}


def _columns(metric_dicts: Iterable[dict]) -> dict[str, list[float]]:
    ms = [_metrics(m) for m in metric_dicts]
    return {k: [m[k] for m in ms] for k in METRICS}


def run_assessment(job: dict, path: str) -> dict:
    """A design judged three ways: one deterministic TetherNet-v0 step (the paper's way), an
    ensemble of start-noise runs, and (if ``launches``) TetherNetRobust-v0's held-out launches.
    With ``designs`` (several) and no launches it serves the sensitivity sweep."""
    import gymnasium as gym

    import tethernet_gym as tg

    tic = time.perf_counter()
    cfg = tg.get_preset(job["preset"]).replace(snapshot_interval=0.0, **job["overrides"])
    out: dict[str, Any] = {"key": job, "done": True, "designs": []}
    members = job["members"]
    designs = [np.asarray(x, dtype=float) for x in job["designs"]]
    configs = [cfg.replace(start_noise=job["noise"], seed=s + 1) for s in range(members)]
    runs = tg.simulate_launches(
        [x for x in designs for _ in range(members)], configs * len(designs)
    )
    for i, x in enumerate(designs):
        item: dict[str, Any] = {
            "design": x.tolist(),
            "noise": _columns(r.metrics for r in runs[i * members : (i + 1) * members]),
        }
        if job.get("single"):
            env = gym.make(
                "TetherNet-v0", preset=job["preset"], disable_env_checker=True, **job["overrides"]
            )
            env.reset(seed=0)
            _, reward, *_, info = env.step(x)
            item["single"] = _metrics(info)
            item["single"]["reward"] = float(reward)
        if job.get("launches"):
            env = gym.make(
                "TetherNetRobust-v0",
                preset=job["preset"],
                n_launches=job["launches"],
                disable_env_checker=True,
                **job["overrides"],
            )
            env.reset(seed=job["reset_seed"])
            _, reward, *_, info = env.step(x)
            item["launches"] = _columns(info["launches"])
            item["launches"]["reward"] = float(reward)
        out["designs"].append(item)
    out["wall_seconds"] = time.perf_counter() - tic
    write_json_atomic(path, out)
    return out


class Runner:
    """Runs jobs on a process pool (or in this process), reusing every cached result."""

    def __init__(self, cache: Path, workers: int, log: Callable[[str], None]) -> None:
        self.cache = cache
        self.workers = workers
        self.log = log
        self.computed = 0
        self.reused = 0
        # the key of every job names the code that computes it (simulator, optimisers, the
        # benchmark's problems): a cache made by other code is never reused
        from benchmarks.runner import code_hash

        self.code = code_hash()
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> Runner:
        if self.workers > 1:
            threads = max(1, (os.cpu_count() or 1) // self.workers)
            self._pool = ProcessPoolExecutor(
                self.workers,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=_init_worker,
                initargs=(threads,),
            )
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)

    def run(
        self, fn: Callable[[dict, str], dict], jobs: dict[str, dict], folder: str
    ) -> dict[str, dict]:
        results, todo = {}, {}
        for name, job in jobs.items():
            job = _normal({**job, "code": self.code})
            path = self.cache / folder / f"{name}.json"
            hit = _read_cache(path, job)
            if hit is not None and hit.get("done"):
                results[name] = hit
            else:
                todo[name] = (job, path)
        self.reused += len(results)
        if todo:
            self.log(f"{folder}: {len(todo)} jobs to run, {len(results)} from the cache")
        tic = time.perf_counter()
        if self._pool is None:
            for k, (name, (job, path)) in enumerate(todo.items()):
                results[name] = fn(job, str(path))
                self._done(folder, name, results[name], k + 1, len(todo), tic)
        else:
            futures = {
                self._pool.submit(fn, job, str(path)): name for name, (job, path) in todo.items()
            }
            for k, fut in enumerate(as_completed(futures)):
                name = futures[fut]
                results[name] = fut.result()
                self._done(folder, name, results[name], k + 1, len(todo), tic)
        self.computed += len(todo)
        return {name: results[name] for name in jobs}

    def _done(self, folder: str, name: str, res: dict, k: int, n: int, tic: float) -> None:
        note = f", best f {res['best_f']:.2f}" if "best_f" in res else ""
        self.log(
            f"  [{k}/{n}] {folder}/{name}: {res.get('wall_seconds', 0):.1f} s{note} "
            f"({time.perf_counter() - tic:.0f} s into {folder})"
        )


# -- the study ---------------------------------------------------------------------------------
def optimisation_jobs(s: Settings) -> dict[str, dict]:
    """Every optimisation run, the longest first so that the pool stays busy to the end."""
    nominal = {"type": "nominal", "preset": s.preset, "overrides": {}}
    jobs = {}
    for seed in range(s.layout_seeds):
        jobs[f"layout_rbfbs_seed{seed}"] = {
            "optimizer": "rbfbs",
            "seed": seed,
            "budget": s.layout_budget,
            "objective": {**nominal, "overrides": {"band_layout": "all"}},
        }
    for seed in range(s.robust_seeds):
        jobs[f"robust_rbfbs_seed{seed}"] = {
            "optimizer": "rbfbs",
            "seed": seed,
            "budget": s.robust_budget,
            "objective": {
                "type": "robust",
                "preset": s.preset,
                "overrides": {},
                "n_launches": s.robust_launches,
                "reset_seed": ROBUST_TRAIN_SEED + seed,
            },
        }
    for opt in s.optimizers:
        for seed in range(s.seeds):
            jobs[f"study_{opt}_seed{seed}"] = {
                "optimizer": opt,
                "seed": seed,
                "budget": s.budget,
                "objective": nominal,
            }
    return jobs


def _evaluated_design(run: dict) -> np.ndarray:
    """The best design of a run as its objective evaluated it: env_problem hands the robust
    env float32 actions, so the robust optimum is the float32 rounding of the recorded x."""
    x = np.asarray(run["best_x"], dtype=float)
    if run["key"]["objective"]["type"] == "robust":
        x = x.astype(np.float32).astype(float)
    return x


def assessment_jobs(s: Settings, runs: dict[str, dict]) -> dict[str, dict]:
    def job(x, overrides=None, launches=True):
        return {
            "preset": s.preset,
            "overrides": overrides or {},
            "designs": [list(map(float, x))],
            "members": s.members,
            "noise": s.noise,
            "single": True,
            "launches": s.heldout_launches if launches else 0,
            "reset_seed": HELDOUT_SEED,
        }

    d = len(X_STAR)
    jobs = {"ref_x0": job(np.zeros(d)), "ref_xstar": job(X_STAR)}
    for name, run in runs.items():
        part, opt = name.split("_")[:2]
        overrides = run["key"]["objective"]["overrides"]
        # launch scatter for the designs part 3 compares; the other optimisers' optima only
        # get the start-noise ensemble (whether their single-run best survives)
        jobs[name] = job(_evaluated_design(run), overrides, launches=opt == "rbfbs")
    return jobs


def sweep_values(s: Settings) -> list[tuple[str, float, float]]:
    """(parameter, level, value) of every sweep point (level 0 = the preset)."""
    import tethernet_gym as tg

    cfg = tg.get_preset(s.preset)
    points = [("nominal", 0.0, math.nan)]
    for p in s.sweep_parameters:
        base = float(getattr(cfg, p))
        for lv in s.sweep_levels:
            if p == "band_start_ratio":
                if lv <= 0:
                    continue  # L0 cannot go below 0
                value = base + lv * cfg.band_end_ratio
            elif p == "stitch_lag":
                value = min(base * (1 + lv), 1.0)
            else:
                value = base * (1 + lv)
            points.append((p, lv, value))
    return points


def sweep_jobs(s: Settings, designs: dict[str, np.ndarray]) -> dict[str, dict]:
    jobs = {}
    for p, lv, value in sweep_values(s):
        overrides = {} if p == "nominal" else {p: value}
        jobs[f"{p}_{lv:+.2f}"] = {
            "preset": s.preset,
            "overrides": overrides,
            "designs": [list(map(float, x)) for x in designs.values()],
            "members": s.sweep_members,
            "noise": s.noise,
        }
    return jobs


# -- numbers -------------------------------------------------------------------------------------
def _stats(values: Iterable[float]) -> dict[str, float]:
    v = np.asarray(list(values), dtype=float)
    ok = v[np.isfinite(v)]
    if ok.size == 0:
        return {"mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {
        "mean": float(ok.mean()),
        "std": float(ok.std()),
        "min": float(ok.min()),
        "max": float(ok.max()),
        "n": int(v.size),
    }


def convergence_table(runs: dict[str, dict]) -> pd.DataFrame:
    """Best de so far at every evaluation of every run (de = -f; failures count as 0 m)."""
    frames = []
    for name, run in runs.items():
        part, opt, seed = name.split("_")
        f = np.array([r["f"] for r in run["rows"]], dtype=float)
        de = np.where(np.isfinite(f), -f, 0.0)
        frames.append(
            pd.DataFrame(
                {
                    "part": part,
                    "optimizer": opt,
                    "seed": int(seed.removeprefix("seed")),
                    "eval_index": np.arange(f.size),
                    "de": de.round(4),
                    "best_de": np.maximum.accumulate(de).round(4),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def _holm(pvalues: dict[str, float]) -> dict[str, float]:
    names = sorted(pvalues, key=pvalues.get)
    out, running = {}, 0.0
    for rank, name in enumerate(names):
        running = max(running, min(1.0, (len(names) - rank) * pvalues[name]))
        out[name] = running
    return out


def compare_at(conv: pd.DataFrame, n_eval: int) -> dict[str, Any]:
    """Median best de of each optimiser after ``n_eval`` evaluations, and RBFBS against each
    baseline (two-sided Mann-Whitney U over the seeds, Holm-corrected)."""
    from scipy.stats import mannwhitneyu

    at = conv[(conv.part == "study") & (conv.eval_index == n_eval - 1)]
    by = {
        opt: g.sort_values("seed")["best_de"].to_numpy()
        for opt, g in at.groupby("optimizer", sort=False)
    }
    table = {
        opt: {
            "median": float(np.median(v)),
            "q1": float(np.quantile(v, 0.25)),
            "q3": float(np.quantile(v, 0.75)),
            "n": int(v.size),
        }
        for opt, v in by.items()
    }
    raw = {}
    for opt, v in by.items():
        if opt != "rbfbs":
            raw[opt] = float(mannwhitneyu(by["rbfbs"], v, alternative="two-sided").pvalue)
    holm = _holm(raw) if raw else {}
    for opt in raw:
        table[opt]["p_vs_rbfbs"] = raw[opt]
        table[opt]["p_holm"] = holm[opt]
        table[opt]["rbfbs_minus"] = table["rbfbs"]["median"] - table[opt]["median"]
    return {"evaluations": n_eval, "optimizers": table}


def proposal_diagnostics(runs: dict[str, dict], preset: str) -> dict[str, dict[str, float]]:
    """Where each optimiser of the study puts its points after the first 12 (RBFBS's initial
    design): the median distance, in the unit box, to the best point evaluated so far, and the
    share of points with a coordinate on the box's boundary (within 1e-3)."""
    import tethernet_gym as tg

    lower, upper = tg.design_bounds(preset)
    dist: dict[str, list[float]] = {}
    edge: dict[str, list[bool]] = {}
    for name, run in runs.items():
        part, opt, _ = name.split("_")
        if part != "study":
            continue
        X = (np.array([r["x"] for r in run["rows"]]) - lower) / (upper - lower)
        f = np.array([r["f"] for r in run["rows"]], dtype=float)
        f = np.where(np.isfinite(f), f, np.inf)
        for i in range(12, len(X)):
            dist.setdefault(opt, []).append(float(np.linalg.norm(X[i] - X[np.argmin(f[:i])])))
            edge.setdefault(opt, []).append(bool(np.any((X[i] < 1e-3) | (X[i] > 1 - 1e-3))))
    return {
        o: {
            "median_distance_to_best": float(np.median(dist[o])),
            "share_on_boundary": float(np.mean(edge[o])),
        }
        for o in dist
    }


def compare_ensembles(study_optima: pd.DataFrame) -> dict[str, Any]:
    """RBFBS against each baseline on the ensemble mean de of each run's final best design
    (two-sided Mann-Whitney U over the seeds, Holm-corrected)."""
    from scipy.stats import mannwhitneyu

    by = {
        opt: g.sort_values("seed")["noise_de_mean"].to_numpy()
        for opt, g in study_optima.groupby("optimizer", sort=False)
    }
    raw = {
        o: float(mannwhitneyu(by["rbfbs"], v, alternative="two-sided").pvalue)
        for o, v in by.items()
        if o != "rbfbs"
    }
    holm = _holm(raw) if raw else {}
    return {
        o: {
            "median": float(np.median(v)),
            "rbfbs_minus": float(np.median(by["rbfbs"]) - np.median(v)),
            "p_holm": holm.get(o, math.nan),
        }
        for o, v in by.items()
    }


def _item(assessed: dict) -> dict:
    return assessed["designs"][0]


def optima_table(runs: dict[str, dict], assessed: dict[str, dict]) -> pd.DataFrame:
    rows = []
    for name, run in runs.items():
        part, opt, seed = name.split("_")
        it = _item(assessed[name])
        noise = _stats(it["noise"]["de"])
        row = {
            "part": part,
            "optimizer": opt,
            "seed": int(seed.removeprefix("seed")),
            "budget": run["key"]["budget"],
            "design": " ".join(f"{v:.4f}" for v in it["design"]),
            "objective_best": -run["best_f"],
            "single_de": it["single"]["de"],
            "noise_de_mean": noise["mean"],
            "noise_de_std": noise["std"],
            "noise_de_min": noise["min"],
            "noise_max_tension_mean": _stats(it["noise"]["max_tension"])["mean"],
            "noise_w_max_mean": _stats(it["noise"]["w_max"])["mean"],
            "single_max_tension": it["single"]["max_tension"],
            "single_w_max": it["single"]["w_max"],
            "single_rebound": it["single"]["rebound_pilot_vxy"],
        }
        if "launches" in it:
            la = _stats(it["launches"]["de"])
            row.update(
                {
                    "launch_de_mean": la["mean"],
                    "launch_de_std": la["std"],
                    "launch_de_min": la["min"],
                }
            )
        rows.append(row)
    return pd.DataFrame(rows)


def sweep_table(s: Settings, names: list[str], results: dict[str, dict]) -> pd.DataFrame:
    rows = []
    for p, lv, value in sweep_values(s):
        res = results[f"{p}_{lv:+.2f}"]
        for name, it in zip(names, res["designs"], strict=True):
            row = {"parameter": p, "level": lv, "value": value, "design": name}
            for k in (
                "de",
                "flight_distance",
                "max_tension",
                "rebound_pilot_vxy",
                "w_max",
                "final_pilot_vz",
            ):
                st = _stats(it["noise"][k])
                row[f"{k}_mean"] = st["mean"]
                row[f"{k}_std"] = st["std"]
            rows.append(row)
    return pd.DataFrame(rows)


# -- figures -------------------------------------------------------------------------------------
LABELS = {
    "rbfbs": "RBFBS",
    "random": "random",
    "cmaes": "CMA-ES",
    "nsga2": "NSGA-II",
    "optuna-tpe": "Optuna TPE",
    "ppo": "PPO",
}


def fig18(conv: pd.DataFrame, de0: float, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.6), constrained_layout=True)
    study = conv[conv.part == "study"]
    for opt, g in study.groupby("optimizer", sort=False):
        wide = g.pivot(index="eval_index", columns="seed", values="best_de")
        obj = -wide.to_numpy()
        n = np.arange(1, obj.shape[0] + 1)
        med = np.median(obj, axis=1)
        lw = 2.4 if opt == "rbfbs" else 1.2
        (line,) = ax.plot(n, med, lw=lw, label=f"{LABELS.get(opt, opt)} ({obj.shape[1]} seeds)")
        ax.fill_between(
            n,
            np.quantile(obj, 0.25, axis=1),
            np.quantile(obj, 0.75, axis=1),
            color=line.get_color(),
            alpha=0.15 if opt == "rbfbs" else 0.08,
        )
    ax.axhline(
        -PAPER_XSTAR["de"],
        ls="--",
        lw=0.8,
        color="k",
        label=f"paper's optimum, -{PAPER_XSTAR['de']} m",
    )
    ax.axhline(-de0, ls=":", lw=0.8, color="k", label=f"uncontrolled net, -{de0:.1f} m")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best objective -de so far (m)")
    ax.set_title("Convergence on TetherNet-v0 (chen2019): median and quartiles over seeds")
    ax.legend(fontsize=8, ncol=2)
    save_figure(fig, path)


def fig_single_vs_ensemble(optima: pd.DataFrame, de0: float, factor: float, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    study = optima[optima.part == "study"]
    opts = list(dict.fromkeys(study.optimizer))
    fig, ax = plt.subplots(figsize=(7.5, 4.4), constrained_layout=True)
    for i, opt in enumerate(opts):
        g = study[study.optimizer == opt]
        jitter = np.linspace(-0.15, 0.15, len(g))
        for j, (_, r) in enumerate(g.iterrows()):
            ax.plot(
                [i - 0.2 + jitter[j] * 0.3, i + 0.2 + jitter[j] * 0.3],
                [r.single_de, r.noise_de_mean],
                color="0.6",
                lw=0.6,
            )
        ax.scatter(
            i - 0.2 + jitter * 0.3,
            g.single_de,
            color="C3",
            s=14,
            label="single deterministic run (the paper's way)" if i == 0 else None,
        )
        ax.scatter(
            i + 0.2 + jitter * 0.3,
            g.noise_de_mean,
            color="C0",
            s=14,
            label="mean of 0.1 mm start-noise ensemble" if i == 0 else None,
        )
    ax.axhline(
        PAPER_XSTAR["de"],
        ls="--",
        lw=0.8,
        color="k",
        label=f"paper's optimum {PAPER_XSTAR['de']} m",
    )
    ax.axhline(
        de0 * factor,
        ls=":",
        lw=0.8,
        color="C2",
        label=f"{factor:.2f} x uncontrolled, what x* reaches ({factor * de0:.1f} m)",
    )
    ax.set_xticks(range(len(opts)), [LABELS.get(o, o) for o in opts])
    ax.set_ylabel("de of the best design found (m)")
    ax.set_title("Each run's best design: as found, and re-evaluated on an ensemble")
    ax.legend(fontsize=8)
    save_figure(fig, path)


def fig_robustness(groups: dict[str, list[float]], path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.4), constrained_layout=True)
    names = list(groups)
    ax.boxplot([groups[n] for n in names], whis=(0, 100))
    for i, n in enumerate(names):
        v = np.asarray(groups[n], dtype=float)
        ax.scatter(
            np.full(v.size, i + 1) + np.linspace(-0.18, 0.18, v.size), v, s=5, color="C0", alpha=0.5
        )
    ax.set_xticks(range(1, len(names) + 1), names, fontsize=8)
    ax.set_ylabel("de under held-out launches (m)")
    ax.set_title(
        "TetherNetRobust-v0 launch scatter (speed +-10 %, angle +-5 deg, stitch stiffness +-20 %)",
        fontsize=9,
    )
    save_figure(fig, path)


def fig_layout(optima: pd.DataFrame, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    border = optima[(optima.part == "study") & (optima.optimizer == "rbfbs")]
    every = optima[optima.part == "layout"]
    panels = (
        ("single_de", "de, single run (m)"),
        ("noise_de_mean", "de, ensemble mean (m)"),
        ("noise_max_tension_mean", "peak force, ensemble mean (N)"),
        ("noise_w_max_mean", "largest w, ensemble mean"),
    )
    fig, axes = plt.subplots(1, 4, figsize=(12, 3.6), constrained_layout=True)
    for ax, (col, label) in zip(axes, panels, strict=True):
        for i, g in enumerate((border, every)):
            v = g[col].to_numpy(dtype=float)
            ax.scatter(np.full(v.size, i) + np.linspace(-0.1, 0.1, v.size), v, s=16)
            if v.size:
                ax.hlines(np.median(v), i - 0.25, i + 0.25, color="k")
        ax.set_xticks([0, 1], ["border", "every thread"])
        ax.set_xlim(-0.6, 1.6)
        ax.set_title(label, fontsize=9)
    fig.suptitle("RBFBS optima: bands on the border (paper) against bands on every thread")
    save_figure(fig, path)


def fig_sensitivity(sweep: pd.DataFrame, path: Path) -> None:
    import matplotlib.pyplot as plt

    from tethernet_gym.plots import save_figure

    params = [p for p in dict.fromkeys(sweep.parameter) if p != "nominal"]
    cols = 4
    rows = math.ceil(len(params) / cols)
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(3.2 * cols, 2.6 * rows),
        sharey=True,
        constrained_layout=True,
        squeeze=False,
    )
    nominal = sweep[sweep.parameter == "nominal"]
    for ax, p in zip(axes.flat, params, strict=False):
        for k, name in enumerate(dict.fromkeys(sweep.design)):
            g = pd.concat(
                [
                    nominal[nominal.design == name],
                    sweep[(sweep.parameter == p) & (sweep.design == name)],
                ]
            )
            g = g.sort_values("level")
            ax.errorbar(
                100 * g.level,
                g.de_mean,
                yerr=g.de_std,
                marker="o",
                ms=3,
                lw=1,
                capsize=2,
                color=f"C{k}",
                label=name,
            )
        ax.set_title(p + (" (+ share of stroke)" if p == "band_start_ratio" else ""), fontsize=9)
        ax.axvline(0, color="0.8", lw=0.6)
    for ax in axes.flat[len(params) :]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("de, ensemble mean (m)")
    for ax in axes[-1]:
        ax.set_xlabel("change of the parameter (%)")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(
        "One-at-a-time sensitivity of de to the reconstructed Table 1 values "
        "(mean +- std over start-noise runs)"
    )
    save_figure(fig, path)


# -- orchestration ---------------------------------------------------------------------------
@dataclass
class Study:
    """What one invocation computed: every table the report is written from."""

    settings: Settings
    runs: dict[str, dict]
    assessed: dict[str, dict]
    conv: pd.DataFrame
    optima: pd.DataFrame
    sweep: pd.DataFrame
    sweep_designs: dict[str, list[float]]
    figure_runs: dict[str, Any]
    best_run: str
    command: str
    timings: dict[str, Any] = field(default_factory=dict)


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_study(
    settings: Settings,
    out: Path,
    workers: int = 2,
    fresh: bool = False,
    log: Callable[[str], None] = _log,
    command: str = "python -m benchmarks.paper_study",
) -> dict[str, Any]:
    """Run (or resume) the study and write the report into ``out``; returns the summary."""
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
    with Runner(cache, workers, log) as runner:
        t = time.perf_counter()
        runs = runner.run(run_optimisation, optimisation_jobs(settings), "runs")
        timings["optimisation_s"] = time.perf_counter() - t
        t = time.perf_counter()
        assessed = runner.run(run_assessment, {**assessment_jobs(settings, runs)}, "assess")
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
        sweep_res = runner.run(run_assessment, sweep_jobs(settings, designs), "sweep")
        timings["sweep_s"] = time.perf_counter() - t
        timings["jobs_computed"] = runner.computed
        timings["jobs_from_cache"] = runner.reused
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
    summary = write_outputs(study, out)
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


def _single(study: Study, name: str) -> dict:
    return _item(study.assessed[name])["single"]


def _noise(study: Study, name: str, key: str = "de") -> dict:
    return _stats(_item(study.assessed[name])["noise"][key])


def _launch(study: Study, name: str) -> dict:
    return _stats(_item(study.assessed[name])["launches"]["de"])


def _series_facts(run) -> dict[str, float]:
    """Numbers the paper reads off Figs. 22-23: the xy speed's dip before the rebound."""
    ts = run.timeseries
    vxy = ts["pilot_vxy"].to_numpy()
    m = run.metrics
    t_open = m.get("open_time")
    k_min = int(np.argmin(vxy))
    return {
        "initial_pilot_vxy": float(vxy[0]),
        "min_pilot_vxy": float(vxy[k_min]),
        "min_pilot_vxy_distance": float(ts["distance"].iloc[k_min]),
        "open_time": float(t_open) if t_open is not None else math.nan,
    }


def write_outputs(study: Study, out: Path) -> dict[str, Any]:
    """Tables and figures; returns the summary the report is written from."""
    import tethernet_gym as tg
    from tethernet_gym.plots import save_all
    from tethernet_gym.tensile import run_tensile

    s = study.settings
    figs = out / "figures"
    write_csv_atomic(study.conv, out / "convergence.csv")
    write_csv_atomic(study.optima.round(5), out / "optima.csv")
    write_csv_atomic(study.sweep.round(5), out / "sensitivity.csv")

    de0_single = _single(study, "ref_x0")["de"]
    de0_noise = _noise(study, "ref_x0")["mean"]
    fig18(study.conv, de0_single, figs / "fig18_convergence.png")
    # issue 7's bar: the factor the paper's x* reaches over x = 0 in our model (single runs,
    # as results/chen2019/targets.md reports it)
    factor = _single(study, "ref_xstar")["de"] / de0_single
    fig_single_vs_ensemble(study.optima, de0_single, factor, figs / "optima_single_vs_ensemble.png")
    save_all(study.figure_runs, figs)

    rb = study.optima[(study.optima.part == "study") & (study.optima.optimizer == "rbfbs")]
    robust = study.optima[study.optima.part == "robust"]
    layout = study.optima[study.optima.part == "layout"]
    best = study.best_run
    groups = {
        "x = 0": _item(study.assessed["ref_x0"])["launches"]["de"],
        "paper's x*": _item(study.assessed["ref_xstar"])["launches"]["de"],
        "best design": _item(study.assessed[best])["launches"]["de"],
    }
    groups["RBFBS optima\n(all seeds)"] = [
        v
        for n in rb.itertuples()
        for v in _item(study.assessed[f"study_rbfbs_seed{n.seed}"])["launches"]["de"]
    ]
    if len(robust):
        groups["robust RBFBS\noptima"] = [
            v
            for n in robust.itertuples()
            for v in _item(study.assessed[f"robust_rbfbs_seed{n.seed}"])["launches"]["de"]
        ]
    fig_robustness(groups, figs / "robustness.png")
    if len(layout):
        fig_layout(study.optima, figs / "layout_all_threads.png")
    fig_sensitivity(study.sweep, figs / "sensitivity.png")

    # ---- numbers ----
    per_opt = {}
    study_opt = study.optima[study.optima.part == "study"]
    for opt, g in study_opt.groupby("optimizer", sort=False):
        kept = (g.noise_de_mean - de0_noise) / (g.single_de - de0_single)
        per_opt[opt] = {
            "median_best_de_single": float(g.single_de.median()),
            "median_best_de_noise_mean": float(g.noise_de_mean.median()),
            "median_gain_kept": float(kept.median()),
            "median_factor_single": float(g.single_de.median() / de0_single),
            "median_factor_noise": float(g.noise_de_mean.median() / de0_noise),
            "best_noise_mean": float(g.noise_de_mean.max()),
            "n": int(len(g)),
        }
    at = compare_at(study.conv, s.compare_at)
    at_budget = compare_at(study.conv, s.budget)
    ens = compare_ensembles(study_opt)
    proposals = proposal_diagnostics(study.runs, s.preset)

    facts = {
        name: {
            **{k: float(run.metrics[k]) for k in (*METRICS, "open_distance", "close_distance")},
            **_series_facts(run),
        }
        for name, run in study.figure_runs.items()
    }
    names = list(study.figure_runs)
    tensile = run_tensile().summary

    def ref(name):
        return {
            "single": _single(study, name),
            "noise": {k: _noise(study, name, k) for k in METRICS},
            "launches": _launch(study, name),
        }

    refs = {"x0": ref("ref_x0"), "xstar": ref("ref_xstar"), "best": ref(best)}
    robust_rows = []
    for kind, g in (("nominal", rb), ("robust", robust)):
        for r in g.itertuples():
            robust_rows.append(
                {
                    "objective": kind,
                    "seed": r.seed,
                    "design": r.design,
                    "single_de": r.single_de,
                    "noise_de_mean": r.noise_de_mean,
                    "launch_de_mean": r.launch_de_mean,
                    "launch_de_std": r.launch_de_std,
                    "launch_de_min": r.launch_de_min,
                }
            )
    for key, label in (("x0", "x = 0"), ("xstar", "paper's x*")):
        robust_rows.append(
            {
                "objective": label,
                "seed": -1,
                "design": "",
                "single_de": refs[key]["single"]["de"],
                "noise_de_mean": refs[key]["noise"]["de"]["mean"],
                "launch_de_mean": refs[key]["launches"]["mean"],
                "launch_de_std": refs[key]["launches"]["std"],
                "launch_de_min": refs[key]["launches"]["min"],
            }
        )
    write_csv_atomic(pd.DataFrame(robust_rows).round(4), out / "robustness.csv")

    def med(g, col):
        return float(g[col].median()) if len(g) else math.nan

    sens = {}
    nominal = study.sweep[study.sweep.parameter == "nominal"].set_index("design")
    for (p, name), g in study.sweep[study.sweep.parameter != "nominal"].groupby(
        ["parameter", "design"], sort=False
    ):
        row = {}
        for k in ("de", "flight_distance", "max_tension", "rebound_pilot_vxy", "w_max"):
            base = nominal.loc[name, f"{k}_mean"]
            row[k] = {
                f"{lv:+.2f}": float(v / base - 1) if base else math.nan
                for lv, v in zip(g.level, g[f"{k}_mean"], strict=True)
            }
        sens.setdefault(p, {})[name] = row

    return {
        "settings": asdict(s),
        "command": study.command,
        "uncontrolled": {"single_de": de0_single, "noise_de_mean": de0_noise},
        "factor_target": factor,
        "optimizers": per_opt,
        "compare_at": at,
        "compare_at_budget": at_budget,
        "compare_ensembles": ens,
        "proposals": proposals,
        "best": {
            "run": best,
            "design": study.sweep_designs["best design"],
            **{k: v for k, v in refs["best"].items()},
        },
        "references": refs,
        "figure_runs": {"names": names, "facts": facts},
        "robust": {
            "nominal": {
                "median_single_de": med(rb, "single_de"),
                "median_noise_de_mean": med(rb, "noise_de_mean"),
                "median_launch_de_mean": med(rb, "launch_de_mean"),
                "median_launch_de_std": med(rb, "launch_de_std"),
                "median_launch_de_min": med(rb, "launch_de_min"),
            },
            "robust": {
                "median_single_de": med(robust, "single_de"),
                "median_noise_de_mean": med(robust, "noise_de_mean"),
                "median_launch_de_mean": med(robust, "launch_de_mean"),
                "median_launch_de_std": med(robust, "launch_de_std"),
                "median_launch_de_min": med(robust, "launch_de_min"),
                "median_objective": med(robust, "objective_best"),
                "n": int(len(robust)),
            },
            "rows": robust_rows,
        },
        "layout": {
            "border": {
                "median_single_de": med(rb, "single_de"),
                "median_noise_de_mean": med(rb, "noise_de_mean"),
                "median_max_tension": med(rb, "noise_max_tension_mean"),
                "median_w_max": med(rb, "noise_w_max_mean"),
                "median_launch_de_mean": med(rb, "launch_de_mean"),
                "budget": s.budget,
                "n": int(len(rb)),
            },
            "all": {
                "median_single_de": med(layout, "single_de"),
                "median_noise_de_mean": med(layout, "noise_de_mean"),
                "median_max_tension": med(layout, "noise_max_tension_mean"),
                "median_w_max": med(layout, "noise_w_max_mean"),
                "median_launch_de_mean": med(layout, "launch_de_mean"),
                "budget": s.layout_budget,
                "n": int(len(layout)),
                "designs": layout.design.tolist(),
            },
        },
        "sensitivity": sens,
        "sensitivity_noise_floor": _noise_floor(study.sweep, s.sweep_members),
        "committed_benchmark": committed_benchmark(at["evaluations"]),
        "tensile": {
            k: tensile[k]
            for k in ("mean_force_N", "quasi_static_mean_force_N", "max_force_N", "energy_J")
        },
        "total_mass_kg": float(tg.get_preset(s.preset).total_mass),
    }


# -- the report --------------------------------------------------------------------------------
def _pct(ours: float, paper: float) -> str:
    if not (math.isfinite(ours) and paper):
        return ""
    return f"{ours / paper - 1:+.0%}"


def _f(v: float, nd: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "n/a"
    return f"{v:.{nd}g}"


def side_by_side(summary: dict) -> tuple[list[str], list[str]]:
    """The table of every DESIGN.md section 2 number beside ours, and the notes on each that
    differs by more than 15 % (why, and which reconstructed assumption it rests on)."""
    refs = summary["references"]
    f0, fx, fb = (summary["figure_runs"]["facts"][n] for n in summary["figure_runs"]["names"])
    s0, sx, sb = refs["x0"]["single"], refs["xstar"]["single"], refs["best"]["single"]
    nb = refs["best"]["noise"]
    lever = _levers(summary)
    rows: list[tuple[str, float | None, float, float | None, float, float, str]] = [
        # label, paper x=0, ours x=0, paper x*, ours x*, ours best (single), best ens. mean
        (
            "de (m)",
            PAPER_X0["de"],
            s0["de"],
            PAPER_XSTAR["de"],
            sx["de"],
            sb["de"],
            nb["de"]["mean"],
        ),
        (
            "de / de(x = 0)",
            None,
            1.0,
            PAPER_RATIOS["de"],
            sx["de"] / s0["de"],
            sb["de"] / s0["de"],
            nb["de"]["mean"] / refs["x0"]["noise"]["de"]["mean"],
        ),
        (
            "flight distance when w falls to 0.05 (m)",
            PAPER_X0["flight_distance"],
            s0["flight_distance"],
            PAPER_XSTAR["flight_distance"],
            sx["flight_distance"],
            sb["flight_distance"],
            nb["flight_distance"]["mean"],
        ),
        (
            "flight distance / that of x = 0",
            None,
            1.0,
            PAPER_RATIOS["flight_distance"],
            sx["flight_distance"] / s0["flight_distance"],
            sb["flight_distance"] / s0["flight_distance"],
            math.nan,
        ),
        (
            "peak internal force (N)",
            PAPER_X0["max_tension"],
            s0["max_tension"],
            PAPER_XSTAR["max_tension"],
            sx["max_tension"],
            sb["max_tension"],
            nb["max_tension"]["mean"],
        ),
        (
            "peak force / that of x = 0",
            None,
            1.0,
            PAPER_RATIOS["max_tension"],
            sx["max_tension"] / s0["max_tension"],
            sb["max_tension"] / s0["max_tension"],
            math.nan,
        ),
        (
            "distance of the peak force (m)",
            PAPER_X0["max_tension_distance"],
            s0["max_tension_distance"],
            None,
            sx["max_tension_distance"],
            sb["max_tension_distance"],
            nb["max_tension_distance"]["mean"],
        ),
        (
            "pilot speed in the xy plane at launch (m/s)",
            PAPER_X0["initial_pilot_vxy"],
            f0["initial_pilot_vxy"],
            PAPER_X0["initial_pilot_vxy"],
            fx["initial_pilot_vxy"],
            fb["initial_pilot_vxy"],
            math.nan,
        ),
        (
            "lowest pilot speed in the xy plane (m/s)",
            0.0,
            f0["min_pilot_vxy"],
            0.0,
            fx["min_pilot_vxy"],
            fb["min_pilot_vxy"],
            math.nan,
        ),
        (
            "pilot rebound speed in the xy plane (m/s)",
            PAPER_X0["rebound_pilot_vxy"],
            s0["rebound_pilot_vxy"],
            PAPER_XSTAR["rebound_pilot_vxy"],
            sx["rebound_pilot_vxy"],
            sb["rebound_pilot_vxy"],
            nb["rebound_pilot_vxy"]["mean"],
        ),
        (
            "final pilot speed along oz (m/s)",
            PAPER_X0["final_pilot_vz"],
            s0["final_pilot_vz"],
            PAPER_XSTAR["final_pilot_vz"],
            sx["final_pilot_vz"],
            sb["final_pilot_vz"],
            nb["final_pilot_vz"]["mean"],
        ),
        (
            "largest w (paper: smaller with control)",
            None,
            s0["w_max"],
            None,
            sx["w_max"],
            sb["w_max"],
            nb["w_max"]["mean"],
        ),
    ]
    lines = [
        "| quantity | paper, x = 0 | ours, x = 0 | diff. | paper, x* | ours, x* | diff. | "
        "our best, single run | our best, ensemble mean |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    notes = []
    for label, p0, o0, px, ox, ob, ne in rows:
        d0 = _pct(o0, p0) if p0 else ("" if p0 is None else f"{o0:+.2g} m/s")
        dx = _pct(ox, px) if px else ("" if px is None else f"{ox:+.2g} m/s")
        lines.append(
            f"| {label} | {_f(p0) if p0 is not None else ''} | {_f(o0)} | {d0} | "
            f"{_f(px) if px is not None else ''} | {_f(ox)} | {dx} | {_f(ob)} | "
            f"{_f(ne)} |"
        )
        for which, paper, ours in (("x = 0", p0, o0), ("x*", px, ox)):
            if paper and math.isfinite(ours) and abs(ours / paper - 1) > 0.15:
                notes.append(_note(label, which, paper, ours, lever, summary))
    w0, wx = s0["w_max"], sx["w_max"]
    notes.append(
        f"- **largest w**: the paper reports only that it is smaller with control; "
        f"ours falls from {w0:.2f} (x = 0) to {wx:.2f} (x*) and {sb['w_max']:.2f} "
        f"(our best design): {'the same direction' if wx < w0 else 'NOT the same'}."
    )
    return lines, notes


#: Why each quantity that misses the paper by more than 15 % misses it, and which
#: reconstructed value it rests on (the sweep names the strongest lever).
WHY = {
    "peak internal force (N)": (
        "A 566 N peak needs lines about ten times stiffer than the rest of the paper's "
        "numbers allow at a 1e-4 s step (docs/parameters.md): the calibration traded the peak "
        "force for de and the rebound. It rests on diagonal_EA and riser_EA (calibrated) and "
        "the 0.21 kg net mass (inferred); chen2019-stiff reaches the paper's peak with lines "
        "too heavy for the net. The ratio to the uncontrolled peak, the paper's own measure, "
        "agrees."
    ),
    "flight distance / that of x = 0": "Follows from the two flight distances.",
}


def _why(label: str, which: str, summary: dict) -> str:
    """Why a quantity misses the paper, from our own runs where the numbers can say it."""
    if label in WHY:
        return WHY[label]
    facts = summary["figure_runs"]["facts"]
    f0, fx = (facts[n] for n in summary["figure_runs"]["names"][:2])
    if label.startswith("flight distance") and which == "x = 0":
        left = PAPER_X0["flight_distance"] - (f0["open_distance"] + PAPER_X0["de"])
        return (
            "The paper gives no number here: 'about 20 m' is DESIGN.md's reading of 'about "
            "120 m ... almost 6 times of that without control', so anything from 20 to about "
            "22 m fits it. With our opening distance "
            f"({f0['open_distance']:.1f} m) the paper's {PAPER_X0['de']} m window would end at "
            f"{f0['open_distance'] + PAPER_X0['de']:.1f} m and leave {left:.1f} m for w to fall "
            f"from 0.6 to 0.05; our net, rebounding at about the paper's speed, takes "
            f"{f0['flight_distance'] - f0['close_distance']:.1f} m. Our distance follows the "
            "centre of mass of the whole 1.85 kg system (distance_reference='system', "
            "inferred), which moves at a constant 12.5 m/s, so flight distance is a time."
        )
    if label.startswith("flight distance"):
        closing = fx["flight_distance"] - fx["close_distance"]
        paper_closing = PAPER_XSTAR["flight_distance"] - (fx["open_distance"] + PAPER_XSTAR["de"])
        ratio = fx["rebound_pilot_vxy"] / 1.03
        return (
            f"Our x*'s window matches the paper's, but after it our net falls from w = 0.6 to "
            f"0.05 within {closing:.1f} m of flight, the paper's within about "
            f"{paper_closing:.0f} m (120 m less its window and our opening distance). The net "
            f"closes at the speed it rebounds with, {fx['rebound_pilot_vxy']:.2f} against "
            f"1.03 m/s: closing {ratio:.2f} times slower would take {closing * ratio:.0f} m, a "
            f"flight of {fx['close_distance'] + closing * ratio:.0f} m. The flight shortfall "
            "and the rebound excess are one discrepancy: the energy left in the net once the "
            "stitches are spent, which rests on the band geometry (band_end_ratio, stitch_lag, "
            "band_start_ratio) and band_damping_time, all calibrated."
        )
    if label.startswith("pilot rebound"):
        return (
            "A residual of under 2 m/s from 14.14 m/s: the paper's qualitative claim (rebound "
            "tamed) holds, the absolute number is small. It is the energy left in the net once "
            "the stitches are spent, the same discrepancy as the flight distance (see there); "
            "it rests on the calibrated band geometry and damping."
        )
    return ""


def _levers(summary: dict) -> dict[tuple[str, str], list[tuple[str, float, list[float]]]]:
    """For each metric and design, the sweep parameters by how much they move its ensemble
    mean: (parameter, its largest relative change, the changes at every level)."""
    keymap = {
        "de (m)": "de",
        "flight distance when w falls to 0.05 (m)": "flight_distance",
        "peak internal force (N)": "max_tension",
        "pilot rebound speed in the xy plane (m/s)": "rebound_pilot_vxy",
    }
    out = {}
    for label, key in keymap.items():
        for design, which in (("uncontrolled", "x = 0"), ("paper's x*", "x*")):
            moves = []
            for p, by_design in summary["sensitivity"].items():
                changes = [
                    v for v in by_design.get(design, {}).get(key, {}).values() if math.isfinite(v)
                ]
                if changes:
                    moves.append((p, max(changes, key=abs), changes))
            out[(label, which)] = sorted(moves, key=lambda m: -abs(m[1]))
    return out


def _note(label: str, which: str, paper: float, ours: float, lever: dict, summary: dict) -> str:
    why = _why(label, which, summary)
    moves = lever.get((label, which), [])
    sweep = ""
    if moves:
        listed = ", ".join(f"`{p}` ({v:+.0%})" for p, v, _ in moves[:3])
        need = paper / ours - 1
        sweep = (
            f" In the sweep (section 5) it moves most with {listed}, the largest change "
            "of its ensemble mean over the levels"
        )
        if not any(v * need > 0 and abs(v) >= abs(need) for _, _, levels in moves for v in levels):
            sweep += (
                f"; matching the paper needs {need:+.0%}, more than any one "
                "reconstructed value moves it within the sweep"
            )
        sweep += "."
    return (
        f"- **{label}, {which}**: ours {ours:.3g} against {paper:g} "
        f"({ours / paper - 1:+.0%}). {why}{sweep}"
    )


def _noise_floor(sweep: pd.DataFrame, members: int) -> float:
    """Twice the standard error of the difference of two ``members``-run ensemble means of
    the best design's de, relative to its nominal mean: sweep changes below it are within the
    start-noise scatter, not an effect of the parameter."""
    nominal = sweep[(sweep.parameter == "nominal") & (sweep.design == "best design")]
    if nominal.empty or not members:
        return math.nan
    row = nominal.iloc[0]
    return float(2 * math.sqrt(2 / members) * row.de_std / row.de_mean)


def committed_benchmark(
    evaluations: int, root: Path = ROOT / "results" / "benchmark"
) -> dict | None:
    """TetherNet-v0's medians and RBFBS's pairwise tests at ``evaluations`` from the committed
    benchmark (``python -m benchmarks.run_committed``), which issue 7 asks RBFBS to be judged
    against; ``None`` when it has not been run or has no such budget. Its values are -de."""
    tables = root / "tables"
    try:
        budget = pd.read_csv(tables / "budget_table.csv")
        tests = pd.read_csv(tables / "pairwise_tests.csv")
    except FileNotFoundError:
        return None
    rows = budget[(budget.problem == "tethernet-v0") & (budget.budget == evaluations)]
    if "rbfbs" not in set(rows.optimizer):
        return None
    tests = tests[(tests.problem == "tethernet-v0") & (tests.budget == evaluations)]
    out = {
        "path": root.relative_to(ROOT).as_posix() if root.is_relative_to(ROOT) else str(root),
        "evaluations": int(evaluations),
        "optimizers": {},
    }
    for r in rows.itertuples():
        pair = tests[
            ((tests.optimizer_a == r.optimizer) & (tests.optimizer_b == "rbfbs"))
            | ((tests.optimizer_a == "rbfbs") & (tests.optimizer_b == r.optimizer))
        ]
        out["optimizers"][r.optimizer] = {
            "median_de": float(-r.median),
            "runs": int(r.runs),
            "p_holm": float(pair.p_holm.iloc[0]) if len(pair) else math.nan,
        }
    return out


def _committed_benchmark_sentence(bench: dict | None) -> str:
    if bench is None:
        return (
            " The committed benchmark (`results/benchmark/`) has no TetherNet-v0 results at "
            "this budget to compare with."
        )
    opts = bench["optimizers"]
    rbm = opts["rbfbs"]["median_de"]
    n = bench["evaluations"]
    above = sorted(
        ((o, v) for o, v in opts.items() if o != "rbfbs" and v["median_de"] > rbm),
        key=lambda kv: -kv[1]["median_de"],
    )
    below = [LABELS.get(o, o) for o, v in opts.items() if o != "rbfbs" and v["median_de"] <= rbm]
    text = (
        f" In the committed benchmark (`{bench['path']}/`, {opts['rbfbs']['runs']} seeds) "
        f"RBFBS's median best de at {n} evaluations is {rbm:.1f} m"
    )
    if above:
        text += ", beaten by " + "; ".join(
            f"{LABELS.get(o, o)} by {v['median_de'] - rbm:.1f} m ({v['median_de']:.1f} m, "
            f"Holm p = {v['p_holm']:.2g})"
            for o, v in above
        )
    else:
        text += ", at least as high as every baseline's"
    if below:
        text += "; it is at least as high as " + ", ".join(below)
    return text + "."


def _verdicts(summary: dict) -> dict[str, str]:
    """The plain-language answers to issue 7's questions, from the numbers."""
    s = summary["settings"]
    at = summary["compare_at"]["optimizers"]
    ens = summary["compare_ensembles"]
    rb = summary["optimizers"]["rbfbs"]
    rbm = at["rbfbs"]["median"]
    bar = summary["factor_target"]
    out = {}
    out["factor"] = (
        f"Median over the {rb['n']} RBFBS seeds of the best design's de over the uncontrolled "
        f"net's: **{rb['median_factor_single']:.2f}x** judged the paper's way (single runs), "
        f"**{rb['median_factor_noise']:.2f}x** on ensemble means (issue 7 asks for at least "
        f"the factor the paper's x* reaches in our model, {bar:.2f}x in single runs: "
        f"{'met' if rb['median_factor_single'] >= bar else 'NOT met'} judged the paper's way, "
        f"{'met' if rb['median_factor_noise'] >= bar else 'not met'} on ensemble means)."
    )
    beaten = {o: v for o, v in at.items() if o != "rbfbs" and v["median"] > rbm}
    n = summary["compare_at"]["evaluations"]
    if beaten:
        parts = [
            f"{LABELS.get(o, o)} by {v['median'] - rbm:.1f} m ({v['median']:.1f} "
            f"against {rbm:.1f} m, Holm-corrected Mann-Whitney p = {v['p_holm']:.2g})"
            for o, v in sorted(beaten.items(), key=lambda kv: -kv[1]["median"])
        ]
        text = (
            f"At {n} evaluations RBFBS's median best de ({rbm:.1f} m) is beaten by "
            + "; ".join(parts)
            + "."
        )
    else:
        text = (
            f"At {n} evaluations RBFBS's median best de ({rbm:.1f} m) is at least as high "
            "as every baseline's."
        )
    ens_beaten = [o for o, v in ens.items() if o != "rbfbs" and v["rbfbs_minus"] < 0]
    text += (
        f" Judged on the ensemble mean of each run's final design (after {s['budget']} "
        "evaluations), RBFBS's median is "
        + (
            f"{ens['rbfbs']['median']:.1f} m, below "
            + ", ".join(
                f"{LABELS.get(o, o)} ({ens[o]['median']:.1f} m, p = {ens[o]['p_holm']:.2g})"
                for o in ens_beaten
            )
            if ens_beaten
            else f"{ens['rbfbs']['median']:.1f} m, the highest"
        )
        + "."
    )
    sig = ", ".join(LABELS.get(o, o) for o, v in at.items() if o != "rbfbs" and v["p_holm"] < 0.05)
    text += (
        f" Significant at 5 % after Holm's correction at {n} evaluations: {sig}."
        if sig
        else f" None of the differences at {n} evaluations is significant at 5 % after "
        "Holm's correction."
    )
    text += _committed_benchmark_sentence(summary.get("committed_benchmark"))
    out["baselines"] = text

    rob = summary["robust"]
    refs = summary["references"]
    nom, rbt = rob["nominal"], rob["robust"]
    l0 = refs["x0"]["launches"]["mean"]
    kept = (nom["median_launch_de_mean"] - l0) / (
        nom["median_single_de"] - refs["x0"]["single"]["de"]
    )
    text = (
        f"Under the launch scatter the nominal RBFBS optima keep {kept:.0%} of their "
        f"single-run gain over the uncontrolled net (median launch mean "
        f"{nom['median_launch_de_mean']:.1f} m against {nom['median_single_de']:.1f} m "
        f"single-run; uncontrolled {l0:.1f} m), with a spread of "
        f"{nom['median_launch_de_std']:.1f} m and a worst launch of "
        f"{nom['median_launch_de_min']:.1f} m (medians over seeds)."
    )
    if rbt["n"]:
        better = rbt["median_launch_de_mean"] > nom["median_launch_de_mean"]
        text += (
            f" The robust-objective optima reach a held-out launch mean of "
            f"{rbt['median_launch_de_mean']:.1f} m ("
            f"{'above' if better else 'not above'} the nominal optima's "
            f"{nom['median_launch_de_mean']:.1f} m), spread "
            f"{rbt['median_launch_de_std']:.1f} m, worst {rbt['median_launch_de_min']:.1f} "
            f"m; judged the paper's way (one nominal run) they give "
            f"{rbt['median_single_de']:.1f} m against the nominal optima's "
            f"{nom['median_single_de']:.1f} m."
        )
    out["robust"] = text

    lay = summary["layout"]
    b, a = lay["border"], lay["all"]
    if a["n"]:
        beats = a["median_noise_de_mean"] > b["median_noise_de_mean"]
        out["layout"] = (
            f"Bands on every thread ({a['n']} RBFBS runs, {a['budget']} evaluations in 25-D) "
            f"against the border layout ({b['n']} runs, {b['budget']} evaluations in 5-D), "
            f"medians: de {a['median_single_de']:.1f} against {b['median_single_de']:.1f} m "
            f"single-run and {a['median_noise_de_mean']:.1f} against "
            f"{b['median_noise_de_mean']:.1f} m on ensemble means "
            f"({'beats' if beats else 'does not beat'} the border layout on de); "
            f"peak force {a['median_max_tension']:.0f} against "
            f"{b['median_max_tension']:.0f} N "
            f"({'lower' if a['median_max_tension'] < b['median_max_tension'] else 'not lower'}); "
            f"largest w {a['median_w_max']:.2f} against {b['median_w_max']:.2f} "
            f"({'kept higher' if a['median_w_max'] > b['median_w_max'] else 'not kept higher'}"
            f"; uncontrolled {refs['x0']['noise']['w_max']['mean']:.2f})."
        )
    sens = summary["sensitivity"]
    moves = []
    for p, by in sens.items():
        ch = [v for v in by.get("best design", {}).get("de", {}).values() if math.isfinite(v)]
        if ch:
            moves.append((p, max(ch, key=abs)))
    moves.sort(key=lambda m: -abs(m[1]))
    floor = summary.get("sensitivity_noise_floor", math.nan)
    big = [f"`{p}` ({v:+.0%})" for p, v in moves if abs(v) >= 0.15]
    small = [f"`{p}`" for p, v in moves if abs(v) < floor]
    out["sensitivity"] = (
        "The best design's ensemble-mean de moves by 15 % or more with "
        + (", ".join(big) if big else "none of the values")
        + " (largest change over the levels)"
    )
    if math.isfinite(floor):
        out["sensitivity"] += (
            f"; within the start-noise scatter (under {floor:.0%}, twice the standard error "
            f"of a difference of two {s['sweep_members']}-run means) it stays with "
            + (", ".join(small) if small else "none of them")
        )
    out["sensitivity"] += "."
    return out


def render_report(summary: dict) -> str:
    s = summary["settings"]
    un = summary["uncontrolled"]
    at = summary["compare_at"]
    opts = summary["optimizers"]
    best = summary["best"]
    refs = summary["references"]
    rob = summary["robust"]
    lay = summary["layout"]
    tm = summary.get("timings", {})
    table, notes = side_by_side(summary)
    verdict = _verdicts(summary)
    ens = summary["compare_ensembles"]

    lines = [
        "# The paper's study, reproduced and extended (issue 7)",
        "",
        f"Written by `{summary['command']}` ({s['seeds']} seeds, {s['budget']} evaluations "
        f"per run on TetherNet-v0 with the `{s['preset']}` preset). Every number below comes "
        "from the files beside this one: `convergence.csv` (best de after every evaluation of "
        "every run), `optima.csv` (each run's best design judged three ways), "
        "`robustness.csv`, `sensitivity.csv`, `summary.json`, `figures/`.",
        "",
        "Three ways to judge a design, used throughout: **single run**, one deterministic "
        "deployment, what `TetherNet-v0` returns and what the paper reports; **ensemble "
        f"mean**, {s['members']} runs with {s['noise'] * 1e3:g} mm of start noise on the folded "
        "knots (the deployment is chaotic in the design: designs 1e-7 apart differ in de by "
        "tens of per cent, so an optimiser's single-run best is partly luck); **launch "
        f"scatter**, {s['heldout_launches']} held-out `TetherNetRobust-v0` launches (speed "
        "+-10 %, angle +-5 deg, stitch stiffness +-20 %, plus the start noise), the same "
        "launches for every design.",
        "",
        "## In short",
        "",
        f"- {verdict['factor']}",
        f"- {verdict['baselines']}",
        f"- {verdict['robust']}",
        *([f"- {verdict['layout']}"] if "layout" in verdict else []),
        f"- {verdict['sensitivity']}",
        "",
        "## 1. The study: RBFBS with the paper's settings (Fig. 18)",
        "",
        "RBFBS: n0 = 12 Latin-hypercube points, c = 0.8, NSGA-II and JADE with population "
        "100 x 100 generations, three points per iteration (docs/optimizers.md); "
        f"{s['seeds']} seeds x {s['budget']} evaluations. Baselines at the same budget and "
        "seeds, with their registry defaults (docs/optimizers.md).",
        "",
        "![Fig. 18](figures/fig18_convergence.png)",
        "",
        f"| optimiser | median best de at {at['evaluations']} evals (m) [quartiles] | "
        f"RBFBS minus it at {at['evaluations']} (m), Holm p | median best de at {s['budget']} "
        "| final best design, ensemble mean (median over seeds) | RBFBS minus it, ensemble "
        "(m), Holm p | share of the single-run gain over x = 0 kept on the ensemble |",
        "|---|---|---|---|---|---|---|",
    ]
    for opt, v in at["optimizers"].items():
        o = opts[opt]
        e = ens[opt]
        c1 = "" if opt == "rbfbs" else f"{v['rbfbs_minus']:+.1f}, p = {v['p_holm']:.2g}"
        c2 = "" if opt == "rbfbs" else f"{e['rbfbs_minus']:+.1f}, p = {e['p_holm']:.2g}"
        lines.append(
            f"| {LABELS.get(opt, opt)} | {v['median']:.1f} [{v['q1']:.1f}, {v['q3']:.1f}] | "
            f"{c1} | {summary['compare_at_budget']['optimizers'][opt]['median']:.1f} | "
            f"{o['median_best_de_noise_mean']:.1f} | {c2} | {o['median_gain_kept']:.0%} |"
        )
    lines += [
        "",
        f"Uncontrolled net: de = {un['single_de']:.2f} m single run, "
        f"{un['noise_de_mean']:.2f} m ensemble mean.",
        "",
        f"These are this study's own runs ({s['seeds']} seeds, the same seeds for every "
        "optimiser; the committed benchmark's are compared in the verdict above); the "
        f"best-so-far at {at['evaluations']} evaluations is read from runs "
        f"of {s['budget']}, which for NSGA-II means a population sized for the longer budget "
        "(`clip(budget // 10, 10, 40)`).",
        "",
        "What the single-run numbers hide: every optimiser's best design loses part of its "
        "lead when it is run again with 0.1 mm of start noise, because the best of many "
        "chaotic evaluations is an extreme value (selection on noise). The ensemble mean of "
        "the design each run ended with is the fairer ranking.",
        "",
        "![single run against ensemble](figures/optima_single_vs_ensemble.png)",
        "",
        *_proposal_lines(summary),
        "### Figs. 19-25: uncontrolled net, the paper's x*, our best design",
        "",
        "Our best design is the RBFBS optimum whose ensemble mean is highest "
        f"(`{best['run']}`; chosen on the ensemble, so judge it on the independent launch "
        f"scatter of section 3): x = [{', '.join(f'{v:.3f}' for v in best['design'])}]; "
        f"single run de = {best['single']['de']:.1f} m, ensemble mean "
        f"{best['noise']['de']['mean']:.1f} +- {best['noise']['de']['std']:.1f} m.",
        "",
        "![Fig. 19](figures/fig19_expanded_area.png)",
        "![Fig. 21](figures/fig21_pilot_trajectories.png)",
        "![Figs. 22-23](figures/fig22_23_pilot_speeds.png)",
        "![Figs. 24-25](figures/fig24_25_peak_tension.png)",
        "",
        "Net shapes (Fig. 20): `figures/fig20_net_shapes_*.png`.",
        "",
        "## 2. Side by side with the paper (DESIGN.md section 2)",
        "",
        "Single deterministic runs unless marked; differences relative to the paper's value "
        "(for a paper value of 0, the difference in m/s). The lowest xy speed is the pilots' "
        "mean speed at the 0.01 s sampling.",
        "",
        *table,
        "",
        "Differences above 15 %:",
        "",
        *notes,
        "- **our best design** is not the paper's design but an optimum of our reconstructed "
        "model over the same box: that RBFBS finds designs far better than x* in it (on "
        "ensembles too) says the paper's x* is not an optimum of our reconstruction; its "
        "column is there for scale, not as a reproduction target.",
        "",
        "Also reported by the paper:",
        "",
        "| quantity | paper | ours | note |",
        "|---|---|---|---|",
        f"| total mass (kg) | 1.85 | {summary['total_mass_kg']:.3f} | pilot and net masses "
        "inferred from it |",
        "| stitch mass (kg) | about 5e-5, negligible | 0 | stitches are massless in the model |",
        "| RBFBS settings | n0 = 12 LHS, c = 0.8, NSGA-II and JADE 100 x 100, DE F = 0.5, "
        "CR = 0.9, 3 points per iteration | the same (RBFBS defaults) | |",
        f"| EDB tensile test mean force (N) | 4.82 simulated, 4.69 measured | "
        f"{summary['tensile']['mean_force_N']:.2f} | "
        f"{summary['tensile']['mean_force_N'] / 4.82 - 1:+.0%}: eqs. (1)-(5) with the printed "
        f"values give {summary['tensile']['quasi_static_mean_force_N']:.2f} N "
        "quasi-statically, so they cannot give 4.8 N over the stroke (docs/model.md); a "
        "question of the printed test parameters, not of Table 1 |",
        "| tensile test Pearson correlation | 0.60 | n/a | needs the measured curve, which "
        "the paper does not publish |",
        "",
        "## 3. Robustness of the optimum",
        "",
        verdict["robust"],
        "",
        "| design | single run | ensemble mean | launch scatter: mean | std | worst |",
        "|---|---|---|---|---|---|",
    ]
    for key, label in (
        ("x0", "uncontrolled, x = 0"),
        ("xstar", "paper's x*"),
        ("best", "our best design"),
    ):
        r = refs[key]
        lines.append(
            f"| {label} | {r['single']['de']:.1f} | {r['noise']['de']['mean']:.1f} | "
            f"{r['launches']['mean']:.1f} | {r['launches']['std']:.1f} | "
            f"{r['launches']['min']:.1f} |"
        )
    nom, robv = rob["nominal"], rob["robust"]
    lines.append(
        f"| RBFBS nominal optima, median of {s['seeds']} | "
        f"{nom['median_single_de']:.1f} | {nom['median_noise_de_mean']:.1f} | "
        f"{nom['median_launch_de_mean']:.1f} | {nom['median_launch_de_std']:.1f} | "
        f"{nom['median_launch_de_min']:.1f} |"
    )
    if robv["n"]:
        lines.append(
            f"| RBFBS robust optima, median of {robv['n']} | "
            f"{robv['median_single_de']:.1f} | {robv['median_noise_de_mean']:.1f} | "
            f"{robv['median_launch_de_mean']:.1f} | "
            f"{robv['median_launch_de_std']:.1f} | {robv['median_launch_de_min']:.1f} |"
        )
        lines += [
            "",
            "The robust runs: RBFBS with its paper settings on TetherNetRobust-v0's reward, "
            f"the mean de over K = {s['robust_launches']} launches, {s['robust_budget']} "
            f"evaluations ({s['robust_budget'] * s['robust_launches']} deployments) per seed, "
            f"{robv['n']} seeds. Each run draws its K launches once (reset seed fixed: common "
            "random numbers, so the objective is deterministic and the surrogate can "
            "interpolate it) and its optimum is then judged on the held-out launches that "
            "judge every design here. Its in-sample objective at the optimum (median over "
            f"seeds) was {robv['median_objective']:.1f} m; the gap to the held-out mean is the "
            "overfit to K launches. Per-seed rows: `robustness.csv`.",
        ]
    lines += [
        "",
        "![robustness](figures/robustness.png)",
        "",
    ]
    if lay["all"]["n"]:
        lines += [
            "## 4. Bands on every thread (the paper's conclusion)",
            "",
            '`band_layout="all"`: a band beside every grid thread (180 bands), the design '
            "vector reduced by the square's 8 symmetries to 25 classes. RBFBS with the paper's "
            "settings; medians over seeds, peak force and largest w as ensemble means.",
            "",
            verdict["layout"],
            "",
            "| layout | runs x evaluations | de single run | de ensemble mean | "
            "de launch scatter mean | peak force (N) | largest w |",
            "|---|---|---|---|---|---|---|",
        ]
        for key, label in (("border", "border (paper), 5-D"), ("all", "every thread, 25-D")):
            v = lay[key]
            lines.append(
                f"| {label} | {v['n']} x {v['budget']} | {v['median_single_de']:.1f} "
                f"| {v['median_noise_de_mean']:.1f} | "
                f"{v['median_launch_de_mean']:.1f} | {v['median_max_tension']:.0f} | "
                f"{v['median_w_max']:.2f} |"
            )
        lines += [
            f"| uncontrolled | | {refs['x0']['single']['de']:.1f} | "
            f"{refs['x0']['noise']['de']['mean']:.1f} | {refs['x0']['launches']['mean']:.1f} | "
            f"{refs['x0']['noise']['max_tension']['mean']:.0f} | "
            f"{refs['x0']['noise']['w_max']['mean']:.2f} |",
            "",
            "In the 25-D vector the border bands are classes 0, 1, 3, 5, 7 (the orbits are "
            "ordered by their distance from the border, and the spokes that leave the border "
            "count as on it); the border layout is the subspace with every other class 0.",
            "",
            "![layout](figures/layout_all_threads.png)",
            "",
        ]
    lines += [
        "## 5. Sensitivity to the reconstructed Table 1 values",
        "",
        "One at a time, each value of the preset scaled by "
        f"{', '.join(f'{100 * v:+.0f} %' for v in s['sweep_levels'])}; "
        "`band_start_ratio` is 0 in the preset (the bands engage from the stowed state), so a "
        "relative change does nothing: it moves up by the positive levels times the band's "
        "stroke (band_end_ratio) instead. `thread_EA` (contour and inner mesh) and "
        "`diagonal_EA` (corner-to-corner lines) are swept separately. `stitch_lag` is capped "
        f"at 1. Each point is the mean of {s['sweep_members']} start-noise runs, for our best "
        "design, the paper's x* and the uncontrolled net (the designs stay fixed: an optimum "
        "re-tuned to the changed net would lose less).",
        "",
        verdict["sensitivity"],
        "",
        "![sensitivity](figures/sensitivity.png)",
        "",
        *_sensitivity_table(summary),
        "",
        "## Cost of this run",
        "",
        f"Wall time {tm.get('wall_s', math.nan) / 60:.1f} min with {tm.get('workers')} workers "
        f"on {tm.get('cpu_count')} cores (load average {_load(tm.get('load_average_start'))} "
        f"at the start, {_load(tm.get('load_average_end'))} at the end: a shared machine); "
        f"{tm.get('jobs_computed')} jobs computed, {tm.get('jobs_from_cache')} taken from "
        "the cache (`cache/`, not committed); the jobs' own wall times sum to "
        f"{tm.get('job_seconds', math.nan) / 60:.1f} min.",
        "",
        *_last_full(tm),
    ]
    return "\n".join(lines)


#: One line each for the project README: why a quantity misses the paper by over 15 %.
SHORT_WHY = {
    "flight distance when w falls to 0.05 (m)": "x = 0: the paper's 'about 20 m' is a reading "
    "of 'almost 6 times'; x*: after the de window our net closes at its rebound speed, faster "
    "than the paper's, so the flight shortfall and the rebound excess are one discrepancy "
    "(calibrated band geometry)",
    "flight distance / that of x = 0": "follows from the flight distances",
    "peak internal force (N)": "a 566 N peak needs lines about ten times stiffer than a net of "
    "0.21 kg allows (diagonal_EA, riser_EA calibrated; chen2019-stiff reaches it); the ratio "
    "to the uncontrolled peak agrees",
    "pilot rebound speed in the xy plane (m/s)": "x*: a residual of under 2 m/s from "
    "14.14 m/s, the same discrepancy as its flight distance",
}


def render_readme_section(summary: dict) -> str:
    """The text proposed for the project README: the side-by-side table and a summary."""
    table, _ = side_by_side(summary)
    verdict = _verdicts(summary)
    s = summary["settings"]
    misses = []
    for label, why in SHORT_WHY.items():
        if any(f"**{label}," in n for n in side_by_side(summary)[1]):
            misses.append(f"{label.split(' (')[0]}: {why}")
    lines = [
        "## The paper's study, reproduced",
        "",
        f"`{summary['command']}` ([results/paper/README.md](results/paper/README.md), "
        "[docs/paper_study.md](docs/paper_study.md)) reruns Chen et al.'s optimisation: RBFBS "
        f"with the paper's settings and five baselines, {s['seeds']} seeds x {s['budget']} "
        "evaluations on TetherNet-v0, every optimum judged on one deterministic run (the "
        "paper's way), on an ensemble of start-noise runs and under launch scatter; then RBFBS "
        "on the robust objective, bands on every thread (25-D) and a sensitivity sweep of the "
        "reconstructed Table 1. Single deterministic runs unless marked:",
        "",
        *table,
        "",
        "Over 15 % from the paper: " + "; ".join(misses) + "." if misses else "",
        "",
        f"- {verdict['factor']}",
        f"- {verdict['baselines']}",
        f"- {verdict['robust']}",
        *([f"- {verdict['layout']}"] if "layout" in verdict else []),
        f"- {verdict['sensitivity']}",
        "",
    ]
    return "\n".join(lines)


def _proposal_lines(summary: dict) -> list[str]:
    """Why RBFBS trails here: where its points go, beside the baselines'."""
    prop = summary.get("proposals", {})
    if "rbfbs" not in prop:
        return []
    rb = prop["rbfbs"]
    rnd = prop.get("random", {})
    lines = [
        "Why RBFBS trails on this objective, most likely: it interpolates every value "
        "exactly (eqs. 15-19 have no smoothing term), and the exact interpolant of a chaotic "
        "objective overshoots between and beyond the points, so its predicted minima lie away "
        "from the data. Consistent with that: after its 12 initial points, "
        f"{rb['share_on_boundary']:.0%} of RBFBS's points have a coordinate "
        "on the box's boundary and they lie a median "
        f"{rb['median_distance_to_best']:.2f} (unit box) from the best point evaluated so "
        "far"
        + (f", further than random search's {rnd['median_distance_to_best']:.2f}" if rnd else "")
        + ": it neither exploits its best region nor samples the box evenly. On the smooth "
        "test functions (results/optimizers/) the same code beats the published GPEME on "
        "three of four.",
        "",
        "| optimiser | median distance of a new point to the best so far (unit box) | "
        "points with a coordinate on the boundary |",
        "|---|---|---|",
    ]
    for opt, v in prop.items():
        lines.append(
            f"| {LABELS.get(opt, opt)} | {v['median_distance_to_best']:.2f} | "
            f"{v['share_on_boundary']:.0%} |"
        )
    return [*lines, ""]


def _last_full(tm: dict) -> list[str]:
    last = tm.get("last_full_computation")
    if (
        not last
        or last.get("jobs_computed") == tm.get("jobs_computed")
        and tm.get("jobs_from_cache") == 0
    ):
        return []
    return [
        f"The last invocation that computed every job (`{last.get('command')}`, finished "
        f"{last.get('finished')}) took {last.get('wall_s', math.nan) / 60:.1f} min "
        f"(load average {_load(last.get('load_average_start'))} at its start); "
        "`runs_log.json` lists every invocation.",
        "",
    ]


def _load(v: Any) -> str:
    return "n/a" if not v else f"{v[0]:.1f}"


def _sensitivity_table(summary: dict) -> list[str]:
    sens = summary["sensitivity"]
    lines = [
        "Relative change of the ensemble-mean de at the extreme levels:",
        "",
        "| parameter | best design | paper's x* | uncontrolled |",
        "|---|---|---|---|",
    ]
    for p, by in sens.items():
        cells = []
        for name in ("best design", "paper's x*", "uncontrolled"):
            ch = by.get(name, {}).get("de", {})
            cells.append(
                " / ".join(
                    f"{lv}: {v:+.0%}"
                    for lv, v in ch.items()
                    if abs(float(lv)) >= 0.2 - 1e-9 or p == "band_start_ratio"
                )
            )
        lines.append(f"| `{p}` | " + " | ".join(cells) + " |")
    return lines


# -- command line ----------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (the project's convention)
        print(f"paper_study: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    ap = _Parser(prog="python -m benchmarks.paper_study", description=__doc__.split("\n")[0])
    ap.add_argument(
        "--quick",
        action="store_true",
        help="the same pipeline with small settings (under 5 min); writes "
        "results/paper/quick unless --out is given",
    )
    ap.add_argument("--out", type=Path, default=None, help="output folder (results/paper)")
    ap.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="processes running jobs (default: the cores)",
    )
    ap.add_argument("--seeds", type=int, default=None, help="seeds of the study (override)")
    ap.add_argument("--budget", type=int, default=None, help="evaluations per run (override)")
    ap.add_argument("--fresh", action="store_true", help="delete the caches first")
    ap.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error(f"--workers={args.workers}: expected an integer >= 1")
    settings = QUICK if args.quick else FULL
    try:
        if args.seeds is not None:
            settings = replace(settings, seeds=args.seeds)
        if args.budget is not None:
            settings = replace(
                settings, budget=args.budget, compare_at=min(settings.compare_at, args.budget)
            )
    except ValueError as exc:
        ap.error(f"--{str(exc).split('=')[0]}: {exc}")
    out = args.out or (ROOT / "results" / "paper" / ("quick" if args.quick else ""))
    command = " ".join(
        ["python -m benchmarks.paper_study", *(argv if argv is not None else sys.argv[1:])]
    )
    summary = run_study(settings, out, workers=args.workers, fresh=args.fresh, command=command)
    if args.json:
        print(json.dumps(_clean(summary)))
    else:
        _log(f"wrote {out}/README.md ({summary['timings']['wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
