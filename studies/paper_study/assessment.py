"""Designs judged on ensembles: each optimum, the references and the sensitivity sweep.

A job judges designs three ways: one deterministic TetherNet-v0 step (the paper's way), an
ensemble of start-noise runs, and (if ``launches``) TetherNetRobust-v0's held-out launches. Each
job is one batched simulator call (``simulate_launches`` spreads it over the cores), run in
this process; its result goes atomically to ``CACHE/FOLDER/NAME.json`` keyed by the job and the
code hash, so a rerun reuses every finished job and a killed study loses at most the job it was
computing. (The optimisation runs are the benchmark suite's: ``optimisation``.)
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.runner import code_hash
from studies.paper_study.settings import HELDOUT_SEED, METRICS, Settings
from studies.paper_values import X_STAR
from tethernet_gym.io import write_json_atomic


def _normal(obj: Any) -> Any:
    """The JSON form of a job (tuples become lists), so that a cached key compares equal."""
    return json.loads(json.dumps(obj))


def _read_cache(path: Path, key: Any) -> dict | None:
    try:
        payload = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return payload if payload.get("key") == key else None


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
        jobs[name] = job(run["best_x"], overrides, launches=opt == "rbfbs")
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


def assess(
    jobs: dict[str, dict],
    cache: Path,
    folder: str,
    counts: dict[str, int],
    log: Callable[[str], None],
) -> dict[str, dict]:
    """Run every job of ``jobs`` not found in the cache (``run_assessment``), in order."""
    results = {}
    todo = 0
    tic = time.perf_counter()
    for name, job in jobs.items():
        job = _normal({**job, "code": code_hash()})
        path = cache / folder / f"{name}.json"
        hit = _read_cache(path, job)
        if hit is not None and hit.get("done"):
            results[name] = hit
            counts["reused"] += 1
            continue
        results[name] = run_assessment(job, str(path))
        counts["computed"] += 1
        todo += 1
        log(
            f"  {folder}/{name}: {results[name]['wall_seconds']:.1f} s "
            f"({time.perf_counter() - tic:.0f} s into {folder})"
        )
    if todo:
        log(f"{folder}: {todo} jobs computed, {len(jobs) - todo} from the cache")
    return results
