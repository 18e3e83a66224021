"""A chen2019 reconstruction against every target of the v2 issue, on 16-member ensembles.

    python -m studies.chen2019_v2_targets --preset chen2019 --out results/chen2019

For the uncontrolled net (x = 0) and the paper's optimum x*: ensemble mean +- standard
deviation over start-noise members (seeds 1..members), beside the paper's value and the
issue's tolerance; the peak force of the rebound window and the phase of the largest force;
the local-optimality check of x* (every single-coordinate move of one stiffness unit); a
short CMA-ES optimisation of the ensemble-mean de started at x* and the gap between x* and
the best design it finds; the energy ledger at x = 0 and x* with the bands' share split into
breaking and damping. Writes ``targets.md`` and ``targets.json`` under ``--out``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.band_ledger import energy_ledger
from studies.ensembles import ensemble, local_optimality, summary
from studies.paper_values import OPTIMUM, RATIOS, UNCONTROLLED, X_STAR
from tethernet_gym.cli._common import ArgumentParser, nonnegative_int, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.presets import DESIGN_UPPER

#: (key in the ensemble summary, label, paper value, relative tolerance) for x = 0.
UNCONTROLLED_TARGETS = (
    ("de", "de (m)", UNCONTROLLED["de"], 0.15),
    ("flight_distance", "flight distance at w = 0.05 (m)", UNCONTROLLED["flight_distance"], 0.30),
    ("rebound_peak", "peak force in the rebound window (N)", UNCONTROLLED["max_tension"], 0.25),
    ("rebound_peak_distance", "its distance (m)", UNCONTROLLED["max_tension_distance"], 0.25),
    ("rebound_pilot_vxy", "pilot rebound speed (m/s)", UNCONTROLLED["rebound_pilot_vxy"], 0.25),
    ("final_pilot_vz", "final pilot speed along oz (m/s)", UNCONTROLLED["final_pilot_vz"], 0.10),
)
REPORTED = ("max_tension", "max_tension_distance", "opening_peak", "w_max", "corner_w_max")


def xstar_met(ratio: float, peak_ratio: float, flight: float, rebound: float) -> dict:
    """The reconstruction issue's targets for x*, from ensemble means: the gain de(x*) / de(0)
    >= 2.5, the peak force below the uncontrolled net's, the flight within 30 % of the
    paper's about 120 m and the rebound speed at most twice its 1.03 m/s."""
    return {
        "ratio": ratio >= 2.5,
        "peak_ratio": peak_ratio < 1.0,
        "flight": abs(flight / OPTIMUM["flight_distance"] - 1) <= 0.30,
        "rebound": rebound <= 2.0 * OPTIMUM["rebound_pilot_vxy"],
    }


def _fmt(stat: dict) -> str:
    return f"{stat['mean']:.4g} +- {stat['sd']:.2g}"


