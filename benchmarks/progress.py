"""The runner's progress bar (tqdm on stderr, over evaluations)."""

from __future__ import annotations

import sys
import time


class Progress:
    """tqdm bar on stderr over evaluations; runs done in its postfix."""

    def __init__(self, total_runs: int, skipped: int, budget: int, enabled: bool) -> None:
        from tqdm.auto import tqdm

        self.budget = budget
        self.total_runs = total_runs
        self.done_runs = skipped
        self.base = skipped * budget
        self.started = time.perf_counter()
        self.bar = tqdm(
            total=total_runs * budget,
            initial=self.base,
            unit="eval",
            file=sys.stderr,
            disable=not enabled,
            dynamic_ncols=True,
            desc="tethernet-bench",
            smoothing=0.05,
            mininterval=0.5,
        )
        self._postfix()

    def _postfix(self) -> None:
        self.bar.set_postfix_str(f"runs {self.done_runs}/{self.total_runs}", refresh=False)

    def set_running(self, evaluations_in_running_runs: int) -> None:
        value = min(self.base + evaluations_in_running_runs, self.bar.total)
        if value > self.bar.n:
            self.bar.update(value - self.bar.n)  # update() keeps tqdm's refresh throttling

    def run_done(self) -> None:
        self.done_runs += 1
        self.base += self.budget
        self._postfix()
        self.set_running(0)

    def write(self, message: str) -> None:
        self.bar.write(message, file=sys.stderr)

    def close(self) -> None:
        self.bar.close()
