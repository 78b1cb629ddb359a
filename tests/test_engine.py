"""The particle engine: conservation, neighbour search, history, typed errors."""

from dataclasses import replace

import numpy as np
import pytest

from virtualwheel.dem.contact import effective_moduli
from virtualwheel.dem.engine import (FIRE_STIFFNESS_LIMIT, MAX_NEIGHBOURS_LIMIT, EngineSettings,
                                      wall_candidates)
from virtualwheel.dem.errors import (NeighbourBufferFullError, NonFiniteStateError,
                                     ParticleEscapedError, UnsafeTimeStepError)
from virtualwheel.dem import hugepages, kernels as K
from virtualwheel.dem.neighbours import ROW_SLOTS, build_half_list, cell_order, transfer_history

from conftest import (RHO, R, exact_restore_goes_on_bit_for_bit, lattice, make_law, make_sim,
                      walled_pile)

ENERGY_TOL = 2e-3
"""Relative total-energy error of an undamped, frictionless gas of spheres with
walls and gravity after 20 000 steps at dt = 0.1 T_R: velocity Verlet keeps the
error bounded at O(dt²); measured ~3e-4."""


def _gas(rng, law, n_side=5, threads=1, gravity=9.81, dt_fraction=0.1):
    sim = make_sim(law, box_side=12 * R * n_side / 5 * 2, dt_fraction=dt_fraction,
                   gravity=gravity, threads=threads)
    pts = lattice(n_side, 2.6 * R, [3 * R, 3 * R, 3 * R], rng)
    radii = R * (0.9 + 0.2 * rng.random(len(pts)))
    sim.add(pts, radii, radii / 1.06, 0.5 * (rng.random(pts.shape) - 0.5))
    return sim


def _total_energy(sim):
    return sim.kinetic_energy() + sim.potential_energy() + sim.elastic_energy()


def test_energy_is_conserved_without_damping_or_friction(rng):
    law = make_law(restitution=1.0, friction=0.0, wall_friction=0.0)
    sim = _gas(rng, law)
    e0 = _total_energy(sim)
    worst = 0.0
    for _ in range(40):
        sim.run(500)
        worst = max(worst, abs(_total_energy(sim) - e0) / e0)
    assert worst < ENERGY_TOL
    # the gas really collided: many contacts happened
    assert sim.rebuild_count > 5


def test_damping_dissipates(rng):
    sim = _gas(rng, make_law(restitution=0.5))
    e0 = _total_energy(sim)
    sim.run(20000)
    assert _total_energy(sim) < e0


def test_momentum_is_conserved_in_free_space(rng):
    sim = make_sim(make_law(), box_side=200 * R, gravity=0.0, dt_fraction=0.1)
    pts = lattice(4, 2.1 * R, [90 * R] * 3, rng, jitter=0.05)
    sim.add(pts, np.full(len(pts), R), np.full(len(pts), R / 1.06),
            rng.normal(0, 0.3, pts.shape))
    m = sim.mass
    p0 = (m[:, None] * sim.v).sum(0)
    sim.run(3000)
    p1 = (m[:, None] * sim.v).sum(0)
    scale = np.sum(m * np.linalg.norm(sim.v, axis=1))
    assert np.all(np.abs(p1 - p0) < 1e-12 * scale)


@pytest.mark.parametrize("in_cell_order", [False, True])
@pytest.mark.parametrize("side", [20, 8])
def test_neighbour_list_matches_brute_force(rng, side, in_cell_order):
    """A loose cloud, and one so dense that some rows outgrow the build's single
    scan (more than ROW_SLOTS partners) and take its second; each in random order
    (every cell around a particle scanned) and sorted by cell as the engine keeps
    it (only the cells after the particle's)."""
    x = rng.random((400, 3)) * side * R
    r = R * (0.8 + 0.4 * rng.random(400))
    skin = 0.2 * R
    if in_cell_order:
        order = cell_order(x, r, skin)
        assert not np.array_equal(order, np.arange(400))
        x, r = x[order], r[order]
    start, nbr = build_half_list(x, r, skin, max_neighbours=400)
    got = {(i, int(j)) for i in range(400) for j in nbr[start[i]:start[i + 1]]}
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    want = {(i, j) for i in range(400) for j in range(i + 1, 400) if d[i, j] < r[i] + r[j] + skin}
    assert got == want
    assert (np.diff(start).max() >= ROW_SLOTS) == (side == 8)


