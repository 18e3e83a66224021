"""Bit-identity of the deployment kernel across a refactor: record every output, then compare.

    python .ci/kernel_identity.py --out DIR [--digests-only]   # record
    python .ci/kernel_identity.py --check DIR                  # compare with DIR's record

The committed results (benchmark, discrepancy, chen2019-v2 targets) were computed on one
kernel; a change meant to leave the numbers alone (a refactor, a speed-up) must give the same
bits. This runs the cases that reach every branch of the kernel and stores every array that
comes back (time series, snapshots, final state, the metrics as numbers), and checks that each
``Deployment`` carries the config it was run with:

- every registered preset at x = 0 and at x* (X_STAR, cut to the preset's design length),
  with its own start noise, snapshots and field;
- one ``simulate_batch`` of four designs (the parallel kernel);
- ``chen2019-stiff`` sub-cycled (outer step 1e-4 s: its stiff lines at dt / substeps);
- ``simulate_launches`` of launches with different start noise, seeds and launch speeds;
- the drag and uniform-gravity branches and the half-step velocity (no predictor), on the
  coarse net;
- ``TetherNet-v0`` and ``TetherNetRobust-v0`` episodes (reward and info as numbers);
- the tensile-test kernel and the bare reference loop of ``studies/sim_speed.py``.

The record is ``DIR/kernel_outputs.npz`` (every array, tens of MB) and
``DIR/kernel_digests.json`` (a SHA-256 of each array's dtype, shape and bytes: small enough to
commit; ``--digests-only`` writes just this). ``--check`` compares with the arrays when DIR has
them (``np.array_equal``, NaN equal to NaN, nothing else tolerated; it says how many entries
differ), else with the digests, and exits 1 naming every case and array that differs by even
one bit, is missing or is new; 0 when all agree. Bits are only comparable on one machine and
one numba/LLVM: the record names both, and ``--check`` refuses (exit 2) a record made
elsewhere. ``results/kernel_identity/`` holds the digests of the kernel that computed the
committed results (``tests/test_kernel_identity.py`` checks against it, ``-m slow``).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import platform
import sys
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np

# run from the checkout as a file (python .ci/NAME.py): the checkout's packages come first
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import tethernet_gym as tg  # noqa: E402
from studies.paper_values import X_STAR  # noqa: E402
from tethernet_gym.io import write_bytes_atomic, write_json_atomic  # noqa: E402
from tethernet_gym.kernel_inputs import launch_state  # noqa: E402
from tethernet_gym.kernels import band_force_series  # noqa: E402
from tethernet_gym.kernels_reference import spring_steps  # noqa: E402
from tethernet_gym.topology import net_topology  # noqa: E402

RECORD = "kernel_outputs.npz"
DIGESTS = "kernel_digests.json"


def _machine() -> str:
    return f"{platform.machine()} {platform.processor()} numba {numba.__version__}"


def _deployment(
    prefix: str, run: tg.Deployment, out: dict[str, np.ndarray], config: tg.NetConfig
) -> None:
    if run.config != config:  # a key no record holds: --check names it
        out[f"{prefix}/config-is-not-the-one-run"] = np.zeros(0)
    out[f"{prefix}/samples"] = run.samples
    out[f"{prefix}/final_positions"] = run.final_positions
    out[f"{prefix}/final_velocities"] = run.final_velocities
    if run.snapshots is not None:
        for name in ("t", "positions", "tensions", "broken_stitches"):
            out[f"{prefix}/snap_{name}"] = getattr(run.snapshots, name)
    _numbers(f"{prefix}/metrics", run.metrics, out)


def _numbers(prefix: str, values: dict, out: dict[str, np.ndarray]) -> None:
    """The numeric entries of a metrics or info dict (strings as their bytes)."""
    for key in sorted(values):
        v = values[key]
        if isinstance(v, str):
            out[f"{prefix}/{key}"] = np.frombuffer(v.encode(), dtype=np.uint8)
        elif isinstance(v, (bool, int, float, np.number, np.bool_, np.ndarray, list, tuple)):
            try:
                out[f"{prefix}/{key}"] = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                pass  # nested structures: not a kernel output


def outputs() -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for preset in tg.PRESETS:
        cfg = tg.get_preset(preset)
        d = cfg.design_length
        for name, x in (("zero", np.zeros(d)), ("xstar", X_STAR[:d])):
            _deployment(f"{preset}/{name}", tg.simulate(x, cfg), out, cfg)
    designs = np.random.default_rng(7).uniform(0.0, 10.0, (4, 5))
    for r, run in enumerate(tg.simulate_batch(designs, "chen2019")):
        _deployment(f"batch/{r}", run, out, tg.get_preset("chen2019"))
    stiff = tg.get_preset("chen2019-stiff").replace(dt=1e-4)
    for name, x in (("zero", np.zeros(5)), ("xstar", X_STAR)):
        _deployment(f"stiff-subcycled/{name}", tg.simulate(x, stiff), out, stiff)
    base = tg.get_preset("chen2019")
    launches = [
        base.replace(seed=3, start_noise=1e-3),
        base.replace(seed=4, start_noise=3e-4, launch_speed=19.0),
        base.replace(seed=5, start_noise=0.0, launch_angle_deg=43.0),
    ]
    for r, run in enumerate(tg.simulate_launches([X_STAR] * 3, launches)):
        _deployment(f"launches/{r}", run, out, launches[r])
    coarse = tg.get_preset("chen2019-coarse")
    variants = {
        "drag": coarse.replace(air_density=1.2, pilot_drag_area=0.01, snapshot_interval=0.0),
        "uniform-gravity": coarse.replace(gravity_model="uniform", gravity_vector=(0, 0, -9.81)),
        "no-predictor": coarse.replace(damping_predictor=False),
        "single-rate": coarse.replace(multiple_time_stepping=False, dt=2e-5),
    }
    for name, cfg in variants.items():
        _deployment(f"coarse-{name}", tg.simulate(X_STAR[:3], cfg), out, cfg)
    for env_id in ("TetherNet-v0", "TetherNetRobust-v0"):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=11)
        obs, reward, _, _, info = env.step(np.asarray(X_STAR, dtype=np.float32))
        out[f"{env_id}/obs"] = np.asarray(obs)
        out[f"{env_id}/reward"] = np.asarray(reward, dtype=float)
        _numbers(f"{env_id}/info", info, out)
        env.close()
    _tensile(out)
    topo = net_topology(base)
    pos, vel = launch_state(base, topo)
    e = (topo.element_nodes, topo.element_rest, topo.element_stiffness)
    out["spring_steps/checksum"] = np.asarray(
        spring_steps(pos, vel, 1.0 / topo.masses, *e, base.dt, 500)
    )
    out["spring_steps/pos"] = pos
    return out


def _tensile(out: dict[str, np.ndarray]) -> None:
    t = np.linspace(0.0, 0.2, 2001)
    length = 0.1 + 0.05 * t
    rate = np.full_like(t, 0.05)
    rest = np.linspace(0.1, 0.1 + 0.004, 10)
    force = np.empty_like(t)
    count = np.empty(t.shape, np.int64)
    elastic = np.empty_like(t)
    band_force_series(
        length, rate, rest, rest + 0.002, np.full(10, 600.0), np.full(10, 0.9), force, count,
        elastic,
    )  # fmt: skip
    out["tensile/force"], out["tensile/count"], out["tensile/elastic"] = force, count, elastic


def digest(a: np.ndarray) -> str:
    head = f"{a.dtype.str} {a.shape} ".encode()
    return hashlib.sha256(head + np.ascontiguousarray(a).tobytes()).hexdigest()


def compare_digests(record: dict[str, str], now: dict[str, np.ndarray]) -> list[str]:
    """Every key whose array's digest differs, is missing or is new."""
    bad = []
    for key in sorted(set(record) | set(now)):
        if key not in now or key not in record:
            bad.append(f"{key}: {'missing now' if key not in now else 'not in the record'}")
        elif digest(now[key]) != record[key]:
            bad.append(f"{key}: differs (digest)")
    return bad


