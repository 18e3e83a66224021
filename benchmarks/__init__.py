"""Benchmark problems, the benchmark runner, its evaluation store and its analysis."""
