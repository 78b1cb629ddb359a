"""The press: units, stop rules, snapshots at levels, snapshot files."""

from dataclasses import replace

import numpy as np
import pytest

from virtualwheel.compression import (CompressionSettings, contact_plane_distances,
                                      core_contacts, press, touching_pairs)
from virtualwheel.dem.engine import Box, EngineSettings, Simulation
from virtualwheel.states.snapshot import SnapshotFormatError, load_snapshot, save_snapshot
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking
from virtualwheel.units import N_PER_MM2, PSI

THREADS = 1
"""A bed of ~500 particles gains nothing from a second thread (tests/test_convergence.py),
and ``make test`` runs two test files side by side on the two cores."""


@pytest.fixture(scope="module")
def bed():
    return pour(mix_of(parse_marking("A46K5V")), np.random.default_rng(3),
                PackingSettings(n_edge=8, frames=2), threads=THREADS)


@pytest.fixture(scope="module")
def pressed(bed):
    return press(bed, CompressionSettings(levels_percent=(1.0, 2.0, 99.0),
                                          levels_of_max_percent=(0.0, 50.0, 100.0)),
                 threads=THREADS)


def test_press_reaches_the_maximum_feasible_compression(pressed):
    r = pressed
    assert r.stop_reason == "maximum feasible compression"
    rec = r.record
    assert rec.core_share[-1] > 0.005 >= rec.core_share[-2]
    assert r.max_feasible_percent == pytest.approx(rec.compression_percent[-1])
    # pressure is plate force over the mould's cross-section
    assert np.allclose(rec.pressure, rec.plate_force / r.side ** 2)
    # compression rises monotonically once the plate has crossed its start gap
    c = rec.compression_percent
    assert np.all(np.diff(c[c > 0]) > 0)
    assert rec.pressure[-1] > 10 * np.median(rec.pressure[rec.pressure > 0][:10])
    # quasi-static once loaded: the adaptive plate keeps I at its target
    loaded = rec.pressure > 0.2 * N_PER_MM2
    assert np.all(rec.inertial_number[loaded] < 1e-3)


def test_snapshots_at_levels(pressed):
    by = {s.label: s for s in pressed.snapshots}
    assert by["c1"].compression_percent >= 1.0 and by["c2"].compression_percent >= 2.0
    assert "c99" not in by  # not reached: reported, not faked
    c_max = pressed.max_feasible_percent
    assert by["m100"].compression_percent == pytest.approx(c_max)
    assert by["m50"].compression_percent >= 0.5 * c_max
    assert by["m50"].compression_percent <= 0.5 * c_max + 2 * pressed.settings.keep_every_percent
    assert by["m0"].compression_percent < pressed.settings.keep_every_percent
    # the pressed bed has more contacts than the poured one (not monotone on the
    # way: the plate first flattens the loose top, which can open contacts)
    assert len(by["m0"].contacts) < len(by["m100"].contacts)
    assert len(by["m50"].contacts) < len(by["m100"].contacts)


def test_unsteady_snapshots_are_relaxed_at_the_held_plate(bed, pressed):
    # a level taken while the bed moves (non-affine kinetic energy above its share of
    # the elastic energy) is relaxed; the others are the press's own states
    by = {s.label: s for s in pressed.snapshots}
    limit = pressed.settings.relax_kinetic_ratio
    for s in pressed.snapshots:
        assert (s.relaxation_steps > 0) == (not s.kinetic_ratio <= limit), s.label
    assert by["c1"].relaxation_steps > 0 and by["m100"].relaxation_steps == 0
    # the press curve records the ratio; under load it is quasi-static
    rec = pressed.record
    loaded = rec.pressure > 0.2 * N_PER_MM2
    assert np.all(rec.kinetic_ratio[loaded] < limit)
    assert rec.kinetic_ratio[-1] == pytest.approx(by["m100"].kinetic_ratio)
    moving = {s.label: s for s in press(bed, replace(pressed.settings,
                                                     relax_unsteady_snapshots=False),
                                        threads=THREADS).snapshots}
    for label in ("c1", "c2"):
        relaxed, unrelaxed = by[label], moving[label]
        assert relaxed.compression_percent == unrelaxed.compression_percent
        # the plate met the loose top at its approach speed and threw particles into
        # flight; at rest they touch again (measured: 112 -> 24 without a contact at
        # c1; 9 at m0, where the plate has only just met the bed). Half is a wide margin
        free = [int(np.sum(s.contact_counts() == 0)) for s in (relaxed, unrelaxed)]
        assert free[0] < 0.5 * free[1], (label, free)
        # positions still belong to their radii: no overlap beyond a press's
        d = np.linalg.norm(relaxed.positions[relaxed.contacts[:, 0]]
                           - relaxed.positions[relaxed.contacts[:, 1]], axis=1)
        r = relaxed.radii
        overlap = (r[relaxed.contacts[:, 0]] + r[relaxed.contacts[:, 1]] - d) / r.min()
        assert overlap.max() < 0.05
        assert np.all(relaxed.positions[:, 2] + r <= relaxed.plate_height + 0.05 * r.min())
    # levels at and beyond the quasi-static point are the same either way
    assert np.array_equal(by["m100"].positions, moving["m100"].positions)


