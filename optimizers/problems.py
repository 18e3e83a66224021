"""What is minimised: a ``Problem`` (bounds plus a vectorised objective) and adapters to it.

pymoo keeps the problem (what is evaluated) apart from the algorithm (how); so do we. Nothing
here knows the net: the TetherNet adapter, ``tethernet_problem``, is in ``tethernet_gym.problem``.
``minimize`` accepts a ``Problem`` in place of ``(fun, bounds)``. Adapters:

- ``from_pymoo(problem)``: a single-objective, unconstrained pymoo ``Problem``.
- ``env_problem(env)``: any one-step Gymnasium environment (``TetherNet-v0``: one ``step``
  per episode, ``terminated=True``), value = ``info["objective"]`` if present, else -reward.
- ``ProblemEnv(problem)``: the other way round, a problem as a one-step Gymnasium environment
  (what PPO trains on).

Every objective here is a module-level callable, so problems pickle and run in process pools
and on Dask workers.
"""

from __future__ import annotations

import dataclasses
import pickle
from collections.abc import Callable
from typing import Any

import numpy as np

from optimizers.base import check_bounds


@dataclasses.dataclass(frozen=True, eq=False)
class Problem:
    """A box-bounded minimisation problem: ``fun`` maps an ``(n, d)`` array to ``n`` values.

    Parameters
    ----------
    fun : callable
        Vectorised objective, ``fun(X) -> array of shape (n,)``; NaN/inf mark a failure.
    bounds : (lower, upper)
        Finite arrays of length d, lower < upper.
    name : str
        A label carried into results (``NAME-dD`` for the test functions).
    """

    fun: Callable[[np.ndarray], Any]
    bounds: tuple[np.ndarray, np.ndarray]
    name: str = "problem"

    def __post_init__(self) -> None:
        if not callable(self.fun):
            raise ValueError(f"fun: expected a callable, got {self.fun!r}")
        object.__setattr__(self, "bounds", check_bounds(self.bounds))

    @property
    def lower(self) -> np.ndarray:
        return self.bounds[0]

    @property
    def upper(self) -> np.ndarray:
        return self.bounds[1]

    @property
    def dim(self) -> int:
        return int(self.bounds[0].size)

    def __call__(self, X: Any) -> np.ndarray:
        """Evaluate ``X`` (n, d) or a single point (d,); returns an array of n values."""
        X = np.array(X, dtype=float, ndmin=2)
        return np.asarray(self.fun(X), dtype=float).reshape(-1)


# -- pymoo -------------------------------------------------------------------------------------
class _PymooObjective:
    def __init__(self, problem: Any) -> None:
        self.problem = problem

    def __call__(self, X: np.ndarray) -> np.ndarray:
        out = self.problem.evaluate(np.asarray(X, dtype=float), return_as_dictionary=True)
        return np.asarray(out["F"], dtype=float).reshape(len(X))


def from_pymoo(problem: Any, name: str | None = None) -> Problem:
    """A ``Problem`` from a single-objective, unconstrained pymoo ``Problem`` (vectorised)."""
    if getattr(problem, "n_obj", 1) != 1:
        raise ValueError(
            f"problem: expected a single-objective pymoo problem, got n_obj={problem.n_obj}"
        )
    n_constr = getattr(problem, "n_ieq_constr", 0) + getattr(problem, "n_eq_constr", 0)
    if n_constr:
        raise ValueError(
            f"problem: constrained pymoo problems are not supported ({n_constr} constraints)"
        )
    if problem.xl is None or problem.xu is None:
        raise ValueError("problem: the pymoo problem has no bounds (xl, xu)")
    lower = np.broadcast_to(np.asarray(problem.xl, dtype=float), (problem.n_var,))
    upper = np.broadcast_to(np.asarray(problem.xu, dtype=float), (problem.n_var,))
    return Problem(
        _PymooObjective(problem),
        (lower, upper),
        name=name or f"{type(problem).__name__.lower()}-{problem.n_var}d",
    )


# -- Gymnasium -------------------------------------------------------------------------------------
_ENV_CACHE: dict[Any, Any] = {}