@pytest.mark.parametrize("in_cell_order", [False, True])
@pytest.mark.parametrize("k", [ROW_SLOTS - 2, ROW_SLOTS - 1, ROW_SLOTS, ROW_SLOTS + 1])
def test_neighbour_rows_at_the_single_scans_room(k, in_cell_order):
    """A particle with k partners at the edge of the single scan's room (ROW_SLOTS - 1
    partners fit; the last slot takes the branchless writes of the non-partners):
    its row holds exactly its k partners, in the given order (every cell around it
    scanned) and sorted by cell (the cells after its own)."""
    # a big particle (6 R) with k small ones (R) in a ring touching it, far enough
    # apart not to be one another's partners; 40 more small ones far away
    big = 6 * R
    a = 2 * np.pi * np.arange(k) / k
    ring = (big + R) * np.stack([np.cos(a), np.sin(a), np.zeros(k)], 1)
    far = np.stack(np.meshgrid(*[np.arange(4) * 6 * R] * 3), -1).reshape(-1, 3)[:40]
    x = np.concatenate([[[0.0, 0.0, 0.0]], ring, far + 10 * R]) + 10 * R
    r = np.concatenate([[big], np.full(k + 40, R)])
    skin = 0.05 * R
    assert 2 * (big + R) * np.sin(np.pi / k) > 2 * R + skin  # ring neighbours: no partners
    if in_cell_order:
        order = cell_order(x, r, skin)
        x, r = x[order], r[order]
    start, nbr = build_half_list(x, r, skin, max_neighbours=64)
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    cut = r[:, None] + r[None] + skin
    want = {(i, j) for i in range(len(x)) for j in range(i + 1, len(x)) if d[i, j] < cut[i, j]}
    got = {(i, int(j)) for i in range(len(x)) for j in nbr[start[i]:start[i + 1]]}
    assert got == want and len(want) == k
    assert np.diff(start).max() == k  # all in one row (the big one is first in cell order)


@pytest.mark.parametrize("odd", [True, False])
def test_history_follows_a_permutation(rng, odd):
    """A pair's history goes with it; where its two particles swap their order, the
    tangential one (``odd``, of v_i - v_j) changes sign, the rolling one (of
    (w_i - w_j) x n, both factors turning) does not."""
    x = rng.random((50, 3)) * 6 * R
    r = np.full(50, R)
    start, nbr = build_half_list(x, r, 0.5 * R)
    shear = rng.normal(size=(len(nbr), 3))
    perm = rng.permutation(50)  # new i is old perm[i]
    start2, nbr2 = build_half_list(x[perm], r, 0.5 * R)
    shear2 = transfer_history(start, nbr, shear, start2, nbr2, perm, odd=odd)
    old = {(i, int(j)): shear[k] for i in range(50) for k, j in
           enumerate(nbr[start[i]:start[i + 1]], start[i])}
    swapped = 0
    for i in range(50):
        for k in range(start2[i], start2[i + 1]):
            a, b = perm[i], perm[nbr2[k]]
            swapped += (a, b) not in old
            want = old[(a, b)] if (a, b) in old else (-1 if odd else 1) * old[(b, a)]
            assert np.array_equal(shear2[k], want)
    assert swapped > 0


