"""``studies.run_committed --publish``: a suite run made on scratch space becomes the
committed folder only when it is this suite's, of today's problem and complete, and then
without the runner's working files."""

from __future__ import annotations

import json

import pytest

from benchmarks import cli
from studies import run_committed as rc

SUITE = rc.Suite(
    out=None,  # type: ignore[arg-type]  # set per test
    problems=("sphere-2d",),
    budgets=(4,),
    batch_sizes=(1,),
    heldout_k=2,
    title="a rehearsal",
    optimizers=("random",),
    seeds=2,
)


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("scratch") / "store"
    assert cli.main(rc.run_arguments(path, 1, SUITE)) == 0
    rc.write_versions(path)
    return path


def test_publish_copies_what_the_report_reads_and_nothing_else(store, tmp_path):
    out = tmp_path / "results" / "benchmark-x"
    out.mkdir(parents=True)
    (out / "stale.md").write_text("from an older run\n")
    (out / ".gitignore").write_text("index.html\n")
    rc.publish(store, SUITE, out)
    assert sorted(p.name for p in out.iterdir()) == sorted([*rc.PUBLISHED, ".gitignore"])
    assert (out / ".gitignore").read_text() == "index.html\n"
    assert (out / "runs.csv").read_bytes() == (store / "runs.csv").read_bytes()
    assert not list(tmp_path.joinpath("results").glob(".*"))  # no staging left behind
    assert cli.main(["report", str(out)]) == 0
    text = rc.write_summary(out, SUITE, "python -m studies.run_committed")
    assert str(store) not in text and "random" in text


def test_publish_refuses_another_suite_a_partial_run_and_another_problem(store, tmp_path):
    out = tmp_path / "committed"
    out.mkdir()
    (out / "kept.md").write_text("the committed record\n")
    more_seeds = rc.Suite(**{**SUITE.__dict__, "seeds": 3})
    with pytest.raises(ValueError, match=r"--publish .*seeds 2 \(the suite's: 3\)"):
        rc.publish(store, more_seeds, out)

    partial = tmp_path / "partial"
    partial.mkdir()
    for name in rc.PUBLISHED:
        src = store / name
        if src.is_file():
            (partial / name).write_bytes(src.read_bytes())
    lines = (store / "runs.csv").read_text().splitlines()
    (partial / "runs.csv").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(ValueError, match="1 of the suite's 2 runs finished"):
        rc.publish(partial, SUITE, out)

    config = json.loads((store / "config.json").read_text())
    problem = config["config"]["problem_configurations"]["sphere-2d"]
    problem["recalibrated"] = True  # as a preset's values changed since the runs
    (partial / "runs.csv").write_bytes((store / "runs.csv").read_bytes())
    (partial / "config.json").write_text(json.dumps(config))
    with pytest.raises(ValueError, match="sphere-2d differs from today's"):
        rc.publish(partial, SUITE, out)
    assert sorted(p.name for p in out.iterdir()) == ["kept.md"]


def test_publish_on_the_command_line_exits_2_naming_the_store(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        rc.main(["--publish", str(tmp_path / "nothing"), "--out", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert "--publish" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_versions_record_the_machine_numerics_and_the_readme_names_them(store, tmp_path):
    """A store's numbers depend on the machine's vectorised math (studies.ask_replay found
    two machines giving one seed different runs): versions.json names it, apart from the
    library versions, and the README says which machine the suite finished on."""
    versions = json.loads((store / "versions.json").read_text())
    assert set(versions["machine"]) == {"cpu", "numpy", "numpy_simd", "NPY_DISABLE_CPU_FEATURES"}
    out = tmp_path / "results" / "benchmark-y"
    out.mkdir(parents=True)
    rc.publish(store, SUITE, out)
    assert cli.main(["report", str(out)]) == 0
    text = rc.write_summary(out, SUITE, "python -m studies.run_committed")
    library_line = next(line for line in text.splitlines() if line.startswith("python "))
    assert "numpy_simd" not in library_line
    assert f"numpy_simd `{versions['machine']['numpy_simd']}`" in text
