"""The runner: seeds, checked configuration, resume, cache, failures, and a SIGKILL midway."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks.problems import ProblemSpec
from benchmarks.runner import BenchmarkConfig, derive_seed, execute_run, run_benchmark
from benchmarks.store import Store, read_jsonl

ROOT = Path(__file__).resolve().parents[1]
# Cheap test functions; rbfbs makes a run take a noticeable fraction of a second.
ARGS = [
    "--problems",
    "ellipsoid-4d,rastrigin-3d",
    "--optimizers",
    "random,rbfbs",
    "--budgets",
    "15,30",
    "--seeds",
    "2",
]
CONFIG = dict(
    problems="ellipsoid-4d,rastrigin-3d", optimizers="random,rbfbs", budgets="15,30", seeds=2
)
N_RUNS = 8
SUMMARY_KEYS = [
    "problem",
    "optimizer",
    "budget",
    "seed",
    "best_f",
    "best_eval_index",
    "best_x",
    "n_evals",
    "n_failed",
    "batches",
    "run_id",
]
ROW_KEYS = [
    "run_id",
    "eval_index",
    "batch_index",
    "x",
    "f",
    "failed",
    "origin",
    "seed",
    "optimizer_seed",
]


def env():
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path, "PYTHONUNBUFFERED": "1"}


def bench(*args):
    return [sys.executable, "-m", "benchmarks", *args]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted benchmark, run in this process."""
    out = tmp_path_factory.mktemp("reference")
    run_benchmark(BenchmarkConfig.create(**CONFIG), out, progress=False)
    return Store(out).evaluations(), pd.read_csv(out / "summary.csv")


def same_results(out, reference):
    evaluations, summary = reference
    mine = Store(out).evaluations()
    assert mine.duplicated(["run_id", "eval_index"]).sum() == 0
    assert len(mine) == len(evaluations) == N_RUNS * 30
    a = mine[ROW_KEYS].reset_index(drop=True)
    b = evaluations[ROW_KEYS].reset_index(drop=True)
    assert a.drop(columns="x").equals(b.drop(columns="x"))
    assert all(np.array_equal(x, y) for x, y in zip(a["x"], b["x"], strict=True))
    pd.testing.assert_frame_equal(
        pd.read_csv(Path(out) / "summary.csv")[SUMMARY_KEYS], summary[SUMMARY_KEYS]
    )
    return mine


def test_seeds_depend_only_on_master_problem_optimizer_and_index():
    a = derive_seed(0, "ellipsoid-4d", "rbfbs", 0)
    assert a == derive_seed(0, "ellipsoid-4d", "rbfbs", 0)
    others = {
        derive_seed(0, "ellipsoid-4d", "rbfbs", 1),
        derive_seed(1, "ellipsoid-4d", "rbfbs", 0),
        derive_seed(0, "rastrigin-3d", "rbfbs", 0),
        derive_seed(0, "ellipsoid-4d", "random", 0),
    }
    assert a not in others and len(others) == 4
    small = BenchmarkConfig.create("ellipsoid-4d", "rbfbs", "20", 2)
    large = BenchmarkConfig.create("sphere-2d,ellipsoid-4d", "random,rbfbs", "10,20", 3)
    seeds = {s.run_id: s.optimizer_seed for s in large.runs()}
    assert all(seeds[s.run_id] == s.optimizer_seed for s in small.runs())


@pytest.mark.parametrize(
    "field, kwargs, message",
    [
        ("problems", {"problems": "nosuch-3d"}, "unknown problem 'nosuch-3d'"),
        ("problems", {"problems": ""}, "problems: expected at least one"),
        ("optimizers", {"optimizers": "random,nosuch"}, "unknown optimizer 'nosuch'"),
        ("optimizers", {"optimizers": "random,random"}, "given more than once"),
        ("budgets", {"budgets": ""}, "budgets: expected a list"),
        ("budgets", {"budgets": "40,20"}, "strictly increasing"),
        ("budgets", {"budgets": "0,20"}, "budgets: 0 is not positive"),
        ("budgets", {"budgets": "-5"}, "budgets: -5 is not positive"),
        ("budgets", {"budgets": "10,abc"}, "'abc' is not an integer"),
        ("budgets", {"budgets": "5"}, "smaller than the initial design of rbfbs"),
        ("seeds", {"seeds": 0}, "seeds: expected an integer >= 1"),
        ("options", {"options": {"cmaes": {"x": 1}}}, "not among the optimizers"),
        ("options", {"options": {"rbfbs": {"no_such_option": 1}}}, "options: rbfbs"),
    ],
)
def test_bad_configuration_is_a_value_error_naming_the_field(field, kwargs, message):
    with pytest.raises(ValueError, match=message):
        BenchmarkConfig.create(**{**CONFIG, **kwargs})


