"""``tethernet animate``: an animated GIF of one whole deployment of a design."""

from __future__ import annotations

import sys

import numpy as np

from tethernet_gym.cli._common import UsageError, parse_assignments, parse_float_list, print_json
from tethernet_gym.presets import PRESETS, resolve_config


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="write an animation (GIF) of one deployment",
        description="Deploy the net of a preset with a band design and write every stored "
        "net shape (one per snapshot_interval, 0.05 s by default) as a frame of an animated "
        "GIF: 3-D view following the net, threads coloured by tension, bands with broken "
        "stitches marked.",
    )
    p.add_argument("--preset", default="chen2019", help=f"one of {', '.join(PRESETS)}")
    p.add_argument(
        "--design",
        default=None,
        help="comma-separated stitch stiffnesses, e.g. 0.5,2.29,7.67,7.8,4.91 "
        "(default: all zeros, the uncontrolled net)",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="the animation, .gif or .webp")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="override a preset field (value parsed as a JSON literal); repeatable; "
        "snapshot_interval sets the time between frames",
    )
    p.add_argument("--fps", type=float, default=10.0, help="frames per second (default 10)")
    p.add_argument(
        "--every", type=int, default=1, metavar="K", help="keep every K-th snapshot (default 1)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    from tethernet_gym import render  # noqa: PLC0415 - matplotlib only when used
    from tethernet_gym.simulation import simulate  # noqa: PLC0415

    overrides = parse_assignments(args.overrides)
    cfg = resolve_config(args.preset, overrides)
    if cfg.snapshot_interval <= 0:
        raise UsageError("snapshot_interval=0: an animation needs net snapshots; use > 0")
    if args.every < 1:
        raise UsageError(f"--every={args.every}: expected an integer >= 1")
    if not args.fps > 0:
        raise UsageError(f"--fps={args.fps}: expected a number > 0")
    design = (
        np.zeros(cfg.design_length)
        if args.design is None
        else parse_float_list(args.design, field="--design")
    )
    # check the file name before the (long) run
    suffixes = render.ANIMATION_SUFFIXES
    if not args.out.lower().endswith(suffixes):
        raise UsageError(f"--out={args.out!r}: expected a file ending in {' or '.join(suffixes)}")
    run_ = simulate(design, args.preset, **overrides)
    path, n_frames = render.animate(run_, args.out, fps=args.fps, every=args.every)
    print(f"wrote {n_frames} frames to {path}", file=sys.stderr)
    payload = {
        "out": str(path),
        "frames": n_frames,
        "fps": args.fps,
        "design": design.tolist(),
        "preset": args.preset,
        **run_.metrics,
    }
    if args.json:
        print_json(payload)
    return 0
