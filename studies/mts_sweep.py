"""Why the stiff lines are sub-cycled with their buffer ring: the substep sweep, both ways.

    python -m studies.mts_sweep [--members 32] [--outer-dt 1e-4] [--substeps 2 3 4 5 6 8 12 16]
                                [--ring-substeps 8 16] [--out results/mts_check/sweep]

chen2019-stiff at the outer step ``--outer-dt``, x = 0 and the paper's x*, start-noise
ensembles (seeds 0 .. members-1, common to every row), mean and standard error of de, the peak
force, its distance and the rebound speed, for:

- the stiff elements sub-cycled alone (``plan_override(buffer_ring=False)``, the scheme before
  the eleventh session) at each count of ``--substeps``;
- the stiff elements with their buffer ring (the scheme), at the rule's own count and at each
  of ``--ring-substeps``;
- every element at one rate at ``--reference-dt`` (2e-5 s, the preset's own) and at
  ``--fine-dt`` (5e-6 s).

A splitting error shows as a mean that does not approach the single-rate ones as the substeps
grow. ``tethernet_gym.stability.plan_override`` changes the plan for this study only; no
result of the package runs with it. Writes ``mts_sweep.json`` and ``mts_sweep.md`` into
``--out``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.mts_check import METRICS, ensemble
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, output_dir, positive_float, positive_int
from tethernet_gym.io import write_json_atomic, write_text_atomic
from tethernet_gym.stability import MAX_SUBSTEPS, plan_override


def _summary(values: dict) -> dict:
    n = len(next(iter(values.values())))
    return {
        k: {"mean": float(v.mean()), "se": float(v.std(ddof=1) / np.sqrt(n))}
        for k, v in values.items()
    }


def sweep(args) -> dict:
    base = tg.get_preset("chen2019-stiff").replace(snapshot_interval=0.0)
    multi = base.replace(dt=args.outer_dt, multiple_time_stepping=True)
    rows: dict[str, dict] = {}
    for name, x in (("x=0", np.zeros(5)), ("x*", np.asarray(X_STAR, dtype=float))):
        cases = [
            (
                f"one rate, dt = {dt:g} s",
                None,
                True,
                base.replace(dt=dt, multiple_time_stepping=False),
            )
            for dt in (args.reference_dt, args.fine_dt)
        ]
        cases += [(f"stiff alone, {s} substeps", s, False, multi) for s in args.substeps]
        cases += [("with ring, the rule's substeps", None, True, multi)]
        cases += [(f"with ring, {s} substeps", s, True, multi) for s in args.ring_substeps]
        rows[name] = {}
        for label, substeps, ring, cfg in cases:
            with plan_override(substeps, ring):
                values, wall = ensemble(cfg, x, args.members)
            rows[name][label] = {**_summary(values), "wall_s": wall}
    return {
        "members": args.members,
        "outer_dt": args.outer_dt,
        "reference_dt": args.reference_dt,
        "fine_dt": args.fine_dt,
        "rows": rows,
    }


def markdown(res: dict, command: str) -> str:
    lines = [
        "# The substep sweep of chen2019-stiff, with and without the buffer ring",
        "",
        f"Written by `{command}`. {res['members']}-member start-noise ensembles (seeds 0 .. "
        f"{res['members'] - 1}, common to every row), mean +- standard error; sub-cycled rows "
        f"at outer dt = {res['outer_dt']:g} s. 'stiff alone': only the stiff elements "
        "sub-cycled (the scheme before the eleventh session); 'with ring': the stiff elements "
        "and every element sharing a node with one (the scheme).",
    ]
    for name, rows in res["rows"].items():
        lines += [
            "",
            f"## {name}",
            "",
            "| scheme | " + " | ".join(METRICS) + " |",
            "|---|" + "---|" * len(METRICS),
        ]
        for label, r in rows.items():
            cells = [f"{r[k]['mean']:.3f} +- {r[k]['se']:.3f}" for k in METRICS]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--members", type=positive_int, default=32)
    ap.add_argument("--outer-dt", type=positive_float, default=1e-4)
    ap.add_argument("--substeps", type=positive_int, nargs="+", default=[2, 3, 4, 5, 6, 8, 12, 16])
    ap.add_argument("--ring-substeps", type=positive_int, nargs="*", default=[8, 16])
    ap.add_argument("--reference-dt", type=positive_float, default=2e-5)
    ap.add_argument("--fine-dt", type=positive_float, default=5e-6)
    ap.add_argument("--out", type=output_dir, default=Path("results/mts_check/sweep"))
    args = ap.parse_args(argv)
    if args.members < 2:
        ap.error(f"--members: a standard error needs two members at least, got {args.members}")
    for flag, values in (("--substeps", args.substeps), ("--ring-substeps", args.ring_substeps)):
        bad = [s for s in values if not 2 <= s <= MAX_SUBSTEPS]
        if bad:
            ap.error(f"{flag}: expected counts in 2 .. {MAX_SUBSTEPS}, got {bad}")
    res = sweep(args)
    command = (
        "python -m studies.mts_sweep " + " ".join(argv if argv is not None else sys.argv[1:])
    ).strip()
    write_json_atomic(args.out / "mts_sweep.json", {"command": command, **res})
    text = markdown(res, command)
    write_text_atomic(args.out / "mts_sweep.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
