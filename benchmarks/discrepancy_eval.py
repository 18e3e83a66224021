"""Evaluate the discrepancy workflow on synthetic data with hidden effects (issue 6).

    python benchmarks/discrepancy_eval.py --calibrate   # null data only: sets the thresholds
    python benchmarks/discrepancy_eval.py               # the evaluation: results/discrepancy/
    python benchmarks/discrepancy_eval.py --quick       # one case per group, for a smoke test

Every case is ``tethernet synth`` (in-process) followed by ``tethernet discrepancy``; its row
is written to ``OUT/cases/<id>.json`` atomically as soon as it is done, so a killed run
resumes where it stopped (finished cases are not redone) and the tables are rebuilt from the
case files at the end (``summary.csv``, ``cases.csv``, ``README.md``).

Groups (seeds 1..; the calibration uses seeds from 10001, which the evaluation never uses):
  library      each canonical effect at two magnitudes and two noise levels, 5 seeds each
               (20 cases per effect)
  null         no hidden effect, 20 seeds at each noise level (40 per experiment)
  off_library  effects outside the library (offlibrary.py), 5 seeds each, both noise levels
  pair         two library effects at once, 10 seeds each
Half the seeds (the odd ones) leave noise_std out of the sidecar, so the noise floor is
estimated from the data.

Criteria of the issue: right effect named in >= 90 % of library cases, parameter within 20 %
of the truth, rms_after <= 1.3 noise_floor and rms_after <= rms_before / 2; null: "none" in
>= 95 %; off-library: "unexplained" in >= 90 % and never a wrong name with
rms_after <= 1.3 noise_floor; pairs: both effects named in >= 80 %.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from tethernet_gym.io import write_json_atomic, write_text_atomic  # noqa: E402

NOISE = {"tensile": (0.05, 0.2), "deployment": (0.005, 0.02)}
MAGNITUDES = {
    "stitch_friction": ({"friction_N": 0.5}, {"friction_N": 2.0}),
    "stiffness_hardening": ({"hardening": 0.1}, {"hardening": 0.4}),
    "stitch_strength_scatter": ({"break_scatter": 0.03}, {"break_scatter": 0.1}),
    "extra_damping": ({"extra_Cs_Ns_per_m": 20.0}, {"extra_Cs_Ns_per_m": 80.0}),
    "aero_drag": ({"air_density_kg_per_m3": 0.4}, {"air_density_kg_per_m3": 1.2}),
    "gravity": (1.0, 9.81),  # |g| in m/s^2, direction drawn per seed
    "launch_speed_loss": ({"speed_loss_m_per_s": 0.5}, {"speed_loss_m_per_s": 2.0}),
}
EXPERIMENT = {
    "stitch_friction": "tensile",
    "stiffness_hardening": "tensile",
    "stitch_strength_scatter": "tensile",
    "extra_damping": "tensile",
    "aero_drag": "deployment",
    "gravity": "deployment",
    "launch_speed_loss": "deployment",
}
OFF_LIBRARY = {
    "tensile": {
        "sensor_gain": {"gain": 0.05},
        "load_cell_offset": {"offset_N": 0.3},
        "stitch_stiffness_error": {"stiffness_factor": 1.15},
        "stick_slip": {"amplitude_N": 1.0, "period_m": 2e-3},
        "clamp_slip": {"slack_m": 2e-3},
    },
    "deployment": {
        "launch_angle_error": {"angle_error_deg": 3.0},
        "pilot_mass_change": {"mass_factor": 0.8},
        "trigger_delay": {"delay_s": 0.01},
        "camera_scale": {"scale": 1.03},
        "camera_tilt": {"tilt_deg": 3.0},
    },
}
PAIRS = (
    ("stitch_friction", "stiffness_hardening"),
    ("extra_damping", "stitch_strength_scatter"),
    ("aero_drag", "gravity"),
    ("launch_speed_loss", "gravity"),
)
CALIBRATION_SEED = 10001


def _gravity(magnitude: float, seed: int) -> dict:
    """A direction across oz, as a ground test's camera frame would have it, tilted at most
    30 degrees towards +-z: drawn per seed."""
    rng = np.random.default_rng(1000 + seed)
    az = rng.uniform(0, 2 * np.pi)
    el = rng.uniform(-np.pi / 6, np.pi / 6)
    v = magnitude * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    return {"g_x_m_per_s2": float(v[0]), "g_y_m_per_s2": float(v[1]), "g_z_m_per_s2": float(v[2])}


def _params(effect: str, level: int, seed: int) -> dict:
    mag = MAGNITUDES[effect][level]
    return _gravity(mag, seed) if effect == "gravity" else dict(mag)


def cases(calibrate: bool = False, quick: bool = False) -> list[dict]:
    out = []

    def add(group, experiment, effects, params, noise, seed, tag):
        out.append(
            {
                "id": f"{group}-{experiment}-{tag}-n{noise:g}-s{seed}",
                "group": group,
                "experiment": experiment,
                "effects": effects,
                "params": params,
                "noise": noise,
                "seed": seed,
                "hide_noise": seed % 2 == 1,
            }
        )

    if calibrate:
        # the deployment's tail (chaos covariance estimated from a finite ensemble) needs more
        for exp, n_cal in (("tensile", 20), ("deployment", 40)):
            for noise in NOISE[exp]:
                for s in range(CALIBRATION_SEED, CALIBRATION_SEED + (2 if quick else n_cal)):
                    add("null", exp, [], {}, noise, s, "none")
        return out
    n_lib, n_null, n_off, n_pair = (1, 1, 1, 1) if quick else (5, 20, 5, 10)
    for eff, exp in EXPERIMENT.items():
        for level in (0, 1):
            for noise in NOISE[exp]:
                for s in range(1, 1 + n_lib):
                    seed = s + 10 * level + (100 if noise == NOISE[exp][1] else 0)
                    add(
                        "library",
                        exp,
                        [eff],
                        {eff: _params(eff, level, seed)},
                        noise,
                        seed,
                        f"{eff}-m{level}",
                    )
    for exp in ("tensile", "deployment"):
        for noise in NOISE[exp]:
            for s in range(1, 1 + n_null):
                add("null", exp, [], {}, noise, 200 + s, "none")
        for eff, par in OFF_LIBRARY[exp].items():
            for s in range(1, 1 + n_off):
                noise = NOISE[exp][s % 2]
                add("off_library", exp, [eff], {eff: dict(par)}, noise, 300 + s, eff)
    for a, b in PAIRS:
        exp = EXPERIMENT[a]
        for s in range(1, 1 + n_pair):
            noise = NOISE[exp][s % 2]
            seed = 400 + s
            add(
                "pair",
                exp,
                [a, b],
                {a: _params(a, 1, seed), b: _params(b, 1, seed)},
                noise,
                seed,
                f"{a}+{b}",
            )
    return out


# -- one case ----------------------------------------------------------------------------------
def _relative_error(fit: dict, truth: dict) -> float:
    keys = sorted(truth)
    t = np.array([truth[k] for k in keys])
    f = np.array([fit.get(k, np.nan) for k in keys])
    return float(np.linalg.norm(f - t) / max(np.linalg.norm(t), 1e-300))


def run_case(case: dict, workdir: str) -> dict:
    from tethernet_gym.discrepancy import analyse  # noqa: PLC0415
    from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize  # noqa

    exp = case["experiment"]
    params = {f"{e}.{k}": v for e, p in case["params"].items() for k, v in p.items()}
    hidden = resolve_effects(exp, case["effects"], params)
    spec = SynthSpec(exp, hidden, case["noise"], case["seed"], hide_noise=case["hide_noise"])
    path = Path(workdir) / f"{case['id']}.csv"
    truth = synthesize(spec, path)
    tic = time.perf_counter()
    js = analyse(path).summary()
    wall = time.perf_counter() - tic
    for suffix in (".csv", ".json", ".truth.json"):
        path.with_suffix(suffix).unlink(missing_ok=True)
    row = {k: case[k] for k in ("id", "group", "experiment", "noise", "seed", "hide_noise")}
    row |= {
        "hidden": "+".join(case["effects"]) or "none",
        "named_effect": js["named_effect"],
        "effects_found": "+".join(js["effects"]) or "none",
        "rms_before": js["rms_before"],
        "rms_after": js["rms_after"],
        "noise_floor": js["noise_floor"],
        "sigma": js["measurement_noise"]["sigma"],
        "sigma_source": js["measurement_noise"]["source"],
        "z_after": js["check_after"]["z"],
        "windows_after": js["check_after"]["windows"],
        "z_holdout": (js["check_after"]["holdout"] or {}).get("z", math.nan),
        "windows_holdout": (js["check_after"]["holdout"] or {}).get("windows", 0),
        "min_delta_bic": min(c["delta_bic"] for c in js["candidates"]),
        "best_candidate": min(js["candidates"], key=lambda c: c["delta_bic"])["effect"],
        "wall_time_s": wall,
        "truth_parameters": truth["parameters"],
        "fitted_parameters": js["parameters"],
    }
    errs = {}
    for eff, tp in truth["parameters"].items():
        if eff in js["parameters"]:
            errs[eff] = _relative_error(js["parameters"][eff], tp)
    row["parameter_errors"] = errs
    row["max_parameter_error"] = (
        max(errs.values()) if errs and len(errs) == len(truth["parameters"]) else math.nan
    )
    return row


def _worker(case: dict, out_dir: str, workdir: str) -> str:
    target = Path(out_dir) / "cases" / f"{case['id']}.json"
    try:
        row = run_case(case, workdir)
    except Exception as exc:  # noqa: BLE001 - one failing case is a result, not a crash
        row = {**case, "error": f"{type(exc).__name__}: {exc}"}
    write_json_atomic(target, row)
    return case["id"]


# -- tables ------------------------------------------------------------------------------------
def markdown_table(df: pd.DataFrame) -> str:
    def cell(v):
        if isinstance(v, float):
            return "" if math.isnan(v) else f"{v:.3g}"
        return str(v)

    head = "| " + " | ".join(df.columns) + " |"
    rule = "|" + "---|" * len(df.columns)
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def _load_rows(out: Path) -> pd.DataFrame:
    rows = [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]
    return pd.DataFrame(rows)


def summarise(df: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    lines = []
    groups = []
    df = df.copy()
    df["small_rms"] = df["rms_after"] <= 1.3 * df["noise_floor"]
    df["halved"] = df["rms_after"] <= 0.5 * df["rms_before"]
    gap_b = np.sqrt(np.clip(df["rms_before"] ** 2 - df["noise_floor"] ** 2, 0, None))
    gap_a = np.sqrt(np.clip(df["rms_after"] ** 2 - df["noise_floor"] ** 2, 0, None))
    df["gap_halved"] = gap_a <= 0.5 * gap_b
    lib = df[df.group == "library"]
    for eff, g in lib.groupby("hidden"):
        right = g.named_effect == eff
        ok_par = g.max_parameter_error <= 0.2
        groups.append(
            {
                "group": "library",
                "experiment": g.experiment.iloc[0],
                "hidden": eff,
                "cases": len(g),
                "named_right": right.mean(),
                "parameter_within_20pct": (right & ok_par).mean(),
                "rms_after_within_1.3_floor": g.small_rms.mean(),
                "gap_halved": g.gap_halved.mean(),
                "rms_halved": g.halved.mean(),
                "all_criteria": (right & ok_par & g.small_rms & g.gap_halved).mean(),
                "median_parameter_error": g.max_parameter_error.median(),
                "median_rms_before_over_floor": (g.rms_before / g.noise_floor).median(),
                "median_wall_s": g.wall_time_s.median(),
            }
        )
    for exp, g in df[df.group == "null"].groupby("experiment"):
        groups.append(
            {
                "group": "null",
                "experiment": exp,
                "hidden": "none",
                "cases": len(g),
                "named_none": (g.named_effect == "none").mean(),
                "median_wall_s": g.wall_time_s.median(),
            }
        )
    off = df[df.group == "off_library"]
    for eff, g in off.groupby("hidden"):
        wrong = ~g.named_effect.isin(["unexplained", "none"])
        groups.append(
            {
                "group": "off_library",
                "experiment": g.experiment.iloc[0],
                "hidden": eff,
                "cases": len(g),
                "named_unexplained": (g.named_effect == "unexplained").mean(),
                "named_none": (g.named_effect == "none").mean(),
                "wrong_name": wrong.mean(),
                "wrong_name_small_rms": (wrong & g.small_rms).sum(),
                "median_rms_before_over_floor": (g.rms_before / g.noise_floor).median(),
                "median_wall_s": g.wall_time_s.median(),
            }
        )
    for exp, g in off.groupby("experiment"):
        wrong = ~g.named_effect.isin(["unexplained", "none"])
        groups.append(
            {
                "group": "off_library_all",
                "experiment": exp,
                "hidden": "(all)",
                "cases": len(g),
                "named_unexplained": (g.named_effect == "unexplained").mean(),
                "wrong_name_small_rms": int((wrong & g.small_rms).sum()),
            }
        )
    for pair, g in df[df.group == "pair"].groupby("hidden"):
        a, b = pair.split("+")
        both = g.effects_found.apply(lambda s, want={a, b}: set(s.split("+")) >= want)
        groups.append(
            {
                "group": "pair",
                "experiment": g.experiment.iloc[0],
                "hidden": pair,
                "cases": len(g),
                "both_named": (both & (g.named_effect != "unexplained")).mean(),
                "median_parameter_error": g.max_parameter_error.median(),
                "median_wall_s": g.wall_time_s.median(),
            }
        )
    table = pd.DataFrame(groups)
    return table, lines


def write_tables(out: Path, meta: dict) -> pd.DataFrame:
    df = _load_rows(out)
    if "error" in df.columns:
        errors = df[df["error"].notna()] if df["error"].notna().any() else df.iloc[0:0]
    else:
        errors = df.iloc[0:0]
    ok = df.drop(index=errors.index)
    table, _ = summarise(ok)
    flat = ok.drop(
        columns=[
            c
            for c in (
                "truth_parameters",
                "fitted_parameters",
                "parameter_errors",
                "params",
                "effects",
            )
            if c in ok.columns
        ]
    )
    from tethernet_gym.io import write_csv_atomic  # noqa: PLC0415

    write_csv_atomic(flat, out / "cases.csv")
    write_csv_atomic(table, out / "summary.csv")
    md = [
        "# Discrepancy workflow: evaluation on synthetic data with hidden effects",
        "",
        f"Written by `{meta['command']}` on {time.strftime('%Y-%m-%d %H:%M')}: "
        f"{len(ok)} cases in {meta.get('wall_time_s', float('nan')):.0f} s of wall time "
        f"({os.cpu_count()} cores, shared; 1-minute load average {_loads(meta)}), "
        f"{len(errors)} failed.",
        "",
        "Noise levels: tensile 0.05 and 0.2 N; deployment 5 and 20 mm. Odd seeds leave "
        "noise_std out of the sidecar (estimated from the data). Thresholds were calibrated "
        "on null data (calibration/calibration.json, seeds >= 10001) before this evaluation: "
        f"{meta.get('thresholds', '')}.",
        "",
        "RMS gap = sqrt(rms^2 - noise_floor^2), the disagreement beyond the noise; "
        "`gap_halved` asks gap_after <= gap_before / 2, `rms_halved` the plain "
        "rms_after <= rms_before / 2.",
        "",
    ]
    for grp, cols in (
        (
            "library",
            [
                "experiment",
                "hidden",
                "cases",
                "named_right",
                "parameter_within_20pct",
                "rms_after_within_1.3_floor",
                "gap_halved",
                "rms_halved",
                "all_criteria",
                "median_parameter_error",
                "median_rms_before_over_floor",
                "median_wall_s",
            ],
        ),
        ("null", ["experiment", "cases", "named_none", "median_wall_s"]),
        (
            "off_library",
            [
                "experiment",
                "hidden",
                "cases",
                "named_unexplained",
                "named_none",
                "wrong_name",
                "wrong_name_small_rms",
                "median_rms_before_over_floor",
                "median_wall_s",
            ],
        ),
        ("off_library_all", ["experiment", "cases", "named_unexplained", "wrong_name_small_rms"]),
        (
            "pair",
            [
                "experiment",
                "hidden",
                "cases",
                "both_named",
                "median_parameter_error",
                "median_wall_s",
            ],
        ),
    ):
        sub = table[table.group == grp]
        if sub.empty:
            continue
        md += [f"## {grp}", "", markdown_table(sub[cols]), ""]
    if "single_call" in meta:
        sc = meta["single_call"]
        md += [
            "## One `tethernet discrepancy` call on a deployment",
            "",
            f"`{sc['command']}`: {sc['wall_time_s']:.1f} s (limit 60 s), named "
            f"{sc['named_effect']}.",
            "",
        ]
    if len(errors):
        md += ["## Failed cases", ""] + [f"- {r.id}: {r.error}" for r in errors.itertuples()]
    write_text_atomic(out / "README.md", "\n".join(md) + "\n")
    return table


def _loads(meta: dict) -> str:
    runs = meta.get("load_average", [])
    if not runs:
        return "not recorded"
    return "; ".join(
        f"{a.get('start', 0):.1f} at the start, {a.get('end', 0):.1f} at the end" for a in runs
    )


def single_call(out: Path, workdir: str) -> dict:
    """Time one CLI call on the README's ground-test deployment (drag and gravity hidden)."""
    data = Path(workdir) / "ground.csv"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    base = [sys.executable, "-m", "tethernet_gym"]
    subprocess.run(
        base
        + [
            "synth",
            "--experiment",
            "deployment",
            "--effect",
            "aero_drag,gravity",
            "--param",
            "air_density_kg_per_m3=1.2",
            "--param",
            "g_y_m_per_s2=-9.81",
            "--noise",
            "0.01",
            "--seed",
            "1",
            "--out",
            str(data),
        ],
        check=True,
        env=env,
        capture_output=True,
    )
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
        "command": "tethernet discrepancy ground.csv --json",
        "wall_time_s": wall,
        "named_effect": js["named_effect"],
        "effects": js["effects"],
    }


