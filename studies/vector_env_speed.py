"""Throughput of the batched vector env against Gymnasium's SyncVectorEnv, same run.

    python -m studies.vector_env_speed [--num-envs 8] [--repeats 7] [--preset chen2019]
                                          [--out results/env] [--no-frame | --frame-only]

Both vector envs come from ``gym.make_vec("TetherNet-v0", num_envs=N, ...)``, one with
``vectorization_mode="vector_entry_point"`` (the N deployments of a step in one
``simulate_batch`` call, a parallel kernel over the cores), one with ``"sync"`` (N single envs
stepped one after another). Both use ``AutoresetMode.SAME_STEP``, so every ``step`` deploys
all N designs. Each repeat draws N designs uniformly in the design box and steps both envs
with them, alternating which goes first (the machine is shared: drift hits both alike); the
rewards must agree bit for bit.
Medians over the repeats after a warm-up step; the ratio is sync time / vector time.

Writes ``vector_env_speed.json`` and ``vector_env_speed.md`` into ``--out``, and
``frame_x_star.png``: the ``rgb_array`` frame of TetherNet-v0 after a step with the paper's
optimum x*, the net at its widest.
"""

from __future__ import annotations

import io
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import tethernet_gym as tg
from studies.paper_values import X_STAR
from tethernet_gym.cli._common import ArgumentParser, positive_int
from tethernet_gym.io import write_bytes_atomic, write_json_atomic, write_text_atomic

#: The paper's optimum, eq. (13) order (band next to the corner first).


def _load() -> list[float]:
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover - not on every platform
        return []


def _step_time(envs, actions) -> tuple[float, float, np.ndarray]:
    """Wall time and CPU time (all threads of this process) of one step, and its rewards."""
    cpu = time.process_time()
    tic = time.perf_counter()
    _, rewards, terminated, _, _ = envs.step(actions)
    elapsed = time.perf_counter() - tic
    cpu = time.process_time() - cpu
    assert terminated.all()
    return elapsed, cpu, rewards


def measure(num_envs: int, repeats: int, preset: str, seed: int = 0) -> dict:
    kw = {"preset": preset}
    vec = gym.make_vec(
        "TetherNet-v0",
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        **kw,
    )
    sync = gym.make_vec(
        "TetherNet-v0",
        num_envs=num_envs,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
        **kw,
    )
    vec.reset(seed=seed)
    sync.reset(seed=seed)
    rng = np.random.default_rng(seed)
    space = vec.single_action_space

    def batch():
        return rng.uniform(space.low, space.high, size=(num_envs, *space.shape)).astype(space.dtype)

    warm = batch()  # numba's cache loads and the threads start here, not in the timings
    _step_time(vec, warm)
    _step_time(sync, warm)
    times = {"vector_entry_point": [], "sync": []}
    cpu = {"vector_entry_point": [], "sync": []}
    load_before = _load()
    for r in range(repeats):
        actions = batch()
        order = ("vector_entry_point", "sync") if r % 2 == 0 else ("sync", "vector_entry_point")
        rewards = {}
        for mode in order:
            envs = vec if mode == "vector_entry_point" else sync
            elapsed, cpu_s, rewards[mode] = _step_time(envs, actions)
            times[mode].append(elapsed)
            cpu[mode].append(cpu_s)
        if not np.array_equal(rewards["vector_entry_point"], rewards["sync"]):
            raise AssertionError("vector_entry_point and sync rewards differ for the same designs")
    med = {m: float(np.median(t)) for m, t in times.items()}
    return {
        "num_envs": num_envs,
        "repeats": repeats,
        "preset": preset,
        "median_step_s": med,
        "deployments_per_s": {m: num_envs / t for m, t in med.items()},
        "step_times_s": times,
        # CPU seconds per wall second: the cores the step actually got (2 at best here)
        "cores_used": {m: float(np.sum(cpu[m]) / np.sum(times[m])) for m in times},
        "deployments_per_cpu_s": {m: num_envs * len(cpu[m]) / float(np.sum(cpu[m])) for m in cpu},
        "speedup_vector_over_sync": med["sync"] / med["vector_entry_point"],
        "load_average_before": load_before,
        "load_average_after": _load(),
    }


def write_frame(out: Path, preset: str) -> Path:
    from PIL import Image  # noqa: PLC0415 - the render extra

    env = gym.make("TetherNet-v0", preset=preset, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(X_STAR)
    png = io.BytesIO()
    Image.fromarray(env.render()).save(png, format="PNG")
    return write_bytes_atomic(out / "frame_x_star.png", png.getvalue())


def markdown(res: dict, machine: dict) -> str:
    med = res["median_step_s"]
    dps = res["deployments_per_s"]
    lines = [
        "# Vector env throughput: `vector_entry_point` against `sync`",
        "",
        f"`python -m studies.vector_env_speed --num-envs {res['num_envs']} "
        f"--repeats {res['repeats']} --preset {res['preset']}`",
        "",
        f"TetherNet-v0 ({res['preset']}), N = {res['num_envs']} envs, one step = N "
        f"deployments of random designs (SAME_STEP autoreset), median of {res['repeats']} "
        "repeats after a warm-up, both modes in the same run, alternating.",
        "",
        "| vectorization_mode | median s per step | deployments per s | cores used | "
        "deployments per CPU s |",
        "|---|---|---|---|---|",
        *(
            f"| {m} | {med[m]:.3f} | {dps[m]:.1f} | {res['cores_used'][m]:.2f} | "
            f"{res['deployments_per_cpu_s'][m]:.1f} |"
            for m in ("vector_entry_point", "sync")
        ),
        "",
        f"**Speed-up of vector_entry_point over sync: {res['speedup_vector_over_sync']:.2f}x** "
        f"(target >= 1.6x for N = 8 on 2 cores).",
        "",
        f"Machine: {machine['cpus']} CPUs, numba threads {machine['numba_threads']}, "
        f"load average before {res['load_average_before']}, after "
        f"{res['load_average_after']}. Cores used = CPU seconds of this process per wall "
        "second during the steps: the machine is shared, and a load above its CPU count "
        "takes the parallel kernel's second core away, and the ratio with it.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--num-envs", type=positive_int, default=8)
    p.add_argument("--repeats", type=positive_int, default=7)
    p.add_argument("--preset", default="chen2019", choices=tg.PRESETS)
    p.add_argument("--out", default="results/env")
    frame = p.add_mutually_exclusive_group()
    frame.add_argument("--no-frame", action="store_true", help="skip the rendered frame PNG")
    frame.add_argument(
        "--frame-only",
        action="store_true",
        help="write the rendered frame PNG only (no timing: the speed files stay as they are)",
    )
    args = p.parse_args(argv)
    import numba  # noqa: PLC0415

    out = Path(args.out)
    if args.frame_only:
        print(f"wrote {write_frame(out, args.preset)}")
        return 0
    res = measure(args.num_envs, args.repeats, args.preset)
    machine = {
        "cpus": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "python": platform.python_version(),
        "gymnasium": gym.__version__,
        "numba": numba.__version__,
    }
    write_json_atomic(out / "vector_env_speed.json", {**res, "machine": machine})
    write_text_atomic(out / "vector_env_speed.md", markdown(res, machine))
    print(markdown(res, machine))
    if not args.no_frame:
        print(f"wrote {write_frame(out, args.preset)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