def targets(cfg: tg.NetConfig, members: int) -> tuple[dict, list[str]]:
    s0 = summary(ensemble(cfg, np.zeros(cfg.design_length), members))
    rows1 = ensemble(cfg, X_STAR, members)
    s1 = summary(rows1)
    checks: dict = {}
    lines = [
        "## Uncontrolled net, x = 0",
        "",
        "| quantity | mean +- sd | paper | difference | tolerance | met |",
        "|---|---|---|---|---|---|",
    ]
    for key, label, paper, tol in UNCONTROLLED_TARGETS:
        rel = s0[key]["mean"] / paper - 1.0
        ok = abs(rel) <= tol
        checks[f"x0_{key}"] = {
            "value": s0[key]["mean"],
            "paper": paper,
            "relative": rel,
            "tolerance": tol,
            "met": ok,
        }
        lines.append(
            f"| {label} | {_fmt(s0[key])} | {paper:g} | {rel:+.1%} | +-{tol:.0%} | "
            f"{'yes' if ok else '**no**'} |"
        )
    phase_ok = s0["peak_phase"] == "rebound"
    checks["x0_peak_phase"] = {"value": s0["peak_phase"], "met": phase_ok}
    lines.append(
        f"| phase of the largest force (majority) | {s0['peak_phase']} | rebound | | | "
        f"{'yes' if phase_ok else '**no**'} |"
    )
    for key in REPORTED:
        if key in s0:
            lines.append(f"| {key} | {_fmt(s0[key])} | | | | |")
    ratio = s1["de"]["mean"] / s0["de"]["mean"]
    peak_ratio = s1["max_tension"]["mean"] / s0["max_tension"]["mean"]
    fl = s1["flight_distance"]["mean"]
    vr = s1["rebound_pilot_vxy"]["mean"]
    met = xstar_met(ratio, peak_ratio, fl, vr)
    checks["xstar_ratio"] = {"value": ratio, "paper": RATIOS["de"], "met": met["ratio"]}
    checks["xstar_peak_below"] = {
        "value": peak_ratio,
        "paper": RATIOS["max_tension"],
        "met": met["peak_ratio"],
    }
    checks["xstar_flight"] = {
        "value": fl,
        "paper": OPTIMUM["flight_distance"],
        "met": met["flight"],
    }
    checks["xstar_rebound"] = {
        "value": vr,
        "paper": OPTIMUM["rebound_pilot_vxy"],
        "met": met["rebound"],
    }
    lines += [
        "",
        "## The paper's optimum x* = [0.50, 2.29, 7.67, 7.80, 4.91]",
        "",
        "| quantity | mean +- sd | paper | target | met |",
        "|---|---|---|---|---|",
        f"| de (m) | {_fmt(s1['de'])} | {OPTIMUM['de']:g} | | |",
        f"| de(x*) / de(0) | {ratio:.2f} | {RATIOS['de']:g} | >= 2.5 | "
        f"{'yes' if met['ratio'] else '**no**'} |",
        f"| flight distance (m) | {_fmt(s1['flight_distance'])} | about 120 | +-30 % | "
        f"{'yes' if met['flight'] else '**no**'} |",
        f"| rebound speed (m/s) | {_fmt(s1['rebound_pilot_vxy'])} | 1.03 | <= 2.06 | "
        f"{'yes' if met['rebound'] else '**no**'} |",
        f"| peak force (N) | {_fmt(s1['max_tension'])} | 443.2 | | |",
        f"| peak against the uncontrolled | {peak_ratio:.1%} | 78.3 % | < 100 % | "
        f"{'yes' if peak_ratio < 1 else '**no**'} |",
        f"| phase of the largest force | {s1['peak_phase']} | | | |",
        f"| final pilot speed along oz (m/s) | {_fmt(s1['final_pilot_vz'])} | 12.5 | | |",
        f"| w_max | {_fmt(s1['w_max'])} | smaller than x = 0 | | |",
    ]
    if "corner_w_max" in s1:
        lines.append(f"| corner_w_max | {_fmt(s1['corner_w_max'])} | | | |")
    lines.append(f"| stitches broken | {_fmt(s1['broken_fraction'])} | | | |")
    return {
        "uncontrolled": s0,
        "controlled": s1,
        "rows_xstar": rows1,
        "checks": checks,
        "ratio": ratio,
        "peak_ratio": peak_ratio,
    }, lines


def optimise(cfg: tg.NetConfig, members: int, budget: int, seed: int) -> dict:
    """CMA-ES on the ensemble-mean de from x*, in the design box; the best design seen."""
    import cma  # noqa: PLC0415

    es = cma.CMAEvolutionStrategy(
        X_STAR.tolist(),
        1.5,
        {"bounds": [0, DESIGN_UPPER], "seed": seed, "popsize": 6, "verbose": -9},
    )
    seen = []
    while len(seen) < budget:
        pop = es.ask()
        fits = []
        for x in pop:
            de = float(np.mean([r["de"] for r in ensemble(cfg, x, members)]))
            seen.append((de, [float(v) for v in x]))
            fits.append(-de)
        es.tell(pop, fits)
    best = max(seen)
    return {
        "evaluations": len(seen),
        "members": members,
        "best_de_search": best[0],
        "best_design": best[1],
    }