def test_snapshot_contacts_are_the_geometric_ones(pressed):
    s = pressed.snapshots[-1]
    d = np.linalg.norm(s.positions[:, None] - s.positions[None], axis=2)
    i, j = np.triu_indices(s.count, 1)
    touch = d[i, j] < s.radii[i] + s.radii[j]
    assert {tuple(p) for p in s.contacts} == set(zip(i[touch], j[touch]))
    di = s.plane_distances[:, 0]
    a, b = s.contacts.T
    # radical plane: R_i² - d_i² = R_j² - d_j² (the neck radius seen from both sides)
    assert np.allclose(s.radii[a] ** 2 - di ** 2, s.radii[b] ** 2 - s.plane_distances[:, 1] ** 2)


def test_contact_plane_of_equal_spheres_is_halfway():
    d = contact_plane_distances(np.array([1.8]), np.array([1.0]), np.array([1.0]))
    assert np.allclose(d, [[0.9, 0.9]])


def test_touching_pairs_small_case():
    x = np.array([[0, 0, 0], [1.9, 0, 0], [5, 0, 0]], float)
    pairs, r = touching_pairs(x, np.ones(3))
    assert pairs.tolist() == [[0, 1]] and r == pytest.approx([1.9])


def test_snapshot_file_roundtrip_and_corruption(pressed, tmp_path):
    by = {s.label: s for s in pressed.snapshots}
    for s in (by["max"], by["c1"], by["m0"]):  # m0: I infinite (no load on the plate)
        f = tmp_path / "s.npz"
        save_snapshot(f, s, {"marking": "A46K5V"})
        back, meta = load_snapshot(f)
        assert np.array_equal(back.positions, s.positions)
        assert np.array_equal(back.contacts, s.contacts)
        assert back.compression_percent == s.compression_percent and meta["marking"] == "A46K5V"
        assert (back.relaxation_steps, back.inertial_number) == (s.relaxation_steps,
                                                                 s.inertial_number)
    raw = f.read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(SnapshotFormatError, match="cut.npz"):
        load_snapshot(tmp_path / "cut.npz")
    with pytest.raises(SnapshotFormatError, match="no such"):
        load_snapshot(tmp_path / "missing.npz")


def test_pressure_units():
    assert 35 * N_PER_MM2 / PSI == pytest.approx(5076.3, rel=1e-4)  # Table 1: ~5000 PSI


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="level"):
        CompressionSettings(levels_of_max_percent=(120.0,))
    with pytest.raises(ValueError, match="strain rates"):
        CompressionSettings(min_strain_rate=2.0, max_strain_rate=1.0)
    with pytest.raises(ValueError, match="relax_criterion"):
        CompressionSettings(relax_criterion="plate")
    with pytest.raises(ValueError, match="relax_kinetic_ratio"):
        CompressionSettings(relax_kinetic_ratio=0.0)
    with pytest.raises(ValueError, match="converged up to 0.2"):
        CompressionSettings(time_step_fraction=0.25)


def test_a_time_step_longer_than_the_converged_one_is_refused(bed):
    """A fixed step in seconds is checked against the bed's smallest particle: 1.25x
    the longest converged step is refused before the press starts; the longest runs."""
    from virtualwheel.compression import MAX_PRESS_TIME_STEP_FRACTION
    from virtualwheel.dem.engine import stable_time_step

    longest = stable_time_step(float(bed.checkpoint.radii.min()), bed.mix.particle_density,
                               bed.mix.law, MAX_PRESS_TIME_STEP_FRACTION)
    with pytest.raises(ValueError, match="0.25 of the smallest particle's Rayleigh"):
        press(bed, CompressionSettings(time_step=1.25 * longest), threads=THREADS)
    r = press(bed, CompressionSettings(time_step=longest, target_percent=0.5), threads=THREADS)
    assert r.time_step == longest


