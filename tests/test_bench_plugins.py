"""Plugins (optimisers and problems registered by a module), in the runner, in two worker
processes and on a Dask cluster; entry points; the held-out score on a noisy function."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmarks import analysis
from benchmarks.functions import get_function
from benchmarks.runner import BenchmarkConfig, run_benchmark
from benchmarks.store import Store

ROOT = Path(__file__).resolve().parents[1]
TESTS = Path(__file__).resolve().parent
PLUGIN = "bench_plugin_example"
CONFIG = dict(
    problems="example-shifted-sphere,sphere-2d",
    optimizers="example-explorer,example-local",
    budgets="6,12",
    seeds=2,
    plugins=[PLUGIN],
)
KEYS = ["run_id", "eval_index", "f", "optimizer_seed"]


def env():
    path = os.pathsep.join(p for p in (str(ROOT), str(TESTS), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path}


@pytest.fixture(scope="module")
def one_worker(tmp_path_factory):
    out = tmp_path_factory.mktemp("plugin1")
    run_benchmark(BenchmarkConfig.create(**CONFIG), out, progress=False)
    return Store(out).evaluations()[KEYS]


def test_a_plugin_runs_on_two_worker_processes_as_in_one(tmp_path, one_worker):
    """Fails if the workers do not import the plugin (every run fails: unknown optimizer)."""
    outcome = run_benchmark(
        BenchmarkConfig.create(**CONFIG), tmp_path, workers=2, progress=False, retries=0
    )
    assert outcome.ok and outcome.runs_done == 8
    pd.testing.assert_frame_equal(Store(tmp_path).evaluations()[KEYS], one_worker)


def test_a_plugin_runs_on_a_dask_local_cluster(tmp_path, one_worker, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.setenv("PYTHONPATH", env()["PYTHONPATH"])  # the workers' interpreters
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        outcome = run_benchmark(
            BenchmarkConfig.create(**CONFIG),
            tmp_path,
            progress=False,
            dask_scheduler=cluster.scheduler_address,
            retries=0,
        )
    assert outcome.ok and outcome.runs_done == 8
    pd.testing.assert_frame_equal(Store(tmp_path).evaluations()[KEYS], one_worker)


def test_the_cli_names_a_plugin_optimizer_only_with_the_plugin(tmp_path):
    args = [
        sys.executable,
        "-m",
        "benchmarks",
        "run",
        "--problems",
        "example-shifted-sphere",
        "--optimizers",
        "example-local",
        "--budgets",
        "5",
        "--seeds",
        "1",
        "--out",
        str(tmp_path / "b"),
        "--no-progress",
        "--workers",
        "2",
    ]
    without = subprocess.run(args, env=env(), capture_output=True, text=True, timeout=120)
    assert without.returncode == 2 and "unknown problem 'example-shifted-sphere'" in without.stderr
    ok = subprocess.run(
        [*args, "--plugin", PLUGIN], env=env(), capture_output=True, text=True, timeout=300
    )
    assert ok.returncode == 0, ok.stderr
    bad = subprocess.run(
        [*args, "--plugin", "no_such_plugin_module"],
        env=env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "plugin: cannot import 'no_such_plugin_module'" in bad.stderr


def test_entry_point_groups_register_optimizers_and_problems(tmp_path, monkeypatch):
    import optimizers
    from benchmarks import plugins, problems

    (tmp_path / "ep_plugin_mod.py").write_text(
        "import numpy as np\nfrom optimizers import Problem\n"
        "from optimizers.sampling import RandomSearch\n"
        "def make():\n    return Problem(lambda X: np.sum(X, axis=1), ([0, 0], [1, 1]))\n"
    )
    dist = tmp_path / "ep_plugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: ep-plugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[tethernet_gym.optimizers]\nep-random = optimizers.sampling:RandomSearch\n\n"
        "[tethernet_gym.problems]\nep-problem = ep_plugin_mod:make\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(plugins, "_ENTRY_POINTS", False)
    monkeypatch.setattr(problems, "_ENTRY_POINTS_LOADED", False)
    plugins.load_entry_points()
    assert "ep-random" in optimizers.available()
    spec = problems.describe("ep-problem")
    assert spec.kind == "plugin" and spec.dim == 2 and spec.factory == "ep_plugin_mod:make"


def test_register_problem_refuses_what_a_worker_could_not_import():
    import benchmarks

    with pytest.raises(ValueError, match="module-level function"):
        benchmarks.register_problem("lambda-problem", lambda: None)


def test_best_seen_picks_the_wrong_optimizer_and_the_heldout_score_the_right_one(tmp_path):
    """noisy-ellipsoid-5d: example-explorer samples the whole box, where the multiplicative
    noise is large, so its best value seen is a lucky draw far from the optimum; example-local
    samples only the central tenth, where every noise-free value is below 15 * 0.512**2 = 3.9
    (ellipsoid weights 1..5, |x_i| <= 0.512), and explorer's typical values are near 50. By
    construction local is the better optimiser. Fails if ranking by best seen were right
    here, or if the held-out score were not
    the noise-free value of the recommendation (checked against the function itself)."""
    config = BenchmarkConfig.create(
        "noisy-ellipsoid-5d", "example-explorer,example-local", "40", 6, plugins=[PLUGIN]
    )
    summary = run_benchmark(config, tmp_path, progress=False).summary
    by_seen = analysis.winners(summary, value="best_f").iloc[0]
    by_heldout = analysis.winners(summary, value="heldout_f").iloc[0]
    assert by_seen["best"] == "example-explorer"  # the wrong one
    assert by_heldout["best"] == "example-local"  # the right one
    assert by_heldout["beats"] == "example-explorer"  # and significantly so (6 seeds)
    clean = get_function("ellipsoid-5d")
    for row in summary.itertuples():
        x = np.array(eval(row.recommended_x))  # noqa: S307 - a list of floats we wrote
        assert row.heldout_f == clean(x[None, :])[0]
    local = summary[summary["optimizer"] == "example-local"]
    assert (local["heldout_f"] < 15 * 0.512**2).all()