def test_thread_count_gives_same_physics(rng):
    law = make_law()
    a = _gas(np.random.default_rng(3), law, threads=1)
    b = _gas(np.random.default_rng(3), law, threads=2)
    for sim in (a, b):
        sim.run(200)
    # the chunkings sum forces in other orders: equal to round-off, not bitwise (a
    # long run would let the round-off grow: granular flow is chaotic)
    assert np.allclose(a.state().velocities, b.state().velocities, rtol=1e-9, atol=1e-12)


def test_same_inputs_same_result(rng):
    law = make_law()
    runs = []
    for _ in range(2):
        s = _gas(np.random.default_rng(7), law, threads=2)
        s.run(2000)
        runs.append(s.state().positions)
    assert np.array_equal(runs[0], runs[1])


def test_escape_is_a_typed_error():
    sim = make_sim(make_law(), side_walls=True, gravity=0.0)
    sim.add([[20 * R, 20 * R, 20 * R]], [R], [R / 1.06], [[0, 0, -1e4]])
    with pytest.raises(ParticleEscapedError, match="left the mould"):
        sim.run(100)


def _two_particles():
    sim = make_sim(make_law(), side_walls=True)
    sim.add([[20 * R, 20 * R, 20 * R], [30 * R, 20 * R, 20 * R]], [R, R], [R / 1.06] * 2)
    sim.run(1)
    return sim


@pytest.mark.parametrize("field", ["v", "w"])
def test_non_finite_state_is_a_typed_error(field):
    """The engine checks the particles at a run's start and end and before each list
    rebuild, not at every step."""
    sim = _two_particles()
    getattr(sim, field)[1, 0] = np.nan
    with pytest.raises(NonFiniteStateError, match="non-finite"):
        sim.run(10)


def test_a_nan_displacement_asks_for_a_rebuild():
    """Within a run, a non-finite position is caught through the rebuild it asks for
    (a NaN displacement fails the comparison with the half skin)."""
    sim = _two_particles()
    flags = np.zeros_like(sim._flags)

    def drift():
        K._kick_drift(sim.x, sim.v, sim.w, sim.force, sim.torque, sim._inv_mass,
                      sim._inv_inertia, sim._x_ref, sim._chunks, flags, sim._prm, 1.0)
        return bool(flags[:, 0].any())

    assert not drift()  # at rest, nothing has moved
    sim.v[1, 0] = np.nan
    assert drift()


def test_unsafe_time_step_is_refused():
    law = make_law()
    sim = make_sim(law)
    sim.add([[20 * R] * 3], [R], [R / 1.06])
    sim.set_law(law, sim.dt * 10)
    with pytest.raises(UnsafeTimeStepError, match="Rayleigh"):
        sim.run(1)


def test_collapsed_packing_fills_the_neighbour_buffer(rng):
    x = rng.random((200, 3)) * 2 * R
    with pytest.raises(NeighbourBufferFullError, match="collapsed"):
        build_half_list(x, np.full(200, R), 0.1 * R, max_neighbours=64)


def test_settings_are_checked():
    with pytest.raises(ValueError, match="skin"):
        EngineSettings(skin=-1.0)
    with pytest.raises(ValueError, match="threads"):
        EngineSettings(skin=1e-5, threads=0)
    # no longer bound to the force loop's block: a block ends anywhere in a row
    assert EngineSettings(skin=1e-5, max_neighbours=4 * K.BLOCK).max_neighbours > K.BLOCK
    with pytest.raises(ValueError, match="max_neighbours"):
        EngineSettings(skin=1e-5, max_neighbours=MAX_NEIGHBOURS_LIMIT + 1)


DELTA, DELTA_WALL = 2e-3 * R, 5e-4 * R
"""The overlaps of the two spheres of _two_spheres, between them and on the floor."""


