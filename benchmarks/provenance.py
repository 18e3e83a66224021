"""What made a benchmark's numbers: the package version, a hash of the code behind them and
the machine's vectorised math."""

from __future__ import annotations

import hashlib
import os
import platform
import re
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[1]
#: The benchmark modules whose code determines evaluations and scores.
_BENCH_FILES = (
    "functions.py",
    "problems.py",
    "tethernet_problems.py",
    "execute.py",
    "heldout.py",
    "config.py",
)


def package_version() -> str:
    """The tethernet-gym version, without importing the simulator (and numba)."""
    try:
        from importlib.metadata import version

        return version("tethernet-gym")
    except Exception:  # noqa: BLE001 - not installed: read it from the source tree
        text = (_ROOT / "tethernet_gym" / "__init__.py").read_text()
        match = re.search(r"__version__\s*=\s*[\"']([^\"']+)", text)
        return match.group(1) if match else "unknown"


_CODE_HASH: str | None = None


def code_hash() -> str:
    """A short hash of the source that determines evaluations (simulator, optimisers, test
    functions, problems, the run and its scoring): stored with every run, so that runs made by
    different code are visible (``tethernet-bench report`` warns) even where the
    configuration is the same."""
    global _CODE_HASH
    if _CODE_HASH is None:
        digest = hashlib.sha256()
        files = sorted(
            [
                *(_ROOT / "tethernet_gym").rglob("*.py"),
                *(_ROOT / "optimizers").rglob("*.py"),
                *(_ROOT / "benchmarks" / n for n in _BENCH_FILES),
            ]
        )
        for path in files:
            digest.update(path.relative_to(_ROOT).as_posix().encode())
            digest.update(path.read_bytes())
        _CODE_HASH = digest.hexdigest()[:12]
    return _CODE_HASH


def machine_numerics() -> dict[str, str]:
    """What decides the last bits of the optimisers' arithmetic on this machine.

    numpy picks its vectorised exp, log, ... by the CPU's instruction set at import
    (``numpy_simd``: the dispatch targets in use; ``NPY_DISABLE_CPU_FEATURES`` turns some off), and
    they round differently in the last bit: on the chaotic TetherNet objective two machines
    then give the same seed different runs (``studies.ask_replay`` finds where).
    """
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__ as targets
        from numpy._core._multiarray_umath import __cpu_features__ as features

        simd = " ".join(k for k in targets if features.get(k)) or "baseline only"
    except ImportError:  # a numpy without these private tables: say so rather than guess
        simd = "unknown"
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numpy as np

    return {
        "cpu": cpu,
        "numpy": np.__version__,
        "numpy_simd": simd,
        "NPY_DISABLE_CPU_FEATURES": os.environ.get("NPY_DISABLE_CPU_FEATURES", ""),
    }
