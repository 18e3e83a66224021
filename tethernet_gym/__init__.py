"""tethernet-gym: a space tethered-net with energy dissipation bands, as a fast simulator, a
Gymnasium environment and a benchmark for expensive black-box optimisation.

    >>> import tethernet_gym as tg
    >>> run = tg.simulate([0, 0, 0, 0, 0])  # the uncontrolled chen2019 net
    >>> run.metrics["de"]  # effective working distance (m)  # doctest: +SKIP
"""

# first: the kernels' cache stamp must be in place before any kernel is decorated
from tethernet_gym import kernel_cache as _kernel_cache  # noqa: F401, I001
from tethernet_gym.config import ConfigError, NetConfig
from tethernet_gym.envs import registration as _registration  # noqa: F401 - registers the envs
from tethernet_gym.errors import DesignError
from tethernet_gym.presets import PRESETS, design_bounds, get_preset
from tethernet_gym.simulation import (
    Deployment,
    simulate,
    simulate_batch,
    simulate_launches,
    stable_time_step,
)

__version__ = "0.1.0"

__all__ = [
    "PRESETS",
    "ConfigError",
    "Deployment",
    "DesignError",
    "NetConfig",
    "design_bounds",
    "get_preset",
    "simulate",
    "simulate_batch",
    "simulate_launches",
    "stable_time_step",
]
