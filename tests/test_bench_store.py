"""The evaluation store: fingerprint refusal, crash-safe appends, consolidation, corrupt files."""

import json
import time

import numpy as np
import pandas as pd
import pytest

from benchmarks.store import (
    EVALUATION_COLUMNS,
    Store,
    StoreError,
    _open_for_append,
    point_key,
    read_jsonl,
)

PAYLOAD = {"problems": ["sphere-2d"], "optimizers": ["random"], "budgets": [3], "seeds": 1}


def _row(run_id, i, f, x=None):
    return {
        "run_id": run_id,
        "problem": "sphere-2d",
        "optimizer": "random",
        "seed": 0,
        "optimizer_seed": 7,
        "eval_index": i,
        "batch_index": i,
        "batch_size": 1,
        "x": x or [float(i), 0.5],
        "f": f,
        "failed": False,
        "eval_seconds": 0.01,
        "optimizer_seconds": 0.001,
        "origin": "random",
        "cached": False,
        "started_at": time.time(),
        "finished_at": time.time(),
        "written_at": time.time(),
        "package_version": "test",
    }


def _finished_run(store, run_id, n=3):
    writer = store.begin_run(run_id, "sphere-2d")
    rows = [_row(run_id, i, float(10 - i)) for i in range(n)]
    writer.record_evaluations(
        [{k: r[k] for k in ("x", "f", "eval_seconds", "started_at", "finished_at")} for r in rows]
    )
    writer.record_rows(rows)
    writer.finish(
        {
            "run_id": run_id,
            "problem": "sphere-2d",
            "optimizer": "random",
            "seed": 0,
            "n_evals": n,
            "best_f": float(10 - n + 1),
        }
    )
    return rows


def test_initialize_creates_then_refuses_another_configuration(tmp_path):
    store = Store(tmp_path / "bench")
    digest = store.initialize(PAYLOAD, "0.1.0")
    assert store.initialize(dict(PAYLOAD), "0.1.0") == digest  # same configuration: fine
    before = store.config_path.read_bytes()
    with pytest.raises(StoreError, match=r"different configuration.*budgets: stored \[3\]"):
        store.initialize({**PAYLOAD, "budgets": [5]}, "0.1.0")
    assert store.config_path.read_bytes() == before


def test_files_without_config_are_refused(tmp_path):
    (tmp_path / "segments").mkdir()
    with pytest.raises(StoreError, match="no config.json"):
        Store(tmp_path).initialize(PAYLOAD, "0.1.0")


def test_corrupt_config_is_a_clear_error_and_stays(tmp_path):
    store = Store(tmp_path)
    store.config_path.write_text("{not json")
    with pytest.raises(StoreError, match="config.json: corrupt"):
        store.initialize(PAYLOAD, "0.1.0")
    assert store.config_path.read_text() == "{not json"


def test_read_jsonl_torn_tail_and_corrupt_line(tmp_path):
    path = tmp_path / "a.jsonl"
    path.write_bytes(b'{"a": 1}\n{"a": 2}\n{"a": 3')
    assert [r["a"] for r in read_jsonl(path, torn_tail_ok=True)] == [1, 2]
    with pytest.raises(StoreError, match="incomplete"):
        read_jsonl(path, torn_tail_ok=False)
    path.write_bytes(b'{"a": 1}\ngarbage\n{"a": 3}\n')
    with pytest.raises(StoreError, match="line 2 is corrupt"):
        read_jsonl(path, torn_tail_ok=True)


def test_append_cuts_off_a_torn_last_line(tmp_path):
    path = tmp_path / "j.jsonl"
    path.write_bytes(b'{"a": 1}\n{"a": 2')
    with _open_for_append(path) as fh:
        fh.write(b'{"a": 3}\n')
    assert [r["a"] for r in read_jsonl(path, torn_tail_ok=False)] == [1, 3]