def _two_spheres(law):
    """Two equal spheres overlapping by DELTA, the lower one also on the floor by
    DELTA_WALL; and their mass."""
    sim = make_sim(law, gravity=0.0)
    z = R - DELTA_WALL
    sim.add([[20 * R, 20 * R, z], [20 * R, 20 * R, z + 2 * R - DELTA]], [R, R], [R / 1.06] * 2)
    return sim, RHO * 4.0 / 3.0 * np.pi * R ** 3


def test_contact_frequency_by_hand():
    """Two equal spheres overlapping by delta, one of them also on the floor:
    omega_i = sqrt(sum k_n / m), k_n = 2 E* sqrt(R* delta), R* = R/2 between the
    spheres and R against the wall."""
    law = make_law()
    sim, m = _two_spheres(law)
    delta, delta_w = DELTA, DELTA_WALL
    e_star, _ = effective_moduli(law.particle, law.particle)
    e_star_w, _ = effective_moduli(law.particle, law.wall)
    k = 2 * e_star * np.sqrt(R / 2 * delta)
    k_w = 2 * e_star_w * np.sqrt(R * delta_w)
    assert sim.highest_contact_frequency() == pytest.approx(np.sqrt((k + k_w) / m), rel=1e-9)


@pytest.mark.parametrize("rolling", [0.0, 0.1])
def test_damping_rate_by_hand(rolling):
    """The same two spheres: D = (1/m + R²/I) sum eta_t = 3.5 sum eta_t / m on the lower
    one, eta_t = alpha sqrt(2/3 m* k_t), k_t = 8 G* sqrt(R* delta) (docs/model.md §4),
    m* = m/2 between the spheres and m against the wall; rolling resistance's damper
    adds R*² eta_t / I on the spin (R* = R/2 and R)."""
    law = replace(make_law(restitution=0.3), rolling_friction=rolling)
    sim, m = _two_spheres(law)
    delta, delta_w = DELTA, DELTA_WALL
    _, g_star = effective_moduli(law.particle, law.particle)
    _, g_star_w = effective_moduli(law.particle, law.wall)
    eta = law.alpha * np.sqrt(2 / 3 * m / 2 * 8 * g_star * np.sqrt(R / 2 * delta))
    eta_w = law.alpha * np.sqrt(2 / 3 * m * 8 * g_star_w * np.sqrt(R * delta_w))
    rate = 3.5 * (eta + eta_w) / m
    if rolling:
        rate += ((R / 2) ** 2 * eta + R ** 2 * eta_w) / (0.4 * m * R ** 2)
    assert sim.highest_damping_rate() == pytest.approx(rate, rel=1e-9)


def test_non_affine_kinetic_energy_by_hand():
    """Under a plate at h moving at v_p, a sphere at height z moving with the press's
    uniform compression (v_z = v_p z / h) carries no non-affine energy; one that also
    moves sideways at u, or spins at w, carries m u² / 2 and (2/5) m R² w² / 2."""
    sim = make_sim(make_law(), gravity=0.0)
    h, v_p, u, w = 30 * R, -0.02, 0.003, 7.0
    z = np.array([5 * R, 15 * R])
    sim.add([[10 * R, 10 * R, z[0]], [25 * R, 25 * R, z[1]]], [R, R], [R / 1.06] * 2,
            [[0.0, 0.0, v_p * z[0] / h], [u, 0.0, v_p * z[1] / h]])
    sim.set_plate(h, v_p)
    sim.w[0] = [0.0, 0.0, w]
    m = RHO * 4.0 / 3.0 * np.pi * R ** 3
    want = 0.5 * m * u ** 2 + 0.5 * 0.4 * m * R ** 2 * w ** 2
    assert sim.non_affine_kinetic_energy() == pytest.approx(want, rel=1e-12)
    assert sim.kinetic_energy() > want  # the affine motion is kinetic energy too
    sim.set_plate(None)
    assert sim.non_affine_kinetic_energy() == pytest.approx(sim.kinetic_energy(), rel=1e-15)


