"""Growing a benchmark: a new request on an existing directory extends what is stored.

A benchmark directory holds the grid problems x optimisers x batch tracks x seeds, every run
to the largest budget. A request on a directory that already holds one is merged with it:
problems, optimisers, batch tracks and plugins are united, the seeds are the larger count,
budgets are united (the runs already record a recommendation after every round, so a new
budget within the stored runs' length is scored from them without running anything), and the
runs of the merged grid that are not yet finished run; nothing finished runs again. What
cannot be merged is refused with the reason (``StoreError``), the directory unchanged:

- another ``master_seed`` or held-out set (every stored seed or score would differ);
- a budget above the stored runs' length (they would have to be longer runs; an optimiser
  that plans its budget, ``lhs``, would not be the same run);
- a stored problem whose configuration changed (a recalibrated preset is another problem);
- a stored optimiser with other options.
"""

from __future__ import annotations

from typing import Any

from benchmarks.config import BenchmarkConfig
from benchmarks.journal import StoreError


def _union(a: tuple[Any, ...], b: tuple[Any, ...]) -> tuple[Any, ...]:
    return tuple(dict.fromkeys((*a, *b)))


def merge(stored: dict[str, Any], requested: BenchmarkConfig, out: Any) -> BenchmarkConfig:
    """The configuration of directory ``out`` (``stored``: its config.json payload) grown by
    ``requested``; ``StoreError`` with the reason when they cannot be merged."""
    old = BenchmarkConfig.from_payload(stored)

    def refuse(reason: str) -> StoreError:
        return StoreError(
            f"out: {out} cannot be extended by this request: {reason}; nothing "
            "was changed; choose another --out"
        )

    if "heldout" not in stored:
        raise refuse(
            "it was written by the first store format, whose runs have no held-out scores "
            "or batch tracks"
        )
    if old.master_seed != requested.master_seed:
        raise refuse(
            f"master_seed: stored {old.master_seed}, requested "
            f"{requested.master_seed} (every run's seed derives from it)"
        )
    if (old.heldout_k, old.heldout_seed) != (requested.heldout_k, requested.heldout_seed):
        raise refuse(
            f"held-out set: stored K = {old.heldout_k} from seed {old.heldout_seed}, "
            f"requested K = {requested.heldout_k} from seed {requested.heldout_seed}"
        )
    if requested.max_budget > old.max_budget:
        raise refuse(
            f"budgets: the stored runs end at {old.max_budget} evaluations; a budget "
            f"of {requested.max_budget} needs longer runs"
        )
    changed = changed_problems(
        stored.get("problem_configurations") or {},
        requested.payload()["problem_configurations"],
    )
    if changed:
        raise refuse(
            f"the configuration of {', '.join(changed)} changed since its runs were "
            "made (e.g. a recalibrated preset)"
        )
    for name in set(old.optimizers) & set(requested.optimizers):
        if dict(old.options.get(name, {})) != dict(requested.options.get(name, {})):
            raise refuse(
                f"options of {name}: stored {dict(old.options.get(name, {}))}, "
                f"requested {dict(requested.options.get(name, {}))}"
            )
    options = {
        **{k: dict(v) for k, v in old.options.items()},
        **{k: dict(v) for k, v in requested.options.items()},
    }
    return BenchmarkConfig(
        problems=_union(old.problems, requested.problems),
        optimizers=_union(old.optimizers, requested.optimizers),
        budgets=tuple(sorted(set(old.budgets) | set(requested.budgets))),
        seeds=max(old.seeds, requested.seeds),
        master_seed=old.master_seed,
        batch_sizes=tuple(sorted(set(old.batch_sizes) | set(requested.batch_sizes))),
        options=options,
        heldout_k=old.heldout_k,
        heldout_seed=old.heldout_seed,
        plugins=_union(old.plugins, requested.plugins),
    )


def changed_problems(stored: dict[str, Any], current: dict[str, Any]) -> list[str]:
    """The problems in both maps whose configuration (``config.json``'s
    ``problem_configurations``) differs: their stored runs are not runs of today's problem."""
    return sorted(
        p for p in set(stored) & set(current) if _canonical(stored[p]) != _canonical(current[p])
    )


def _canonical(value: Any) -> str:
    import json

    return json.dumps(value, sort_keys=True, default=str)
