"""Register the TetherNet envs with Gymnasium (``import tethernet_gym`` runs this).

Entry points are strings, so registering imports nothing but Gymnasium's registry: the env
modules (and the simulator's numba kernels, matplotlib for rendering) load on ``gym.make``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: id -> (entry point, vector entry point)
ENVS = {
    "TetherNet-v0": (
        "tethernet_gym.envs.tethernet:TetherNetEnv",
        "tethernet_gym.envs.vector:TetherNetVectorEnv",
    ),
    "TetherNetRandomized-v0": (
        "tethernet_gym.envs.randomized:TetherNetRandomizedEnv",
        "tethernet_gym.envs.vector:TetherNetRandomizedVectorEnv",
    ),
    "TetherNetRobust-v0": (
        "tethernet_gym.envs.robust:TetherNetRobustEnv",
        "tethernet_gym.envs.vector:TetherNetRobustVectorEnv",
    ),
}


def register_envs() -> None:
    """Register every env once (a second call, e.g. after a module reload, is a no-op)."""
    for env_id, (entry_point, vector_entry_point) in ENVS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, vector_entry_point=vector_entry_point)


register_envs()
