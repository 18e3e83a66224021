"""Calibrate the bands of the chen2019 v2 reconstruction: breaking, not damping, and x* optimal.

    python -m studies.calibrate_chen2019_v2 --out results/chen2019-v2/calibration

The net (threads, masses, geometry) is the base preset's (``--base``, default chen2019-v2,
whose uncontrolled deployment lands on the paper's figures, its peak in the rebound). The
stitches are tied to the tested band of section III.B: the lag a = 0.30 and the damping time
Cs / Ks = 0.923 / 628.7 s stay at the tested values. What is fitted is what the paper leaves
open for the net's bands: the unit of x (N/m of stitch stiffness per unit), and the start and
end lengths L0, LN of a band as fractions of the contour segment beside it. The loss (CMA-ES,
ensemble means over start noise with common seeds) asks for

* de(x*) / de(0) = 3.27 (log error over a 15 % tolerance, squared),
* x* a local optimum of the ensemble-mean de: every single-coordinate move of one stiffness
  unit is simulated and a move whose z = (de(move) - de(x*)) / SE exceeds ``--z-allow`` adds
  (z - z_allow)^2,
* x*'s flight (about 120 m), rebound speed (1.03 m/s) and peak force below the uncontrolled
  one (weight ``--side-weight`` each).

The record (``calibration.json``: every evaluation, the best parameters and their metrics) is
written atomically under ``--out``; rerunning with the same ``--out`` resumes from
``checkpoint.pkl``.
"""

from __future__ import annotations

import json
import math
import pickle
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import tethernet_gym as tg
from studies.ensembles import ensemble, local_optimality, summary
from studies.paper_values import OPTIMUM, RATIOS, X_STAR
from tethernet_gym.cli._common import (
    ArgumentParser,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
)
from tethernet_gym.io import write_json_atomic
from tethernet_gym.presets import TESTED_BAND_DAMPING_TIME as TESTED_DAMPING_TIME
from tethernet_gym.presets import TESTED_STITCH_LAG as TESTED_LAG


@dataclass(frozen=True)
class Unknown:
    """One fitted field, searched on the unit interval (log-scaled when ``log``)."""

    name: str
    low: float
    high: float
    log: bool = False

    def value(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + u * math.log(self.high / self.low))
        return self.low + u * (self.high - self.low)

    def unit(self, v: float) -> float:
        if self.log:
            return math.log(v / self.low) / math.log(self.high / self.low)
        return (v - self.low) / (self.high - self.low)


UNKNOWNS = (
    Unknown("stiffness_unit", 0.3, 100.0, log=True),
    Unknown("band_start_ratio", 0.0, 0.9),
    Unknown("band_span", 0.02, 1.0),  # band_end_ratio = band_start_ratio + band_span
)


def config_of(u: np.ndarray, base: tg.NetConfig) -> tg.NetConfig:
    v = {k.name: k.value(x) for k, x in zip(UNKNOWNS, u, strict=True)}
    return base.replace(
        stiffness_unit=v["stiffness_unit"],
        band_start_ratio=v["band_start_ratio"],
        band_end_ratio=v["band_start_ratio"] + v["band_span"],
    )


def _log_term(value: float, target: float, tol: float) -> float:
    if not (value > 0 and math.isfinite(value)):
        return 100.0
    return (math.log(value / target) / math.log(1.0 + tol)) ** 2


def evaluate(cfg: tg.NetConfig, members: int, z_allow: float, side_weight: float) -> dict:
    """Loss of one band calibration and the numbers behind it."""
    s0 = summary(ensemble(cfg, np.zeros(cfg.design_length), members))
    rows = ensemble(cfg, X_STAR, members)
    s1 = summary(rows)
    ratio = s1["de"]["mean"] / s0["de"]["mean"]
    terms = {"ratio": _log_term(ratio, RATIOS["de"], 0.15)}
    if terms["ratio"] < 9.0:  # the neighbours only matter once the gain is in range
        opt = local_optimality(cfg, X_STAR, members, centre=rows)
        terms["local"] = sum(max(0.0, m["z"] - z_allow) ** 2 for m in opt["moves"])
    else:
        opt = None
        terms["local"] = 25.0
    terms["flight"] = side_weight * _log_term(
        s1["flight_distance"]["mean"], OPTIMUM["flight_distance"], 0.5
    )
    terms["rebound"] = side_weight * _log_term(
        s1["rebound_pilot_vxy"]["mean"] + 0.1, OPTIMUM["rebound_pilot_vxy"] + 0.1, 1.0
    )
    peak_ratio = s1["max_tension"]["mean"] / s0["max_tension"]["mean"]
    terms["peak"] = (
        side_weight
        * max(0.0, math.log(peak_ratio / RATIOS["max_tension"])) ** 2
        / (math.log(1.25) ** 2)
    )
    return {
        "loss": float(sum(terms.values())),
        "terms": terms,
        "ratio": ratio,
        "uncontrolled": s0,
        "controlled": s1,
        "local_optimality": opt,
        "peak_ratio": peak_ratio,
    }