def test_rerun_skips_finished_runs_and_duplicates_nothing(tmp_path):
    config = BenchmarkConfig.create("sphere-2d,ackley-3d", "random,lhs", "5,10", 2)
    first = run_benchmark(config, tmp_path, progress=False)
    assert first.runs_done == 8 and first.ok and first.evaluations == 80
    rows = Store(tmp_path).evaluations()
    again = run_benchmark(config, tmp_path, progress=False)
    assert again.runs_skipped == 8 and again.runs_done == 0 and again.evaluations == 80
    pd.testing.assert_frame_equal(Store(tmp_path).evaluations(), rows)
    pd.testing.assert_frame_equal(again.summary, first.summary)
    assert list(first.summary["budget"].unique()) == [5, 10]


def test_a_restarted_run_gets_its_paid_evaluations_from_the_cache(tmp_path, monkeypatch):
    config = BenchmarkConfig.create("rastrigin-3d", "rbfbs", "30", 1)
    store = Store(tmp_path)
    spec = config.runs(store.initialize(config.payload(), "test"))[0]
    first = execute_run(spec, tmp_path)
    rows = pd.DataFrame(read_jsonl(store.segment_path(spec.run_id), torn_tail_ok=False))
    store.marker_path(spec.run_id).unlink()  # as if killed just before the marker
    calls = []

    class Counting:  # counts what reaches the objective
        def __init__(self, problem):
            self.problem, self.bounds = problem, problem.bounds
            self.lower, self.upper = problem.lower, problem.upper

        def __call__(self, X):
            calls.append(len(X))
            return self.problem(X)

    real = ProblemSpec.build
    monkeypatch.setattr(ProblemSpec, "build", lambda self: Counting(real(self)))
    second = execute_run(spec, tmp_path)
    assert calls == [] and second["cache_hits"] == 30
    assert second["best_f"] == first["best_f"]
    again = pd.DataFrame(read_jsonl(store.segment_path(spec.run_id), torn_tail_ok=False))
    assert again["f"].tolist() == rows["f"].tolist() and again["cached"].all()
    assert np.allclose(again["eval_seconds"], rows["eval_seconds"])  # the price once paid


def test_a_failing_run_is_retried_then_reported_and_the_others_kept(tmp_path, monkeypatch):
    real = ProblemSpec.build

    def build(self):
        problem = real(self)
        if self.name == "rastrigin-3d":

            def broken(X):
                raise RuntimeError("simulator exploded")

            return type(problem)(fun=broken, bounds=problem.bounds, name=self.name)
        return problem

    monkeypatch.setattr(ProblemSpec, "build", build)
    outcome = run_benchmark(
        BenchmarkConfig.create(**{**CONFIG, "optimizers": "random"}),
        tmp_path,
        progress=False,
        retries=1,
    )
    assert sorted(outcome.failures) == [f"rastrigin-3d__random__seed00{i}" for i in range(2)]
    assert "simulator exploded" in outcome.failures["rastrigin-3d__random__seed000"]
    assert set(outcome.summary["problem"]) == {"ellipsoid-4d"} and outcome.runs_done == 2


