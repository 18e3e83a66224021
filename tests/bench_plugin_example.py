"""A complete tethernet-bench plugin (the one docs/benchmarks.md shows): two optimisers and a
problem, registered on import. ``tethernet-bench run --plugin bench_plugin_example`` imports it
in the runner and in every worker."""

import numpy as np

import benchmarks
import optimizers
from optimizers import AskTellOptimizer, Problem


class Explorer(AskTellOptimizer):
    """Uniform random points over the whole box; recommends the best point seen."""

    name = "example-explorer"

    def _ask(self):
        return self.from_unit(self.rng.random((self.batch_size, self.dim)))


class Local(AskTellOptimizer):
    """Uniform random points in the central tenth of the box only (it knows where the optimum
    of a centred test function is); recommends the best point seen."""

    name = "example-local"

    def _ask(self):
        return self.from_unit(0.45 + 0.1 * self.rng.random((self.batch_size, self.dim)))


def shifted_sphere(X):
    return np.sum((np.asarray(X) - 0.5) ** 2, axis=1)


def make_shifted_sphere():
    """sum (x - 0.5)^2 on [-2, 2]^3, optimum 0 at 0.5."""
    problem = Problem(
        shifted_sphere, (np.full(3, -2.0), np.full(3, 2.0)), name="example-shifted-sphere"
    )
    object.__setattr__(problem, "f_opt", 0.0)
    return problem


optimizers.register("example-explorer", Explorer)
optimizers.register("example-local", Local)
benchmarks.register_problem("example-shifted-sphere", make_shifted_sphere)