def main(argv: list[str] | None = None) -> int:
    import cma  # noqa: PLC0415

    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/chen2019-v2/calibration"))
    ap.add_argument("--base", default="chen2019-v2", help="preset whose net is kept")
    ap.add_argument(
        "--dt", type=positive_float, default=None, help="time step during the search (s)"
    )
    ap.add_argument("--budget", type=positive_int, default=42, help="loss evaluations")
    ap.add_argument("--popsize", type=positive_int, default=6)
    ap.add_argument(
        "--members", type=positive_int, default=6, help="start-noise members per ensemble"
    )
    ap.add_argument("--z-allow", type=nonnegative_float, default=1.0)
    ap.add_argument("--side-weight", type=nonnegative_float, default=0.5)
    ap.add_argument(
        "--t-max", type=positive_float, default=15.0, help="t_max during the search (s)"
    )
    ap.add_argument("--seed", type=nonnegative_int, default=1)
    ap.add_argument(
        "--start", default="0.43,0.0044,0.356", help="starting point on the unit box (3 values)"
    )
    ap.add_argument(
        "--sigma", type=positive_float, default=0.1, help="CMA-ES initial step (unit box)"
    )
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    base = tg.get_preset(args.base).replace(
        t_max=args.t_max, stitch_lag=TESTED_LAG, band_damping_time=TESTED_DAMPING_TIME
    )
    if args.dt:
        base = base.replace(dt=args.dt)
    ckpt = args.out / "checkpoint.pkl"
    if ckpt.exists():
        es, history = pickle.loads(ckpt.read_bytes())
    else:
        u0 = [float(v) for v in args.start.split(",")]
        es = cma.CMAEvolutionStrategy(
            u0,
            args.sigma,
            {"bounds": [0, 1], "seed": args.seed, "popsize": args.popsize, "verbose": -9},
        )
        history = []
    tic = time.time()
    while len(history) < args.budget and not es.stop():
        pop = es.ask()
        losses = []
        for u in pop:
            cfg = config_of(np.asarray(u), base)
            rec = evaluate(cfg, args.members, args.z_allow, args.side_weight)
            rec["parameters"] = {
                "stiffness_unit": cfg.stiffness_unit,
                "band_start_ratio": cfg.band_start_ratio,
                "band_end_ratio": cfg.band_end_ratio,
                "stitch_lag": cfg.stitch_lag,
                "band_damping_time": cfg.band_damping_time,
            }
            history.append(rec)
            losses.append(rec["loss"])
            lo = rec["local_optimality"]
            print(
                f"[{len(history):3d}, {time.time() - tic:5.0f} s] loss {rec['loss']:7.2f} "
                f"unit {cfg.stiffness_unit:6.2f} L0 {cfg.band_start_ratio:.3f} "
                f"LN {cfg.band_end_ratio:.3f} ratio {rec['ratio']:.2f} "
                f"largest z {lo['largest_z'] if lo else math.nan:5.1f}",
                file=sys.stderr,
                flush=True,
            )
        es.tell(pop, losses)
        ckpt.write_bytes(pickle.dumps((es, history)))
    best = min(history, key=lambda r: r["loss"])
    payload = {
        "command": "python -m studies.calibrate_chen2019_v2 " + " ".join(argv or sys.argv[1:]),
        "base": args.base,
        "fixed": {"stitch_lag": TESTED_LAG, "band_damping_time": TESTED_DAMPING_TIME},
        "unknowns": [k.__dict__ for k in UNKNOWNS],
        "members": args.members,
        "evaluations": len(history),
        "best": best,
        "history": [
            {
                "parameters": r["parameters"],
                "loss": r["loss"],
                "terms": r["terms"],
                "ratio": r["ratio"],
            }
            for r in history
        ],
    }
    write_json_atomic(args.out / "calibration.json", payload)
    print(json.dumps(best["parameters"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