def calibration_table(out: Path) -> dict:
    df = _load_rows(out)
    info = {"cases": len(df)}
    for exp, g in df.groupby("experiment"):
        info[exp] = {
            "cases": len(g),
            "named_none": float((g.named_effect == "none").mean()),
            "min_delta_bic": {
                "min": float(g.min_delta_bic.min()),
                "q01": float(g.min_delta_bic.quantile(0.01)),
                "median": float(g.min_delta_bic.median()),
            },
            "z_after": {
                "max": float(g.z_after.max()),
                "q99": float(g.z_after.quantile(0.99)),
                "mean": float(g.z_after.mean()),
                "sd": float(g.z_after.std()),
            },
            "windows_after_nonzero": float((g.windows_after > 0).mean()),
            "z_holdout_max": float(g.z_holdout.max()) if g.z_holdout.notna().any() else None,
            "windows_holdout_nonzero": float((g.windows_holdout > 0).mean()),
            "sigma_ratio_estimated": float(
                (
                    g.sigma[g.sigma_source == "estimated"] / g.noise[g.sigma_source == "estimated"]
                ).mean()
            ),
        }
    # the rule, fixed before any case with a hidden effect was run (docs/discrepancy.md)
    info["thresholds"] = {
        "rule": "ADD_THRESHOLD = max(10, ceil(-(most negative null delta_bic) + 5)); "
        "FIT_ALPHA = 0.001 while the largest null z stays below 3.09",
        "add_threshold": {
            exp: float(max(10, math.ceil(-info[exp]["min_delta_bic"]["min"] + 5)))
            for exp in ("tensile", "deployment")
            if exp in info
        },
        "fit_alpha_ok": all(
            info[e]["z_after"]["max"] < 3.09 and (info[e]["z_holdout_max"] or 0.0) < 3.09
            for e in ("tensile", "deployment")
            if e in info
        ),
    }
    write_json_atomic(out / "calibration.json", info)
    return info


