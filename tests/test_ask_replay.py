"""studies.ask_replay: a store made here replays bit for bit, and a one-ulp change is found
at the evaluation where it was made."""

import numpy as np
import pandas as pd
import pytest

from benchmarks.runner import BenchmarkConfig, run_benchmark
from studies.ask_replay import NO_DIFFERENCE, main, replay


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """Runs of a seeded sampler, a population method and a surrogate method, two batch
    tracks: the three ways an optimiser's asks depend on what it was told."""
    out = tmp_path_factory.mktemp("store")
    config = BenchmarkConfig.create(
        problems="ellipsoid-4d",
        optimizers="random,nsga2,rbfbs",
        budgets="24",
        seeds=2,
        batch_sizes="1,4",
    )
    run_benchmark(config, out, progress=False)
    return out


def test_a_store_made_on_this_machine_is_reproduced_to_the_last_bit(store):
    df = replay(store)
    assert len(df) == 3 * 2 * 2
    assert (df["first_difference"] == NO_DIFFERENCE).all(), df
    assert (df["first_recommendation_difference"] == NO_DIFFERENCE).all(), df
    assert (df["replayed_evals"] == df["stored_evals"]).all()


def _tamper(store, tmp_path, optimizer, index, column="x"):
    """A copy of ``store`` with one coordinate of one run's evaluation ``index`` moved by an
    ulp: the kind of difference another CPU's vectorised math makes."""
    import shutil

    copy = tmp_path / "tampered"
    shutil.copytree(store, copy)
    evals = pd.read_parquet(copy / "evaluations.parquet")
    run = evals[(evals["optimizer"] == optimizer) & (evals["track_batch_size"] == 1)]
    run_id = sorted(run["run_id"])[0]
    row = evals.index[(evals["run_id"] == run_id) & (evals["eval_index"] == index)][0]
    point = np.array(evals.at[row, column], dtype=float)
    point[2] = np.nextafter(point[2], np.inf)
    evals.at[row, column] = point.tolist()
    evals.to_parquet(copy / "evaluations.parquet")
    return copy, run_id


@pytest.mark.parametrize("optimizer,index", [("rbfbs", 17), ("nsga2", 11), ("random", 3)])
def test_a_point_one_ulp_off_is_the_first_difference(store, tmp_path, optimizer, index):
    copy, run_id = _tamper(store, tmp_path, optimizer, index)
    df = replay(copy, [optimizer]).set_index("run_id")
    assert df.loc[run_id, "first_difference"] == index
    assert df.loc[run_id, "replayed_evals"] == index  # the stored values up to it were used
    assert 0 < df.loc[run_id, "difference"] < 1e-12
    others = df.drop(index=run_id)
    assert (others["first_difference"] == NO_DIFFERENCE).all()


def test_a_recommendation_one_ulp_off_is_reported(store, tmp_path):
    copy, run_id = _tamper(store, tmp_path, "rbfbs", 20, column="recommended_x")
    df = replay(copy, ["rbfbs"]).set_index("run_id")
    assert df.loc[run_id, "first_recommendation_difference"] == 20
    assert df.loc[run_id, "first_difference"] == NO_DIFFERENCE


def test_max_evals_and_seeds_limit_the_replay(store):
    df = replay(store, ["random", "rbfbs"], seeds=1, max_evals=10)
    assert set(df["seed"]) == {0} and len(df) == 4
    replayed = df.set_index(["optimizer", "batch_size"])["replayed_evals"]
    assert replayed["random", 1] == 10
    # a round is replayed whole: random's round of four that passes 10 ends at 12, and
    # rbfbs asks its initial design in one round
    assert replayed["random", 4] == 12
    assert 10 <= replayed["rbfbs", 1] < 24 and 10 <= replayed["rbfbs", 4] < 24


def test_bad_input_exits_2_naming_the_field(store, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["--store", str(store), "--optimizers", "cmaes", "--out", str(out)]) == 2
    assert "--optimizers" in capsys.readouterr().err and not out.exists()
    with pytest.raises(SystemExit) as exc:
        main(["--store", str(tmp_path / "none"), "--out", str(out)])
    assert exc.value.code == 2


def test_the_report_counts_what_it_replayed(store, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["--store", str(store), "--optimizers", "random", "--out", str(out)]) == 0
    text = (out / "replay.md").read_text()
    assert "4 of 4 runs reproduced bit for bit." in text
    assert len(pd.read_csv(out / "replay.csv")) == 4
