"""The analysis functions on small hand-made evaluation frames with known answers."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from benchmarks import analysis


def frame(curves, problem="sphere-2d", batch=1):
    """Evaluations from {optimizer: [f values of seed 0, f values of seed 1, ...]}."""
    rows = []
    for optimizer, runs in curves.items():
        for seed, values in enumerate(runs):
            run_id = f"{problem}__{optimizer}__seed{seed:03d}"
            for i, f in enumerate(values):
                rows.append(
                    {
                        "run_id": run_id,
                        "problem": problem,
                        "optimizer": optimizer,
                        "seed": seed,
                        "eval_index": i,
                        "batch_index": i // batch,
                        "x": [float(i), 0.0],
                        "f": float(f),
                        "failed": not np.isfinite(f),
                        "eval_seconds": 0.1,
                        "optimizer_seconds": 0.01,
                        "cached": False,
                    }
                )
    return pd.DataFrame(rows)


def summary_of(samples, budget=10, problem="p"):
    return pd.DataFrame(
        [
            {
                "problem": problem,
                "optimizer": o,
                "budget": budget,
                "seed": s,
                "best_f": float(v),
                "run_id": f"{o}{s}",
                "eval_seconds": 1.0,
                "optimizer_seconds": 0.1,
            }
            for o, values in samples.items()
            for s, v in enumerate(values)
        ]
    )


def test_summarize_reads_smaller_budgets_off_the_best_so_far_curve():
    ev = frame({"a": [[5, 3, np.nan, 4, 1, 2]]})
    s = analysis.summarize(ev, [2, 4, 6])
    assert s["best_f"].tolist() == [3.0, 3.0, 1.0]
    assert s["best_eval_index"].tolist() == [1, 1, 4]
    assert s["n_failed"].tolist() == [0, 1, 1]
    assert s["batches"].tolist() == [2, 4, 6]
    assert s["best_x"].iloc[2] == "[4.0, 0.0]"
    assert math.isclose(s["eval_seconds"].iloc[1], 0.4)


def test_all_failed_prefix_is_inf_not_a_number():
    s = analysis.summarize(frame({"a": [[np.nan, np.inf, 3.0]]}), [2, 3])
    assert s["best_f"].tolist() == [np.inf, 3.0] and s["best_eval_index"].iloc[0] == -1


def test_budget_table_median_iqr_and_rank():
    s = summary_of({"a": [1, 2, 3, 4, 5], "b": [0, 0, 1, 1, 9]})
    t = analysis.budget_table(s).set_index("optimizer")
    assert t.loc["a", "median"] == 3 and t.loc["a", "iqr"] == 2 and t.loc["b", "median"] == 1
    assert t.loc["b", "rank"] == 1 and t.loc["a", "rank"] == 2


def test_holm_and_a12_and_the_minimum_p_value():
    assert np.allclose(analysis.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    assert np.allclose(analysis.holm([0.2, 0.9]), [0.4, 0.9])
    assert analysis.a12([1, 2], [3, 4]) == 1.0 and analysis.a12([1, 2], [1, 2]) == 0.5
    assert analysis.a12([3, 4], [1, 2]) == 0.0
    assert analysis.min_p_value(5, 5) == pytest.approx(2 / 252)
    # The exact test reaches that bound when the samples do not overlap.
    p = stats.mannwhitneyu([1, 2, 3, 4, 5], [6, 7, 8, 9, 10], method="exact").pvalue
    assert p == pytest.approx(2 / 252)


def test_five_optimisers_need_six_seeds():
    assert analysis.seeds_needed(5) == 6
    assert analysis.seeds_needed(2) == 4
    rng = np.random.default_rng(0)
    for seeds, warned in ((5, True), (6, False)):
        s = summary_of({f"o{k}": rng.normal(k, 0.1, seeds) for k in range(5)})
        warnings = analysis.significance_warnings(s)
        assert bool(warnings) == warned
    s = summary_of({f"o{k}": np.arange(5) + 10 * k for k in range(5)})
    assert "use at least 6 seeds" in analysis.significance_warnings(s)[0]
    # ... and with 5 seeds even perfectly separated results are not declared significant.
    tests = analysis.pairwise_tests(s)
    assert not tests["significant"].any() and (tests["min_p_holm"] > 0.05).all()


def test_pairwise_tests_find_a_clear_difference_and_name_the_better():
    rng = np.random.default_rng(1)
    s = summary_of(
        {
            "good": rng.normal(0, 1, 10),
            "bad": rng.normal(10, 1, 10),
            "also_good": rng.normal(0, 1, 10),
        }
    )
    t = analysis.pairwise_tests(s)
    assert len(t) == 3 and (t["p_holm"] >= t["p_value"]).all()
    # pairs are ordered better median first, A12 = P(optimizer_a ends better)
    row = t[(t["optimizer_a"] == "good") & (t["optimizer_b"] == "bad")].iloc[0]
    assert row["significant"] and row["better"] == "good" and row["a12"] == 1.0
    assert (t["a12"] >= 0.5).all()
    expected = stats.mannwhitneyu(
        s[s.optimizer == "bad"].best_f, s[s.optimizer == "good"].best_f
    ).pvalue
    assert row["p_value"] == pytest.approx(expected)
    tie = t[
        t["optimizer_a"].isin(["also_good", "good"]) & t["optimizer_b"].isin(["also_good", "good"])
    ].iloc[0]
    assert not tie["significant"] and tie["better"] == ""
    w = analysis.winners(s, t).iloc[0]
    assert w["best"] in ("good", "also_good") and w["beats"] == "bad"
    assert "not than" in w["sentence"] and "significantly better than bad" in w["sentence"]


def test_winner_sentence_when_everything_is_beaten():
    rng = np.random.default_rng(2)
    s = summary_of({"a": rng.normal(0, 1, 8), "b": rng.normal(9, 1, 8)})
    w = analysis.winners(s).iloc[0]
    assert w["significant_vs_all"] and "significantly better than every other" in w["sentence"]


def test_fixed_target_censors_unsolved_runs():
    ev = frame({"a": [[9, 5, 1, 1], [9, 9, 9, 9]], "b": [[9, 9, 9, 0.5], [9, 2, 2, 2]]})
    targets = pd.DataFrame({"problem": "sphere-2d", "level": [0.5, 1.0], "target": [2.0, 1.0]})
    rt = analysis.runtimes(ev, targets)
    a_hard = rt[(rt.optimizer == "a") & (rt.level == 1.0)].sort_values("seed")
    assert a_hard["runtime"].iloc[0] == 3 and np.isnan(a_hard["runtime"].iloc[1])
    assert a_hard["solved"].tolist() == [True, False]
    table = analysis.fixed_target_table(rt).set_index(["optimizer", "level"])
    assert table.loc[("a", 1.0), "success_rate"] == 0.5
    assert table.loc[("a", 1.0), "aRT"] == (3 + 4) / 1  # the censored run counts its 4 evals
    assert table.loc[("b", 1.0), "aRT"] == 4 / 1 + 4 / 1  # (4 + 4) / 1
    assert table.loc[("b", 0.5), "aRT"] == (4 + 2) / 2
    none = analysis.fixed_target_table(rt[rt.optimizer == "a"].assign(solved=False, runtime=np.nan))
    assert np.isinf(none["aRT"]).all()
    ecdf = analysis.runtime_ecdf(rt)
    a = ecdf[ecdf.optimizer == "a"]["fraction"].to_numpy()
    assert np.all(np.diff(a) >= 0) and a[-1] == pytest.approx(2 / 4)  # 2 of 4 pairs solved


def test_targets_span_from_a_random_point_to_the_reference():
    ev = frame({"a": [[10, 1, 0.01], [30, 3, 0.1]]})  # sphere-2d: known optimum 0 -> log
    t = analysis.targets(ev, [0.0, 0.5, 1.0]).set_index("level")
    assert t.loc[0.0, "target"] == pytest.approx(20.0)  # median first value
    assert t.loc[1.0, "target"] == pytest.approx(0.01)  # best found
    assert t.loc[0.5, "target"] == pytest.approx(math.sqrt(20 * 0.01))
    lin = analysis.targets(
        frame({"a": [[-1, -5], [-3, -4]]}, problem="tethernet-v0"), [0.0, 0.5, 1.0]
    ).set_index("level")
    assert lin["scale"].eq("linear").all()
    assert lin["target"].tolist() == pytest.approx([-2.0, -3.5, -5.0])


def test_normalized_score_is_zero_at_random_median_and_hundred_at_reference():
    s = summary_of({"random": [10, 20, 30], "good": [0.0, 5, 10]}, problem="p")
    sc = analysis.normalized_scores(s, known_optima={"p": 0.0})
    rnd = sc[sc.optimizer == "random"]["score"].tolist()
    assert rnd == pytest.approx([50.0, 0.0, -50.0])
    assert sc[sc.optimizer == "good"]["score"].iloc[0] == pytest.approx(100.0)
    table = analysis.score_table(sc)
    overall = table[table.problem == "all problems"].set_index("optimizer")
    assert overall.loc["random", "median_score"] == pytest.approx(0.0)
    assert analysis.normalized_scores(s, baseline="absent").empty


def test_convergence_against_evaluations_and_rounds():
    ev = frame({"a": [[4, 3, 2, 1], [8, 6, 4, 2], [6, 6, 6, 6]]}, batch=2)
    c = analysis.convergence(ev, by="evaluations")
    assert c["median"].tolist() == [6, 6, 4, 2] and c["q25"].iloc[0] == 5
    r = analysis.convergence(ev, by="rounds")
    assert r["step"].tolist() == [1, 2] and r["median"].tolist() == [6, 2]
    with pytest.raises(ValueError, match="by"):
        analysis.convergence(ev, by="time")


def test_data_profile_fractions():
    ev = pd.concat(
        [
            frame({"a": [[10, 1], [10, 10]], "b": [[10, 10], [10, 10]]}),
            frame({"a": [[5, 5], [5, 5]], "b": [[5, 0], [5, 5]]}, problem="ackley-2d"),
        ]
    )
    p = analysis.data_profile(ev, taus=[0.01])
    final = p.groupby("optimizer")["fraction"].max()
    assert final["a"] == pytest.approx(0.25) and final["b"] == pytest.approx(0.25)
    assert p.groupby("optimizer")["fraction"].apply(lambda f: np.all(np.diff(f) >= 0)).all()


def test_holm_matches_the_textbook_example():
    """Holm (1979): sorted p 0.01, 0.03, 0.04 times 3, 2, 1, then the running maximum."""
    assert analysis.holm([0.04, 0.01, 0.03]).tolist() == pytest.approx([0.06, 0.03, 0.06])


def test_detectable_difference_has_eighty_percent_power_by_simulation():
    """The normal approximation against a Monte Carlo of the Mann-Whitney test itself: normal
    samples of 20 seeds shifted by the detectable difference are found (p < 0.05) about 80 %
    of the time. Fails if the formula is off by more than the simulation's error."""
    rng = np.random.default_rng(5)
    a, b = rng.normal(0, 2, 20), rng.normal(0, 2, 20)
    delta, a12_min = analysis.detectable_difference(a, b, alpha=0.05, m=1)
    pooled = np.sqrt((a.var(ddof=1) + b.var(ddof=1)) / 2)
    hits = sum(
        stats.mannwhitneyu(rng.normal(0, pooled, 20), rng.normal(delta, pooled, 20)).pvalue < 0.05
        for _ in range(600)
    )
    assert 0.74 <= hits / 600 <= 0.86
    assert 0.5 < a12_min < 1
    # more pairs (Holm's strictest threshold) or fewer seeds: a larger detectable difference
    assert analysis.detectable_difference(a, b, alpha=0.05, m=10)[0] > delta
    assert analysis.detectable_difference(a[:5], b[:5], alpha=0.05)[0] > delta
    assert analysis.detectable_difference(a[:3], b[:3], alpha=0.05, m=3)[0] == np.inf


