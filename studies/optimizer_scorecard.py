"""Where one optimiser stands in every committed benchmark cell: issue 15's bars, read off.

    python -m studies.optimizer_scorecard [--stores results/benchmark ...]
        [--optimizer rbfbs-plus] [--out results/optimizers/scorecard]

A cell is one (store, problem, batch track, budget) of a committed store's tables
(``tables/budget_table.csv`` and ``tables/pairwise_tests.csv``, written by
``tethernet-bench report``). Per cell: the leader by median held-out value, the optimiser's
median, rank and gap to the leader (in the problem's units, positive = behind), the peers it
is significantly better and worse than after Holm's correction over the cell's pairs, the
seeds' detectable difference (80 % power), and for a minimised problem the ratio of its
median to the best (issue 15's "within a factor of 2" on the noiseless functions). Where it
leads but does not separate from every peer, ``seeds_to_separate`` says how many seeds per
optimiser the closest such peer would take: the pair's detectable difference shrinks as
``1 / sqrt(n)`` (``benchmarks.statistics.detectable_difference``), so the observed median gap
``g`` becomes detectable at 80 % power with ``n (delta / g)^2`` seeds. The observed gap is
itself a noisy estimate, so this is an order of magnitude, not a plan. A store
run on a problem configuration other than today's (a preset recalibrated since) is listed
with ``stale`` set: its numbers are the record of another problem. Nothing is rerun; the
tables are the judge. Writes ``scorecard.csv`` and ``scorecard.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pandas as pd

from benchmarks.report import changed_configurations
from tethernet_gym.cli._common import ArgumentParser, output_dir
from tethernet_gym.io import write_text_atomic

COLUMNS = [
    "store",
    "problem",
    "batch_size",
    "budget",
    "quantity",
    "runs",
    "leader",
    "leader_median",
    "median",
    "rank",
    "of",
    "gap",
    "ratio_to_best",
    "leads",
    "better_than",
    "worse_than",
    "not_separated",
    "detectable_difference",
    "closest_peer",
    "seeds_to_separate",
    "stale",
]


def committed_stores(root: Path = Path("results")) -> list[Path]:
    """Every folder under ``root`` that holds a benchmark report's tables."""
    return sorted(p.parent.parent for p in root.glob("*/tables/budget_table.csv"))


def store_with_tables(text: str) -> Path:
    path = Path(text)
    for name in ("budget_table.csv", "pairwise_tests.csv"):
        if not (path / "tables" / name).is_file():
            raise argparse.ArgumentTypeError(
                f"{text!r} has no tables/{name} (run `tethernet-bench report {text}` first)"
            )
    return path


def store_cells(store: Path, optimizer: str) -> list[dict]:
    """One row of ``COLUMNS`` per cell of ``store`` in which ``optimizer`` ran."""
    budget = pd.read_csv(store / "tables" / "budget_table.csv")
    tests = pd.read_csv(store / "tables" / "pairwise_tests.csv")
    config = store / "config.json"
    stale = (
        set(changed_configurations(json.loads(config.read_text()))) if config.exists() else set()
    )
    # stores from before the batch tracks ran each optimiser at its own batch size: track 0
    budget = budget.assign(batch_size=budget.get("batch_size", 0))
    tests = tests.assign(batch_size=tests.get("batch_size", 0))
    rows = []
    for (problem, track, evaluations), cell in budget.groupby(
        ["problem", "batch_size", "budget"], sort=True
    ):
        if optimizer not in set(cell.optimizer):
            continue
        quantity = str(cell["quantity"].iloc[0]) if "quantity" in cell else ""
        larger = "larger is better" in quantity
        ordered = cell.sort_values("median", ascending=not larger)
        mine = cell[cell.optimizer == optimizer].iloc[0]
        lead = ordered.iloc[0]
        pairs = tests[
            (tests.problem == problem)
            & (tests.batch_size == track)
            & (tests.budget == evaluations)
            & ((tests.optimizer_a == optimizer) | (tests.optimizer_b == optimizer))
        ]
        better, worse, level = [], [], []
        closest, seeds = "", float("nan")
        for p in pairs.itertuples():
            other = p.optimizer_b if p.optimizer_a == optimizer else p.optimizer_a
            target = better if p.better == optimizer else worse if p.significant else level
            target.append(other)
            if lead["optimizer"] == optimizer and target is level:
                n = min(p.n_a, p.n_b)
                gap = abs(p.median_a - p.median_b)
                needed = (
                    math.ceil(n * (p.detectable_difference / gap) ** 2)
                    if gap > 0 and math.isfinite(p.detectable_difference)
                    else math.inf
                )
                if math.isnan(seeds) or needed > seeds:  # the first, or a harder pair
                    closest, seeds = other, float(needed)
        ratio = (
            float(mine["median"] / lead["median"])
            if not larger and lead["median"] > 0
            else float("nan")
        )
        rows.append(
            {
                "store": store.as_posix(),
                "problem": problem,
                "batch_size": int(track),
                "budget": int(evaluations),
                "quantity": quantity,
                "runs": int(mine["runs"]),
                "leader": lead["optimizer"],
                "leader_median": float(lead["median"]),
                "median": float(mine["median"]),
                "rank": int(mine["rank"]),
                "of": len(cell),
                "gap": float(abs(lead["median"] - mine["median"])),
                "ratio_to_best": ratio,
                "leads": bool(lead["optimizer"] == optimizer),
                "better_than": ",".join(sorted(better)),
                "worse_than": ",".join(sorted(worse)),
                "not_separated": ",".join(sorted(level)),
                "detectable_difference": float(pairs.detectable_difference.median())
                if len(pairs)
                else float("nan"),
                "closest_peer": closest,
                "seeds_to_separate": seeds,
                "stale": problem in stale,
            }
        )
    return rows


