"""Progress reporting: stages call a :data:`Progress` callback; the CLI prints it."""

from __future__ import annotations

import sys
import time
from typing import Callable

__all__ = ["Progress", "silent", "PrintProgress"]

Progress = Callable[[str, float, str], None]
"""progress(stage, fraction done in [0, 1], message)."""


def silent(stage: str, fraction: float, message: str) -> None:
    """A progress callback that says nothing."""


class PrintProgress:
    """Prints one line per stage at most every ``interval`` seconds, to stderr."""

    def __init__(self, interval: float = 2.0, stream=None):
        self.interval = interval
        self.stream = stream if stream is not None else sys.stderr
        self._last: dict[str, float] = {}
        self._start = time.perf_counter()

    def __call__(self, stage: str, fraction: float, message: str) -> None:
        now = time.perf_counter()
        first = stage not in self._last
        if not first and fraction < 1.0 and now - self._last[stage] < self.interval:
            return
        self._last[stage] = now
        print(f"[{now - self._start:7.1f} s] {stage:>9} {100 * fraction:5.1f} %  {message}",
              file=self.stream, flush=True)