def test_consolidate_folds_runs_once_and_cleans_up(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    rows = _finished_run(store, "r1")
    assert store.finished_run_ids() == {"r1"}
    assert store.consolidate() == 1
    frame = pd.read_parquet(store.parquet_path)
    assert list(frame.columns) == list(EVALUATION_COLUMNS)
    assert frame["f"].tolist() == [r["f"] for r in rows]
    # the run's journal and marker stay: they are what the parquet is rebuilt from
    assert store.segment_path("r1").exists() and store.marker_path("r1").exists()
    assert not store.journal_path("sphere-2d", "r1").exists()  # the cache journal goes
    assert store.finished_run_ids() == {"r1"}
    assert store.consolidate() == 0
    _finished_run(store, "r2")
    store.consolidate()
    assert len(store.evaluations()) == 6
    assert store.evaluations().duplicated(["run_id", "eval_index"]).sum() == 0


def test_crash_between_parquet_and_cleanup_gives_no_duplicates(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    _finished_run(store, "r1")
    # What a crash right after the parquet's rename leaves: parquet holds r1, pieces still there.
    store.evaluations().to_parquet(store.parquet_path, index=False)
    assert len(store.evaluations()) == 3
    store.consolidate()
    assert len(store.evaluations()) == 3
    assert len(store.runs()) == 1


def test_corrupt_parquet_is_a_clear_error_and_nothing_is_lost(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    _finished_run(store, "r1")
    store.consolidate()
    _finished_run(store, "r2")  # not consolidated: its segment must survive the error
    store.parquet_path.write_bytes(b"PAR1 this is not parquet")
    for action in (store.evaluations, store.consolidate):
        with pytest.raises(
            StoreError, match="evaluations.parquet: damaged.*tethernet-bench repair"
        ):
            action()
    assert store.parquet_path.read_bytes() == b"PAR1 this is not parquet"
    assert len(read_jsonl(store.segment_path("r2"), torn_tail_ok=False)) == 3
    # the advised repair rebuilds it from the journals, keeping the damaged file
    assert "rebuilt" in store.repair()
    assert len(store.evaluations()) == 6
    assert (tmp_path / "evaluations.parquet.damaged").read_bytes() == b"PAR1 this is not parquet"


def test_finished_run_with_incomplete_segment_is_an_error(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    _finished_run(store, "r1")
    data = store.segment_path("r1").read_bytes()
    store.segment_path("r1").write_bytes(data[: data.rfind(b"\n", 0, len(data) - 1) + 1])
    with pytest.raises(StoreError, match="finished with 3"):
        store.consolidate()


def test_corrupt_marker_is_an_error(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    store.marker_path("r9").parent.mkdir(parents=True)
    store.marker_path("r9").write_text("{")
    with pytest.raises(StoreError, match="corrupt run marker"):
        store.finished_run_ids()


def test_cache_holds_journal_and_consolidated_points(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    rows = _finished_run(store, "r1")
    writer = store.begin_run("r2", "sphere-2d")  # in progress: only its journal so far
    writer.record_evaluations(
        [{"x": [9.0, 9.0], "f": 162.0, "eval_seconds": 0.5, "started_at": 1.0, "finished_at": 1.5}]
    )
    writer.close()
    cache = store.load_cache("sphere-2d")
    assert cache[point_key([9.0, 9.0])]["f"] == 162.0
    assert cache[point_key(rows[1]["x"])]["f"] == rows[1]["f"]
    store.consolidate()  # r1 leaves its journal for the parquet; still cached
    cache = store.load_cache("sphere-2d")
    assert cache[point_key(np.array(rows[2]["x"]))]["f"] == rows[2]["f"]
    assert store.load_cache("other-2d") == {}


def test_markers_are_json_and_atomic(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    _finished_run(store, "r1")
    assert json.loads(store.marker_path("r1").read_text())["n_evals"] == 3
    assert not list(store.marker_path("r1").parent.glob(".*.tmp"))


def test_a_second_run_on_the_same_directory_is_refused(tmp_path):
    store = Store(tmp_path)
    with store.lock():
        with pytest.raises(StoreError, match=r"in use by another tethernet-bench run \(pid"):
            with Store(tmp_path).lock():
                pass
    with Store(tmp_path).lock():  # released with its holder
        pass


def test_a_corrupt_cache_journal_is_found_before_any_run(tmp_path):
    store = Store(tmp_path)
    store.initialize(PAYLOAD, "0.1.0")
    path = store.journal_path("sphere-2d", "r1")
    path.parent.mkdir(parents=True)
    path.write_bytes(b'{"x": [1.0, 2.0], "f": 5.0}\n[1, 2]\n{"x": [3.0')
    with pytest.raises(StoreError, match="line 2"):
        store.check_cache()
    assert path.read_bytes().endswith(b'{"x": [3.0')
    path.write_bytes(b'{"x": [1.0, 2.0], "f": 5.0}\n{"x": [3.0')  # a torn tail is expected
    assert store.check_cache() == 1
