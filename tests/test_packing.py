"""The pour: packing fraction, rest, fill, seeds, taps."""

from dataclasses import replace

import numpy as np
import pytest
from scipy.spatial import cKDTree

from virtualwheel.dem.engine import Box, EngineSettings, Simulation, stable_time_step
from virtualwheel.grains import GrainSizeDistribution
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, _column_heights, mould_side, pour
from virtualwheel.spec import parse_marking

RANDOM_PACKING = (0.55, 0.64)
"""Random loose (frictional, ~0.55) to random close packing (0.64) of monodisperse
spheres (Onoda & Liniger 1990; Scott & Kilgour 1969)."""
WEIGHT_TOL = 0.02
"""Floor force against the weight, averaged over 40 000 steps after the drain. Spheres
resting on one neighbour at the top of the bed keep rolling (the model has no
rolling resistance), so the force fluctuates by ~3 % over 5 000-step windows."""
TRIM_TOL = 0.003
"""Tops may rise above the fill height by this share of it after the trim: restoring
the real modulus releases the pour's overlaps (measured ~0.1 % of the height)."""

SMALL = PackingSettings(n_edge=8, frames=2)


def _mix(monodisperse=False, wall_friction=None):
    mix = mix_of(parse_marking("A46K5V"))
    if monodisperse:
        from dataclasses import replace
        mix = replace(mix, grains=GrainSizeDistribution.monodisperse(mix.grains.d_mean))
    if wall_friction is not None:
        from dataclasses import replace
        mix = replace(mix, wall_friction=wall_friction)
    return mix


def _solid_fraction(x, r, lo, hi, spacing):
    """Share of grid points in [lo, hi] inside a sphere."""
    axes = [np.arange(a + spacing / 2, b, spacing) for a, b in zip(lo, hi)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    d, k = cKDTree(x).query(pts, k=8, distance_upper_bound=2 * r.max())
    inside = np.zeros(len(pts), bool)
    for col in range(k.shape[1]):
        ok = k[:, col] < len(x)
        inside[ok] |= d[ok, col] < r[k[ok, col]]
    return inside.mean()


@pytest.fixture(scope="module")
def mono_bed():
    return pour(_mix(monodisperse=True), np.random.default_rng(0),
                PackingSettings(n_edge=10, frames=2), threads=1)


def test_monodisperse_packing_fraction_is_random_packing(mono_bed):
    cp = mono_bed.checkpoint
    d = 2 * cp.radii[0]
    L = mono_bed.side
    top = np.quantile(_column_heights(cp.positions, cp.radii, L, d), 0.1)
    lo = np.array([2 * d, 2 * d, 2 * d])
    hi = np.array([L - 2 * d, L - 2 * d, top - 2 * d])
    phi = _solid_fraction(cp.positions, cp.radii, lo, hi, d / 12)
    assert RANDOM_PACKING[0] <= phi <= RANDOM_PACKING[1], phi


def test_mould_is_full_and_trimmed(mono_bed):
    cp = mono_bed.checkpoint
    assert np.all(cp.positions[:, 2] + cp.radii <= mono_bed.fill_height * (1 + TRIM_TOL))
    assert mono_bed.removed > 0  # there was an excess to remove
    assert mono_bed.bed_height > 0.97 * mono_bed.fill_height
    assert mono_bed.side == pytest.approx(mould_side(mono_bed.mix, 10))


def _rest(bed, steps=40000):
    """Mean wall forces over ``steps`` after the drained bed has run 5000 more."""
    mix = bed.mix
    law = mix.law
    dt = stable_time_step(float(bed.checkpoint.radii.min()), mix.particle_density, law)
    sim = Simulation(Box(bed.side, bed.side, bed.side * 4), law, mix.particle_density, dt,
                     EngineSettings(skin=0.05 * mix.mean_particle_diameter))
    sim.restore(bed.checkpoint)
    sim.run(5000)
    return sim.run(steps), float(np.sum(sim.mass)) * 9.81


def test_floor_carries_the_weight_at_rest():
    # frictionless side walls: the floor alone carries the bed (no Janssen effect)
    st, weight = _rest(pour(_mix(wall_friction=0.0), np.random.default_rng(1), SMALL))
    assert st.floor_force == pytest.approx(weight, rel=WEIGHT_TOL)
    assert abs(st.side_wall_vertical_force) < 1e-6 * weight


def test_floor_and_walls_carry_the_weight_with_wall_friction():
    st, weight = _rest(pour(_mix(), np.random.default_rng(1), SMALL))
    assert st.floor_force + st.side_wall_vertical_force == pytest.approx(weight, rel=WEIGHT_TOL)


def test_same_seed_same_bed_other_seed_other_bed():
    a = pour(_mix(), np.random.default_rng(5), SMALL, threads=1)
    b = pour(_mix(), np.random.default_rng(5), SMALL, threads=1)
    c = pour(_mix(), np.random.default_rng(6), SMALL, threads=1)
    assert np.array_equal(a.checkpoint.positions, b.checkpoint.positions)
    assert a.count == b.count
    assert a.count != c.count or not np.array_equal(a.checkpoint.positions, c.checkpoint.positions)


TAP_GAIN = 0.01
"""Least rise of the packing fraction from ten taps of one mean diameter: measured on
this bed +0.024 and +0.022 (seeds 0 and 1: 0.536 -> 0.560, 0.539 -> 0.561), against a
spread of 0.004 between the seeds' untapped beds."""


def test_taps_densify_the_bed():
    """Tapped, the settled bed packs closer (the top-up then fills the room it leaves)."""
    untapped = pour(_mix(), np.random.default_rng(0), SMALL, threads=1)
    tapped = pour(_mix(), np.random.default_rng(0), replace(SMALL, taps=10), threads=1)
    assert tapped.packing_fraction > untapped.packing_fraction + TAP_GAIN
    assert tapped.pour_steps > untapped.pour_steps
    with pytest.raises(ValueError, match="taps"):
        PackingSettings(taps=-1)


def test_a_lift_adds_its_speed_to_every_particle():
    """A tap seen from the mould: every vertical velocity grows by the lift, the rest
    is untouched; a particle in free flight then rises v² / 2g (velocity Verlet is
    exact under constant gravity)."""
    mix = _mix()
    law = mix.law.with_modulus_factor(1e-3)
    r = 1.7e-4
    dt = stable_time_step(r, mix.particle_density, law, 0.2)
    sim = Simulation(Box(40 * r, 40 * r, 400 * r), law, mix.particle_density, dt,
                     EngineSettings(skin=0.1 * r))
    sim.add([[20 * r, 20 * r, 50 * r]], [r], [r / 1.06], [[0.01, 0.0, 0.0]])
    speed = 0.08
    sim.lift(speed)
    assert sim.v[0].tolist() == [0.01, 0.0, speed]
    z0, top = sim.x[0, 2], sim.x[0, 2]
    while sim.v[0, 2] > 0:
        sim.run(10)
        top = max(top, sim.x[0, 2])
    assert top - z0 == pytest.approx(speed ** 2 / (2 * 9.81), rel=1e-3)
