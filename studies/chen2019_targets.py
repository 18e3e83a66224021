"""A preset against the paper's reported numbers, the first release's targets (issue 2).

    python -m studies.chen2019_targets --preset chen2019-stiff [--members 16]

(The reconstruction's own targets, the default preset's, are ``studies.chen2019_v2_targets``,
written to ``results/chen2019``; this script is committed for ``chen2019-stiff``.)

For the uncontrolled net (x = 0) and the paper's optimum x*, reports the single deterministic
run that ``tethernet simulate --preset chen2019`` prints and the mean and spread of an
ensemble with 0.1 mm start noise (the deployment is chaotic: judge on ensembles), each beside
the paper's value with the relative difference and issue 2's tolerance. Also the EDB tensile
test of section III.B. Writes ``targets.md`` and ``targets.json``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.paper_values import OPTIMUM as PAPER_XSTAR
from studies.paper_values import UNCONTROLLED as PAPER_X0
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, nonnegative_float, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.simulation import simulate_launches
from tethernet_gym.tensile import run_tensile

# (metric, label, paper value, tolerance of issue 2 or None)
UNCONTROLLED = (
    ("de", "de (m)", PAPER_X0["de"], 0.15),
    (
        "flight_distance",
        "flight distance when w reaches 0.05 (m)",
        PAPER_X0["flight_distance"],
        0.30,
    ),
    ("max_tension", "peak internal force (N)", PAPER_X0["max_tension"], 0.25),
    (
        "max_tension_distance",
        "distance of the peak force (m)",
        PAPER_X0["max_tension_distance"],
        None,
    ),
    (
        "rebound_pilot_vxy",
        "pilot rebound speed in the xy plane (m/s)",
        PAPER_X0["rebound_pilot_vxy"],
        0.25,
    ),
    ("final_pilot_vz", "final pilot speed along oz (m/s)", PAPER_X0["final_pilot_vz"], 0.10),
    ("w_max", "largest w", None, None),
)
CONTROLLED = tuple(
    (key, label, None if key == "w_max" else PAPER_XSTAR[key], None)
    for key, label, *_ in UNCONTROLLED
    if key != "max_tension_distance"
)


def _ensemble(cfg, design, members, noise):
    configs = [cfg.replace(start_noise=noise, seed=s + 1) for s in range(members)]
    return [r.metrics for r in simulate_launches([design] * members, configs)]


def _row(label, key, paper, tol, single, ens):
    vals = np.array([m[key] for m in ens], dtype=float)
    mean, std = float(np.nanmean(vals)), float(np.nanstd(vals))
    s = single[key]
    if paper is None:
        return f"| {label} | {s:.3g} | {mean:.3g} +- {std:.2g} | | | |", None
    rel_s, rel_m = s / paper - 1, mean / paper - 1
    ok = "" if tol is None else ("yes" if abs(rel_s) <= tol else "**no**")
    tol_txt = "" if tol is None else f"+-{tol:.0%}"
    return (
        f"| {label} | {s:.3g} | {mean:.3g} +- {std:.2g} | {paper:g} | {rel_s:+.1%} "
        f"(mean {rel_m:+.1%}) | {tol_txt} {ok} |"
    ), (rel_s, ok)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019-stiff", choices=sorted(tg.PRESETS))
    ap.add_argument("--members", type=positive_int, default=16)
    ap.add_argument("--noise", type=nonnegative_float, default=1e-4)
    ap.add_argument("--out", type=Path, default=Path("results/chen2019-stiff"))
    args = ap.parse_args(argv)
    cfg = tg.get_preset(args.preset).replace(snapshot_interval=0.0)
    zeros = np.zeros(cfg.design_length)
    single0 = tg.simulate(zeros, cfg).metrics
    single1 = tg.simulate(X_STAR, cfg).metrics
    ens0 = _ensemble(cfg, zeros, args.members, args.noise)
    ens1 = _ensemble(cfg, X_STAR, args.members, args.noise)
    ratio_single = single1["de"] / single0["de"]
    ratio_mean = np.mean([m["de"] for m in ens1]) / np.mean([m["de"] for m in ens0])
    tension_ratio = single1["max_tension"] / single0["max_tension"]
    tensile = run_tensile().summary

    header = [
        "| quantity | single run | ensemble mean +- std | paper | difference | issue 2 tolerance |",
        "|---|---|---|---|---|---|",
    ]
    lines = [
        f"# The `{args.preset}` preset against the paper",
        "",
        f"Written by `python -m studies.chen2019_targets --preset {args.preset} "
        f"--members {args.members}`. Single run: the deterministic start, as "
        "`tethernet simulate` gives it. Ensemble: "
        f"{args.members} starts with {args.noise * 1e3:g} mm noise on the stowed knots.",
        "",
        "## Uncontrolled net, x = 0",
        "",
        *header,
    ]
    checks = {}
    for key, label, paper, tol in UNCONTROLLED:
        text, chk = _row(label, key, paper, tol, single0, ens0)
        lines.append(text)
        if chk:
            checks[f"uncontrolled_{key}"] = chk
    lines += ["", "## The paper's optimum x* = [0.50, 2.29, 7.67, 7.80, 4.91]", "", *header]
    for key, label, paper, tol in CONTROLLED:
        text, chk = _row(label, key, paper, tol, single1, ens1)
        lines.append(text)
    lines += [
        "",
        f"de(x*) / de(0): **{ratio_single:.2f}** (single run), {ratio_mean:.2f} (ensemble "
        "means); paper 3.27; issue 2 asks for at least 2.5.",
        f"Peak force of x* against x = 0: {tension_ratio:.1%} (paper 78.3 %; issue 2: below "
        "100 %).",
        "",
        "## EDB tensile test (section III.B)",
        "",
        f"Mean force over the stroke {tensile['mean_force_N']:.2f} N, largest "
        f"{tensile['max_force_N']:.2f} N, energy {tensile['energy_J']:.3f} J, "
        f"{tensile['broken_stitches']} stitches broken. Paper: 4.82 N simulated, 4.69 N "
        "measured. Eqs. (1)-(5) with the section's values give "
        f"N_xi Ks lsmax^2 / (2 (LN - L0)) = {tensile['quasi_static_mean_force_N']:.2f} N "
        "quasi-statically: the printed parameters cannot give 4.8 N over the stroke (see "
        "docs/model.md).",
        "",
    ]
    payload = {
        "preset": args.preset,
        "members": args.members,
        "uncontrolled_single": single0,
        "controlled_single": single1,
        "ratio_single": ratio_single,
        "ratio_ensemble_means": float(ratio_mean),
        "tension_ratio_single": tension_ratio,
        "tensile": tensile,
        "checks": {
            k: {"relative_difference": v[0], "within_tolerance": v[1]} for k, v in checks.items()
        },
    }
    write_text_atomic(args.out / "targets.md", "\n".join(lines))
    write_json_atomic(args.out / "targets.json", payload)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
