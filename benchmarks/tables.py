"""Tables of a report as text: numbers to a few digits, Markdown, the budget pivot."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd


def _fmt(value: Any, digits: int = 4) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}g}"
    return str(value)


def markdown_table(frame: pd.DataFrame, digits: int = 4) -> str:
    """``frame`` as a GitHub Markdown table (numbers to ``digits`` significant digits)."""
    columns = [str(c) for c in frame.columns]
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in frame.itertuples(index=False):
        cells = [_fmt(v, digits).replace("|", "\\|") for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def budget_pivot(table: pd.DataFrame, problem: str, batch_size: int | None = None) -> pd.DataFrame:
    """One cell's budget table as optimisers x budgets, cells ``median [q25, q75]``
    (``batch_size`` None: the problem's first batch track)."""
    part = table[table["problem"] == problem]
    if "batch_size" in part.columns and len(part):
        track = part["batch_size"].min() if batch_size is None else batch_size
        part = part[part["batch_size"] == track]
    cells: dict[str, dict[str, str]] = {}
    for row in part.itertuples(index=False):
        mark = " *" if row.rank == 1 else ""
        cells.setdefault(row.optimizer, {})[f"{row.budget} evals"] = (
            f"{_fmt(row.median)} [{_fmt(row.q25)}, {_fmt(row.q75)}]{mark}"
        )
    frame = pd.DataFrame.from_dict(cells, orient="index")
    frame = frame.reindex(columns=[f"{b} evals" for b in sorted(part["budget"].unique())])
    return frame.rename_axis("optimizer").reset_index()


def track_name(q: int) -> str:
    return f"batch size {q}" if q else "each optimiser's own batch size"


def caption(problem: str, q: int, quantity: str) -> str:
    return f"{problem}, {track_name(q)}: median [q25, q75] of the {quantity}"


def budget_text(table: pd.DataFrame) -> str:
    """Every problem's pivot as Markdown, with a line saying what the cells are."""
    parts = []
    for (problem, q), part in table.groupby(["problem", "batch_size"], sort=True):
        runs = part["runs"]
        seeds = (
            f"{int(runs.min())}-{int(runs.max())}"
            if runs.min() != runs.max()
            else f"{int(runs.min())}"
        )
        parts.append(
            f"{caption(problem, int(q), part['quantity'].iloc[0])} over {seeds} "
            "seeds; * = best median"
        )
        parts.append(markdown_table(budget_pivot(table, problem, int(q))))
        parts.append("")
    return "\n".join(parts).rstrip() + "\n"
