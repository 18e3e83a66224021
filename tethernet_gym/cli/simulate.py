"""``tethernet simulate``: one deployment of a preset with a design; metrics and figures."""

from __future__ import annotations

import sys
import time

import numpy as np

from tethernet_gym.cli._common import parse_assignments, parse_float_list, print_json
from tethernet_gym.presets import PRESETS, resolve_config

SUMMARY_KEYS = (
    "de",
    "w_max",
    "flight_distance",
    "max_tension",
    "max_tension_distance",
    "rebound_pilot_vxy",
    "final_pilot_vz",
    "t_end",
    "steps",
    "end_reason",
)


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="deploy the net with a band design and report metrics",
        description="Deploy the net of a preset carrying the bands of a design "
        "(stitch stiffness per band class, paper eq. (13)).",
    )
    p.add_argument(
        "--preset", default=None,
        help=f"one of {', '.join(PRESETS)} (default: chen2019, or the --model's)",
    )
    p.add_argument(
        "--design",
        default=None,
        help="comma-separated stitch stiffnesses, e.g. 0.5,2.29,7.67,7.8,4.91 "
        "(default: all zeros, the uncontrolled net)",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="override a preset field (value parsed as a JSON literal); repeatable",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        default=None,
        help="a corrected model (DIR/model.json of tethernet discrepancy --out): its preset, "
        "design and overrides; --preset, --design and --set apply on top",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--plot",
        metavar="DIR",
        default=None,
        help="write the paper's Figs. 19-25 for this design (beside the uncontrolled net) into DIR",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from tethernet_gym.simulation import simulate  # noqa: PLC0415 - keep --help fast

    overrides = parse_assignments(args.overrides)
    model_design = None
    if args.model:
        from tethernet_gym.discrepancy.model import load_model  # noqa: PLC0415

        model = load_model(args.model)
        model._need("deployment")
        overrides = {**model.overrides(), **overrides}
        args.preset = args.preset or model.preset
        model_design = model.design
    args.preset = args.preset or "chen2019"
    cfg = resolve_config(args.preset, overrides)
    if args.design is not None:
        design = parse_float_list(args.design, field="--design")
    elif model_design is not None:
        design = np.asarray(model_design, dtype=float)
    else:
        design = np.zeros(cfg.design_length)
    if args.plot:
        overrides = {**overrides, "snapshot_interval": overrides.get("snapshot_interval", 0.05)}
    tic = time.perf_counter()
    run_ = simulate(design, args.preset, **overrides)
    wall = time.perf_counter() - tic
    payload = {
        **run_.metrics,
        "design": design.tolist(),
        "preset": args.preset,
        "wall_time_s": wall,
    }
    if args.plot:
        from tethernet_gym import plots  # noqa: PLC0415

        runs = {f"design {np.array2string(design, precision=2, separator=', ')}": run_}
        if np.any(design):
            runs = {
                "uncontrolled": simulate(np.zeros_like(design), args.preset, **overrides),
                **runs,
            }
        files = plots.save_all(runs, args.plot)
        print(f"wrote {len(files)} figures to {args.plot}", file=sys.stderr)
        payload["figures"] = [str(f) for f in files]
    if args.json:
        print_json(payload)
    else:
        width = max(len(k) for k in SUMMARY_KEYS)
        for k in SUMMARY_KEYS:
            v = payload[k]
            print(f"{k:<{width}}  {v:.4g}" if isinstance(v, float) else f"{k:<{width}}  {v}")
        print(f"{'wall_time_s':<{width}}  {wall:.3f}")
    return 0