def _settling_pile(rng, fire_fraction):
    sim = make_sim(make_law(), gravity=9.81, fire_time_step_fraction=fire_fraction)
    pts = lattice(4, 2.05 * R, [3 * R, 3 * R, 1.05 * R], rng, jitter=0.02)
    sim.add(pts, np.full(len(pts), R), np.full(len(pts), R / 1.06))
    sim.run(3000)  # fall and land: overlaps of gravity alone
    sim.quench = True
    return sim


def test_fire_lengthens_its_step_within_its_bounds(rng):
    """Under gravity alone the contacts are soft: FIRE's step grows beyond the run's
    (the simulated time runs ahead of steps x dt), never beyond its longest, and the
    dynamics after it run at the run's own step again."""
    sim = _settling_pile(rng, 0.5)
    t0, steps = sim.time, 2000
    sim.run(steps)
    longest = min(sim.stable_time_step(0.5), FIRE_STIFFNESS_LIMIT / sim.highest_contact_frequency())
    assert longest > 1.5 * sim.dt  # the case tests something: soft contacts
    assert steps * sim.dt * 1.2 < sim.time - t0 <= steps * longest * (1 + 1e-9)
    sim.quench = False
    t1 = sim.time
    sim.run(100)
    assert sim.time - t1 == pytest.approx(100 * sim.dt, rel=1e-12)
    fixed = _settling_pile(np.random.default_rng(12345), 0.2)  # FIRE at the run's step
    t0 = fixed.time
    fixed.run(steps)
    assert fixed.time - t0 == pytest.approx(steps * fixed.dt, rel=1e-12)


def test_fire_step_is_held_by_stiff_contacts():
    """A sphere pressed hard between two (omega dt above FIRE_STIFFNESS_LIMIT at the
    run's step) keeps FIRE at the run's own step: a longer one is where a pressed bed
    gave way."""
    sim = make_sim(make_law(), gravity=0.0, fire_time_step_fraction=0.5)
    sim.add([[20 * R, 20 * R, (20 + 1.6 * k) * R] for k in range(3)], [R] * 3, [R / 1.06] * 3)
    assert sim.highest_contact_frequency() * sim.dt > FIRE_STIFFNESS_LIMIT
    sim.quench = True
    t0 = sim.time
    sim.run(500)
    assert sim.time - t0 == pytest.approx(500 * sim.dt, rel=1e-12)


def test_a_low_restitution_holds_fire_sooner():
    """At e = 0.1 the stiffness bound of FIRE's step shrinks with the run's step
    (contact.damping_step_factor): pressed spheres whose omega dt lies between the two
    bounds keep FIRE at the run's own step, where the undamped bound would have let it
    lengthen to ~5x the damping's edge (the damping rate D is ~3 omega_max in a
    pressed bed and 4.9x e = 0.5's: docs/model.md §4)."""
    from virtualwheel.dem.contact import damping_step_factor

    sim = make_sim(make_law(restitution=0.1), gravity=0.0, fire_time_step_fraction=0.5)
    sim.add([[20 * R, 20 * R, (20 + 1.5 * k) * R] for k in range(3)], [R] * 3, [R / 1.06] * 3)
    w_dt = sim.highest_contact_frequency() * sim.dt
    assert FIRE_STIFFNESS_LIMIT * damping_step_factor(0.1) < w_dt < FIRE_STIFFNESS_LIMIT
    sim.quench = True
    t0 = sim.time
    sim.run(500)
    assert sim.time - t0 == pytest.approx(500 * sim.dt, rel=1e-12)


