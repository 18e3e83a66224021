"""``tethernet discrepancy``, ``tethernet effects`` and ``tethernet synth``: the model-discrepancy
workflow (docs/interfaces.md "Discrepancy workflow", docs/discrepancy.md)."""

from __future__ import annotations

import sys

from tethernet_gym.cli._common import (
    UsageError,
    output_dir,
    output_file,
    parse_assignments,
    parse_float_list,
    print_json,
)


def register(sub) -> None:
    _register_discrepancy(sub)
    _register_effects(sub)
    _register_synth(sub)


# -- tethernet discrepancy ---------------------------------------------------------------------
def _register_discrepancy(sub) -> None:
    p = sub.add_parser(
        "discrepancy",
        help="find where measured data and the model disagree, and which effect is missing",
        description="Compare a measured tensile test or deployment (DATA.csv and its sidecar "
        "DATA.json) with the model; find the windows where they disagree; fit the candidate "
        "effects (tethernet effects), add them stepwise by BIC; report the effect that "
        "explains the data, 'none' or 'unexplained'.",
    )
    p.add_argument("data", metavar="DATA.csv", help="measured data; DATA.json beside it")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=output_dir,
        default=None,
        help="write DIR/report.md, figures and DIR/model.json (the corrected model)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run_discrepancy)


def run_discrepancy(args) -> int:
    from tethernet_gym.discrepancy import analyse  # noqa: PLC0415

    say = None if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    result = analyse(args.data, progress=say)
    payload = result.summary()
    if args.out:
        files = result.write(args.out)
        payload = {**payload, "report": str(files[0]), "model": str(files[1])}
        if say:
            say(f"wrote {', '.join(str(f) for f in files)}")
    if args.json:
        print_json(payload)
        return 0
    unit = result.problem.channel_unit
    print(f"experiment      {payload['experiment']}")
    print(f"named_effect    {payload['named_effect']}")
    print(f"effects         {', '.join(payload['effects']) or '(none)'}")
    for eff, pars in payload["parameters"].items():
        if eff.startswith("parameter:"):
            for field in eff.split(":", 1)[1].split("+"):
                change = 100 * pars[f"{field}_relative_change"]
                print(
                    f"  {field} = {pars[field]:.5g} +- {pars[f'{field}_stderr']:.2g} (nominal "
                    f"{pars[f'{field}_nominal']:.5g}, {change:+.2f} %)"
                )
            continue
        for k, v in pars.items():
            print(f"  {eff}.{k} = {v:.5g}")
    for g in payload["identifiability"]:
        corr = ", ".join(f"{v:+.3f}" for v in g["correlation"][0][1:])
        print(f"  not told apart: {', '.join(g['fields'])} (correlation {corr})")
    for amb in payload.get("ambiguity", []):
        alts = ", ".join(
            f"{r['name']} {r['value']:+.4g}" + (" s" if r["unit"] == "s" else "")
            for r in amb["rivals"]
        )
        print(f"  ambiguous: {amb['correction']} fits, and so does {alts}")
    print(f"rms_before      {payload['rms_before']:.4g} {unit}")
    print(f"rms_after       {payload['rms_after']:.4g} {unit}")
    print(
        f"noise_floor     {payload['noise_floor']:.4g} {unit} (measurement noise "
        f"{payload['measurement_noise']['sigma']:.3g}, {payload['measurement_noise']['source']})"
    )
    print(
        f"windows         {len(payload['disagreement'])} before, "
        f"{len(payload['disagreement_after'])} after"
    )
    print(
        "candidates      "
        + ", ".join(f"{c['effect']} ({c['delta_bic']:.1f})" for c in payload["candidates"])
    )
    u = payload["unexplained"]
    if u is not None:
        size = ", ".join(f"{k} {v:.4g}" for k, v in u["size"].items()) or "-"
        print(
            f"unexplained     {', '.join(u['channels'])}, {u['window']['start']:.4g}-"
            f"{u['window']['end']:.4g} s, shape {u['shape']} ({size})"
        )
    return 0


