"""The store and runner items of the robustness issue, each reproduced: the lock file after a
clean exit, --out that names no directory, flipped bits, the advised recovery of a truncated
parquet, workers outliving a killed runner, an absurd dimension."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.runner import BenchmarkConfig, run_benchmark
from benchmarks.store import Store, StoreError

ROOT = Path(__file__).resolve().parents[1]
RUN = [
    "run",
    "--problems",
    "sphere-2d",
    "--optimizers",
    "random,lhs",
    "--budgets",
    "5,10",
    "--seeds",
    "2",
    "--no-progress",
]


def env():
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path}


@pytest.fixture()
def bench(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    return out


def test_the_lock_file_is_removed_after_a_clean_exit(bench):
    """Fails if the .lock file stays behind after a finished run."""
    assert not (bench / ".lock").exists()
    assert not (bench / "segments").joinpath(".lock").exists()


@pytest.mark.parametrize(
    "out, fragment",
    [
        ("", "out: expected a directory name"),
        ("  ", "out: expected a directory name"),
        ("FILE", "exists and is not a directory"),
    ],
)
def test_out_must_name_a_directory(tmp_path, monkeypatch, capsys, out, fragment):
    """Fails if --out "" writes the benchmark into the working directory."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "FILE").write_text("mine")
    assert main([*RUN, "--out", out]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["FILE"]
    assert (tmp_path / "FILE").read_text() == "mine"


def test_flipped_bits_in_the_parquet_are_found_and_the_file_named(bench):
    """Page checksums: each of 40 single-bit flips spread over the file either raises an error
    naming evaluations.parquet or leaves every value read unchanged (a flip in unused
    metadata). Fails if any flip changes a value silently (the first format's behaviour)."""
    store = Store(bench)
    original = store.parquet_path.read_bytes()
    rows = store.evaluations()
    detected = 0
    for i in range(40):
        data = bytearray(original)
        position = 4 + (len(data) - 12) * i // 40
        data[position] ^= 0x10
        store.parquet_path.write_bytes(bytes(data))
        try:
            again = store.evaluations()
        except StoreError as exc:
            assert "evaluations.parquet: damaged" in str(exc)
            detected += 1
            continue
        pd.testing.assert_frame_equal(again, rows)
    assert detected >= 30
    store.parquet_path.write_bytes(original)


def test_a_flipped_digit_in_a_run_journal_is_found(bench):
    """Line checksums: a digit changed inside a journal line (still valid JSON) is named."""
    store = Store(bench)
    path = next((bench / "segments").glob("*.jsonl"))
    data = path.read_bytes()
    i = data.index(b'"f": ') + 6
    flipped = data[:i] + (b"7" if data[i : i + 1] != b"7" else b"3") + data[i + 1 :]
    path.write_bytes(flipped)
    store.parquet_path.unlink()  # force reading the journals
    with pytest.raises(StoreError, match=f"{path.name}: line 1 fails its checksum"):
        store.evaluations()
    marker = next((bench / "runs").glob("*.json"))
    path.write_bytes(data)
    text = marker.read_text()
    marker.write_text(text.replace('"n_failed": 0', '"n_failed": 1'))
    with pytest.raises(StoreError, match=f"{marker.name}: fails its checksum"):
        store.evaluations()


def test_moving_a_truncated_parquet_away_and_rerunning_keeps_every_evaluation(bench, capsys):
    """The issue's path: the first format advised moving a truncated parquet away and
    rerunning, which then skipped every run and kept no evaluation. Now the rerun rebuilds it
    from the journals; fails if any evaluation is lost or a run recomputed."""
    store = Store(bench)
    rows = store.evaluations()
    data = store.parquet_path.read_bytes()
    store.parquet_path.write_bytes(data[: len(data) // 2])
    assert main(["report", str(bench), "--no-figures"]) == 2
    assert "evaluations.parquet: damaged" in capsys.readouterr().err
    store.parquet_path.rename(bench / "moved-away.parquet")
    assert main([*RUN, "--out", str(bench), "--json"]) == 0
    assert '"runs_skipped": 4' in capsys.readouterr().out
    pd.testing.assert_frame_equal(store.evaluations(), rows)
    assert main(["report", str(bench), "--no-figures"]) == 0
    assert main(["repair", str(bench)]) == 0
    assert "sound, nothing to repair" in capsys.readouterr().out


def test_workers_end_when_the_runner_is_killed(tmp_path):
    """SIGKILL of the runner: its two workers exit within seconds and write nothing more.
    Fails if the workers live on (the first format's pools did)."""
    psutil = pytest.importorskip("psutil")
    out = tmp_path / "bench"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "benchmarks",
            "run",
            "--problems",
            "ellipsoid-6d,rastrigin-6d",
            "--optimizers",
            "rbfbs",
            "--budgets",
            "300",
            "--seeds",
            "3",
            "--workers",
            "2",
            "--out",
            str(out),
            "--no-progress",
        ],
        env=env(),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    workers = []
    deadline = time.time() + 120
    while time.time() < deadline and not workers:
        segments = list((out / "segments").glob("*.jsonl")) if out.exists() else []
        if len(segments) >= 2:
            workers = [
                c
                for c in psutil.Process(proc.pid).children(recursive=True)
                if "spawn_main" in " ".join(c.cmdline())
                and "resource_tracker" not in " ".join(c.cmdline())
            ]
        time.sleep(0.05)
    assert len(workers) == 2, "the workers never started"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    gone, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, f"workers still alive after the runner died: {alive}"
    files = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    time.sleep(1.0)
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()} == files


def test_an_absurd_dimension_is_refused_before_anything_is_allocated(tmp_path, capsys):
    tic = time.perf_counter()
    code = main(
        [
            "run",
            "--problems",
            "ellipsoid-100000000d",
            "--optimizers",
            "random",
            "--budgets",
            "5",
            "--seeds",
            "1",
            "--out",
            str(tmp_path / "b"),
        ]
    )
    assert code == 2 and time.perf_counter() - tic < 10
    err = capsys.readouterr().err
    assert "ellipsoid-100000000d" in err and "between 1 and 1000" in err
    assert not (tmp_path / "b").exists()


def test_a_run_reports_compile_time_apart_from_its_evaluations(tmp_path):
    """The warm-up evaluation happens once per process and problem, untimed in the run."""
    from benchmarks import execute

    execute._WARM.clear()
    run_benchmark(BenchmarkConfig.create("sphere-2d", "random", "5", 2), tmp_path, progress=False)
    runs = Store(tmp_path).runs().sort_values("seed")
    assert runs["compile_seconds"].iloc[0] > 0 and runs["compile_seconds"].iloc[1] == 0
    assert (runs["n_evals"] == 5).all()


@pytest.mark.slow
def test_the_runner_says_when_the_kernels_compile_before_the_workers_start(tmp_path):
    """A fresh clone's quick start sat at 0 % for 45 s while its workers compiled in silence
    (issue 16): on an empty numba cache the runner compiles first, with one line before and
    one with the time, and the progress bar starts after it. Slow: a cold compile of the
    deployment and batch kernels (about a minute)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    argv = [sys.executable, "-m", "benchmarks", "run", "--problems", "tethernet-chen2019-coarse"]
    argv += ["--optimizers", "random", "--budgets", "2", "--seeds", "2", "--heldout-k", "1"]
    argv += ["--workers", "2", "--out", str(tmp_path / "b")]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=900, env=env)
    assert r.returncode == 0, r.stderr
    notice = r.stderr.find("compiling the simulator's numba kernels")
    assert notice >= 0 and "kernels compiled in" in r.stderr
    bar = r.stderr.find("%|")  # tqdm's first render
    assert bar == -1 or notice < bar, r.stderr


def test_recommend_time_is_reported_apart(tmp_path):
    """``recommend()`` ran after every round untimed (14 min of the committed run): its time
    is ``runs.csv``'s ``recommend_seconds``, apart from the optimiser's ask/tell time."""
    run_benchmark(BenchmarkConfig.create("sphere-2d", "rbfbs", "12", 1), tmp_path, progress=False)
    runs = Store(tmp_path).runs()
    assert "recommend_seconds" in runs.columns
    assert (runs["recommend_seconds"] > 0).all()
    assert (runs["recommend_seconds"] < runs["wall_seconds"]).all()
