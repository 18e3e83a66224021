"""Spatial refinement: how the ensemble means move when the mesh is refined (n_knots doubled).

    python -m studies.refinement_report [--members 16] [--out results/refinement]

The uncontrolled chen2019 net (x = 0) at n_knots = 10 against n_knots = 19 (every grid
segment halved), two ways:

- ``same lines``: only ``n_knots`` changes, so the net gets twice as many mesh lines of the
  same EA and shares the same ``net_mass`` among them (a different, denser net);
- ``same membrane``: the refined mesh represents the same sheet: half the EA and half the
  linear density per mesh line (EA and mass per unit width kept), diagonals and risers as
  they were, every damping time kept (Kelvin-Voigt times do not depend on the mesh).

Both refined nets run at dt / 2 (their lightest knots weigh a quarter); the coarse net at
dt / 2 as well tells the time step's part of each shift from the mesh's. Ensemble means
+- sd over start-noise seeds 0 .. members-1 of de, w_max, the peak force and the rebound
speed, and each mean's shift in per cent and in standard errors; a report, not a test. Writes
``refinement.json`` and ``refinement.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from tethernet_gym.cli._common import positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.lines import linear_densities
from tethernet_gym.simulation import simulate_launches

METRICS = ("de", "w_max", "max_tension", "rebound_pilot_vxy")


def _ensemble(cfg: tg.NetConfig, members: int) -> dict:
    runs = simulate_launches(
        [np.zeros(cfg.design_length)] * members, [cfg.replace(seed=s) for s in range(members)]
    )
    return {k: [float(r.metrics[k]) for r in runs] for k in METRICS}


def variants() -> dict[str, tg.NetConfig]:
    base = tg.get_preset("chen2019").replace(snapshot_interval=0.0)
    rho = linear_densities(base)
    explicit = base.replace(
        thread_linear_density=rho[0], diagonal_linear_density=rho[1], riser_linear_density=rho[2]
    )
    return {
        "n_knots = 10": base,
        "n_knots = 10, dt / 2": base.replace(dt=base.dt / 2),
        "n_knots = 19, same lines": base.replace(n_knots=19, dt=base.dt / 2),
        "n_knots = 19, same membrane": explicit.replace(
            n_knots=19,
            dt=base.dt / 2,
            thread_EA=base.thread_EA / 2,
            thread_linear_density=rho[0] / 2,
        ),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=positive_int, default=16)
    ap.add_argument("--out", type=Path, default=Path("results/refinement"))
    args = ap.parse_args(argv)
    res = {name: _ensemble(cfg, args.members) for name, cfg in variants().items()}
    ref = res["n_knots = 10"]
    lines = [
        "# Spatial refinement of the uncontrolled chen2019 net",
        "",
        f"`python -m studies.refinement_report --members {args.members}`; "
        f"{args.members}-member start-noise ensembles, mean +- sd; shift in standard "
        "errors of the difference against n_knots = 10 (per cent, standard errors).",
        "",
        "| net | " + " | ".join(METRICS) + " |",
        "|---|" + "---|" * len(METRICS),
    ]
    for name, r in res.items():
        cells = []
        for k in METRICS:
            a, b = np.array(r[k]), np.array(ref[k])
            se = np.hypot(a.std(ddof=1), b.std(ddof=1)) / np.sqrt(len(a))
            shift = (a.mean() - b.mean()) / se if se > 0 else 0.0
            pct = 100.0 * (a.mean() / b.mean() - 1.0)
            cells.append(
                f"{a.mean():.3f} +- {a.std(ddof=1):.3f}"
                + ("" if r is ref else f" ({pct:+.1f} %, {shift:+.1f} se)")
            )
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    write_json_atomic(args.out / "refinement.json", res)
    write_text_atomic(args.out / "refinement.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