@pytest.mark.parametrize("threads", [1, 2])
def test_wall_candidates_miss_no_wall_contact(threads):
    """The force loop looks for wall contacts only among the particles chosen at each
    rebuild. Looking at every particle instead must give the same run, bit for bit,
    through contacts with the floor, all four sides and the plate, and through
    rebuilds the moving plate asks for."""
    a, b = walled_pile(threads), walled_pile(threads)

    def every_particle(self=b, plate=None):
        type(self)._choose_wall_candidates(self, plate)
        self._near = wall_candidates([np.ones(self.count, bool)] * K.N_WALLS, self._chunks)

    b._choose_wall_candidates = every_particle
    b._rebuild()
    seen = set()
    for _ in range(25):
        ra, rb = a.run(10), b.run(10)
        seen.update(a.wall_contacts()[1].tolist())
        assert np.array_equal(a.x, b.x) and np.array_equal(a.wall_shear, b.wall_shear)
        assert ra == rb
    assert seen == {0, 1, 2, 3, 4, 5}
    assert len(np.unique(a._near[0])) < a.count  # the choice left some particles out


def test_pooled_arrays_are_aligned_and_apart():
    """Arrays carved from one block: the asked shapes and dtypes, C-contiguous, each on
    a cache line, none overlapping another, the first on a huge page; below the
    pooling size each is its own allocation (and none overlaps another either)."""
    specs = [((1000, 3), np.float64), ((1001,), np.uint8), ((500, 6, 3), np.float64),
             ((7,), np.int64)]
    big = hugepages.pooled([((shape[0] * 100,) + shape[1:], dtype) for shape, dtype in specs])
    small = hugepages.pooled(specs)
    for arrays, scale in ((big, 100), (small, 1)):
        spans = []
        for a, (shape, dtype) in zip(arrays, specs):
            assert a.shape == (shape[0] * scale,) + shape[1:] and a.dtype == dtype
            assert a.flags.c_contiguous
            assert scale == 1 or a.ctypes.data % hugepages.ALIGN == 0
            spans.append((a.ctypes.data, a.ctypes.data + a.nbytes))
        spans.sort()
        assert all(end <= start for (_, end), (start, _) in zip(spans, spans[1:]))
    assert big[0].ctypes.data % hugepages.HUGE_PAGE == 0
    assert all(a.base is big[0].base for a in big[1:])
    assert all(a.base is None for a in small)


@pytest.mark.parametrize("threads", [1, 2])
def test_pooled_arrays_give_the_same_run(threads, monkeypatch):
    """The engine's arrays carved from blocks (as a big bed's are) or allocated one by
    one (as this small one's): the same run, bit for bit, through rebuilds."""
    a, b = walled_pile(threads), walled_pile(threads)

    def pooled_run(sim, steps):
        with monkeypatch.context() as m:
            m.setattr(hugepages, "POOL_MIN_BYTES", 0)
            return sim.run(steps)

    for _ in range(10):
        ra, rb = a.run(25), pooled_run(b, 25)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.w, b.w) and ra == rb
    assert a.rebuild_count == b.rebuild_count > 2
    assert b.x.base is not None and b._mass.base is not None and b._shear.base is not None
    assert a.x.base is None and a._mass.base is None


@pytest.mark.parametrize("threads", [1, 2])
def test_an_exact_restore_goes_on_bit_for_bit(threads):
    """A resumed run (tests/test_resume.py, on one thread), on each thread count; without
    rolling resistance the rolling histories stay zero (tests/test_rolling.py with it)."""
    ca, _ = exact_restore_goes_on_bit_for_bit(threads, make_law())
    assert ca.roll is None and ca.wall_roll is None  # none kept


def test_an_older_checkpoint_restores_without_rolling_histories():
    """A checkpoint saved before the rolling histories and the rolling friction's
    parameter slot (none of the three) restores exactly and goes on as the saved run."""
    a = walled_pile(1)
    a.run(100)
    cp = a.checkpoint()
    old = replace(cp, roll=None, wall_roll=None, params=cp.params[:K.P_MU_ROLL])
    b = make_sim(make_law(), box_side=8.2 * R)
    b.restore(old, exact=True)
    a.run(100), b.run(100)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.w, b.w)
