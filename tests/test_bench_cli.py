"""``tethernet-bench`` on the command line: exit codes, one-line errors, --json, report, export."""

import base64
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from benchmarks.cli import main
from benchmarks.store import Store

ROOT = Path(__file__).resolve().parents[1]
RUN = [
    "run",
    "--problems",
    "sphere-2d,rosenbrock-3d",
    "--optimizers",
    "random,lhs,cmaes",
    "--budgets",
    "6,12",
    "--seeds",
    "3",
    "--no-progress",
]


def env():
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path}


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli") / "bench"
    assert main([*RUN, "--out", str(out)]) == 0
    return out


def one_line_error(capsys, code, *fragments):
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    for fragment in fragments:
        assert fragment in lines[0]
    return lines[0]


@pytest.mark.parametrize(
    "change, fragments",
    [
        ({"--problems": "nosuch-2d"}, ["problem", "'nosuch-2d'"]),
        ({"--problems": "tethernet-v1"}, ["problem", "'tethernet-v1'"]),
        ({"--optimizers": "random,magic"}, ["optimizers", "'magic'"]),
        ({"--budgets": ""}, ["budgets"]),
        ({"--budgets": "12,6"}, ["budgets", "strictly increasing"]),
        ({"--budgets": "0,6"}, ["budgets", "0 is not positive"]),
        ({"--budgets": "-6"}, ["budgets", "not positive"]),
        ({"--seeds": "0"}, ["seeds"]),
        ({"--seeds": "two"}, ["--seeds", "invalid int value"]),
        ({"--workers": "0"}, ["workers"]),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, change, fragments):
    args = [*RUN, "--out", str(tmp_path / "b")]
    for flag, value in change.items():
        if flag in args:
            args[args.index(flag) + 1] = value
        else:
            args += [flag, value]
    try:
        code = main(args)
    except SystemExit as exc:  # argparse's own type errors
        code = exc.code
    one_line_error(capsys, code, *fragments)
    assert not (tmp_path / "b" / "evaluations.parquet").exists()


def test_missing_required_flag_is_one_line(capsys):
    # the project's CLI kit returns the status of a usage error instead of exiting
    one_line_error(capsys, main(["run", "--problems", "sphere-2d"]), "required")


@pytest.mark.parametrize(
    "flag, value, fragments",
    [
        ("--budgets", "6,24", ("cannot be extended", "the stored runs end at 12 evaluations")),
        ("--master-seed", "5", ("cannot be extended", "master_seed: stored 0, requested 5")),
    ],
)
def test_an_incompatible_extension_is_refused_with_the_reason(
    bench_dir, capsys, flag, value, fragments
):
    """Fails if a request that cannot reuse the stored runs changes any file."""
    before = {p: p.read_bytes() for p in bench_dir.rglob("*") if p.is_file()}
    args = [*RUN, "--out", str(bench_dir), flag, value]
    if flag in args[:-2]:
        i = args.index(flag)
        args[i + 1] = value
        args = args[:-2]
    one_line_error(capsys, main(args), *fragments)
    assert {p: p.read_bytes() for p in bench_dir.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize(
    "victim, garbage, fragment",
    [
        ("evaluations.parquet", b"not a parquet file", "evaluations.parquet: damaged"),
        ("runs.csv", b"\x00\x01\x02", "runs.csv: corrupt"),
    ],
)
def test_a_damaged_index_is_named_then_rebuilt_from_the_journals(
    tmp_path, capsys, victim, garbage, fragment
):
    """The advice of the error (repair, or rerun) keeps every row; fails if the rebuilt files
    lack any evaluation or the rerun recomputes a run."""
    out = tmp_path / "bench"
    assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    rows = Store(out).evaluations()
    path = out / victim
    path.write_bytes(garbage)
    line = one_line_error(capsys, main(["report", str(out)]), fragment)
    assert "tethernet-bench repair" in line
    assert main([*RUN, "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["runs_skipped"] == 18 and payload["evaluations"] == 18 * 12
    assert "rebuilt" in payload["notes"][0]
    assert (out / f"{victim}.damaged").read_bytes() == garbage
    pd.testing.assert_frame_equal(Store(out).evaluations(), rows)


def test_a_corrupt_config_is_a_clear_error_and_nothing_is_lost(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main([*RUN, "--out", str(out)]) == 0
    capsys.readouterr()
    path = out / "config.json"
    original = path.read_bytes()
    path.write_bytes(b"{broken")
    others = {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p != path}
    one_line_error(capsys, main([*RUN, "--out", str(out)]), "config.json: corrupt")
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file() and p != path} == others
    path.write_bytes(original)  # put back, and everything is there again
    assert main([*RUN, "--out", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["runs_skipped"] == 18


def test_run_json_is_exactly_one_object_and_resumes(bench_dir, capsys):
    assert main([*RUN, "--out", str(bench_dir), "--json"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    payload = json.loads(out)
    assert payload["runs_total"] == 18 and payload["runs_skipped"] == 18
    assert payload["evaluations"] == 18 * 12 and payload["runs_failed"] == 0
    summary = pd.read_csv(bench_dir / "summary.csv")
    assert {"problem", "optimizer", "budget", "seed", "best_f"} <= set(summary.columns)
    assert len(summary) == 18 * 2
    evaluations = pd.read_parquet(bench_dir / "evaluations.parquet")
    required = {
        "problem",
        "optimizer",
        "seed",
        "eval_index",
        "batch_index",
        "x",
        "f",
        "eval_seconds",
        "optimizer_seconds",
        "run_id",
        "started_at",
        "written_at",
        "package_version",
    }
    assert required <= set(evaluations.columns)
    assert len(evaluations["x"].iloc[0]) in (2, 3)


def test_report_writes_tables_figures_and_a_self_contained_page(bench_dir, capsys):
    assert main(["report", str(bench_dir), "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert len(facts["verdicts"]) == 4  # 2 problems x 2 budgets
    assert any("3 seeds" in w for w in facts["warnings"])  # 3 seeds, 3 optimisers: hopeless
    for name in ("budget_table", "winners", "pairwise_tests", "fixed_target", "scores"):
        assert (bench_dir / "tables" / f"{name}.csv").exists()
        assert (bench_dir / "tables" / f"{name}.md").read_text().startswith("| ")
    pngs = sorted((bench_dir / "figures").glob("*.png"))
    assert {p.name for p in pngs} >= {
        "convergence_sphere-2d.png",
        "ecdf_rosenbrock-3d.png",
        "final_sphere-2d.png",
        "data_profile.png",
        "scores.png",
    }
    # 3 seeds, 3 pairs: no difference is detectable at all (infinite, null in JSON)
    assert len(facts["power"]) == 12 and all(
        r["detectable_difference"] is None for r in facts["power"]
    )
    page = (bench_dir / "index.html").read_text()
    images = re.findall(r"src='data:image/png;base64,([A-Za-z0-9+/=]+)'", page)
    assert len(images) == len(pngs)
    assert base64.b64decode(images[0])[:8] == b"\x89PNG\r\n\x1a\n"
    assert "http://" not in page and "https://" not in page and "<script" not in page
    assert main(["report", str(bench_dir), "--no-figures"]) == 0
    text = capsys.readouterr().out
    assert "| optimizer | 6 evals | 12 evals |" in text and "held-out f" in text


def test_export_writes_coco_and_iohprofiler_files(bench_dir, capsys):
    assert main(["export", str(bench_dir), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    coco = Path(result["folders"]["coco"])
    info = (coco / "cmaes" / "bbobexp_f2_i1.info").read_text().splitlines()
    assert info[0].startswith("suite = 'tethernet-bench', funcId = 2, DIM = 3, Precision")
    assert "algId = 'cmaes'" in info[0] and info[1].startswith("%")
    assert info[2].startswith("data_f2/bbobexp_f2_DIM3_i1.dat, 1:12|")
    assert info[2].count("1:12|") == 3
    dat = (coco / "cmaes" / "data_f2" / "bbobexp_f2_DIM3_i1.tdat").read_text().splitlines()
    assert sum(line.startswith("% function evaluation") for line in dat) == 3
    assert len(dat) == 3 * 13
    first = dat[1].split()
    assert first[0] == "1" and len(first) == 5 + 3
    ioh = Path(result["folders"]["iohprofiler"]) / "random"
    info = (ioh / "IOHprofiler_f1_sphere-2d.info").read_text().splitlines()
    assert 'funcName = "sphere-2d", DIM = 2, maximization = "F", algId = "random"' in info[0]
    assert info[2].startswith("data_f1_sphere-2d/IOHprofiler_f1_DIM2.dat, 1:12|")
    lines = (ioh / "data_f1_sphere-2d" / "IOHprofiler_f1_DIM2.dat").read_text().splitlines()
    headers = [i for i, line in enumerate(lines) if line.startswith('"function evaluation"')]
    assert len(headers) == 3
    ends = [*headers[1:], len(lines)]
    assert all(lines[e - 1].split()[0] == "12" for e in ends)  # every block ends at the last
    best = [float(lines[i].split()[2]) for i in range(1, ends[0])]
    assert best == sorted(best, reverse=True)


def test_module_and_help_from_a_subprocess(bench_dir):
    for args in (["--help"], ["run", "--help"], ["report", "--help"], ["export", "--help"]):
        result = subprocess.run(
            [sys.executable, "-m", "benchmarks", *args],
            env=env(),
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert result.returncode == 0 and "usage: tethernet-bench" in result.stdout
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "benchmarks",
            "run",
            "--problems",
            "x-1d",
            "--optimizers",
            "random",
            "--budgets",
            "5",
            "--out",
            str(bench_dir.parent / "never"),
        ],
        env=env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.count("\n") == 1 and "unknown problem 'x-1d'" in result.stderr