def test_pressure_limit_stops_the_press(bed):
    r = press(bed, CompressionSettings(pressure_limit=0.5 * N_PER_MM2,
                                       levels_of_max_percent=(50.0,)), threads=THREADS)
    assert r.stop_reason == "pressure limit"
    assert r.record.pressure[-1] >= 0.5 * N_PER_MM2 > r.record.pressure[-2]
    assert r.max_feasible_percent is None
    # a level in % of a maximum that was never reached is not invented
    assert [s.label for s in r.snapshots] == ["final"]


def test_target_compression_stops_the_press(bed):
    r = press(bed, CompressionSettings(target_percent=1.5, levels_percent=(1.0,)),
              threads=THREADS)
    assert r.stop_reason == "target compression"
    assert 1.5 <= r.record.compression_percent[-1] < 1.5 + 0.1
    assert [s.label for s in r.snapshots] == ["c1", "final"]


@pytest.mark.parametrize("wall", ["bond", "steel"])
def test_a_wall_contact_reaches_the_core_by_the_particles_share_of_the_approach(wall):
    """A particle on the floor: its own surface gives way by its share s of the approach
    delta (the rest is the wall's), so the contact reaches its core when s delta
    passes R - R_g: 0.06 R (R/R_g = 1.0639) over s = 1/2 for a wall of bond, 210/216.2
    for steel. Just short of it nothing is counted, just past it the floor is."""
    from virtualwheel.dem.contact import ContactLaw, ContactMaterial
    from virtualwheel.dem.engine import WALL_FLOOR

    bond = ContactMaterial(6.2e9, 0.3)
    law = ContactLaw(bond, bond if wall == "bond" else ContactMaterial(210e9, 0.3))
    share = 0.5 if wall == "bond" else 210 / 216.2
    r = 1.7e-4
    rg = r / 1.0639
    limit = (r - rg) / share
    assert WALL_FLOOR == 0
    for delta, reached in ((0.99 * limit, 0), (1.01 * limit, 1)):
        sim = Simulation(Box(40 * r, 40 * r, 400 * r), law, 3690.0, 1e-8, EngineSettings(skin=0.1 * r))
        sim.add([[20 * r, 20 * r, r - delta]], [r], [rg])
        core = core_contacts(sim)
        assert (core.any, core.floor, core.pairs, core.plate, core.side_walls) == \
            (reached, reached, 0, 0, 0), (wall, delta / r)
        assert core.max_overlap_ratio == pytest.approx(delta / r, rel=1e-9)


def test_what_stopped_the_press_and_where_the_walls_would_have(bed, pressed):
    """The stop's record names the contacts in grain cores by kind. The default reading
    counts particle pairs alone; counting the mould's walls and plate too ("all")
    stops the same path (one machine, one thread count) earlier, exactly where the
    default press saw that reading pass, and pressed on from there, pairs alone pass
    the share exactly at the default's stop."""
    limit = pressed.settings.core_share_limit
    core = pressed.stop_contacts
    assert pressed.settings.core_criterion == "pairs"
    assert core.pairs == round(pressed.record.core_share[-1] * core.particles)
    assert core.pairs > limit * core.particles
    assert max(core.pairs, core.floor, core.side_walls, core.plate) <= core.any <= \
        core.pairs + core.floor + core.side_walls + core.plate
    assert pressed.pairs_alone_percent is None  # nothing to press on to
    walls = pressed.reading_stop("all")
    assert walls.compression_percent <= pressed.max_feasible_percent
    counted = press(bed, replace(pressed.settings, core_criterion="all"), threads=THREADS)
    assert counted.stop_reason == "maximum feasible compression"
    assert counted.max_feasible_percent == walls.compression_percent
    assert counted.max_feasible_pressure == walls.plate_pressure
    core = counted.stop_contacts
    assert core.any == round(counted.record.core_share[-1] * core.particles)
    assert core.any > limit * core.particles
    assert core.pairs == round(counted.record.pair_core_share[-1] * core.particles)
    assert counted.pairs_alone_percent == pressed.max_feasible_percent
    assert counted.pairs_alone_pressure == pressed.max_feasible_pressure
    assert counted.pairs_alone_contacts.pair_share > limit
    with pytest.raises(ValueError, match="core_criterion"):
        CompressionSettings(core_criterion="walls")
