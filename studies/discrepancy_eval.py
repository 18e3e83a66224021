"""Evaluate the discrepancy workflow on synthetic data with hidden effects (issues 6, 17).

    python -m studies.discrepancy_eval --calibrate   # null data only: sets the thresholds
    python -m studies.discrepancy_eval               # the evaluation: results/discrepancy/
    python -m studies.discrepancy_eval --size reduced --out /tmp/disc-eval  # a few seeds
    python -m studies.discrepancy_eval --quick       # one case per cell, a smoke test

Every case is ``tethernet synth`` (in-process) followed by ``tethernet discrepancy``; its row
is written to ``OUT/cases/<id>.json`` atomically as soon as it is done, so a killed run
resumes where it stopped (finished cases are not redone) and the tables are rebuilt from the
case files at the end (``summary.csv``, ``cases.csv``, ``README.md``). The cases are in
``studies/discrepancy_cases.py``, the tables in ``studies/discrepancy_tables.py``.

Criteria of the issues: library effects named in >= 95 % with parameters within 20 %;
parameter errors named right (the field, or an identifiable group holding it) in >= 90 % with
the value within 10 % (README.md also counts, apart, an error reported as ambiguous with a
measurement artefact that lists it); null "none" >= 95 %; outside both tiers "unexplained"
>= 90 %, never a wrong name with rms_after <= 1.3 noise_floor, localisation on the right
channel and window in >= 80 %; pairs: both named; one deployment call within 60 s
(``studies/discrepancy_must_show.py`` computes each).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from studies.discrepancy_calibration import calibration_table, check_thresholds  # noqa: E402
from studies.discrepancy_cases import calibration_cases, cases, run_case  # noqa: E402
from studies.discrepancy_tables import write_tables  # noqa: E402
from tethernet_gym.cli._common import positive_int  # noqa: E402
from tethernet_gym.io import write_json_atomic  # noqa: E402


def _worker(case: dict, out_dir: str, workdir: str, calibrate: bool = False) -> str:
    target = Path(out_dir) / "cases" / f"{case['id']}.json"
    if target.exists():  # another invocation on the same directory did it meanwhile
        return case["id"]
    try:
        row = run_case(case, workdir, screen_parameters=calibrate)
    except Exception as exc:  # noqa: BLE001 - one failing case is a result, not a crash
        row = {**case, "error": f"{type(exc).__name__}: {exc}"}
    write_json_atomic(target, row)
    return case["id"]


#: The timed single calls: the README's ground test (library tier) and lighter pilots (the
#: parameter tier runs after the library: the slowest kind of call).
SINGLE_CALLS = {
    "ground test, aero_drag + gravity": [
        "--effect", "aero_drag,gravity", "--param", "air_density_kg_per_m3=1.2",
        "--param", "g_y_m_per_s2=-9.81", "--noise", "0.01",
    ],
    "pilots 20 % lighter, parameter:pilot_mass": [
        "--effect", "parameter:pilot_mass", "--param", "factor=0.8", "--noise", "0.005",
    ],
}  # fmt: skip


def single_call(workdir: str, case: str) -> dict:
    """Time one CLI call (a fresh process, kernels cached) on a synthetic deployment."""
    data = Path(workdir) / "single.csv"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    base = [sys.executable, "-m", "tethernet_gym"]
    subprocess.run(
        base
        + [
            "synth",
            "--experiment",
            "deployment",
            *SINGLE_CALLS[case],
            "--seed",
            "1",
            "--out",
            str(data),
        ],
        check=True,
        env=env,
        capture_output=True,
    )
    load = os.getloadavg()[0]
    tic = time.perf_counter()
    res = subprocess.run(
        base + ["discrepancy", str(data), "--json", "--quiet"],
        check=True,
        env=env,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - tic
    js = json.loads(res.stdout)
    return {
        "case": case,
        "command": "tethernet discrepancy single.csv --json",
        "wall_time_s": wall,
        "load": load,
        "analysis_wall_s": js["wall_time_s"],  # the workflow's own timer
        "named_effect": js["named_effect"],
        "effects": js["effects"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "discrepancy"))
    ap.add_argument("--calibrate", action="store_true", help="null data only (thresholds)")
    ap.add_argument(
        "--size",
        choices=("full", "reduced", "quick"),
        default="full",
        help="full (the committed evaluation), reduced (a few seeds per cell) or quick",
    )
    ap.add_argument("--quick", action="store_true", help="the same as --size quick")
    ap.add_argument(
        "--experiment",
        choices=("tensile", "deployment"),
        default=None,
        help="only this experiment's cases (two invocations may share one --out)",
    )
    ap.add_argument("--no-single-call", action="store_true", help="skip the timed single CLI calls")
    ap.add_argument("--workers", type=positive_int, default=2)
    args = ap.parse_args(argv)
    size = "quick" if args.quick else args.size
    out = Path(args.out) / ("calibration" if args.calibrate else "")
    if size != "full":
        out = out / size
    (out / "cases").mkdir(parents=True, exist_ok=True)
    every = calibration_cases(size) if args.calibrate else cases(size)
    todo = [
        c
        for c in every
        if not (out / "cases" / f"{c['id']}.json").exists()
        and args.experiment in (None, c["experiment"])
    ]
    print(f"{len(todo)} cases to run into {out} ({args.workers} workers)", file=sys.stderr)
    tic = time.perf_counter()
    meta_path = out / "meta.json"
    # the record adds up the invocations of one evaluation (a killed run resumed); with no case
    # done yet it is a new evaluation, and an older record must not count towards it
    started = (out / "cases").is_dir() and any((out / "cases").glob("*.json"))
    meta: dict[str, Any] = (
        json.loads(meta_path.read_text())
        if meta_path.exists() and started
        else {"wall_time_s": 0.0}
    )
    if todo:  # the machine is shared: say how busy it was
        meta.setdefault("load_average", []).append({"start": os.getloadavg()[0]})
    with tempfile.TemporaryDirectory(prefix="disc-eval-") as work:
        # deployments first: they are the long ones, so the two workers finish together
        todo.sort(key=lambda c: c["experiment"] != "deployment")
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futs = [pool.submit(_worker, c, str(out), work, args.calibrate) for c in todo]
            for k, f in enumerate(as_completed(futs), 1):
                cid = f.result()
                if k % 10 == 0 or k == len(futs):
                    print(
                        f"  {k}/{len(futs)} done ({cid}), {time.perf_counter() - tic:.0f} s",
                        file=sys.stderr,
                    )
        meta["wall_time_s"] = meta.get("wall_time_s", 0.0) + time.perf_counter() - tic
        if todo:
            meta["load_average"][-1]["end"] = os.getloadavg()[0]
        meta["command"] = (
            "python -m studies.discrepancy_eval"
            + (" --calibrate" if args.calibrate else "")
            + (f" --size {size}" if size != "full" else "")
        )
        if not args.calibrate and not args.no_single_call and ("single_calls" not in meta or todo):
            meta["single_calls"] = [single_call(work, case) for case in SINGLE_CALLS]
    write_json_atomic(meta_path, meta)
    if args.calibrate:
        print(json.dumps(calibration_table(out), indent=2))
    else:
        meta["thresholds"] = check_thresholds(Path(args.out), size)
        write_json_atomic(meta_path, meta)
        print(meta["thresholds"], file=sys.stderr)
        table = write_tables(out, meta)
        print(table.to_string(), file=sys.stderr)
    print(f"total wall time {meta['wall_time_s']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