def test_sigkill_midway_then_rerun_gives_every_evaluation_once(tmp_path, reference):
    out = tmp_path / "bench"
    command = bench("run", *ARGS, "--out", str(out), "--no-progress")
    proc = subprocess.Popen(command, env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    store = Store(out)
    deadline = time.time() + 120
    killed_in = None
    while time.time() < deadline and proc.poll() is None:
        try:
            done = set(p.stem for p in (out / "runs").glob("*.json"))
            partial = [
                p
                for p in (out / "segments").glob("*.jsonl")
                if p.stem not in done and p.read_bytes().count(b"\n") >= 2
            ]
        except OSError:
            done, partial = set(), []
        if len(done) >= 3 and partial:
            proc.send_signal(signal.SIGKILL)
            killed_in = partial[0].stem
            break
        time.sleep(0.005)
    proc.wait(timeout=60)
    assert killed_in is not None and proc.returncode == -signal.SIGKILL, proc.stderr.read()
    assert killed_in not in store.finished_run_ids()
    assert 3 <= len(store.finished_run_ids()) < N_RUNS

    resumed = subprocess.run(command, env=env(), capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert "already finished" in resumed.stdout
    rows = same_results(out, reference)
    # The killed run restarted and got what it had paid for from the cache.
    assert rows[rows["run_id"] == killed_in]["cached"].sum() >= 2
    assert not (out / "cache").exists() and not (out / ".lock").exists()


def test_dask_local_cluster_with_two_workers_matches_one_worker(tmp_path, reference):
    distributed = pytest.importorskip("distributed", reason="pip install tethernet-gym[dask]")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        assert len(cluster.workers) == 2
        result = subprocess.run(
            bench(
                "run",
                *ARGS,
                "--out",
                str(tmp_path),
                "--no-progress",
                "--json",
                "--dask-scheduler",
                cluster.scheduler_address,
            ),
            env=env(),
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert result.returncode == 0, result.stderr
    payload = __import__("json").loads(result.stdout)
    assert payload["runs_done"] == N_RUNS and payload["runs_failed"] == 0
    rows = same_results(tmp_path, reference)
    assert rows["run_id"].nunique() == N_RUNS


def test_a_dead_worker_loses_no_finished_run_and_its_run_is_retried(tmp_path, reference):
    psutil = pytest.importorskip("psutil", reason="pip install tethernet-gym[dask]")
    out = tmp_path / "bench"
    proc = subprocess.Popen(
        bench("run", *ARGS, "--out", str(out), "--no-progress", "--workers", "2"),
        env=env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    victim = None
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None and victim is None:
        done = set(p.stem for p in (out / "runs").glob("*.json")) if out.exists() else set()
        running = (
            [p for p in (out / "segments").glob("*.jsonl") if p.stem not in done]
            if (out / "segments").exists()
            else []
        )
        if len(done) >= 2 and running:
            workers = [
                c
                for c in psutil.Process(proc.pid).children(recursive=True)
                if "spawn_main" in " ".join(c.cmdline())
                and "resource_tracker" not in " ".join(c.cmdline())
            ]
            if workers:
                victim = workers[0]
                victim.kill()
        time.sleep(0.01)
    stdout, stderr = proc.communicate(timeout=300)
    assert victim is not None, "the benchmark ended before a worker could be killed"
    assert proc.returncode == 0, stderr
    assert "retrying" in stderr
    same_results(out, reference)


def test_each_run_records_its_dispatch_and_a_mixed_store_is_warned_of(tmp_path, monkeypatch):
    # numpy's exp, log, ... round differently under AVX-512 and AVX2 dispatch: a store whose
    # runs come from workers of both must say so, one of a single machine must not
    import benchmarks.execute as execute
    from benchmarks.provenance import machine_numerics
    from benchmarks.report import write_report

    config = BenchmarkConfig.create("sphere-2d", "random", "5", 2)
    run_benchmark(config, tmp_path / "one", progress=False)
    runs = Store(tmp_path / "one").runs()
    assert list(runs["numpy_simd"]) == [machine_numerics()["numpy_simd"]] * 2
    assert not any("dispatch" in w for w in write_report(tmp_path / "one")["warnings"])

    settings = iter(["X86_V3", "X86_V3 X86_V4 AVX512_ICL"])
    monkeypatch.setattr(
        execute, "machine_numerics", lambda: {**machine_numerics(), "numpy_simd": next(settings)}
    )
    run_benchmark(config, tmp_path / "mixed", progress=False)
    assert sorted(Store(tmp_path / "mixed").runs()["numpy_simd"]) == [
        "X86_V3",
        "X86_V3 X86_V4 AVX512_ICL",
    ]
    warned = [w for w in write_report(tmp_path / "mixed")["warnings"] if "dispatch" in w]
    assert len(warned) == 1 and "2 numpy SIMD dispatch settings" in warned[0]
