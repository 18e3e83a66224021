"""Exports of a benchmark's evaluations to the formats COCO's and IOHprofiler's analysers read.

``tethernet-bench export DIR [--format coco|iohprofiler|all] [--to PATH]`` writes, under
``PATH`` (default ``DIR/exports``), one folder per optimiser (the unit both tools compare):

COCO (``coco/OPTIMIZER/``, read by ``cocopp`` and IOHanalyzer), as the bbob logger writes it:

- ``bbobexp_fF_i1.info`` per problem F: ``suite = '...', funcId = F, DIM = d, Precision =
  1.000e-08, algId = '...', coco_version = '...'``, a ``%`` comment line, then
  ``data_fF/bbobexp_fF_DIMd_i1.dat`` followed by ``instance:evaluations|final f - Fopt`` for
  every run;
- ``data_fF/bbobexp_fF_DIMd_i1.dat`` (a line each time the best value improves, and the last
  evaluation) and ``.tdat`` (every evaluation): per run a header ``% function evaluation |
  noise-free fitness - Fopt (...) | best noise-free fitness - Fopt | measured fitness | best
  measured fitness | x1 | x2...`` and lines ``evals f-Fopt best-Fopt f best x...`` (x only when
  d < 22, as COCO does).

IOHprofiler (``iohprofiler/OPTIMIZER/``, IOHexperimenter's ``Analyzer`` format that IOHanalyzer
reads): ``IOHprofiler_fF_NAME.info`` (``suite = "...", funcId = F, funcName = "NAME", DIM = d,
maximization = "F", algId = "...", algInfo = "..."``, ``%``, the data file and
``instance:evaluations|best`` per run) and ``data_fF_NAME/IOHprofiler_fF_DIMd.dat`` with a
``"function evaluation" "current f(x)" "best-so-far f(x)" "current af(x)+b" "best af(x)+b"``
header per run, a line each time the best value improves and the last evaluation.

Function ids are the problems' positions in the benchmark's problem list (1, 2, ...). Every run
is written as instance 1: our problems have no instances, the seeds are repetitions. COCO needs
``Fopt``: the known optimum of a test function, and for TetherNet (optimum unknown) the best
value any run found, so ``f - Fopt`` is never negative; the ``%`` comment line of every
``.info`` says which.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from benchmarks.store import load_finished, write_text_atomic

FORMATS = ("coco", "iohprofiler")
_SUITE = "tethernet-bench"


def _problem_table(evaluations: pd.DataFrame, order: list[str]) -> list[dict[str, Any]]:
    from benchmarks.analysis import _f_opt

    problems = [p for p in order if p in set(evaluations["problem"])]
    problems += sorted(set(evaluations["problem"]) - set(problems))
    rows = []
    for fid, problem in enumerate(problems, start=1):
        part = evaluations[evaluations["problem"] == problem]
        known = _f_opt(problem)
        finite = part["f"][np.isfinite(part["f"])]
        f_opt = known if known is not None else (float(finite.min()) if len(finite) else 0.0)
        rows.append(
            {
                "fid": fid,
                "problem": problem,
                "dim": len(part["x"].iloc[0]),
                "f_opt": float(f_opt),
                "known": known is not None,
                "frame": part,
            }
        )
    return rows


def _runs(frame: pd.DataFrame):
    for run_id, run in frame.groupby("run_id", sort=True):
        run = run.sort_values("eval_index")
        f = run["f"].to_numpy(dtype=float)
        f = np.where(np.isfinite(f), f, np.inf)
        yield run_id, run, f, np.minimum.accumulate(f)


def _improvements(best: np.ndarray) -> np.ndarray:
    """Indices where the best value improves, plus the last evaluation."""
    keep = np.r_[True, best[1:] < best[:-1]]
    keep[-1] = True
    return np.flatnonzero(keep)


def _num(value: float) -> str:
    return f"{value:+.9e}" if np.isfinite(value) else ("+inf" if value > 0 else "-inf")


def export_coco(
    evaluations: pd.DataFrame, to: str | os.PathLike, problem_order: list[str] | None = None
) -> list[Path]:
    """Write COCO's bbob-logger files, one folder per optimiser, under ``to``."""
    to = Path(to)
    written = []
    for info in _problem_table(evaluations, problem_order or []):
        fid, dim, f_opt = info["fid"], info["dim"], info["f_opt"]
        note = (
            "Fopt = the known optimum"
            if info["known"]
            else "Fopt = the best value found by any run of this benchmark (optimum unknown)"
        )
        for optimizer, part in info["frame"].groupby("optimizer", sort=True):
            folder = to / optimizer
            stem = f"data_f{fid}/bbobexp_f{fid}_DIM{dim}_i1"
            header = (
                "% function evaluation | noise-free fitness - Fopt "
                f"({f_opt:13.12e}) | best noise-free fitness - Fopt | measured fitness "
                "| best measured fitness | x1 | x2..."
            )
            dat, tdat, entries = [], [], []
            for _, run, f, best in _runs(part):
                dat.append(header)
                tdat.append(header)
                xs = list(run["x"])
                for rows, out in ((_improvements(best), dat), (range(len(f)), tdat)):
                    for i in rows:
                        x = " ".join(f"{v:+5.4e}" for v in xs[i]) if dim < 22 else ""
                        out.append(
                            f"{i + 1} {_num(f[i] - f_opt)} {_num(best[i] - f_opt)} "
                            f"{_num(f[i])} {_num(best[i])} {x}".rstrip()
                        )
                entries.append(f"1:{len(f)}|{best[-1] - f_opt:.1e}")
            index = (
                f"suite = '{_SUITE}', funcId = {fid}, DIM = {dim}, Precision = 1.000e-08, "
                f"algId = '{optimizer}', coco_version = '{_SUITE}'\n"
                f"% problem = {info['problem']}; {note}\n"
                f"{stem}.dat, " + ", ".join(entries) + "\n"
            )
            written.append(write_text_atomic(folder / f"bbobexp_f{fid}_i1.info", index))
            written.append(write_text_atomic(folder / f"{stem}.dat", "\n".join(dat) + "\n"))
            written.append(write_text_atomic(folder / f"{stem}.tdat", "\n".join(tdat) + "\n"))
    return written


