"""``tethernet tensile``: the EDB tensile test of paper section III.B."""

from __future__ import annotations

import sys

from tethernet_gym import plots
from tethernet_gym.cli._common import (
    add_allow_large,
    apply_allow_large,
    input_file,
    output_dir,
    output_file,
    parse_assignments,
    print_json,
)
from tethernet_gym.compile_notice import warm_up
from tethernet_gym.discrepancy.model import load_model
from tethernet_gym.io import write_csv_atomic
from tethernet_gym.limits import check_work
from tethernet_gym.tensile import TensileConfig, run_tensile

PROG = "tethernet tensile"


def register(sub) -> None:
    p = sub.add_parser(
        "tensile",
        help="pull one energy dissipation band at constant speed",
        description="The EDB tensile test (paper section III.B), its parameters "
        "by default: L0_m=0.0065 LN_m=0.1134 n_stitches=16 a=0.3 "
        "Ks_N_per_m=628.7 Cs_Ns_per_m=0.923.",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="override a test parameter (L0_m, LN_m, n_stitches, a, Ks_N_per_m, "
        "Cs_Ns_per_m, pull_speed_m_per_s, initial_length_m, final_length_m, "
        "sample_rate_hz); repeatable",
    )
    p.add_argument(
        "--model",
        metavar="FILE",
        type=input_file,
        default=None,
        help="a corrected model (DIR/model.json of tethernet discrepancy --out): its band and "
        "fitted band-law effects; --set applies on top",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--csv",
        metavar="FILE",
        type=output_file,
        default=None,
        help="write the curve (time_s, elongation_m, force_N)",
    )
    p.add_argument(
        "--plot",
        metavar="DIR",
        type=output_dir,
        default=None,
        help="write the force curve (Fig. 10)",
    )
    add_allow_large(p)
    p.set_defaults(func=run)


def run(args) -> int:
    apply_allow_large(args)
    overrides = parse_assignments(args.overrides)
    # the configuration is checked before the kernels compile: bad input answers at once
    model = load_model(args.model) if args.model else None
    cfg = model.config(**overrides) if model else TensileConfig().replace(**overrides)
    check_work(cfg)
    warm_up(PROG, "tensile")
    result = model.tensile(cfg) if model else run_tensile(cfg)
    summary = result.summary
    if args.csv:
        write_csv_atomic(result.curve[["time_s", "elongation_m", "force_N"]], args.csv)
        print(f"wrote {args.csv}", file=sys.stderr)
    if args.plot:
        path = plots.save_figure(plots.tensile_curve(result), args.plot / "fig10_tensile.png")
        print(f"wrote {path}", file=sys.stderr)
    payload = {**summary, "config": cfg.__dict__}
    if args.json:
        print_json(payload)
    else:
        for k, v in summary.items():
            print(f"{k:<28} {v:.4g}" if isinstance(v, float) else f"{k:<28} {v}")
    return 0
