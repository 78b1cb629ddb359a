"""MODEL.md §4: halving the pour's modulus reduction, the time step or the plate
speed changes the pressed curve by less than the tolerances below.

Measured at this size (n_edge 8, ~500 particles; benchmarks/RESULTS.md has the
table): between seeds, the compression at a fixed pressure spreads by ±10 % and
the pressure at the maximum feasible compression by ±11 % (that maximum is set by
the 0.5 % of particles, about 3 here, that first reach their grain core). A
numerical setting is converged when halving it moves the curve by less than a
random sample does, with a margin for a single sample: the tolerances are 12 %
for c(p), 10 % for the maximum feasible compression and 25 % for its pressure.
"""

import math

import numpy as np
import pytest

from virtualwheel.compression import CompressionSettings
from virtualwheel.convergence import run_convergence
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings
from virtualwheel.spec import parse_marking

C_OF_P_TOL = 0.12
MAX_C_TOL = 0.10
MAX_P_TOL = 0.25


@pytest.fixture(scope="module")
def rows():
    return run_convergence(mix_of(parse_marking("A46K5V")), [0],
                           PackingSettings(n_edge=8, frames=0), CompressionSettings(),
                           threads=2)


@pytest.mark.parametrize("variant", ["pour modulus x2", "time step /2", "plate speed /2"])
def test_curve_is_converged(rows, variant):
    base = next(r for r in rows if r.name == "baseline")
    other = next(r for r in rows if r.name == variant)
    compared = 0
    for a, b in zip(base.compression_at, other.compression_at):
        if math.isfinite(a) and math.isfinite(b):
            assert abs(b - a) / a < C_OF_P_TOL, (variant, base, other)
            compared += 1
    assert compared >= 2
    assert abs(other.max_percent - base.max_percent) / base.max_percent < MAX_C_TOL
    assert abs(other.max_pressure - base.max_pressure) / base.max_pressure < MAX_P_TOL