def export_iohprofiler(
    evaluations: pd.DataFrame, to: str | os.PathLike, problem_order: list[str] | None = None
) -> list[Path]:
    """Write IOHprofiler's Analyzer files (``.info`` + ``.dat``), one folder per optimiser."""
    to = Path(to)
    written = []
    header = (
        '"function evaluation" "current f(x)" "best-so-far f(x)" "current af(x)+b" "best af(x)+b"'
    )
    for info in _problem_table(evaluations, problem_order or []):
        fid, dim, name = info["fid"], info["dim"], info["problem"]
        for optimizer, part in info["frame"].groupby("optimizer", sort=True):
            folder = to / optimizer
            data_path = f"data_f{fid}_{name}/IOHprofiler_f{fid}_DIM{dim}.dat"
            lines, entries = [], []
            for _, _run, f, best in _runs(part):
                lines.append(header)
                for i in _improvements(best):
                    lines.append(
                        f"{i + 1} {_num(f[i])} {_num(best[i])} {_num(f[i])} {_num(best[i])}"
                    )
                entries.append(f"1:{len(f)}|{best[-1]:g}")
            index = (
                f'suite = "{_SUITE}", funcId = {fid}, funcName = "{name}", DIM = {dim}, '
                f'maximization = "F", algId = "{optimizer}", algInfo = "{_SUITE}"\n'
                "%\n" + f"{data_path}, " + ", ".join(entries) + "\n"
            )
            written.append(write_text_atomic(folder / f"IOHprofiler_f{fid}_{name}.info", index))
            written.append(write_text_atomic(folder / data_path, "\n".join(lines) + "\n"))
    return written


def export(
    out: str | os.PathLike, formats: str = "all", to: str | os.PathLike | None = None
) -> dict[str, Any]:
    """Export benchmark directory ``out`` to ``formats`` (``coco``, ``iohprofiler``, ``all``)
    under ``to`` (default ``out/exports``); returns the folders and files written."""
    chosen = FORMATS if formats == "all" else tuple(f.strip() for f in str(formats).split(","))
    for name in chosen:
        if name not in FORMATS:
            raise ValueError(
                f"format: unknown export format {name!r}; expected one of "
                f"{', '.join(FORMATS)} or all"
            )
    store, config, evaluations = load_finished(out)
    to = Path(to) if to is not None else Path(out) / "exports"
    order = list(config["config"]["problems"])
    result: dict[str, Any] = {"out": str(out), "folders": {}, "files": 0}
    for name in chosen:
        writer = export_coco if name == "coco" else export_iohprofiler
        files = writer(evaluations, to / name, order)
        result["folders"][name] = str(to / name)
        result["files"] += len(files)
    return result
