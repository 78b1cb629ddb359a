"""docs/model.md §4: halving the pour's modulus reduction, the time step or the plate
speed changes the pressed curve by less than the tolerances below.

The curve is compared above a reference pressure of 0.5 N/mm²: the compression
increments c(p) - c(0.5 N/mm²) at 1, 2 and 4 N/mm² and at the maximum feasible
compression, and the pressure at that maximum. Below the reference the plate
flattens the loose top of the poured bed, whose roughness is a property of each
random sample, not of the numerics: on this small bed (n_edge 8, ~500 particles)
c(0.5 N/mm²) itself spreads by ±13 % between seeds, the increments by ±5 %, the
pressure at the maximum by ±11 % (it is set by the 0.5 % of particles, about 3
here, that first reach their grain core). benchmarks/HISTORY.md has the tables.

Each variant is compared with the baseline on the means over four seeds. Single
runs are chaotic: even on the same bed a halved plate speed moves one run's
increments by up to ~10 %, and any change of the code reshuffles the samples.
Per seed, the difference between a variant and the baseline scatters (standard
deviation, measured on eight seeds, 2026-12-14 midday) by up to 12 % in the
increments, 18 % in the maximum's increment and 21 % in the pressure there: the
maximum is set by the ~3 particles that first reach their grain core. A four-seed
mean scatters by half of that; the tolerances are three of those standard
deviations, the same for every variant (the pour's variants, on new beds, scatter
no more than the press's, on the same bed). An earlier estimate of the scatter
from four seeds (6-7 %) was too small: after a change that only reorders sums
(the particles sorted at every list rebuild), the halved press time step came out
13.7 % off at the maximum on seeds 0-3 and 2.1 % on seeds 4-7
(benchmarks/HISTORY.md has the table). At full size (`make validate`) every
variant is within 2.5 %: this small test guards against a gross loss of
convergence, the full-size run measures it. A failure after a change that does
not touch the numerics should be judged against the full-size run.
"""

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np
import pytest

from virtualwheel.compression import CompressionSettings
from virtualwheel.convergence import run_convergence
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings
from virtualwheel.spec import parse_marking

SEEDS = [0, 1, 2, 3]
WORKERS = 2
"""Processes, one thread each, the seeds dealt out among them. A bed of ~500
particles gains nothing from a second thread (measured 2026-12-14: 5.8-6.2 s for
the baseline press on one thread, 5.7-8.2 s on two), so two single-thread processes
use both cores; "spawn", since GNU OpenMP is not fork-safe (a forked child of a
process that has run OpenMP threads may hang in its own first parallel loop)."""
TOLERANCE = {"increment": 0.18, "max_c": 0.27, "max_p": 0.31}
"""3 x (per-seed standard deviation of the difference) / sqrt(4 seeds): 12 %, 17.7 %,
20.8 % per seed (the largest over the four variants, eight seeds)."""


@pytest.fixture(scope="module")
def rows():
    run = partial(run_convergence, mix_of(parse_marking("A46K5V")),
                  packing=PackingSettings(n_edge=8, frames=0),
                  compression=CompressionSettings(), threads=1)
    with ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("spawn")) as pool:
        parts = pool.map(run, [SEEDS[k::WORKERS] for k in range(WORKERS)])
        return [row for part in parts for row in part]


def _response(rows, name):
    """Means over the rows of ``name``: increments above the reference (%), the
    maximum's increment (%), the pressure at the maximum (Pa)."""
    sel = [r for r in rows if r.name == name]
    c = np.array([r.compression_at for r in sel])  # levels 0.5, 1, 2, 4 N/mm²
    inc = c[:, 1:] - c[:, :1]
    inc = np.array([np.nanmean(col) if np.isfinite(col).any() else np.nan for col in inc.T])
    top = np.mean([r.max_percent for r in sel] - c[:, 0])
    return inc, top, np.mean([r.max_pressure for r in sel])


def _check(base, other, tol):
    (ib, mb, pb), (io, mo, po) = base, other
    ok = np.isfinite(ib) & np.isfinite(io)
    assert ok.sum() >= 2
    assert np.all(np.abs(io[ok] - ib[ok]) / ib[ok] < tol["increment"]), (ib, io)
    assert abs(mo - mb) / mb < tol["max_c"], (mb, mo)
    assert abs(po - pb) / pb < tol["max_p"], (pb, po)


@pytest.mark.parametrize("variant", ["press time step /2", "plate speed /2"])
def test_press_settings_are_converged(rows, variant):
    _check(_response(rows, "baseline"), _response(rows, variant), TOLERANCE)


@pytest.mark.parametrize("variant", ["pour modulus x2", "pour time step /2"])
def test_pour_settings_are_converged_on_average(rows, variant):
    _check(_response(rows, "baseline"), _response(rows, variant), TOLERANCE)