def check_thresholds(root: Path) -> str:
    """Whether the thresholds in the code are those the calibration's rule gives."""
    from tethernet_gym.discrepancy import selection  # noqa: PLC0415

    path = root / "calibration" / "calibration.json"
    if not path.exists():
        return "no calibration.json: run --calibrate first"
    want = json.loads(path.read_text())["thresholds"]["add_threshold"]
    have = selection.ADD_THRESHOLD
    if any(abs(have[k] - v) > 1e-9 for k, v in want.items()):
        return f"thresholds in the code {have} differ from the calibration's {want}"
    try:
        shown = path.relative_to(ROOT)
    except ValueError:
        shown = path
    return f"thresholds {have} = the calibration's rule applied to {shown}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "results" / "discrepancy"))
    ap.add_argument("--calibrate", action="store_true", help="null data only (thresholds)")
    ap.add_argument("--quick", action="store_true", help="a few cases, for a smoke test")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    out = Path(args.out) / ("calibration" if args.calibrate else "")
    if args.quick:
        out = out / "quick"
    (out / "cases").mkdir(parents=True, exist_ok=True)
    todo = [
        c
        for c in cases(args.calibrate, args.quick)
        if not (out / "cases" / f"{c['id']}.json").exists()
    ]
    print(f"{len(todo)} cases to run into {out} ({args.workers} workers)", file=sys.stderr)
    tic = time.perf_counter()
    meta_path = out / "meta.json"
    # the record adds up the invocations of one evaluation (a killed run resumed); with no case
    # done yet it is a new evaluation, and an older record must not count towards it
    started = (out / "cases").is_dir() and any((out / "cases").glob("*.json"))
    meta = (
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
            futs = [pool.submit(_worker, c, str(out), work) for c in todo]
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
            "python benchmarks/discrepancy_eval.py"
            + (" --calibrate" if args.calibrate else "")
            + (" --quick" if args.quick else "")
        )
        if not args.calibrate and ("single_call" not in meta or todo):
            meta["single_call"] = single_call(out, work)
    write_json_atomic(meta_path, meta)
    if args.calibrate:
        print(json.dumps(calibration_table(out), indent=2))
    else:
        meta["thresholds"] = check_thresholds(Path(args.out))
        write_json_atomic(meta_path, meta)
        print(meta["thresholds"], file=sys.stderr)
        table = write_tables(out, meta)
        print(table.to_string(), file=sys.stderr)
    print(f"total wall time {meta['wall_time_s']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
