"""What a benchmark runs: its checked configuration, the runs it consists of and their seeds.

Seeds. The optimiser seed of a run is drawn from ``numpy.random.SeedSequence(master_seed,
spawn_key=(h(problem), h(optimizer), seed_index))`` with ``h`` a fixed hash of the name, so it
depends on nothing but those four values: not on the other problems or optimisers asked for,
the batch track, the number of workers, or the order the runs finish in. The batch tracks of
one seed share the optimiser seed (common random numbers across tracks).

Batch tracks. ``batch_sizes`` lists the points per ask every optimiser is run at (each track
one full set of runs, results keyed by ``batch_size``); 0 means each optimiser's own default
(the first format's only track).
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping
from typing import Any

import numpy as np

from benchmarks import plugins
from benchmarks import problems as problem_registry
from benchmarks.problems import ProblemSpec
from benchmarks.store import safe_name

#: Held-out scenarios per score (K) and the seed they are drawn from, unless configured.
HELDOUT_K = 32


def parse_optimizers(value: str | list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """Optimiser names (comma-separated or a sequence), checked against
    ``optimizers.available()``; ``ValueError`` for none, an unknown name or a repeat."""
    import optimizers

    items = value.split(",") if isinstance(value, str) else list(value)
    names = [str(item).strip() for item in items if str(item).strip()]
    if not names:
        raise ValueError(f"optimizers: expected at least one optimizer name, got {value!r}")
    plugins.load_entry_points()
    known = optimizers.available()
    for name in names:
        if name not in known:
            raise ValueError(
                f"optimizers: unknown optimizer {name!r}; available: "
                f"{', '.join(known)} (a plugin's optimizer needs --plugin MODULE)"
            )
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"optimizers: {', '.join(repeated)} given more than once")
    return tuple(names)


def parse_int_list(value: Any, field: str, *, minimum: int, example: str) -> tuple[int, ...]:
    """Strictly increasing integers >= ``minimum`` (comma-separated or a sequence)."""
    items = value.split(",") if isinstance(value, str) else list(value)
    items = [item.strip() if isinstance(item, str) else item for item in items]
    items = [item for item in items if item != ""]
    if not items:
        raise ValueError(f"{field}: expected a list of integers such as {example}, got {value!r}")
    numbers = []
    for item in items:
        try:
            number = int(item)
            if isinstance(item, bool) or float(item) != number:
                raise ValueError
        except (TypeError, ValueError, OverflowError):
            raise ValueError(f"{field}: {item!r} is not an integer") from None
        if number < minimum:
            raise ValueError(f"{field}: {number} is not {'positive' if minimum == 1 else '>= 0'}")
        numbers.append(number)
    for a, b in zip(numbers, numbers[1:], strict=False):
        if b <= a:
            raise ValueError(
                f"{field}: must be strictly increasing, got {a} before {b} "
                f"(in {','.join(map(str, numbers))})"
            )
    return tuple(numbers)


def parse_budgets(value: Any) -> tuple[int, ...]:
    """Budgets: positive integers in increasing order."""
    return parse_int_list(value, "budgets", minimum=1, example="50,100,200")


def positive_int(value: Any, field: str, minimum: int = 1) -> int:
    if isinstance(value, bool):
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}")
    try:
        number = int(value)
        if float(value) != number:
            raise ValueError
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}") from None
    if number < minimum:
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {number}")
    return number


def _name_hash(name: str) -> int:
    return int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")


def derive_seed(master_seed: int, problem: str, optimizer: str, seed_index: int) -> int:
    """The optimiser seed of run (problem, optimizer, seed_index) under ``master_seed``."""
    sequence = np.random.SeedSequence(
        int(master_seed), spawn_key=(_name_hash(problem), _name_hash(optimizer), int(seed_index))
    )
    return int(sequence.generate_state(1, dtype=np.uint32)[0])


def run_id(problem: str, optimizer: str, seed_index: int, batch_size: int = 0) -> str:
    track = f"__q{int(batch_size)}" if batch_size else ""
    return f"{safe_name(problem)}__{safe_name(optimizer)}{track}__seed{int(seed_index):03d}"


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: ``optimizer`` on ``problem`` for ``budget`` evaluations with ``optimizer_seed``
    at ``batch_size`` points per ask (0: the optimiser's default), scored at ``budgets`` on
    the held-out set (``heldout_k`` scenarios from ``heldout_seed``); ``plugins`` are imported
    first wherever it runs."""

    run_id: str
    problem: ProblemSpec
    optimizer: str
    seed: int
    optimizer_seed: int
    budget: int
    batch_size: int
    options: Mapping[str, Any]
    budgets: tuple[int, ...] = ()
    heldout_k: int = HELDOUT_K
    heldout_seed: int = 0
    plugins: tuple[str, ...] = ()
    fingerprint: str = ""


