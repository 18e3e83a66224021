"""``python -m benchmarks`` is ``tethernet-bench``."""

from benchmarks.cli import main

if __name__ == "__main__":  # spawned worker processes import this module: do not run there
    raise SystemExit(main())
