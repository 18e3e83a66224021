"""Render docs/parameters.md: every value of a preset with its origin.

    python -m studies.parameter_table [--preset chen2019] [--out docs]   # writes DIR/parameters.md

The values come from ``tethernet_gym.get_preset`` and the origins from
``tethernet_gym.provenance``; the calibration record (``results/calibration/chen2019.json``),
when present, adds what the calibrated values achieve.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import tethernet_gym as tg
from studies.paper_values import FITTED_METRICS
from tethernet_gym.cli._common import ArgumentParser
from tethernet_gym.config import NetConfig
from tethernet_gym.io import write_text_atomic
from tethernet_gym.provenance import CHEN2019_ORIGINS

UNITS = {
    "side_length": "m",
    "riser_length": "m",
    "stowed_size": "m",
    "launcher_radius": "m",
    "pilot_mass": "kg",
    "net_mass": "kg",
    "thread_EA": "N",
    "diagonal_EA": "N",
    "riser_EA": "N",
    "stiffness_unit": "N/m per unit of x",
    "band_damping_time": "s",
    "launch_speed": "m/s",
    "launch_angle_deg": "deg",
    "orbit_radius": "m",
    "gravity_vector": "m/s^2",
    "air_density": "kg/m^3",
    "pilot_drag_area": "m^2",
    "thread_diameter": "m",
    "dt": "s",
    "t_max": "s",
    "sample_interval": "s",
    "snapshot_interval": "s",
    "start_noise": "m",
}


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple):
        return "(" + ", ".join(f"{x:.3g}" for x in v) + ")"
    return str(v)


def render(preset: str, calibration: Path | None) -> str:
    cfg = tg.get_preset(preset)
    lines = [
        f"# Parameters of the `{preset}` preset",
        "",
        "The paper's Table 1 was lost. Each value below is marked with its origin: **paper** "
        "(stated in Chen et al. 2019), **inferred** (follows from what the paper states), "
        "**calibrated** (fitted by `studies/calibrate_chen2019.py` so that the deployment "
        "lands on the paper's reported numbers) or **chosen** (a modelling decision, with "
        "its reason). Rendered by `python -m studies.parameter_table --out docs`; do not edit "
        "by hand.",
        "",
        "| field | value | unit | origin | why |",
        "|---|---|---|---|---|",
    ]
    for f in dataclasses.fields(NetConfig):
        if f.name == "name":
            continue
        origin, why = CHEN2019_ORIGINS.get(f.name, ("default", "numerics or an optional effect"))
        lines.append(
            f"| `{f.name}` | {_fmt(getattr(cfg, f.name))} | {UNITS.get(f.name, '')} "
            f"| {origin} | {why} |"
        )
    lines += [
        "",
        f"Derived: total mass {cfg.total_mass:.3f} kg, mesh length "
        f"{cfg.mesh_length:.3f} m, design length {cfg.design_length}, stability bound "
        f"of the time step {tg.stable_time_step(cfg, tg.design_bounds(cfg)[1]):.3g} s at "
        "the upper corner of the design box.",
        "",
    ]
    if calibration and calibration.exists():
        rec = json.loads(calibration.read_text())
        lines += [
            "## What the calibration reached",
            "",
            f"`{rec.get('command', '')}` ({rec.get('evaluations', '?')} loss evaluations, "
            f"loss {rec.get('loss', float('nan')):.3f}); ensemble means over noisy starts:",
            "",
            "| quantity | x = 0 | x* |",
            "|---|---|---|",
        ]
        info = rec.get("info", {})
        u, c = info.get("uncontrolled", {}), info.get("controlled", {})
        for k in FITTED_METRICS:
            if k in u:
                lines.append(f"| {k} | {u[k]:.3g} | {c.get(k, float('nan')):.3g} |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--preset", default="chen2019", choices=sorted(tg.PRESETS))
    ap.add_argument("--calibration", type=Path, default=Path("results/calibration/chen2019.json"))
    ap.add_argument(
        "--out",
        type=Path,
        default=Path("docs"),
        help="folder to write parameters.md into (default docs)",
    )
    args = ap.parse_args(argv)
    path = write_text_atomic(args.out / "parameters.md", render(args.preset, args.calibration))
    print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