class OneStepEnvObjective:
    """Evaluate designs on a one-step Gymnasium env: ``reset()``, one ``step(x)``, per design.

    ``env`` is an env id for ``gymnasium.make`` (with ``make_kwargs``) or a picklable
    zero-argument factory. The env is made once per process and kept (``_ENV_CACHE``), so a
    process pool does not rebuild it for every point. The value of a design is
    ``info["objective"]`` when the env provides it (``TetherNet-v0``: -de), else ``-reward``.
    The design is passed in the action space's dtype: a float32 env evaluates the float32
    rounding of the design recorded (``tethernet_gym.problem`` evaluates float64 designs exactly),
    unless ``exact_actions`` passes the float64 design itself, for envs that simulate the value
    they are given (the TetherNet envs).
    """

    def __init__(
        self,
        env: str | Callable[[], Any],
        make_kwargs: dict[str, Any] | None = None,
        reset_seed: int | None = None,
        exact_actions: bool = False,
    ) -> None:
        self.env = env
        self.make_kwargs = dict(make_kwargs or {})
        self.reset_seed = reset_seed
        self.exact_actions = bool(exact_actions)

    def _key(self) -> Any:
        # By value, not identity: every task a process pool runs unpickles a fresh copy.
        try:
            return pickle.dumps((self.env, sorted(self.make_kwargs.items())))
        except Exception:  # noqa: BLE001 - an unpicklable factory: one env per object
            return id(self)

    def make(self) -> Any:
        key = self._key()
        if key not in _ENV_CACHE:
            if isinstance(self.env, str):
                import gymnasium

                _ENV_CACHE[key] = gymnasium.make(self.env, **self.make_kwargs)
            else:
                _ENV_CACHE[key] = self.env(**self.make_kwargs)
        return _ENV_CACHE[key]

    def __call__(self, X: np.ndarray) -> np.ndarray:
        env = self.make()
        out = np.empty(len(X))
        for i, x in enumerate(np.asarray(X, dtype=float)):
            env.reset(seed=self.reset_seed)
            action = x if self.exact_actions else np.asarray(x, dtype=env.action_space.dtype)
            _, reward, terminated, truncated, info = env.step(action)
            if not (terminated or truncated):
                raise RuntimeError(
                    "env: expected a one-step environment (terminated=True after the first step)"
                )
            out[i] = float(info["objective"]) if "objective" in info else -float(reward)
        return out


def env_problem(
    env: str | Callable[[], Any],
    name: str | None = None,
    reset_seed: int | None = None,
    exact_actions: bool = False,
    **make_kwargs: Any,
) -> Problem:
    """A ``Problem`` from a one-step Gymnasium env (an id such as ``"TetherNet-v0"``, or a
    factory); bounds = the env's ``Box`` action space, value = ``info["objective"]`` or -reward.
    ``exact_actions``: see ``OneStepEnvObjective``.
    """
    objective = OneStepEnvObjective(env, make_kwargs, reset_seed, exact_actions)
    space = objective.make().action_space
    if not hasattr(space, "low") or not hasattr(space, "high"):
        raise ValueError(f"env: expected a Box action space, got {space!r}")
    bounds = (
        np.asarray(space.low, dtype=float).reshape(-1),
        np.asarray(space.high, dtype=float).reshape(-1),
    )
    label = name or (env if isinstance(env, str) else getattr(env, "__name__", "env"))
    return Problem(objective, bounds, name=str(label))


def _gym_env_base() -> type:
    import gymnasium

    return gymnasium.Env


class ProblemEnv(_gym_env_base()):  # type: ignore[misc]
    """A ``Problem`` as a one-step Gymnasium env, the contract of ``TetherNet-v0``.

    Observation: a constant ``[0.0]`` (the design problem has no state). Action: a design, in
    the problem's units, ``Box(lower, upper)``. ``step`` evaluates it and ends the episode
    (``terminated=True``); reward = -objective, ``info["objective"]`` = the objective.
    """

    metadata = {"render_modes": []}

    def __init__(self, problem: Problem) -> None:
        import gymnasium

        self.problem = problem
        # float64, so that the env's bounds are the problem's exactly
        self.action_space = gymnasium.spaces.Box(
            low=problem.lower.copy(), high=problem.upper.copy(), dtype=np.float64
        )
        self.observation_space = gymnasium.spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: Any):
        x = np.clip(
            np.asarray(action, dtype=float).reshape(-1), self.problem.lower, self.problem.upper
        )
        value = float(self.problem(x[None, :])[0])
        reward = -value if np.isfinite(value) else float("nan")
        return np.zeros(1, dtype=np.float32), reward, True, False, {"objective": value}