def ledger_lines(cfg: tg.NetConfig, seeds: int) -> tuple[dict, list[str]]:
    out: dict = {}
    lines = [
        "## Energy ledger",
        "",
        f"Mean +- sd over {seeds} start-noise runs (J); the bands' share is split into the "
        "elastic energy stitches hold when they break (breaking) and their damping "
        "(studies/band_ledger.py integrates eq. (4)'s damping power from the band lengths). "
        "The last column is a posteriori: the damping that eq. (4) as printed would add along "
        "the same trajectory, a damper on every unbroken stitch, slack ones too.",
        "",
        "| design | launch kinetic | pilots' radial kinetic | kinetic at end | thread damping "
        "| band damping | band breaking | breaking share of the bands | balance residual "
        "| printed eq. (4): extra damping of slack stitches |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, x in (("x = 0", np.zeros(cfg.design_length)), ("x*", X_STAR)):
        runs = [energy_ledger(cfg.replace(start_noise=1e-4, seed=s + 1), x) for s in range(seeds)]
        keys = runs[0].keys()
        stat = {
            k: (
                float(np.nanmean([r[k] for r in runs])),
                float(np.nanstd([r[k] for r in runs], ddof=1)),
            )
            for k in keys
        }
        out[name] = {"runs": runs, "mean_sd": stat}

        def cell(k, stat=stat):
            m, s = stat[k]
            return "" if math.isnan(m) else f"{m:.3g} +- {s:.2g}"

        lines.append(
            f"| {name} | {cell('kinetic_at_launch_J')} | {cell('pilot_radial_kinetic_at_launch_J')}"
            f" | {cell('kinetic_at_end_J')} | {cell('thread_damping_J')} | "
            f"{cell('band_damping_J')} | {cell('band_breaking_J')} | "
            f"{cell('band_breaking_share')} | {cell('balance_residual_J')} | "
            f"{cell('printed_eq4_extra_damping_J')} |"
        )
    return out, lines


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019", choices=sorted(tg.PRESETS))
    ap.add_argument("--members", type=positive_int, default=16)
    ap.add_argument(
        "--opt-budget", type=positive_int, default=30, help="designs the optimisation tries"
    )
    ap.add_argument("--opt-members", type=positive_int, default=8)
    ap.add_argument("--ledger-seeds", type=positive_int, default=4)
    ap.add_argument("--seed", type=nonnegative_int, default=1)
    ap.add_argument("--out", type=Path, default=Path("results/chen2019"))
    args = ap.parse_args(argv)
    tic = time.time()
    cfg = tg.get_preset(args.preset)
    result, lines = targets(cfg, args.members)
    opt = local_optimality(cfg, X_STAR, args.members, centre=result.pop("rows_xstar"))
    result["checks"]["xstar_local_optimum"] = {
        "value": opt["largest_z"],
        "met": opt["locally_optimal"],
    }
    lines += [
        "",
        f"## Is x* a local optimum? ({args.members} members per design, same seeds)",
        "",
        "| move | de mean +- sd | difference | z |",
        "|---|---|---|---|",
    ]
    for m in opt["moves"]:
        lines.append(
            f"| x[{m['coordinate']}] {m['step']:+.0f} | {m['de_mean']:.3g} +- "
            f"{m['de_sd']:.2g} | {m['difference']:+.2f} | {m['z']:+.1f} |"
        )
    lines.append(
        f"\nLargest z {opt['largest_z']:.1f}: x* is {'' if opt['locally_optimal'] else 'not '}"
        "a local optimum by the issue's test (that no move raises the mean by more than 2 SE)."
    )
    search = optimise(cfg, args.opt_members, args.opt_budget, args.seed)
    best = summary(ensemble(cfg, search["best_design"], args.members))
    gap = best["de"]["mean"] - opt["de_mean"]
    se = math.hypot(best["de"]["se"], opt["de_sd"] / math.sqrt(args.members))
    search.update({"best_de": best["de"], "gap": gap, "gap_se": se})
    lines += [
        "",
        "## Gap between x* and the best design found",
        "",
        f"CMA-ES from x* on the {args.opt_members}-member ensemble mean, {search['evaluations']} "
        f"designs: best [{', '.join(f'{v:.2f}' for v in search['best_design'])}], de "
        f"{_fmt(best['de'])} m on {args.members} members against x*'s {opt['de_mean']:.3g} m: "
        f"gap {gap:+.2f} +- {se:.2f} m.",
        "",
    ]
    ledger, llines = ledger_lines(cfg, args.ledger_seeds)
    lines += llines
    met = sum(bool(c["met"]) for c in result["checks"].values())
    header = [
        f"# `{args.preset}` against the reconstruction targets",
        "",
        f"Written by `python -m studies.chen2019_v2_targets --preset {args.preset} --members "
        f"{args.members} --opt-budget {args.opt_budget} --opt-members {args.opt_members} "
        f"--ledger-seeds {args.ledger_seeds} --seed {args.seed} --out {args.out}` in "
        f"{time.time() - tic:.0f} s. Ensembles: "
        f"{args.members} starts with 0.1 mm noise on the stowed knots (seeds 1..{args.members}).",
        "",
        f"**Targets met: {met} of {len(result['checks'])}.**",
        "",
    ]
    payload = {
        "preset": args.preset,
        "config": cfg.to_dict(),
        "members": args.members,
        **result,
        "local_optimality": opt,
        "search": search,
        "ledger": ledger,
        "targets_met": met,
        "targets_total": len(result["checks"]),
    }
    args.out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(args.out / "targets.md", "\n".join(header + lines) + "\n")
    write_json_atomic(args.out / "targets.json", payload)
    print("\n".join(header + lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
