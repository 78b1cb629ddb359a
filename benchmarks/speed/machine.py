"""How fast this machine is at the moment: two fixed reference loops and the CPU
time the hypervisor steals, printed beside a benchmark so that its readings can be
judged against the machine's state.

On this project's shared 2-core VM the same engine ran at 8.8e6 particle-steps/s
on one thread at about 01:11 on 2026-12-15 and at 1.7e7 at 01:27, with no CPU time
stolen in either. The two loops here moved with it: the compute loop from 330-390
(about 01:13) to 425-456 M iterations/s (01:29-01:32; the clock), the gather from
174-273 to 305-363 M loads/s (the caches and memory that other tenants share). Neither loop
is the engine's work; they tell a slow minute from a slow engine
(benchmarks/RESULTS.md, 2026-12-15 small hours).

Takes about a second (the two reference loops).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np

COMPUTE_ITERATIONS = 30_000_000
"""Iterations of the compute loop: four dependent multiply-add chains (~70 ms)."""
GATHER_TABLE = 700_000
"""Doubles in the gather's table: 5.6 MB, about the engine's working set per step
(~5.3 MB on the benchmark bed), more than a core's 2 MB second-level cache."""
GATHER_LOADS = 3_000_000
"""Random loads from the table per measurement (~10 ms)."""
REPEATS = 3
"""Each loop is timed this many times; the best counts."""
STEAL_FIELD = 7
"""Index of 'steal' among the cpu line's fields in /proc/stat (after the label)."""


@numba.njit(cache=True)
def _compute(n):
    # a factor just below 1 keeps each chain finite, however long it runs
    a0, a1, a2, a3 = 1.0, 2.0, 3.0, 4.0
    for _ in range(n):
        a0 = a0 * 0.9999999 + 1e-7
        a1 = a1 * 0.9999999 + 1e-7
        a2 = a2 * 0.9999999 + 1e-7
        a3 = a3 * 0.9999999 + 1e-7
    return a0 + a1 + a2 + a3


@numba.njit(cache=True)
def _gather(index, table):
    s = 0.0
    for k in range(index.shape[0]):
        s += table[index[k]]
    return s


@dataclass(frozen=True)
class MachineState:
    compute_m_per_s: float  # compute loop, millions of iterations/s (one thread)
    gather_m_per_s: float  # random loads from a 5.6 MB table, millions/s (one thread)

    def line(self) -> str:
        return (f"compute {self.compute_m_per_s:.0f} M it/s, gather "
                f"{self.gather_m_per_s:.0f} M loads/s")


def machine_state(seed: int = 0) -> MachineState:
    """The reference loops' rates now, best of REPEATS."""
    rng = np.random.default_rng(seed)
    table = rng.random(GATHER_TABLE)
    index = rng.integers(0, GATHER_TABLE, GATHER_LOADS)
    _compute(10)
    _gather(index[:10], table)
    tc = tg = float("inf")
    for _ in range(REPEATS):
        t = time.perf_counter()
        _compute(COMPUTE_ITERATIONS)
        tc = min(tc, time.perf_counter() - t)
        t = time.perf_counter()
        _gather(index, table)
        tg = min(tg, time.perf_counter() - t)
    return MachineState(COMPUTE_ITERATIONS / tc / 1e6, GATHER_LOADS / tg / 1e6)


class StealMeter:
    """The share of the CPU time stolen by the hypervisor since the meter was made,
    from /proc/stat (None where there is none)."""

    STAT = Path("/proc/stat")

    def __init__(self) -> None:
        self._start = self._read()

    def _read(self) -> tuple[int, int] | None:
        try:
            fields = [int(v) for v in self.STAT.read_text().split("\n", 1)[0].split()[1:]]
        except (OSError, ValueError):
            return None
        steal = fields[STEAL_FIELD] if len(fields) > STEAL_FIELD else 0
        return steal, sum(fields)

    def share(self) -> float | None:
        end = self._read()
        if self._start is None or end is None or end[1] == self._start[1]:
            return None
        return (end[0] - self._start[0]) / (end[1] - self._start[1])
