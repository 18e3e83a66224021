"""studies/paper_study: the whole pipeline on tiny settings, its cache and its resume."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from extras import require_extra

require_extra("studies", "statsmodels")

from studies import paper_report as pr  # noqa: E402
from studies import paper_study as ps  # noqa: E402

#: Whether the installed benchmark suite has the 25-D layout problem (the layout part needs it).
LAYOUT = ps.known_problem(ps.LAYOUT_PROBLEM)

TINY = ps.Settings(
    optimizers=("rbfbs", "random"),
    seeds=2,
    budget=13,
    compare_at=12,
    members=2,
    heldout_launches=2,
    robust_seeds=1,
    robust_budget=13,
    layout_seeds=1,
    layout_budget=13,
    sweep_levels=(0.2,),
    sweep_members=2,
    sweep_parameters=("riser_length", "band_start_ratio"),
)

#: Every quantity of docs/reconstruction.md section 2 has a row in the side-by-side table.
SECTION_2_ROWS = (
    "de (m)",
    "de / de(x = 0)",
    "flight distance when w falls to 0.05 (m)",
    "peak internal force (N)",
    "peak force / that of x = 0",
    "distance of the peak force (m)",
    "pilot speed in the xy plane at launch (m/s)",
    "lowest pilot speed in the xy plane (m/s)",
    "pilot rebound speed in the xy plane (m/s)",
    "final pilot speed along oz (m/s)",
    "largest w",
    "total mass (kg)",
    "stitch mass (kg)",
    "RBFBS settings",
    "EDB tensile test mean force (N)",
    "tensile test Pearson correlation",
)


def _strict(text):
    def no_nan(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=no_nan)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    summary = ps.run_study(TINY, out, workers=1, log=lambda msg: None)
    return out, summary


def test_writes_the_report_tables_and_figures(tiny):
    out, summary = tiny
    for name in (
        "README.md",
        "summary.json",
        "convergence.csv",
        "optima.csv",
        "robustness.csv",
        "sensitivity.csv",
        "runs_log.json",
    ):
        assert (out / name).stat().st_size > 0, name
    for name in (
        "fig18_convergence.png",
        "fig19_expanded_area.png",
        "fig21_pilot_trajectories.png",
        "fig22_23_pilot_speeds.png",
        "fig24_25_peak_tension.png",
        "robustness.png",
        *(["layout_all_threads.png"] if LAYOUT else []),
        "sensitivity.png",
        "optima_single_vs_ensemble.png",
    ):
        assert (out / "figures" / name).stat().st_size > 0, name
    assert list((out / "figures").glob("fig20_net_shapes_*.png"))
    _strict((out / "summary.json").read_text())  # no NaN in the committed JSON
    report = (out / "README.md").read_text()
    for row in SECTION_2_ROWS:
        assert f"| {row}" in report, row
    conv = pd.read_csv(out / "convergence.csv")
    # every evaluation of every run, best-so-far never decreasing
    assert len(conv) == 2 * 2 * 13 + 13 + (13 if LAYOUT else 0)
    for _, g in conv.groupby(["part", "optimizer", "seed"]):
        assert np.all(np.diff(g.best_de.to_numpy()) >= 0)
    assert set(summary["compare_at"]["optimizers"]) == {"rbfbs", "random"}
    assert set(summary["proposals"]) == {"rbfbs", "random"}
    assert summary["factor_target"] > 1  # the paper's x* against x = 0 in our model


def test_peak_force_facts_say_in_which_phase_the_peak_came(tiny):
    # the kernel keeps the largest tension over every step; the samples keep the largest
    # since the previous sample, so the window of the peak's phase holds the same number
    _, summary = tiny
    for name, f in summary["figure_runs"]["facts"].items():
        assert f["max_tension_phase"] in ("launch", "opening", "rebound"), name
        assert f["rebound_window_peak"] <= f["max_tension"] * (1 + 1e-12), name
        if f["max_tension_phase"] == "rebound":
            assert f["rebound_window_peak"] == pytest.approx(f["max_tension"], rel=1e-12), name
        if f["max_tension_phase"] == "launch":
            assert f["launch_peak"] == pytest.approx(f["max_tension"], rel=1e-12), name


def test_peak_force_is_explained_by_where_it_came():
    # x*'s peak in the launch snap is explained by the launch, with the bands' rebound
    # pulse beside the uncontrolled one; a rebound peak by the rebound pulse
    def facts(phase, peak, at, launch, rebound):
        return {
            "max_tension_phase": phase,
            "max_tension": peak,
            "max_tension_distance": at,
            "launch_peak": launch,
            "rebound_window_peak": rebound,
        }

    summary = {
        "figure_runs": {
            "names": ["x0", "xstar"],
            "facts": {
                "x0": facts("rebound", 546.0, 12.0, 312.0, 546.0),
                "xstar": facts("launch", 356.0, 2.3, 356.0, 236.0),
            },
        }
    }
    xstar = pr.comparison.peak_force_why(summary, "x*")
    assert "launch peak (356 N at 2.3 m" in xstar
    assert "312 N" in xstar and "546 N" in xstar and "236 N" in xstar
    assert "rebound as" not in xstar
    x0 = pr.comparison.peak_force_why(summary, "x = 0")
    assert "rebound as the paper's does (546 N at 12.0 m" in x0
    assert "x*" not in x0


def test_best_design_is_reported_as_the_paper_would(tiny):
    # the single TetherNet-v0 step of each nominal optimum gives exactly the de the
    # optimiser saw: the table's "single run" is the paper's deterministic run
    out, _ = tiny
    optima = pd.read_csv(out / "optima.csv")
    nominal = optima[optima.part.isin(["study", "layout"])]
    np.testing.assert_allclose(nominal.single_de, nominal.objective_best, rtol=0, atol=1e-4)


def test_rerun_takes_everything_from_the_cache(tiny):
    out, summary = tiny
    again = ps.run_study(TINY, out, workers=1, log=lambda msg: None)
    assert again["timings"]["jobs_computed"] == 0
    assert again["timings"]["jobs_from_cache"] == summary["timings"]["jobs_computed"]
    assert again["compare_at"] == summary["compare_at"]
    assert "The last invocation that computed every job" in (out / "README.md").read_text()


def test_runs_are_the_benchmark_suites_own(tiny):
    """The optimisation runs live in the suite's store (one per part), not in a second cache:
    the store's evaluations are the convergence table's rows, value for value. Fails if the
    study evaluated anything outside the runner."""
    from benchmarks.store import Store

    out, _ = tiny
    stores = sorted((out / "cache" / "runs").iterdir())
    assert [p.name.split("-")[0] for p in stores] == (["layout"] if LAYOUT else []) + [
        "robust",
        "study",
    ]
    conv = pd.read_csv(out / "convergence.csv")
    study = Store(stores[-1]).evaluations()
    assert len(study) == 2 * 2 * 13
    ours = conv[conv.part == "study"].sort_values(["optimizer", "seed", "eval_index"])
    theirs = study.sort_values(["optimizer", "seed", "eval_index"])
    de = np.where(np.isfinite(theirs.f), -theirs.f, 0.0)
    np.testing.assert_allclose(ours.de.to_numpy(), de.round(4), atol=1e-9)


def test_holm_is_statsmodels():
    """The one Holm correction: against the step-down adjustment computed by hand."""
    p = {"a": 0.01, "b": 0.04, "c": 0.03}
    # sorted 0.01, 0.03, 0.04 times 3, 2, 1 -> 0.03, 0.06, 0.06 (running maximum)
    assert ps._holm(p) == pytest.approx({"a": 0.03, "c": 0.06, "b": 0.06})


def test_stale_cache_is_not_reused(tmp_path):
    path = tmp_path / "x.json"
    path.write_text(json.dumps({"key": {"budget": 1}, "done": True}))
    assert ps._read_cache(path, {"budget": 2}) is None
    assert ps._read_cache(tmp_path / "missing.json", {"budget": 2}) is None


def test_sweep_points_respect_the_physics():
    pts = ps.sweep_values(
        ps.Settings(
            preset="chen2019-v1",  # a = 0.894: the +20 % level meets the cap at a = 1
            robust_seeds=0,  # the robust problem is on chen2019 only
            sweep_levels=(-0.2, 0.2),
            sweep_parameters=("band_start_ratio", "stitch_lag"),
        )
    )
    bsr = [v for p, lv, v in pts if p == "band_start_ratio"]
    assert len(bsr) == 1 and math.isclose(bsr[0], 0.2 * 0.81)  # upwards only, share of stroke
    assert max(v for p, lv, v in pts if p == "stitch_lag") == 1.0  # capped at a = 1


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"budget": 0}, "budget"),
        ({"compare_at": 200}, "compare_at"),
        ({"optimizers": ("random",)}, "optimizers"),
        ({"sweep_parameters": ("mass",)}, "sweep_parameters"),
        ({"noise": -1.0}, "noise"),
    ],
)
def test_bad_settings_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ps.Settings(**kwargs)


def test_cli_bad_input_exits_2_with_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        ps.main(["--workers", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--workers" in err[0]


@pytest.mark.slow
def test_quick_form_runs_the_whole_pipeline(tmp_path):
    # its duration is recorded in runs_log.json by the script itself, not judged here
    summary = ps.run_study(ps.QUICK, tmp_path, workers=2, log=lambda msg: None)
    assert summary["timings"]["jobs_computed"] > 0
    assert summary["optimizers"]["rbfbs"]["median_factor_single"] > 1
    assert (tmp_path / "runs_log.json").stat().st_size > 0


def _bench_tables(root, medians, p_holm, batch_size=None, quantity=None):
    tables = root / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    budget = pd.DataFrame(
        {
            "problem": "tethernet-v0",
            "optimizer": list(medians),
            "budget": 100,
            "runs": 10,
            # today's tables are in de and say so; the first ones had -de and no quantity
            "median": [v if quantity else -v for v in medians.values()],
        }
    )
    tests = pd.DataFrame(
        {
            "problem": "tethernet-v0",
            "budget": 100,
            "optimizer_a": list(p_holm),
            "optimizer_b": "rbfbs",
            "p_holm": list(p_holm.values()),
        }
    )
    if batch_size is not None:
        budget["batch_size"] = tests["batch_size"] = batch_size
    if quantity is not None:
        budget["quantity"] = quantity
    for frame, name in ((budget, "budget_table.csv"), (tests, "pairwise_tests.csv")):
        path = tables / name
        if path.exists():
            frame = pd.concat([pd.read_csv(path), frame], ignore_index=True)
        frame.to_csv(path, index=False)


def test_committed_benchmark_is_read_as_de_and_stated_plainly(tmp_path):
    _bench_tables(
        tmp_path, {"rbfbs": 68.0, "nsga2": 72.5, "random": 61.0}, {"nsga2": 0.28, "random": 1.0}
    )
    (bench,) = ps.committed_benchmark(100, roots=[tmp_path])
    assert bench["optimizers"]["nsga2"] == {"median_de": 72.5, "runs": 10, "p_holm": 0.28}
    text = pr._committed_benchmark_sentence([bench])
    assert "beaten by NSGA-II by 4.5 m (72.5 m, Holm p = 0.28)" in text
    assert "at least as high as random" in text
    assert ps.committed_benchmark(50, roots=[tmp_path]) == []  # no such budget
    assert ps.committed_benchmark(100, roots=[tmp_path / "missing"]) == []
    assert "no TetherNet-v0 results" in pr._committed_benchmark_sentence([])


def test_committed_benchmark_keeps_batch_tracks_apart_and_names_the_quantity(tmp_path):
    # two tracks of one store: pooled, the q = 4 row overwrote the q = 1 row of each optimiser
    # and its p-value came from whichever track's test came first
    held_out = "held-out de (m), larger is better"
    _bench_tables(tmp_path, {"rbfbs": 40.0, "random": 38.0}, {"random": 0.5}, 1, held_out)
    _bench_tables(tmp_path, {"rbfbs": 36.0, "random": 41.0}, {"random": 0.02}, 4, held_out)
    tracks = ps.committed_benchmark(100, roots=[tmp_path])
    assert [t["batch_size"] for t in tracks] == [1, 4]
    assert tracks[0]["optimizers"]["random"] == {"median_de": 38.0, "runs": 10, "p_holm": 0.5}
    assert tracks[1]["optimizers"]["random"] == {"median_de": 41.0, "runs": 10, "p_holm": 0.02}
    text = pr._committed_benchmark_sentence(tracks)
    assert "q = 1, 10 seeds) RBFBS's median held-out de at 100 evaluations is 40.0 m" in text
    assert "q = 4, 10 seeds) RBFBS's median held-out de at 100 evaluations is 36.0 m" in text
    assert "beaten by random by 5.0 m (41.0 m, Holm p = 0.02)" in text


def test_committed_benchmark_passes_over_a_store_of_a_recalibrated_preset(tmp_path):
    import json

    from benchmarks import problems

    _bench_tables(tmp_path, {"rbfbs": 40.0, "random": 38.0}, {"random": 0.5})
    today = dict(problems.describe("tethernet-v0").configuration)
    config = {"problems": ["tethernet-v0"], "problem_configurations": {"tethernet-v0": today}}
    (tmp_path / "config.json").write_text(json.dumps(config))
    assert len(ps.committed_benchmark(100, roots=[tmp_path])) == 1
    stale = json.loads(json.dumps(today))
    stale["config"]["stiffness_unit"] *= 2  # as chen2019 moved from v2 to v3
    config["problem_configurations"]["tethernet-v0"] = stale
    (tmp_path / "config.json").write_text(json.dumps(config))
    assert ps.committed_benchmark(100, roots=[tmp_path]) == []


def test_noise_floor_is_twice_the_standard_error_of_a_difference():
    sweep = pd.DataFrame(
        {"parameter": ["nominal"], "design": ["best design"], "de_mean": [50.0], "de_std": [10.0]}
    )
    # two 8-run means: se of the difference = 10 * sqrt(2 / 8) = 5 m, twice that over 50 m
    assert math.isclose(ps._noise_floor(sweep, 8), 0.2)
    assert math.isnan(ps._noise_floor(sweep.iloc[:0], 8))
