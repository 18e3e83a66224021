"""Benchmark problems, the benchmark runner, its evaluation store and its analysis.

``benchmarks.register_problem(name, factory)`` adds a problem (``factory()`` returns an
``optimizers.Problem``); see docs/benchmarks.md for plugins.
"""

from benchmarks.problems import ProblemSpec, register_problem

__all__ = ["ProblemSpec", "register_problem"]
