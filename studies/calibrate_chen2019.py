"""Calibrate the unknowns of the chen2019 preset (the paper's lost Table 1) with CMA-ES.

The paper reports (docs/reconstruction.md, section 2) for the uncontrolled net: de = 13.62 m,
a flight of about 20 m when w reaches 0.05, a peak internal force of 565.9 N at about 11.1 m,
a rebound of the pilots to 11.2 m/s in the xy plane and a final speed along oz of about
12.5 m/s; and for its optimum x* = [0.50, 2.29, 7.67, 7.80, 4.91]: de 3.27 times larger, the
peak force 78.3 % of the uncontrolled one, the rebound 1.03 m/s, and a flight of about 120 m.

What is fixed (paper or inferred, see docs/parameters.md) stays fixed; the unknowns (net side,
riser length, thread stiffness and damping, band start and end lengths, the unit of x, the
band damping) are fitted so that ensemble means over noisy starts (the deployment is chaotic:
single runs jump by a few per cent) match those numbers, with log-ratio errors weighted by the
tolerance each number deserves. The fit keeps the threads soft enough that the stiffest mode
satisfies omega_max dt <= ``--max-omega-dt`` at the preset time step, so that the preset's
energy error stays small.

    python -m studies.calibrate_chen2019 --budget 1200 --out results/calibration

writes ``chen2019.json`` (best parameters, the metrics they give, the search history
summary) and ``chen2019.md`` (a table) atomically; rerunning with the same arguments resumes
from ``checkpoint.pkl``.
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
from studies.paper_values import FITTED_METRICS, X_STAR
from studies.paper_values import OPTIMUM as PAPER_XSTAR
from studies.paper_values import RATIOS as PAPER_RATIOS
from studies.paper_values import UNCONTROLLED as PAPER_X0
from tethernet_gym.cli._common import (
    ArgumentParser,
    nonnegative_float,
    nonnegative_int,
    positive_float,
    positive_int,
)
from tethernet_gym.io import write_bytes_atomic
from tethernet_gym.simulation import simulate_launches


@dataclass(frozen=True)
class Unknown:
    name: str
    low: float
    high: float
    log: bool = False

    def from_unit(self, u: float) -> float:
        u = min(max(u, 0.0), 1.0)
        if self.log:
            return float(
                math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
            )
        return float(self.low + u * (self.high - self.low))

    def to_unit(self, v: float) -> float:
        if self.log:
            return (math.log(v) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (v - self.low) / (self.high - self.low)


UNKNOWNS = (
    Unknown("side_length", 6.0, 30.0),
    Unknown("riser_length", 0.3, 6.0),
    Unknown("thread_EA", 1.0e3, 1.0e5, log=True),
    Unknown("diagonal_EA", 1.0e3, 2.0e5, log=True),
    Unknown("riser_EA", 1.0e3, 2.0e5, log=True),
    Unknown("thread_damping_ratio", 0.003, 1.0, log=True),
    Unknown("band_start_ratio", 0.0, 0.9),
    Unknown("band_span", 0.05, 1.0),  # band_end_ratio = start + span * (1.2 - start)
    Unknown("stiffness_unit", 0.1, 100.0, log=True),
    Unknown("band_damping_time", 1.0e-3, 10.0, log=True),
    Unknown("stitch_lag", 0.05, 1.0),
)

# (metric, target, tolerance). Uncontrolled numbers are constraints: the loss adds
# max(0, |log(value / target)| / log(1 + tolerance) - HINGE)^2, nothing inside HINGE of the
# tolerance; the controlled ratios are targets: (log(value / target) / log(1 + tol))^2.
HINGE = 0.5
#: The 566 N peak needs threads about 7 times stiffer than the rest of the numbers want and a
#: three times smaller time step (docs/parameters.md); the fit keeps it in view, weakly.
PEAK_WEIGHT = 0.1
UNCONTROLLED_TARGETS = tuple(
    (key, PAPER_X0[key], tol)
    for key, tol in (
        ("de", 0.15),
        ("flight_distance", 0.30),
        ("max_tension", 0.25),  # weighted down: see PEAK_WEIGHT
        ("max_tension_distance", 0.5),
        ("rebound_pilot_vxy", 0.25),
        ("final_pilot_vz", 0.10),
    )
)
RATIO_TARGETS = tuple(  # controlled / uncontrolled
    (key, PAPER_RATIOS[key], tol)
    for key, tol in (("de", 0.15), ("max_tension", 0.15), ("flight_distance", 0.5))
)
CONTROLLED_TARGETS = (("rebound_pilot_vxy", PAPER_XSTAR["rebound_pilot_vxy"], 1.0),)


def config_from_unit(u: np.ndarray, base: tg.NetConfig, unknowns=UNKNOWNS) -> tg.NetConfig:
    values = {k.name: k.from_unit(float(v)) for k, v in zip(unknowns, u, strict=True)}
    if "band_span" not in values:
        values["band_span"] = (base.band_end_ratio - base.band_start_ratio) / (
            1.2 - base.band_start_ratio
        )
    start = values.get("band_start_ratio", base.band_start_ratio)
    values["band_end_ratio"] = start + values.pop("band_span") * (1.2 - start)
    return base.replace(**values)


def ensemble_metrics(cfg: tg.NetConfig, design: np.ndarray, members: int, noise: float) -> dict:
    configs = [cfg.replace(start_noise=noise, seed=s + 1) for s in range(members)]
    runs = simulate_launches([design] * members, configs)
    keys = FITTED_METRICS
    out = {}
    for k in keys:
        vals = np.array([r.metrics[k] for r in runs], dtype=float)
        out[k] = float(np.nanmean(vals)) if np.isfinite(vals).any() else math.nan
    out["diverged"] = any(r.metrics["diverged"] for r in runs)
    out["de_std"] = float(np.nanstd([r.metrics["de"] for r in runs]))
    return out


def _term(value: float, target: float, tol: float, hinge: float = 0.0) -> float:
    if not (value > 0 and math.isfinite(value)):
        return 400.0  # worse than any finite miss the search should weigh against
    return max(0.0, abs(math.log(value / target)) / math.log(1.0 + tol) - hinge) ** 2


def loss(cfg: tg.NetConfig, members: int, noise: float, max_omega_dt: float) -> tuple[float, dict]:
    # every design of the box must be stable at the preset dt (its upper corner is the most
    # demanding), and the undamped net accurate: omega_max dt small keeps the energy error low
    stability = cfg.dt / tg.stable_time_step(cfg, tg.design_bounds(cfg)[1])
    if stability >= 0.95:
        return 1e3 + stability, {"omega_dt": math.nan}
    omega_dt = 2.0 * cfg.dt / tg.stable_time_step(cfg.replace(thread_damping_ratio=0.0))
    penalty = 100.0 * max(0.0, omega_dt / max_omega_dt - 1.0) ** 2
    m0 = ensemble_metrics(cfg, np.zeros(5), members, noise)
    m1 = ensemble_metrics(cfg, X_STAR, members, noise)
    total = penalty
    for key, target, tol in UNCONTROLLED_TARGETS:
        weight = PEAK_WEIGHT if key == "max_tension" else 4.0
        total += weight * _term(m0[key], target, tol, HINGE)
    for key, target, tol in RATIO_TARGETS:
        total += _term(m1[key] / m0[key] if m0[key] else math.nan, target, tol)
    for key, target, tol in CONTROLLED_TARGETS:
        total += _term(m1[key] + 0.05, target, tol)
    if m0["diverged"] or m1["diverged"]:
        total += 100.0
    return total, {"uncontrolled": m0, "controlled": m1, "omega_dt": omega_dt}


def screen(base, unknowns, n, seed, noise, max_omega_dt, out: Path) -> list[float]:
    """Latin-hypercube screening of the unknowns; returns the best point (unit box)."""
    from scipy.stats import qmc  # noqa: PLC0415

    cache = out / "screen.json"
    done = json.loads(cache.read_text()) if cache.exists() else []
    pts = qmc.LatinHypercube(d=len(unknowns), seed=seed).random(n)
    for u in pts[len(done) :]:
        f, info = loss(config_from_unit(u, base, unknowns), 1, noise, max_omega_dt)
        done.append(
            {
                "u": u.tolist(),
                "loss": f,
                "ratio": info.get("controlled", {}).get("de", 0.0)
                / max(info.get("uncontrolled", {}).get("de", 1.0), 1e-9),
            }
        )
        if len(done) % 20 == 0:
            write_bytes_atomic(cache, json.dumps(done).encode())
            best = min(done, key=lambda r: r["loss"])
            print(
                f"screen {len(done)}/{n}: best loss {best['loss']:.2f} (x*/x0 {best['ratio']:.2f})",
                file=sys.stderr,
                flush=True,
            )
    write_bytes_atomic(cache, json.dumps(done).encode())
    return min(done, key=lambda r: r["loss"])["u"]


def main(argv: list[str] | None = None) -> int:
    import cma  # noqa: PLC0415

    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--budget", type=positive_int, default=1200, help="loss evaluations")
    ap.add_argument("--members", type=positive_int, default=4, help="noisy starts per ensemble")
    ap.add_argument("--noise", type=nonnegative_float, default=1e-4, help="start noise (m)")
    ap.add_argument("--max-omega-dt", type=positive_float, default=0.6)
    ap.add_argument(
        "--t-max", type=positive_float, default=15.0, help="t_max during the search (s)"
    )
    ap.add_argument("--seed", type=nonnegative_int, default=1)
    ap.add_argument("--diagonals", default="corner", help="topology of the diagonal lines")
    ap.add_argument("--x0", type=str, default=None, help="JSON file of starting parameters")
    ap.add_argument(
        "--screen",
        type=nonnegative_int,
        default=0,
        help="first evaluate this many Latin-hypercube points (one noisy start "
        "each) and start CMA-ES from the best",
    )
    ap.add_argument(
        "--vary",
        default=None,
        help="comma-separated unknowns to fit (default all); the rest stay at --x0 or the preset",
    )
    ap.add_argument("--out", type=Path, default=Path("results/calibration"))
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    base = tg.get_preset("chen2019").replace(
        t_max=args.t_max, snapshot_interval=0.0, diagonals=args.diagonals
    )
    if args.x0:
        fixed = dict(json.loads(Path(args.x0).read_text())["parameters"])
        fixed.pop("band_span", None)
        base = base.replace(**fixed)
    unknowns = (
        UNKNOWNS if not args.vary else tuple(k for k in UNKNOWNS if k.name in args.vary.split(","))
    )
    ckpt = args.out / "checkpoint.pkl"

    if ckpt.exists():
        state = pickle.loads(ckpt.read_bytes())
        es, best = state["es"], state["best"]
        print(f"resuming at {es.countevals} evaluations", file=sys.stderr)
    else:
        start = base.to_dict()
        if args.x0:
            start.update(json.loads(Path(args.x0).read_text())["parameters"])
        start["band_span"] = (start["band_end_ratio"] - start["band_start_ratio"]) / (
            1.2 - start["band_start_ratio"]
        )
        u0 = [min(max(k.to_unit(start[k.name]), 0.02), 0.98) for k in unknowns]
        if args.screen:
            u0 = screen(
                base, unknowns, args.screen, args.seed, args.noise, args.max_omega_dt, args.out
            )
        es = cma.CMAEvolutionStrategy(
            u0, 0.2, {"bounds": [0, 1], "seed": args.seed, "maxfevals": args.budget, "verbose": -9}
        )
        best = {"loss": math.inf}
    tic = time.time()
    while not es.stop() and es.countevals < args.budget:
        pop = es.ask()
        fits = []
        for u in pop:
            cfg = config_from_unit(np.asarray(u), base, unknowns)
            f, info = loss(cfg, args.members, args.noise, args.max_omega_dt)
            fits.append(f)
            if f < best["loss"]:
                params = {x.name: getattr(cfg, x.name) for x in UNKNOWNS if hasattr(cfg, x.name)}
                params["band_end_ratio"] = cfg.band_end_ratio
                best = {"loss": f, "parameters": params, "info": info}
                print(
                    f"[{es.countevals:5d} evals, {time.time() - tic:6.0f} s] loss {f:.3f} "
                    f"de0={info.get('uncontrolled', {}).get('de', float('nan')):.2f} "
                    f"de*={info.get('controlled', {}).get('de', float('nan')):.2f}",
                    file=sys.stderr,
                    flush=True,
                )
        es.tell(pop, fits)
        write_bytes_atomic(ckpt, pickle.dumps({"es": es, "best": best}))
    payload = {
        "command": "python -m studies.calibrate_chen2019 " + " ".join(argv or sys.argv[1:]),
        "evaluations": es.countevals,
        **best,
    }
    write_bytes_atomic(args.out / "chen2019.json", json.dumps(payload, indent=2).encode())
    print(json.dumps(payload, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
