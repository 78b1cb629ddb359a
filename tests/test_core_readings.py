"""The readings of the paper's stop criterion: hand-computed small cases, and one press
that goes on to every reading's stop against presses stopped by each reading."""

from dataclasses import replace

import numpy as np
import pytest

from virtualwheel.compression import CompressionSettings, press
from virtualwheel.core_readings import CORE_CRITERIA, core_contacts, reading_values
from virtualwheel.dem.contact import ContactLaw, ContactMaterial
from virtualwheel.dem.engine import Box, EngineSettings, Simulation
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking

THREADS = 1
"""One thread: the presses compared below must follow one path (one machine, one
thread count), and ``make test`` runs two test files side by side."""

R = 1.0639
"""Particle radius over grain radius of the 49 / 10 recipe (docs/model.md §3)."""


def values(*args) -> dict[str, float]:
    return dict(zip(CORE_CRITERIA, reading_values(*args)))


def test_three_particles_by_hand():
    """Particles 0 and 1 (radius R, grain 1) overlap so that their plane lies 0.98 from
    each centre (inside both cores, 2 % below R_g); particle 2 touches a wall only, its
    compressed radius there 0.999 (inside its core by 0.1 %); particle 3 touches
    nothing."""
    radius = np.full(4, R)
    core = np.ones(4)
    i, j = np.array([0]), np.array([1])
    d = np.array([[0.98, 0.98]])
    p, wall_rho = np.array([2]), np.array([0.999])
    v = values(radius, core, i, j, d, p, wall_rho)
    assert v["all"] == pytest.approx(3 / 4)  # particles 0, 1 and 2
    assert v["pairs"] == pytest.approx(2 / 4)
    assert v["contacts"] == pytest.approx(2 / 2)  # the pair and the wall contact
    assert v["contacts-pairs"] == pytest.approx(1.0)
    assert v["radius"] == pytest.approx(0.02) and v["radius-pairs"] == pytest.approx(0.02)
    # the mean of (R_g - rho)/R_g: 0.02, 0.02, 0.001, 1 - R with walls; 1 - R for 2 alone
    assert v["mean-overlap"] == pytest.approx((0.02 + 0.02 + 0.001 + (1 - R)) / 4)
    assert v["mean-overlap-pairs"] == pytest.approx((0.02 + 0.02 + 2 * (1 - R)) / 4)


def test_a_particle_counts_its_deepest_contact_once():
    """Particle 0 has two pair contacts, one in its core: one particle, half the
    contacts, its compressed radius the deeper plane's."""
    radius = np.full(3, R)
    core = np.ones(3)
    i, j = np.array([0, 0]), np.array([1, 2])
    d = np.array([[0.99, 1.05], [1.03, 1.04]])
    v = values(radius, core, i, j, d, np.zeros(0, int), np.zeros(0))
    assert v["all"] == v["pairs"] == pytest.approx(1 / 3)
    assert v["contacts"] == v["contacts-pairs"] == pytest.approx(1 / 2)
    assert v["radius"] == pytest.approx(0.01)
    assert v["mean-overlap"] == pytest.approx((0.01 - 0.04 - 0.05) / 3)


def test_the_engine_analysis_gives_the_same_values():
    """core_contacts on a simulation: two particles pressed together and one on the
    floor give the readings computed by hand from the geometry."""
    bond = ContactMaterial(6.2e9, 0.3)
    law = ContactLaw(bond, bond)
    r = 1.7e-4
    rg = r / R
    sim = Simulation(Box(40 * r, 40 * r, 400 * r), law, 3690.0, 1e-8,
                     EngineSettings(skin=0.1 * r))
    gap = 1.96 * rg  # centre distance: each plane at 0.98 R_g
    sim.add([[10 * r, 10 * r, 20 * r], [10 * r + gap, 10 * r, 20 * r],
             [30 * r, 30 * r, r - 0.02 * r]], [r, r, r], [rg, rg, rg])
    core = core_contacts(sim)
    # the wall of bond: the particle gives half the approach, rho = r - 0.01 r
    rho_wall = r - 0.5 * 0.02 * r
    assert core.share_of("all") == pytest.approx(2 / 3)
    assert core.share_of("radius") == pytest.approx(0.02, rel=1e-9)
    assert core.share_of("mean-overlap") == pytest.approx(
        (0.04 + (rg - rho_wall) / rg) / 3, rel=1e-9)
    assert core.share_of("contacts") == pytest.approx(1 / 2)
    assert core.readings[0] == core.share and core.readings[1] == core.pair_share


