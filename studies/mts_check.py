"""Multiple time stepping against one rate: chen2019-stiff ensembles, both ways.

    python -m studies.mts_check [--members 16] [--outer-dt 1e-4] [--ladder 4e-5 1e-5 5e-6]
                                [--out results/mts_check]

For x = 0 and the paper's x*, a start-noise ensemble (seeds 0 .. members-1, common to both
schemes) is run with sub-cycling at the outer step ``--outer-dt`` (the stiff diagonals and
the elements sharing a node with them sub-cycled, the rest at the outer step) and with every
element at the single rate ``--reference-dt`` (2e-5 s, the preset's own). The ensemble
means of de, the peak force, its distance and the rebound speed must agree within 2 standard
errors of their difference (sqrt(se_a^2 + se_b^2)); the deployment is chaotic, so single
runs are not compared. Single-rate runs at the steps of ``--ladder`` show how far the
reference itself moves with its time step: both the sub-cycled means and the reference's are
compared with each rung, the finest rung standing for the converged solution. Writes
``mts_check.json`` and ``mts_check.md`` into ``--out`` and exits 1 when a mean disagrees
with the 2e-5 reference.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, output_dir, positive_float, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.simulation import simulate_launches
from tethernet_gym.stability import time_step_plan

METRICS = ("de", "max_tension", "max_tension_distance", "rebound_pilot_vxy")


def ensemble(cfg: tg.NetConfig, design: np.ndarray, members: int) -> tuple[dict, float]:
    configs = [cfg.replace(seed=s) for s in range(members)]
    tic = time.perf_counter()
    runs = simulate_launches([design] * members, configs)
    wall = time.perf_counter() - tic
    return {k: np.array([r.metrics[k] for r in runs], dtype=float) for k in METRICS}, wall


def _rows(a: dict, b: dict, members: int) -> dict:
    rows = {}
    for k in METRICS:
        se = float(np.hypot(a[k].std(ddof=1), b[k].std(ddof=1)) / np.sqrt(members))
        diff = float(a[k].mean() - b[k].mean())
        rows[k] = {
            "multiple_mean": float(a[k].mean()),
            "multiple_sd": float(a[k].std(ddof=1)),
            "single_mean": float(b[k].mean()),
            "single_sd": float(b[k].std(ddof=1)),
            "difference": diff,
            "standard_error": se,
            "within_2_se": bool(abs(diff) <= 2 * se),
        }
    return rows


def compare(members: int, outer_dt: float, reference_dt: float, ladder: list[float]) -> dict:
    base = tg.get_preset("chen2019-stiff").replace(snapshot_interval=0.0)
    multi = base.replace(dt=outer_dt, multiple_time_stepping=True)
    single = base.replace(dt=reference_dt, multiple_time_stepping=False)
    plan = time_step_plan(multi, np.zeros((1, 1)), np.zeros((1, 1)))
    out: dict = {
        "members": members,
        "outer_dt": outer_dt,
        "reference_dt": reference_dt,
        "substeps": plan.substeps,
        "stiff_elements": plan.n_stiff,
        "fast_elements": plan.n_fast,
        "ladder": ladder,
        "designs": {},
        "ladder_comparisons": {},
    }
    for name, x in (("x=0", np.zeros(5)), ("x*", np.asarray(X_STAR, dtype=float))):
        a, wall_a = ensemble(multi, x, members)
        b, wall_b = ensemble(single, x, members)
        out["designs"][name] = {
            "metrics": _rows(a, b, members),
            "wall_multiple_s": wall_a,
            "wall_single_s": wall_b,
        }
        out["ladder_comparisons"][name] = {}
        for dt in ladder:
            c, _ = ensemble(base.replace(dt=dt, multiple_time_stepping=False), x, members)
            out["ladder_comparisons"][name][f"{dt:g}"] = {
                "sub_cycled_vs_rung": _rows(a, c, members),
                "reference_vs_rung": _rows(b, c, members),
            }
    out["all_within_2_se"] = all(
        r["within_2_se"] for d in out["designs"].values() for r in d["metrics"].values()
    )
    return out


def markdown(res: dict, command: str) -> str:
    lines = [
        "# Multiple time stepping against one rate (chen2019-stiff)",
        "",
        f"Written by `{command}`. {res['members']}-member start-noise ensembles (seeds 0 .. "
        f"{res['members'] - 1}, common to both), mean +- sd. Sub-cycled: outer dt = "
        f"{res['outer_dt']:g} s, {res['stiff_elements']} stiff elements and the "
        f"{res['fast_elements'] - res['stiff_elements']} that share a node with one at dt / "
        f"{res['substeps']}; reference: every element at {res['reference_dt']:g} s.",
        "",
        "| design | metric | sub-cycled | single rate | difference | 2 s.e. | agree |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, d in res["designs"].items():
        for k, r in d["metrics"].items():
            lines.append(
                f"| {name} | {k} | {r['multiple_mean']:.3f} +- {r['multiple_sd']:.3f} | "
                f"{r['single_mean']:.3f} +- {r['single_sd']:.3f} | {r['difference']:+.3f} | "
                f"{2 * r['standard_error']:.3f} | {'yes' if r['within_2_se'] else 'NO'} |"
            )
    lines += [
        "",
        "How far the single-rate reference moves itself: the sub-cycled means and the "
        f"{res['reference_dt']:g} s reference against one rate at each step of the ladder "
        "(difference / 2 s.e.; the finest step stands for the converged solution):",
        "",
        "| design | metric | single rate at | its mean | sub-cycled - it | reference - it |",
        "|---|---|---|---|---|---|",
    ]
    for name, rungs in res["ladder_comparisons"].items():
        for k in METRICS:
            for dt, d in rungs.items():
                a, b = d["sub_cycled_vs_rung"][k], d["reference_vs_rung"][k]
                lines.append(
                    f"| {name} | {k} | {dt} s | {a['single_mean']:.3f} +- {a['single_sd']:.3f}"
                    f" | {a['difference']:+.3f} / {2 * a['standard_error']:.3f}"
                    f" | {b['difference']:+.3f} / {2 * b['standard_error']:.3f} |"
                )
    lines += ["", "Wall time of each ensemble (batch over the cores, shared machine):", ""]
    for name, d in res["designs"].items():
        lines.append(
            f"- {name}: sub-cycled {d['wall_multiple_s']:.1f} s, single rate "
            f"{d['wall_single_s']:.1f} s"
        )
    lines += ["", f"All within 2 standard errors: **{res['all_within_2_se']}**.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=positive_int, default=16)
    ap.add_argument("--outer-dt", type=positive_float, default=1e-4)
    ap.add_argument("--reference-dt", type=positive_float, default=2e-5)
    ap.add_argument("--ladder", type=positive_float, nargs="+", default=[4e-5, 1e-5, 5e-6])
    ap.add_argument("--out", type=output_dir, default=Path("results/mts_check"))
    args = ap.parse_args(argv)
    if args.members < 2:
        ap.error(f"--members: a standard error needs two members at least, got {args.members}")
    res = compare(args.members, args.outer_dt, args.reference_dt, args.ladder)
    command = (
        "python -m studies.mts_check " + " ".join(argv if argv is not None else sys.argv[1:])
    ).strip()
    write_json_atomic(args.out / "mts_check.json", {"command": command, **res})
    write_text_atomic(args.out / "mts_check.md", markdown(res, command))
    print(markdown(res, command))
    return 0 if res["all_within_2_se"] else 1


if __name__ == "__main__":
    sys.exit(main())
