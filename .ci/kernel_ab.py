"""Two checkouts of the simulator timed against each other in one run: speed and compile time.

    python .ci/kernel_ab.py --base DIR --new DIR [--rounds 5] [--out results/kernel_ab.json]

A change to the kernels must not make them slower, and this machine is shared: a wall time
measured now and one measured an hour ago compare the load, not the code. So both checkouts
(two git worktrees, e.g. ``git worktree add /tmp/base main``) run alternately in fresh
processes, ``--rounds`` times, each process warming up first (numba cache loaded, one call),
and the result is the ratio new / base of the medians over the rounds of each process's
fastest of ``--repeats`` calls, timed in CPU seconds (``time.thread_time``: the deployment
runs on the calling thread; ``process_time`` for the batch, whose runs use every core), which
a shared machine moves less than wall seconds, per case:

- ``chen2019`` at x = 0 and at x* (one deployment each);
- ``chen2019-stiff`` at x* with the outer step 1e-4 s (its stiff lines sub-cycled);
- ``simulate_batch`` of 8 designs (the parallel kernel).

``--compile`` also times, per checkout, a fresh process's first ``simulate`` and first
``simulate_batch`` with an empty numba cache (``NUMBA_CACHE_DIR`` a new folder): the time a
clean clone spends compiling, as CPU seconds (less moved by the load than wall seconds) and
wall seconds. The load average is recorded beside the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

# run from the checkout as a file (python .ci/NAME.py): the checkout's packages come first
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tethernet_gym.io import write_json_atomic  # noqa: E402

TIMING = """
import json, time
import numpy as np
import tethernet_gym as tg
from studies.paper_values import X_STAR
cases = {
    "chen2019 x=0": lambda: tg.simulate(np.zeros(5), "chen2019"),
    "chen2019 x*": lambda: tg.simulate(X_STAR, "chen2019"),
    "stiff sub-cycled x*": lambda: tg.simulate(X_STAR, "chen2019-stiff", dt=1e-4),
    "batch of 8": lambda: tg.simulate_batch(
        np.random.default_rng(0).uniform(0, 10, (8, 5)), "chen2019"
    ),
}
out = {}
for name, fn in cases.items():
    if name not in {CASES}:
        continue
    fn()  # warm-up
    clock = time.process_time if name.startswith("batch") else time.thread_time
    best = []
    for _ in range({REPEATS}):
        tic = clock()
        fn()
        best.append(clock() - tic)
    out[name] = min(best)
print(json.dumps(out))
"""

COMPILE = """
import json, resource, time
t0 = time.perf_counter()
import numpy as np
import tethernet_gym as tg
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
c0, t1 = cpu(), time.perf_counter()
tg.simulate(np.zeros(5), "chen2019", t_max=0.01)
c1, t2 = cpu(), time.perf_counter()
tg.simulate_batch(np.zeros((2, 5)), "chen2019", t_max=0.01)
c2, t3 = cpu(), time.perf_counter()
print(json.dumps({"simulate_cpu_s": c1 - c0, "simulate_wall_s": t2 - t1,
                  "batch_cpu_s": c2 - c1, "batch_wall_s": t3 - t2}))
"""


def _run(tree: Path, code: str, extra_env: dict | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), **(extra_env or {})}
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=tree, env=env, capture_output=True, text=True
    )
    if res.returncode:
        raise RuntimeError(f"{tree}: {res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", type=Path, required=True, help="checkout to compare against")
    ap.add_argument("--new", type=Path, required=True, help="checkout under test")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3, help="timed calls per process")
    ap.add_argument("--cases", default="", help="comma-separated subset of the cases")
    ap.add_argument("--compile", action="store_true", help="also time a cold numba cache")
    ap.add_argument("--out", type=Path, default=None, help="write the numbers as JSON here")
    args = ap.parse_args(argv)
    sides = {"base": args.base.resolve(), "new": args.new.resolve()}
    load0 = os.getloadavg()
    wanted = [c for c in args.cases.split(",") if c] or [
        "chen2019 x=0",
        "chen2019 x*",
        "stiff sub-cycled x*",
        "batch of 8",
    ]
    code = TIMING.replace("{CASES}", repr(set(wanted))).replace("{REPEATS}", str(args.repeats))
    times: dict[str, dict[str, list[float]]] = {s: {} for s in sides}
    for k in range(args.rounds):
        order = list(sides) if k % 2 == 0 else list(sides)[::-1]
        for side in order:
            for case, t in _run(sides[side], code).items():
                times[side].setdefault(case, []).append(t)
    result: dict = {"rounds": args.rounds, "cases": {}}
    for case in times["base"]:
        b, n = np.median(times["base"][case]), np.median(times["new"][case])
        result["cases"][case] = {
            "base_median_s": float(b),
            "new_median_s": float(n),
            "ratio_new_over_base": float(n / b),
        }
        print(f"{case:22s} base {b:.3f} s  new {n:.3f} s  new/base {n / b:.3f}")
    if args.compile:
        result["compile"] = {}
        for side, tree in sides.items():
            with tempfile.TemporaryDirectory() as cache:
                c = _run(tree, COMPILE, {"NUMBA_CACHE_DIR": cache})
            result["compile"][side] = c
            print(f"compile {side}: " + ", ".join(f"{k} {v:.1f}" for k, v in c.items()))
    result["load_average_before_after"] = [load0, os.getloadavg()]
    print(f"load average before {load0[0]:.1f}, after {os.getloadavg()[0]:.1f}")
    if args.out is not None:
        write_json_atomic(args.out, result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
