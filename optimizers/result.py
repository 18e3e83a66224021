"""``OptimizeResult``, in the style of ``scipy.optimize``, and the columns of its history."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from optimizers.base import Recommendation

#: Columns of ``OptimizeResult.history`` and of the DataFrame a ``callback`` receives, in order.
#: ``eval_index`` 0.. over the run; ``batch_index`` 0.. over ``ask`` calls; ``x`` the point (list
#: of floats, problem units); ``f`` the value returned (NaN/inf kept as returned); ``failed``
#: True when ``f`` is not finite; ``eval_seconds`` the evaluation's wall time where it ran;
#: ``optimizer_seconds`` the optimiser's own time for the batch (its ``ask`` plus the ``tell``
#: of that batch) split evenly over the batch's rows, so the column sums to the run's total;
#: ``origin`` where the optimiser says the point came from (e.g. ``lhs``, ``x_f1``).
HISTORY_COLUMNS: tuple[str, ...] = (
    "eval_index",
    "batch_index",
    "x",
    "f",
    "failed",
    "eval_seconds",
    "optimizer_seconds",
    "origin",
)


def history_frame(rows: dict[str, list[Any]] | None = None) -> pd.DataFrame:
    """A history DataFrame with the canonical columns and dtypes (empty if ``rows`` is None)."""
    rows = rows or {c: [] for c in HISTORY_COLUMNS}
    frame = pd.DataFrame({c: rows[c] for c in HISTORY_COLUMNS})
    return frame.astype(
        {
            "eval_index": "int64",
            "batch_index": "int64",
            "f": "float64",
            "failed": "bool",
            "eval_seconds": "float64",
            "optimizer_seconds": "float64",
        }
    )


class OptimizeResult(dict):
    """The outcome of ``optimizers.minimize`` (a dict with attribute access, like scipy's).

    Attributes
    ----------
    x : ndarray
        The best point evaluated (NaN array if every evaluation failed).
    fun : float
        Its value (inf if every evaluation failed).
    nfev : int
        Evaluations spent (failed ones included).
    nit : int
        Batches evaluated (``ask``/``tell`` rounds).
    success : bool
        True if the run ended normally (budget spent or stopped by the callback) and at least
        one evaluation succeeded.
    message : str
        Why the run ended.
    history : pandas.DataFrame
        One row per evaluation, columns ``HISTORY_COLUMNS``.
    recommendation : Recommendation
        ``(x, f)`` from the optimiser's ``recommend()``: its final recommended point, which may
        differ from the best seen (CMA-ES mean, PPO policy mean; ``f`` NaN if not evaluated).
    optimizer : str
        The optimiser's name. ``seed`` and ``budget`` are kept too.
    optimizer_seconds, eval_seconds, wall_seconds : float
        Totals of the run.
    """

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None

    __setattr__ = dict.__setitem__  # type: ignore[assignment]
    __delattr__ = dict.__delitem__  # type: ignore[assignment]

    def __repr__(self) -> str:
        keys = ("optimizer", "fun", "x", "nfev", "nit", "success", "message")
        body = ", ".join(f"{k}={self[k]!r}" for k in keys if k in self)
        return f"OptimizeResult({body})"

    def __dir__(self) -> list[str]:
        return list(self.keys())


def make_result(
    *,
    optimizer: str,
    seed: int,
    budget: int,
    history: pd.DataFrame,
    nit: int,
    message: str,
    stopped_ok: bool,
    recommendation: Recommendation,
    wall_seconds: float,
) -> OptimizeResult:
    f = history["f"].to_numpy(dtype=float)
    ok = np.isfinite(f)
    if ok.any():
        i = int(np.flatnonzero(ok)[np.argmin(f[ok])])
        x, fun = np.asarray(history["x"].iloc[i], dtype=float), float(f[i])
    else:
        d = len(recommendation.x)
        x, fun = np.full(d, np.nan), float("inf")
        message = f"{message}; every evaluation failed" if len(f) else message
    return OptimizeResult(
        x=x,
        fun=fun,
        nfev=int(len(history)),
        nit=int(nit),
        success=bool(stopped_ok and ok.any()),
        message=message,
        history=history,
        recommendation=recommendation,
        optimizer=optimizer,
        seed=seed,
        budget=budget,
        optimizer_seconds=float(history["optimizer_seconds"].sum()),
        eval_seconds=float(history["eval_seconds"].sum()),
        wall_seconds=float(wall_seconds),
    )