# -- tethernet effects -------------------------------------------------------------------------
def _register_effects(sub) -> None:
    p = sub.add_parser(
        "effects",
        help="list the candidate effects of the discrepancy workflow",
        description="The candidate effects the discrepancy workflow can add to the model, with "
        "their parameters, units and bounds (bounds for the chen2019 preset and the paper's "
        "tensile test).",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument(
        "--all",
        action="store_true",
        help="also list the effects outside the library that tethernet synth can hide (tests)",
    )
    p.set_defaults(func=run_effects)


def run_effects(args) -> int:
    from tethernet_gym.discrepancy.effects import describe  # noqa: PLC0415
    from tethernet_gym.discrepancy.offlibrary import OFF_LIBRARY  # noqa: PLC0415
    from tethernet_gym.discrepancy.parameters import candidates  # noqa: PLC0415
    from tethernet_gym.presets import get_preset  # noqa: PLC0415
    from tethernet_gym.tensile import TensileConfig  # noqa: PLC0415

    contexts = {"deployment": get_preset("chen2019"), "tensile": TensileConfig()}
    effects = describe(contexts)
    payload: dict = {"effects": effects}
    # the second tier: the nominal parameters (chen2019 with a zero design, the paper's band)
    payload["parameter_candidates"] = [
        {
            "name": e.name,
            "experiment": exp,
            "unit": q.unit,
            "nominal": e.nominal,
            "lower": q.lower,
            "upper": q.upper,
            "description": q.doc,
        }
        for exp, ctx in contexts.items()
        for e in candidates(exp, ctx)
        for q in e.parameters
    ]
    if args.all:
        payload["off_library"] = [
            {
                "name": e.name,
                "experiment": e.experiment,
                "summary": e.summary,
                "parameters": [
                    {"name": q.name, "unit": q.unit, "default": q.default, "description": q.doc}
                    for q in e.parameters
                ],
            }
            for e in OFF_LIBRARY.values()
        ]
    if args.json:
        print_json(payload)
        return 0
    for e in effects:
        print(f"{e['name']}  [{e['experiment']}]  {e['summary']}")
        for q in e["parameters"]:
            print(
                f"    {q['name']:<24} {q['unit']:<7} [{q['lower']:g}, {q['upper']:g}]  "
                f"default {q['default']:g}  {q['description']}"
            )
    for q in payload["parameter_candidates"]:
        print(
            f"{q['name']}  [{q['experiment']}, second tier]  nominal {q['nominal']:g} "
            f"{q['unit']}, [{q['lower']:g}, {q['upper']:g}]"
        )
    for e in payload.get("off_library", []):
        print(f"{e['name']}  [{e['experiment']}, outside the library]  {e['summary']}")
        for q in e["parameters"]:
            print(f"    {q['name']:<24} {q['unit']:<7} default {q['default']:g}")
    return 0


# -- tethernet synth ---------------------------------------------------------------------------
def _register_synth(sub) -> None:
    p = sub.add_parser(
        "synth",
        help="make synthetic measurements with a hidden effect (or two, or none)",
        description="Simulate a tensile test or a filmed deployment with effects switched on, "
        "sample it like a real test (load-cell rate, video frame rate, dropped samples) and "
        "add noise. DATA.csv and DATA.json say nothing of the hidden effect; "
        "DATA.truth.json does.",
    )
    p.add_argument("--experiment", required=True, choices=("tensile", "deployment"))
    p.add_argument(
        "--effect",
        required=True,
        action="append",
        metavar="NAME|none",
        help="effect to hide (repeatable, or comma-separated, for two at once); see "
        "tethernet effects --all",
    )
    p.add_argument(
        "--param",
        action="append",
        metavar="KEY=VALUE",
        help="a parameter of a hidden effect (KEY or EFFECT.KEY); repeatable; defaults: "
        "tethernet effects",
    )
    p.add_argument(
        "--noise",
        required=True,
        type=float,
        metavar="SIGMA",
        help="noise standard deviation: N (tensile force) or m (positions)",
    )
    p.add_argument("--seed", required=True, type=int, metavar="S")
    p.add_argument("--out", required=True, metavar="DATA.csv", type=output_file)
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        metavar="KEY=VALUE",
        help="nominal model: a TensileConfig field (tensile) or preset field (deployment); "
        "written to the sidecar; repeatable",
    )
    p.add_argument("--preset", default="chen2019", help="deployment preset")
    p.add_argument("--design", default=None, help="deployment design (default all zeros)")
    p.add_argument(
        "--frame-rate",
        type=float,
        default=120.0,
        metavar="HZ",
        help="deployment: camera frame rate (default 120)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=2.0,
        metavar="S",
        help="deployment: seconds filmed from launch (default 2)",
    )
    p.add_argument(
        "--drop-rate",
        type=float,
        default=None,
        metavar="P",
        help="share of samples lost (default 0.005 tensile, 0.02 deployment)",
    )
    p.add_argument(
        "--start-noise",
        type=float,
        default=1.0e-3,
        metavar="M",
        help="deployment: hidden folding imperfection of the stowed net (default 1 mm)",
    )
    p.add_argument(
        "--hide-noise",
        action="store_true",
        help="leave noise_std out of the sidecar (the analysis must estimate it)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.set_defaults(func=run_synth)


def run_synth(args) -> int:
    import math  # noqa: PLC0415

    from tethernet_gym.discrepancy.synth import SynthSpec, resolve_effects, synthesize  # noqa

    names = [n.strip() for item in args.effect for n in item.split(",") if n.strip()]
    if "none" in names and len(names) > 1:
        raise UsageError("--effect none cannot be combined with other effects")
    params = parse_assignments(args.param, option="--param")
    hidden = resolve_effects(args.experiment, names, params)
    for key, val in (("--frame-rate", args.frame_rate), ("--duration", args.duration)):
        if not (math.isfinite(val) and val > 0):
            raise UsageError(f"{key} {val!r}: must be positive")
    if args.drop_rate is not None and not 0 <= args.drop_rate < 0.5:
        raise UsageError(f"--drop-rate {args.drop_rate!r}: must lie in [0, 0.5)")
    if not (math.isfinite(args.start_noise) and args.start_noise >= 0):
        raise UsageError(f"--start-noise {args.start_noise!r}: must be >= 0")
    design = None if args.design is None else parse_float_list(args.design, field="--design")
    spec = SynthSpec(
        experiment=args.experiment,
        effects=hidden,
        noise=args.noise,
        seed=args.seed,
        config=parse_assignments(args.overrides),
        preset=args.preset,
        design=None if design is None else design.tolist(),
        drop_rate=args.drop_rate,
        frame_rate_hz=args.frame_rate,
        duration_s=args.duration,
        start_noise=args.start_noise,
        hide_noise=args.hide_noise,
    )
    if args.seed < 0:
        raise UsageError(f"--seed {args.seed}: must be >= 0")
    truth = synthesize(spec, args.out)
    from pathlib import Path  # noqa: PLC0415

    out = Path(args.out)
    files = {
        "data": str(out),
        "sidecar": str(out.with_suffix(".json")),
        "truth": str(out.with_suffix(".truth.json")),
    }
    print(f"wrote {files['data']}, {files['sidecar']}, {files['truth']}", file=sys.stderr)
    if args.json:
        print_json({**files, "experiment": truth["experiment"]})
    return 0
