"""The paper's study end to end, and past it where the paper points (issue 7).

    python -m studies.paper_study                 # full study, about 15-30 min on 2 cores
    python -m studies.paper_study --quick         # the same pipeline, small, under 5 min
    python -m studies.paper_study --fresh         # forget the caches first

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

This module runs the jobs and reduces them to ``summary.json``; ``paper_figures`` draws the
study's own figures and ``paper_report`` writes the report from the summary alone;
``paper_values`` holds the paper's published numbers.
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

from studies.paper_figures import (
    fig18,
    fig_layout,
    fig_robustness,
    fig_sensitivity,
    fig_single_vs_ensemble,
)
from studies.paper_report import render_readme_section, render_report
from studies.paper_values import X_STAR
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
    from optimizers.problems import env_problem
    from tethernet_gym.problem import tethernet_problem

    overrides = dict(objective.get("overrides", {}))
    if objective["type"] == "nominal":
        # TetherNet-v0's reward for a float64 design is exactly this simulator call
        return tethernet_problem(objective["preset"], snapshot_interval=0.0, **overrides)
    if objective["type"] == "robust":
        return env_problem(
            "TetherNetRobust-v0",
            reset_seed=objective["reset_seed"],
            exact_actions=True,  # the float64 design, as judged afterwards, not its float32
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
    benchmark (``python -m studies.run_committed``), which issue 7 asks RBFBS to be judged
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
    command: str = "python -m studies.paper_study",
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


# -- command line ----------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2 (the project's convention)
        print(f"paper_study: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def main(argv: list[str] | None = None) -> int:
    ap = _Parser(prog="python -m studies.paper_study", description=__doc__.split("\n")[0])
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
        ["python -m studies.paper_study", *(argv if argv is not None else sys.argv[1:])]
    )
    summary = run_study(settings, out, workers=args.workers, fresh=args.fresh, command=command)
    if args.json:
        print(json.dumps(_clean(summary)))
    else:
        _log(f"wrote {out}/README.md ({summary['timings']['wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
