"""Where one optimiser stands in every committed benchmark cell: issue 15's bars, read off.

    python -m studies.optimizer_scorecard [--stores results/benchmark ...]
        [--optimizer rbfbs-plus] [--out results/optimizers/scorecard]

A cell is one (store, problem, batch track, budget) of a committed store's tables
(``tables/budget_table.csv`` and ``tables/pairwise_tests.csv``, written by
``tethernet-bench report``). Per cell: the leader by median held-out value, the optimiser's
median, rank and gap to the leader (in the problem's units, positive = behind), the peers it
is significantly better and worse than after Holm's correction over the cell's pairs, the
seeds' detectable difference (80 % power), and for a minimised problem the ratio of its
median to the best (issue 15's "within a factor of 2" on the noiseless functions). A store
run on a problem configuration other than today's (a preset recalibrated since) is listed
with ``stale`` set: its numbers are the record of another problem. Nothing is rerun; the
tables are the judge. Writes ``scorecard.csv`` and ``scorecard.md`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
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
        for p in pairs.itertuples():
            other = p.optimizer_b if p.optimizer_a == optimizer else p.optimizer_a
            target = better if p.better == optimizer else worse if p.significant else level
            target.append(other)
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
        "configuration other than today's.",
        "",
        "| store | problem | q | budget | rank | its median | leader (median) | gap | ratio "
        "| better than (Holm) | worse than (Holm) | detectable | stale |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in card.itertuples():
        ratio = "" if pd.isna(r.ratio_to_best) else f"{r.ratio_to_best:.2f}"
        lines.append(
            f"| {r.store} | {r.problem} | {r.batch_size} | {r.budget} | {r.rank} of {r.of} "
            f"| {r.median:.4g} | {r.leader} ({r.leader_median:.4g}) | {r.gap:.3g} | {ratio} "
            f"| {r.better_than or '-'} | {r.worse_than or '-'} "
            f"| {r.detectable_difference:.3g} | {'yes' if r.stale else ''} |"
        )
    current = card[~card.stale]
    lines += [
        "",
        f"On today's configurations {optimizer} leads {int(current.leads.sum())} of "
        f"{len(current)} cells and is significantly better than every other optimiser of "
        f"the cell in {int((current.not_separated.eq('') & current.worse_than.eq('')).sum())}.",
    ]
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