def compare(record: dict[str, np.ndarray], now: dict[str, np.ndarray]) -> list[str]:
    """Every key whose array differs (shape, dtype kind or any bit), is missing or is new."""
    bad = []
    for key in sorted(set(record) | set(now)):
        if key not in now or key not in record:
            bad.append(f"{key}: {'missing now' if key not in now else 'not in the record'}")
            continue
        a, b = record[key], now[key]
        if a.shape != b.shape or not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
            n = int(np.sum(a != b)) if a.shape == b.shape else -1
            bad.append(f"{key}: differs ({n} of {a.size} entries; shapes {a.shape} {b.shape})")
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    group = ap.add_mutually_exclusive_group(required=True)
    group.add_argument("--out", type=Path, help="record the outputs in this folder")
    group.add_argument("--check", type=Path, help="compare with the record in this folder")
    ap.add_argument("--digests-only", action="store_true", help="with --out: no arrays")
    args = ap.parse_args(argv)
    if args.check is not None and not (
        (args.check / RECORD).is_file() or (args.check / DIGESTS).is_file()
    ):
        print(f"--check: no {RECORD} or {DIGESTS} in {args.check}", file=sys.stderr)
        return 2
    now = outputs()
    if args.out is not None:
        doc = {"machine": _machine(), "digests": {k: digest(a) for k, a in now.items()}}
        write_json_atomic(args.out / DIGESTS, doc)
        if not args.digests_only:
            buf = io.BytesIO()
            np.savez(buf, __machine__=np.asarray(_machine()), **now)
            write_bytes_atomic(args.out / RECORD, buf.getvalue())
        print(f"recorded {len(now)} arrays in {args.out}")
        return 0
    if (args.check / RECORD).is_file():
        with np.load(args.check / RECORD) as f:
            record = {k: f[k] for k in f.files}
        machine = str(record.pop("__machine__"))
    else:
        doc = json.loads((args.check / DIGESTS).read_text())
        machine, record = doc["machine"], doc["digests"]
    if machine != _machine():
        print(f"--check: the record was made on {machine!r}, not {_machine()!r}", file=sys.stderr)
        return 2
    bad = compare(record, now) if (args.check / RECORD).is_file() else compare_digests(record, now)
    for line in bad:
        print(line)
    print(f"{len(now)} arrays compared: {'all bit-identical' if not bad else f'{len(bad)} differ'}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