@pytest.fixture(scope="module")
def bed():
    return pour(mix_of(parse_marking("A46K5V")), np.random.default_rng(3),
                PackingSettings(n_edge=7, frames=0), threads=THREADS)


@pytest.fixture(scope="module")
def survey(bed):
    return press(bed, CompressionSettings(core_criterion="all", press_on_to_every_reading=True,
                                          keep_reading_states=True,
                                          pressure_limit=SURVEY_LIMIT), threads=THREADS)


SURVEY_LIMIT = 20e6
"""Pa: where the survey ends. The readings of shares and of one particle pass below it
on this bed (7-15 N/mm²); the mean particle's does not before ~35 N/mm², and a press to
there would double the test's time, so it is tested to be absent."""


def test_one_press_gives_every_readings_stop(survey):
    """Pressed on past its stop, the press records where every reading passes 0.5 %;
    the criterion's own reading stops where the press did, each stop carries its bed,
    and the readings' values grow from the first record to the last."""
    stops = {s.criterion: s for s in survey.reading_stops}
    assert set(stops) == set(CORE_CRITERIA) - {"mean-overlap", "mean-overlap-pairs"}
    assert survey.beyond.pressure[-1] >= SURVEY_LIMIT  # pressed on to the limit, no further
    assert stops["all"].compression_percent == survey.max_feasible_percent
    assert stops["all"].plate_pressure == survey.max_feasible_pressure
    assert stops["pairs"].compression_percent >= stops["all"].compression_percent
    for s in stops.values():
        assert s.snapshot is not None and s.snapshot.label == s.criterion
        assert s.snapshot.compression_percent == s.compression_percent
        assert s.floor_pressure > 0 and s.mean_pressure == pytest.approx(
            (s.plate_pressure + s.floor_pressure) / 2)
    # a reading over pairs alone never passes before its whole (its particles' compressed
    # radii are no smaller); the share of contacts is a ratio of other counts, not bound so
    for whole, alone in (("all", "pairs"), ("radius", "radius-pairs")):
        assert stops[alone].compression_percent >= stops[whole].compression_percent
    assert survey.beyond is not None
    assert survey.beyond.compression_percent[0] > survey.record.compression_percent[-1]


@pytest.mark.parametrize("criterion", ["contacts", "radius-pairs"])
def test_a_press_stopped_by_a_reading_stops_where_the_survey_saw_it(bed, survey, criterion):
    """A press whose criterion is one reading follows the survey's path (one machine,
    one thread count) and stops exactly at that reading's stop."""
    one = press(bed, replace(survey.settings, core_criterion=criterion,
                             press_on_to_every_reading=False, keep_reading_states=False),
                threads=THREADS)
    stop = survey.reading_stop(criterion)
    assert one.stop_reason == "maximum feasible compression"
    assert one.max_feasible_percent == stop.compression_percent
    assert one.max_feasible_pressure == stop.plate_pressure


def test_time_step_in_seconds(bed):
    """A time step given in seconds is the press's time step."""
    r = press(bed, CompressionSettings(time_step=1e-7, target_percent=0.5), threads=THREADS)
    assert r.time_step == 1e-7
    with pytest.raises(ValueError, match="time_step"):
        CompressionSettings(time_step=-1.0)
