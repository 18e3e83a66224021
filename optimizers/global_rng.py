"""Private streams for libraries that draw from *global* random number generators.

pycma samples from ``np.random``; stable-baselines3 seeds and draws from ``np.random``,
``random`` and torch's default generator. Two such optimisers in one process, or an objective
that uses a global RNG, would perturb each other's streams and break "same seed, same history".
``PrivateGlobalRNG`` keeps one optimiser's global states apart: inside ``with rngs:`` the
globals hold that optimiser's states; on exit its states are saved and the caller's restored.
"""

from __future__ import annotations

import random
from typing import Any

import numpy as np


class PrivateGlobalRNG:
    """Swap in private states of numpy's global RNG, ``random`` and (optionally) torch.

    Parameters
    ----------
    seed : int
        Seeds the private streams.
    torch : bool, default False
        Also keep torch's default CPU generator private (imports torch).
    """

    def __init__(self, seed: int, torch: bool = False) -> None:
        self._torch = None
        if torch:
            import torch as _torch

            self._torch = _torch
        outer = self._get()
        np.random.seed(seed % 2**32)  # noqa: NPY002 - the legacy global RNG is the point here
        random.seed(seed)
        if self._torch is not None:
            self._torch.manual_seed(seed)
        self._state = self._get()
        self._set(outer)

    def _get(self) -> tuple[Any, ...]:
        states: tuple[Any, ...] = (np.random.get_state(), random.getstate())  # noqa: NPY002
        if self._torch is not None:
            states += (self._torch.get_rng_state(),)
        return states

    def _set(self, states: tuple[Any, ...]) -> None:
        np.random.set_state(states[0])  # noqa: NPY002
        random.setstate(states[1])
        if self._torch is not None and len(states) > 2:
            self._torch.set_rng_state(states[2])

    def __enter__(self) -> PrivateGlobalRNG:
        self._outer = self._get()
        self._set(self._state)
        return self

    def __exit__(self, *exc: Any) -> None:
        self._state = self._get()
        self._set(self._outer)
