"""``tethernet animate``: an animated GIF of one whole deployment of a design."""

from __future__ import annotations

import sys

from tethernet_gym import render
from tethernet_gym.cli._common import (
    UsageError,
    add_allow_large,
    apply_allow_large,
    design_vector,
    name,
    output_file,
    positive_float,
    positive_int,
    print_json,
)
from tethernet_gym.cli._inputs import read_run_inputs
from tethernet_gym.compile_notice import warm_up
from tethernet_gym.presets import PRESETS
from tethernet_gym.simulation import simulate

PROG = "tethernet animate"


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="write an animation (GIF) of one deployment",
        description="Deploy the net of a preset with a band design and write every stored "
        "net shape (one per snapshot_interval, 0.05 s by default) as a frame of an animated "
        "GIF: 3-D view following the net, threads coloured by tension, bands with broken "
        "stitches marked.",
    )
    p.add_argument(
        "--preset", type=name, default=None, help=f"one of {', '.join(PRESETS)} (default chen2019)"
    )
    p.add_argument(
        "--design",
        type=design_vector,
        default=None,
        help="comma-separated stitch stiffnesses, e.g. 0.5,2.29,7.67,7.8,4.91 "
        "(default: all zeros, the uncontrolled net)",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="FILE",
        type=output_file,
        help="the animation, .gif or .webp",
    )
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="override a preset field (value parsed as a JSON literal); repeatable; "
        "snapshot_interval sets the time between frames",
    )
    p.add_argument(
        "--fps", type=positive_float, default=10.0, help="frames per second (default 10)"
    )
    p.add_argument(
        "--every",
        type=positive_int,
        default=1,
        metavar="K",
        help="keep every K-th snapshot (default 1)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    add_allow_large(p)
    p.set_defaults(func=run)


def run(args) -> int:
    apply_allow_large(args)
    suffixes = render.ANIMATION_SUFFIXES
    if not str(args.out).lower().endswith(suffixes):  # before the (long) run
        raise UsageError(
            f"--out={str(args.out)!r}: expected a file ending in {' or '.join(suffixes)}"
        )
    inputs = read_run_inputs(args, PROG)
    if inputs.config.snapshot_interval <= 0:
        raise UsageError("snapshot_interval=0: an animation needs net snapshots; use > 0")
    warm_up(PROG)
    print(f"{PROG}: simulating the deployment...", file=sys.stderr, flush=True)
    run_ = simulate(inputs.design, inputs.preset, **inputs.overrides)
    path, n_frames = render.animate(
        run_, args.out, fps=args.fps, every=args.every, progress=not args.no_progress
    )
    print(f"wrote {n_frames} frames to {path}", file=sys.stderr)
    payload = {
        "out": str(path),
        "frames": n_frames,
        "fps": args.fps,
        "design": inputs.design.tolist(),
        "preset": inputs.preset,
        **run_.metrics,
    }
    if args.json:
        print_json(payload)
    return 0