@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    """What a benchmark runs. Build it with ``BenchmarkConfig.create`` (which checks it).

    ``options`` maps an optimiser name to constructor options (``{"rbfbs": {"n0": 20}}``);
    ``plugins`` are modules imported in the runner and in every worker.
    """

    problems: tuple[str, ...]
    optimizers: tuple[str, ...]
    budgets: tuple[int, ...]
    seeds: int
    master_seed: int = 0
    batch_sizes: tuple[int, ...] = (0,)
    options: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    heldout_k: int = HELDOUT_K
    heldout_seed: int = 0
    plugins: tuple[str, ...] = ()

    @classmethod
    def create(
        cls,
        problems: Any,
        optimizers: Any,
        budgets: Any,
        seeds: Any,
        master_seed: Any = 0,
        batch_size: Any = None,
        batch_sizes: Any = None,
        options: Mapping[str, Mapping[str, Any]] | None = None,
        heldout_k: Any = HELDOUT_K,
        plugins: Any = (),
        check: bool = True,
    ) -> BenchmarkConfig:
        """A checked configuration; ``ValueError`` naming the field for any bad value.

        With ``check`` every optimiser is also built once for every problem and track at the
        largest budget, which catches unknown options and budgets below an initial design.
        """
        from benchmarks.tethernet_problems import HELDOUT_SEED

        modules = plugin_list(plugins)
        names = problem_registry.parse_problems(problems)
        opt_names = parse_optimizers(optimizers)
        budget_list = parse_budgets(budgets)
        n_seeds = positive_int(seeds, "seeds")
        master = positive_int(master_seed, "master_seed", minimum=0)
        if batch_size is not None and batch_sizes is not None:
            raise ValueError("batch_sizes: give --batch-size or --batch-sizes, not both")
        if batch_sizes is not None:
            tracks = parse_int_list(batch_sizes, "batch_sizes", minimum=0, example="1,4")
        else:
            tracks = (0,) if batch_size is None else (positive_int(batch_size, "batch_size"),)
        opts = {str(k): dict(v) for k, v in (options or {}).items()}
        for name in opts:
            if name not in opt_names:
                raise ValueError(
                    f"options: options given for {name!r}, which is not among the "
                    f"optimizers ({', '.join(opt_names)})"
                )
        k = positive_int(heldout_k, "heldout_k")
        config = cls(
            names, opt_names, budget_list, n_seeds, master, tracks, opts, k, HELDOUT_SEED, modules
        )
        if check:
            config.check_optimizers()
        return config

    @property
    def max_budget(self) -> int:
        return self.budgets[-1]

    @property
    def batch_size(self) -> int | None:
        """The one track's batch size (None for the default track); the first format's field."""
        return self.batch_sizes[0] or None if len(self.batch_sizes) == 1 else None

    def check_optimizers(self) -> None:
        import optimizers

        seen: set[tuple[str, int, tuple[Any, ...]]] = set()
        for problem in self.problems:
            bounds = tuple(map(tuple, problem_registry.describe(problem).configuration["bounds"]))
            for name in self.optimizers:
                for q in self.batch_sizes:
                    key = (name, q, bounds)
                    if key in seen:
                        continue
                    seen.add(key)
                    try:
                        optimizers.get(
                            name,
                            bounds=bounds,
                            seed=0,
                            batch_size=q or None,
                            budget=self.max_budget,
                            **self.options.get(name, {}),
                        )
                    except ValueError as exc:
                        raise ValueError(f"{exc} (optimizer {name} on {problem})") from None

    def payload(self) -> dict[str, Any]:
        """Everything that determines the runs' evaluations: the fingerprint's input."""
        return {
            "problems": list(self.problems),
            "optimizers": list(self.optimizers),
            "budgets": list(self.budgets),
            "seeds": self.seeds,
            "master_seed": self.master_seed,
            "batch_sizes": list(self.batch_sizes),
            "options": {k: dict(v) for k, v in sorted(self.options.items())},
            "heldout": {"k": self.heldout_k, "seed": self.heldout_seed},
            "plugins": list(self.plugins),
            "problem_configurations": {
                p: dict(problem_registry.describe(p).configuration) for p in self.problems
            },
        }

    @classmethod
    def from_payload(cls, payload: Mapping[str, Any]) -> BenchmarkConfig:
        """The configuration a ``config.json`` payload describes (not checked again)."""
        tracks = payload.get("batch_sizes")
        if tracks is None:  # the first format
            tracks = [payload.get("batch_size") or 0]
        heldout = payload.get("heldout") or {}
        return cls(
            tuple(payload["problems"]),
            tuple(payload["optimizers"]),
            tuple(int(b) for b in payload["budgets"]),
            int(payload["seeds"]),
            int(payload.get("master_seed", 0)),
            tuple(int(q) for q in tracks),
            {k: dict(v) for k, v in (payload.get("options") or {}).items()},
            int(heldout.get("k", HELDOUT_K)),
            int(heldout.get("seed", 0)),
            tuple(payload.get("plugins") or ()),
        )

    def runs(self, fingerprint: str = "") -> list[RunSpec]:
        return [
            RunSpec(
                run_id(p, o, s, q),
                problem_registry.describe(p),
                o,
                s,
                derive_seed(self.master_seed, p, o, s),
                self.max_budget,
                q,
                dict(self.options.get(o, {})),
                self.budgets,
                self.heldout_k,
                self.heldout_seed,
                self.plugins,
                fingerprint,
            )
            for p in self.problems
            for o in self.optimizers
            for q in self.batch_sizes
            for s in range(self.seeds)
        ]


def plugin_list(value: Any) -> tuple[str, ...]:
    """Plugin module names, each imported now (``ValueError`` naming one that fails)."""
    items = [value] if isinstance(value, str) else list(value or ())
    names = tuple(dict.fromkeys(str(v).strip() for v in items if str(v).strip()))
    plugins.load(names)
    return names
