"""``tethernet simulate``: one deployment of a preset with a design; metrics and figures."""

from __future__ import annotations

import sys
import time

import numpy as np

from tethernet_gym import plots
from tethernet_gym.cli._common import (
    add_allow_large,
    apply_allow_large,
    design_vector,
    input_file,
    name,
    output_dir,
    print_json,
)
from tethernet_gym.cli._inputs import read_run_inputs
from tethernet_gym.compile_notice import warm_up
from tethernet_gym.presets import PRESETS
from tethernet_gym.simulation import simulate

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
PROG = "tethernet simulate"


def register(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="deploy the net with a band design and report metrics",
        description="Deploy the net of a preset carrying the bands of a design "
        "(stitch stiffness per band class, paper eq. (13)).",
    )
    p.add_argument(
        "--preset",
        type=name,
        default=None,
        help=f"one of {', '.join(PRESETS)} (default: chen2019, or the --model's)",
    )
    p.add_argument(
        "--design",
        type=design_vector,
        default=None,
        help="comma-separated stitch stiffnesses, e.g. 0.5,2.29,7.67,7.8,4.91 "
        "(default: all zeros, the uncontrolled net); outside the design box [0, 10] it is "
        "simulated as given, with a warning",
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
        type=input_file,
        default=None,
        help="a corrected model (DIR/model.json of tethernet discrepancy --out): its preset, "
        "design and overrides; --preset, --design and --set apply on top",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--plot",
        metavar="DIR",
        type=output_dir,
        default=None,
        help="write the paper's Figs. 19-25 for this design (beside the uncontrolled net) into DIR",
    )
    add_allow_large(p)
    p.set_defaults(func=run)


def run(args) -> int:
    apply_allow_large(args)
    inputs = read_run_inputs(args, PROG)
    overrides, design = inputs.overrides, inputs.design
    if args.plot:
        overrides = {**overrides, "snapshot_interval": overrides.get("snapshot_interval", 0.05)}
    warm_up(PROG)
    tic = time.perf_counter()
    run_ = simulate(design, inputs.preset, **overrides)
    wall = time.perf_counter() - tic
    payload = {
        **run_.metrics,
        "design": design.tolist(),
        "preset": inputs.preset,
        "wall_time_s": wall,
    }
    if args.plot:
        runs = {plots.design_label(design): run_}
        if np.any(design):
            runs = {
                "uncontrolled": simulate(np.zeros_like(design), inputs.preset, **overrides),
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
