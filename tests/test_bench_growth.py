"""Growing a benchmark directory: more seeds, optimisers, problems, budgets and batch tracks
reuse every finished run; what cannot be reused is refused with the reason."""

import pandas as pd
import pytest

from benchmarks.runner import BenchmarkConfig, run_benchmark
from benchmarks.store import Store, StoreError


def _stamps(out):
    return {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}


def test_extending_a_directory_recomputes_no_run(tmp_path):
    """Fails if any finished run is run again (its marker, rows or write times change) or if
    the grown directory lacks a run of the merged grid."""
    first = run_benchmark(
        BenchmarkConfig.create("sphere-2d", "random", "10,20", 2), tmp_path, progress=False
    )
    assert first.runs_done == 2
    rows = Store(tmp_path).evaluations()
    stamps = _stamps(tmp_path)
    grown = run_benchmark(
        BenchmarkConfig.create(
            "sphere-2d,ackley-3d", "random,lhs", "5,10,20", 3, batch_sizes="0,2"
        ),
        tmp_path,
        progress=False,
    )
    # grid: 2 problems x 2 optimisers x 2 tracks x 3 seeds
    assert grown.runs_total == 24 and grown.runs_skipped == 2 and grown.runs_done == 22
    assert _stamps(tmp_path).items() >= stamps.items()  # the old markers untouched
    after = Store(tmp_path).evaluations()
    old = after[after["run_id"].isin(set(rows["run_id"]))].reset_index(drop=True)
    pd.testing.assert_frame_equal(old, rows)  # same rows, same written_at: not recomputed
    summary = grown.summary
    assert set(summary["budget"]) == {5, 10, 20} and set(summary["batch_size"]) == {0, 2}
    # the new budget 5 is scored from the stored runs too
    early = summary[(summary["run_id"].isin(set(rows["run_id"]))) & (summary["budget"] == 5)]
    assert len(early) == 2 and early["heldout_f"].notna().all()
    config = Store(tmp_path).read_config()["config"]
    assert config["seeds"] == 3 and config["optimizers"] == ["random", "lhs"]
    again = run_benchmark(
        BenchmarkConfig.create("sphere-2d", "random", "10,20", 2), tmp_path, progress=False
    )
    assert again.runs_done == 0 and again.runs_total == 24  # a smaller request resumes all


@pytest.mark.parametrize(
    "change, reason",
    [
        ({"budgets": "10,40"}, "the stored runs end at 20 evaluations"),
        ({"master_seed": 3}, "master_seed: stored 0, requested 3"),
        ({"heldout_k": 8}, "held-out set: stored K = 32"),
        ({"optimizers": "random,rbfbs", "options": {"random": {"x": 1}}}, None),
    ],
)
def test_an_incompatible_request_is_refused_and_nothing_changes(tmp_path, change, reason):
    run_benchmark(
        BenchmarkConfig.create("sphere-2d", "random", "10,20", 1), tmp_path, progress=False
    )
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    if reason is None:  # options of a stored optimiser changed
        run_benchmark(
            BenchmarkConfig.create("sphere-2d", "rbfbs", "20", 1, options={"rbfbs": {"n0": 7}}),
            tmp_path,
            progress=False,
        )
        before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
        request = BenchmarkConfig.create(
            "sphere-2d", "rbfbs", "20", 1, options={"rbfbs": {"n0": 8}}
        )
        reason = "options of rbfbs"
    else:
        request = BenchmarkConfig.create(
            **{
                "problems": "sphere-2d",
                "optimizers": "random",
                "budgets": "10,20",
                "seeds": 1,
                **change,
            }
        )
    with pytest.raises(StoreError, match=reason):
        run_benchmark(request, tmp_path, progress=False)
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


def test_report_keeps_the_heldout_scores_of_a_since_changed_problem(tmp_path, monkeypatch):
    """A store is the record of the problem its runs saw. After a preset was recalibrated,
    ``report`` looked its held-out scores up under today's configuration, found none and
    judged the runs by their best values seen, under the warning "first store format"
    (fails before: value best_f). It must keep the held-out verdicts and say the problem
    changed."""
    import dataclasses

    from benchmarks import cli
    from benchmarks import problems as bench_problems
    from benchmarks.report import write_report

    out = tmp_path / "store"
    argv = ["run", "--problems", "sphere-2d", "--optimizers", "random", "--budgets", "4"]
    argv += ["--seeds", "2", "--heldout-k", "2", "--no-progress", "--out", str(out)]
    assert cli.main(argv) == 0
    before = write_report(out, figures=False)
    assert before["value"] == "heldout_f"

    describe = bench_problems.describe

    def recalibrated(name):
        spec = describe(name)
        return dataclasses.replace(spec, configuration={**spec.configuration, "recalibrated": 1})

    monkeypatch.setattr(bench_problems, "describe", recalibrated)
    after = write_report(out, figures=False)
    assert after["value"] == "heldout_f"
    assert after["budget_table"] == before["budget_table"]
    assert any("sphere-2d differs from today's" in w for w in after["warnings"])
    assert not any("first store format" in w for w in after["warnings"])
