"""The studies refuse out-of-range arguments before they run anything.

Each case passes one bad value; the study must exit with status 2, name the flag on stderr and
leave its output folder unwritten. Before the studies' numbers were typed, ``--members 0``
ran to the end with nothing to average (chen2019_targets, exit 0), ``--members -1`` wrote a
table of NaN (refinement_report), ``--repeats 0`` ran until killed (sim_speed) and
``--num-envs 0`` ended in a traceback (vector_env_speed); those cases fail here then. An
unknown ``--preset`` ended in a ConfigError traceback from four studies until they listed the
presets as the choices.
"""

from __future__ import annotations

import importlib

import pytest

CASES = [
    ("calibrate_chen2019", ["--budget", "0"]),
    ("calibrate_chen2019", ["--noise", "-1e-4"]),
    ("calibrate_chen2019", ["--t-max", "nan"]),
    ("calibrate_chen2019_v2", ["--popsize", "0"]),
    ("calibrate_chen2019_v2", ["--sigma", "0"]),
    ("chen2019_targets", ["--members", "0"]),
    ("chen2019_targets", ["--preset", "no-such-preset"]),
    ("chen2019_v2_physics", ["--members", "-2"]),
    ("chen2019_v2_targets", ["--opt-budget", "0"]),
    ("chen2019_v2_targets", ["--preset", "no-such-preset"]),
    ("chen2019_v2_tradeoff", ["--units", "0,4.54"]),
    ("chen2019_v2_tradeoff", ["--end-ratios", "0.001"]),  # below the preset's L0
    ("chen2019_v2_tradeoff", ["--members", "1"]),
    ("chen2019_v2_tradeoff", ["--optimality-members", "1"]),
    ("chen2019_v2_tradeoff", ["--recheck-seed", "16"]),  # overlaps seeds 1..16
    ("chen2019_v2_tradeoff", ["--recheck-members", "1"]),
    ("chen2019_v2_tradeoff", ["--preset", "no-such-preset"]),
    ("discrepancy_eval", ["--workers", "0"]),
    ("mts_check", ["--members", "1"]),
    ("mts_check", ["--ladder", "0"]),
    ("mts_sweep", ["--members", "1"]),
    ("mts_sweep", ["--substeps", "1"]),
    ("mts_sweep", ["--ring-substeps", "17"]),
    ("optimizer_overhead", ["--state-seconds", "-5"]),
    ("parameter_table", ["--preset", "no-such-preset"]),
    ("published_comparison", ["--nice", "-1"]),
    ("recommendation_check", ["--validation-k", "0"]),
    ("recommendation_check", ["--validation-seed", "20190"]),
    ("recommendation_check", ["--rules", "median"]),
    ("recommendation_check", ["--store", "no/such/store"]),
    ("recommendation_check", ["--optimizers", "no-such-optimizer"]),
    ("recommendation_check", ["--store", "results/benchmark"]),  # two batch tracks
    ("recommendation_check", ["--problem", "no-such-problem"]),
    ("refinement_report", ["--members", "-1"]),
    ("run_committed", ["--workers", "0"]),
    ("sim_speed", ["--repeats", "0"]),
    ("sim_speed", ["--stiff-dt", "inf"]),
    ("sim_speed", ["--preset", "no-such-preset"]),
    ("vector_env_speed", ["--num-envs", "0"]),
]


@pytest.mark.parametrize(("study", "argv"), CASES, ids=[f"{s} {' '.join(a)}" for s, a in CASES])
def test_bad_argument_exits_2_and_writes_nothing(study, argv, tmp_path, capsys):
    module = importlib.import_module(f"studies.{study}")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        module.main([*argv, "--out", str(out / "result.md" if study == "sim_speed" else out)])
    assert exc.value.code == 2
    assert argv[0] in capsys.readouterr().err
    assert not out.exists()
