"""studies.optimizer_scorecard reads the report's tables right: a planted winner, a planted
loser, a minimised problem's ratio, and bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from benchmarks import analysis, statistics
from studies import optimizer_scorecard


def planted_store(tmp_path, optimizer_loc, problem="tethernet-v0", seeds=12, quantiles=False):
    """A store with only report tables, from a summary in which each optimiser's held-out
    value is ``loc`` plus unit noise (de for TetherNet problems, minimised f otherwise); with
    ``quantiles`` the noise is the standard normal's quantiles scaled to unit sample standard
    deviation, so each sample's median is its ``loc`` and its spread 1 exactly."""
    rng = np.random.default_rng(1)
    tethernet = problem.startswith("tethernet")
    rows = []
    for name, loc in optimizer_loc.items():
        noise = rng.normal(size=seeds)
        if quantiles:
            noise = stats.norm.ppf((np.arange(seeds) + 0.5) / seeds)
            noise /= noise.std(ddof=1)
        for seed in range(seeds):
            v = loc + noise[seed]
            f = -v if tethernet else v
            rows.append(
                dict(
                    problem=problem,
                    optimizer=name,
                    batch_size=4,
                    budget=50,
                    seed=seed,
                    heldout_f=f,
                    best_f=f,
                    eval_seconds=1.0,
                    optimizer_seconds=0.1,
                )
            )
    summary = pd.DataFrame(rows)
    store = tmp_path / "store"
    (store / "tables").mkdir(parents=True)
    analysis.budget_table(summary).to_csv(store / "tables" / "budget_table.csv", index=False)
    statistics.pairwise_tests(summary).to_csv(store / "tables" / "pairwise_tests.csv", index=False)
    return store


def test_planted_winner_leads_and_beats_every_peer(tmp_path):
    store = planted_store(tmp_path, {"rbfbs-plus": 50.0, "a": 40.0, "b": 40.5})
    (row,) = optimizer_scorecard.store_cells(store, "rbfbs-plus")
    assert row["leads"] and row["rank"] == 1 and row["gap"] == 0
    assert row["better_than"] == "a,b" and row["worse_than"] == "" and row["not_separated"] == ""
    assert np.isnan(row["ratio_to_best"])  # de is maximised: no ratio


def test_seeds_to_separate_gives_the_power_it_promises(tmp_path):
    # rbfbs-plus leads "b" by 0.5 sd, not separable at 12 seeds; "a" is far behind
    gap = 0.5
    store = planted_store(
        tmp_path, {"rbfbs-plus": 50.0, "b": 50.0 - gap, "a": 40.0}, quantiles=True
    )
    (row,) = optimizer_scorecard.store_cells(store, "rbfbs-plus")
    assert row["leads"] and row["not_separated"] == "b" and row["closest_peer"] == "b"
    n = int(row["seeds_to_separate"])
    assert 12 < n < 1000
    # an independent check of the promise: Monte Carlo Mann-Whitney tests at n seeds, true
    # shift `gap`, unit normal noise, at Holm's strictest threshold for the cell's 3 pairs
    rng = np.random.default_rng(7)
    trials = 400
    x = rng.normal(gap, 1.0, size=(trials, n))
    y = rng.normal(0.0, 1.0, size=(trials, n))
    p = stats.mannwhitneyu(x, y, axis=1, alternative="two-sided").pvalue
    assert np.mean(p < 0.05 / 3) == pytest.approx(0.8, abs=0.07)
    text = optimizer_scorecard.markdown(
        optimizer_scorecard.scorecard([store], "rbfbs-plus"), "rbfbs-plus", "cmd"
    )
    assert f"| {n} (b) |" in text and f"would need {n} seeds per optimiser" in text
    # a leader that separates from everyone has nothing left to separate
    store = planted_store(tmp_path / "far", {"rbfbs-plus": 60.0, "b": 50.0, "a": 40.0})
    (row,) = optimizer_scorecard.store_cells(store, "rbfbs-plus")
    assert row["closest_peer"] == "" and np.isnan(row["seeds_to_separate"])


def test_planted_loser_on_a_minimised_problem(tmp_path):
    # f minimised: "a" at 10 is best, rbfbs-plus at 20 twice as large, "b" level with it
    store = planted_store(tmp_path, {"rbfbs-plus": 20.0, "a": 10.0, "b": 20.2}, "ellipsoid-10d")
    (row,) = optimizer_scorecard.store_cells(store, "rbfbs-plus")
    medians = pd.read_csv(store / "tables" / "budget_table.csv").set_index("optimizer")["median"]
    assert not row["leads"] and row["leader"] == "a"
    assert row["rank"] == 1 + int((medians < medians["rbfbs-plus"]).sum())
    assert row["worse_than"] == "a" and row["not_separated"] == "b"
    assert row["ratio_to_best"] == pytest.approx(2.0, rel=0.1)
    assert row["gap"] == pytest.approx(10.0, abs=1.0)
    assert np.isnan(row["seeds_to_separate"])  # it does not lead: no separation to reach


def test_bad_input_exits_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        optimizer_scorecard.main(["--stores", str(tmp_path), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert "tables/budget_table.csv" in capsys.readouterr().err
    store = planted_store(tmp_path, {"x": 1.0, "y": 2.0})
    with pytest.raises(SystemExit) as exc:
        optimizer_scorecard.main(["--stores", str(store), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert not (tmp_path / "o" / "scorecard.md").exists()