def scorecard(stores: list[Path], optimizer: str) -> pd.DataFrame:
    rows = [row for store in stores for row in store_cells(store, optimizer)]
    return pd.DataFrame(rows, columns=COLUMNS)


def markdown(card: pd.DataFrame, optimizer: str, command: str) -> str:
    lines = [
        f"# {optimizer} in every committed benchmark cell",
        "",
        f"Written by `{command}` from the stores' report tables (held-out medians over the "
        "seeds; Holm-corrected two-sided Mann-Whitney U per pair within a cell, alpha = 0.05). "
        "`gap`: behind the leader, in the problem's units (0 when it leads); `ratio`: its "
        "median over the best, minimised problems only; `stale`: run on a problem "
        "configuration other than today's; `seeds to separate`: where it leads without separating "
        "from every peer, the seeds per optimiser at which the closest peer's observed gap "
        "would be detectable at 80 % power (an order of magnitude).",
        "",
        "| store | problem | q | budget | rank | its median | leader (median) | gap | ratio "
        "| better than (Holm) | worse than (Holm) | detectable | seeds to separate | stale |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in card.itertuples():
        ratio = "" if pd.isna(r.ratio_to_best) else f"{r.ratio_to_best:.2f}"
        separate = (
            "" if pd.isna(r.seeds_to_separate) else f"{r.seeds_to_separate:.0f} ({r.closest_peer})"
        )
        lines.append(
            f"| {r.store} | {r.problem} | {r.batch_size} | {r.budget} | {r.rank} of {r.of} "
            f"| {r.median:.4g} | {r.leader} ({r.leader_median:.4g}) | {r.gap:.3g} | {ratio} "
            f"| {r.better_than or '-'} | {r.worse_than or '-'} "
            f"| {r.detectable_difference:.3g} | {separate} | {'yes' if r.stale else ''} |"
        )
    current = card[~card.stale]
    lines += [
        "",
        f"On today's configurations {optimizer} leads {int(current.leads.sum())} of "
        f"{len(current)} cells and is significantly better than every other optimiser of "
        f"the cell in {int((current.not_separated.eq('') & current.worse_than.eq('')).sum())}.",
    ]
    needed = current[current.leads & current.seeds_to_separate.notna()]
    if len(needed):

        def span(values: pd.Series) -> str:
            return "-".join(f"{v:.0f}" for v in sorted({values.min(), values.max()}))

        lines[-1] += (
            f" Where it leads without that, the closest peer's gap would need "
            f"{span(needed.seeds_to_separate)} seeds per optimiser to be detectable "
            f"(80 % power), against {span(needed.runs)} run."
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--stores",
        nargs="+",
        type=store_with_tables,
        default=None,
        help="benchmark stores with report tables (default: every results/*/tables)",
    )
    ap.add_argument("--optimizer", default="rbfbs-plus")
    ap.add_argument("--out", type=output_dir, default=Path("results/optimizers/scorecard"))
    args = ap.parse_args(argv)
    stores = args.stores or committed_stores()
    card = scorecard(stores, args.optimizer)
    if card.empty:
        ap.error(f"--optimizer: {args.optimizer!r} ran in none of the stores {stores}")
    command = (
        "python -m studies.optimizer_scorecard "
        + " ".join(argv if argv is not None else sys.argv[1:])
    ).strip()
    write_text_atomic(args.out / "scorecard.csv", card.to_csv(index=False))
    text = markdown(card, args.optimizer, command)
    write_text_atomic(args.out / "scorecard.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
