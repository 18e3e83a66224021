"""The experiments behind the chen2019 v2 reconstruction (docs/parameters.md, "The physics").

    python -m studies.chen2019_v2_physics --out results/chen2019-v2 [--members 8]

1. Where v1's gain comes from: x* on chen2019-v1 with its calibrated stitch damping, with the
   tested band's Cs / Ks, with none, and with the tested lag a = 0.30.
2. Breaking, not damping, in v2: x* on chen2019-v2 with and without stitch damping, and with
   the literal unit of x (N/m) at three band lengths.
3. Where the uncontrolled peak comes: x = 0 on nets between v1 and v2 (line stiffness, mesh
   linear density; pilots carry what the lines leave of 1.85 kg where the lines' materials
   are stated), the largest force of the rebound window against the largest before it.

Ensemble means +- sd over start-noise members (seeds 1..members). Writes ``physics.md`` and
``physics.json`` under ``--out``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.ensembles import ensemble, summary
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.lines import line_mass
from tethernet_gym.presets import ROPE_MATERIAL, TESTED_BAND_DAMPING_TIME, TESTED_STITCH_LAG


def _net(diagonal: float, riser: float, mesh_density: float | None) -> tg.NetConfig:
    """v1's net with diagonals and risers ``diagonal`` and ``riser`` times stiffer (Dyneema
    braid, mass from EA) and the mesh at ``mesh_density`` kg/m (None: v1's uniform lines)."""
    v1 = tg.get_preset("chen2019-v1")
    cfg = v1.replace(diagonal_EA=v1.diagonal_EA * diagonal, riser_EA=v1.riser_EA * riser)
    if mesh_density is not None:
        cfg = cfg.replace(
            thread_linear_density=mesh_density,
            diagonal_linear_density=ROPE_MATERIAL.linear_density(cfg.diagonal_EA),
            riser_linear_density=ROPE_MATERIAL.linear_density(cfg.riser_EA),
        )
        cfg = cfg.replace(pilot_mass=(1.85 - line_mass(cfg)) / 4.0)
    return cfg.replace(dt=5e-5 if (diagonal > 1 or mesh_density) else v1.dt)


def experiments() -> list[tuple[str, str, tg.NetConfig, np.ndarray]]:
    v1, v2 = tg.get_preset("chen2019-v1"), tg.get_preset("chen2019-v2")
    zero = np.zeros(5)
    return [
        ("1", "v1 x*, calibrated Cs/Ks 30.4 ms", v1, X_STAR),
        (
            "1",
            "v1 x*, tested Cs/Ks 1.47 ms",
            v1.replace(band_damping_time=TESTED_BAND_DAMPING_TIME),
            X_STAR,
        ),
        ("1", "v1 x*, no stitch damping", v1.replace(band_damping_time=0.0), X_STAR),
        ("1", "v1 x*, tested a = 0.30", v1.replace(stitch_lag=TESTED_STITCH_LAG), X_STAR),
        ("2", "v2 x = 0", v2, zero),
        ("2", "v2 x*, tested Cs/Ks", v2, X_STAR),
        ("2", "v2 x*, no stitch damping", v2.replace(band_damping_time=0.0), X_STAR),
        *[
            (
                "2",
                f"v2 x*, x in N/m (unit 1), LN {ln}",
                v2.replace(stiffness_unit=1.0, band_end_ratio=ln),
                X_STAR,
            )
            for ln in (0.41, 0.6, 0.85)
        ],
        ("3", "v1 net", _net(1, 1, None), zero),
        ("3", "v1, mesh 3e-4 kg/m", _net(1, 1, 3e-4), zero),
        ("3", "v1, mesh 1e-4 kg/m", _net(1, 1, 1e-4), zero),
        ("3", "diagonals, risers x3 (Dyneema), mesh 7.4e-4 kg/m", _net(3, 3, 7.4e-4), zero),
        ("3", "diagonals x3, risers x10, v1's uniform lines", _net(3, 10, None), zero),
        ("3", "diagonals x1, risers x10, mesh 1e-4 kg/m", _net(1, 10, 1e-4), zero),
        ("3", "diagonals x2, risers x10, mesh 1e-4 kg/m (v2's net)", v2, zero),
    ]


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=positive_int, default=8)
    ap.add_argument("--out", type=Path, default=Path("results/chen2019-v2"))
    args = ap.parse_args(argv)
    tic = time.time()
    rows, lines = (
        [],
        [
            "# The experiments behind chen2019 v2",
            "",
            f"Written by `python -m studies.chen2019_v2_physics --members {args.members}`; "
            f"ensemble mean +- sd over {args.members} start-noise members.",
            "",
            "| item | case | de (m) | rebound speed (m/s) | rebound-window peak (N) "
            "| earlier peak (N) | broken | breaking (J) |",
            "|---|---|---|---|---|---|---|---|",
        ],
    )
    for item, label, cfg, x in experiments():
        s = summary(ensemble(cfg, x, args.members))
        rows.append({"item": item, "case": label, "summary": s})

        def f(k, s=s):
            return f"{s[k]['mean']:.4g} +- {s[k]['sd']:.2g}"

        lines.append(
            f"| {item} | {label} | {f('de')} | {f('rebound_pilot_vxy')} | {f('rebound_peak')} | "
            f"{f('opening_peak')} | {s['broken_fraction']['mean']:.2f} | "
            f"{s['released_energy']['mean']:.3g} |"
        )
        print(lines[-1], file=sys.stderr, flush=True)
    lines += ["", f"{time.time() - tic:.0f} s.", ""]
    write_text_atomic(args.out / "physics.md", "\n".join(lines))
    write_json_atomic(args.out / "physics.json", {"members": args.members, "rows": rows})
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