def test_a12_is_stated_in_one_direction_in_table_and_verdict():
    """The first version's verdict said A12 = 0.75 where its table said 0.25 for the pair.
    Fails if the sentence quotes another number than the table's row."""
    rng = np.random.default_rng(3)
    s = summary_of(
        {"a": rng.normal(0, 1, 12), "b": rng.normal(3, 1, 12), "c": rng.normal(0.3, 1, 12)}
    )
    t = analysis.pairwise_tests(s)
    w = analysis.winners(s, t).iloc[0]
    for row in t[t["optimizer_a"] == w["best"]].itertuples():
        assert f"{row.optimizer_b} (p = {row.p_holm:.2g}, A12 = {row.a12:.2f})" in w["sentence"]
        assert row.a12 >= 0.5


def test_tethernet_tables_show_de_in_metres_larger_is_better():
    """-de minimised becomes de shown: the median flips sign, the best rank goes to the
    largest de, and the column says so."""
    s = summary_of(
        {"near": [-40.0, -41.0, -42.0], "far": [-50.0, -51.0, -52.0]}, problem="tethernet-v0"
    )
    table = analysis.budget_table(s).set_index("optimizer")
    assert table.loc["far", "median"] == 51.0 and table.loc["far", "rank"] == 1
    assert table.loc["far", "q25"] < table.loc["far", "q75"]
    assert table.loc["near", "quantity"] == "best-seen de (m), larger is better"
    w = analysis.winners(s).iloc[0]
    assert w["best"] == "far" and "de 51 m" in w["sentence"]
