"""The LAMMPS backend: the same law (one pair against the analytic restitution, a bed
at rest on the floor), the same press as the embedded engine within a stated
tolerance, and the command under MPI. Skipped where the extra is not installed
(``pip install "virtualwheel[lammps]"``; ``make test`` installs it)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from virtualwheel.compression import CompressionSettings, press
from virtualwheel.dem.backends import engine_factory
from virtualwheel.dem.engine import Box, EngineSettings, stable_time_step
from virtualwheel.dem.lammps_engine import LammpsSimulation, lammps_available
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking

from conftest import RHO, R, make_law

needs_lammps = pytest.mark.skipif(not lammps_available(),
                                  reason="the lammps extra is not installed")

RESTITUTION_TOLERANCE = 0.01
"""The rebound of one head-on pair: the engines share the damping law, LAMMPS is
handed the e' that gives the exact alpha (lammps_restitution); what is left is the
time step's error on the rebound speed, ~0.2 % at 0.2 T_R: allow 1 %."""
PRESS_TOLERANCE = 0.10
"""Median over three seeds of the relative difference of the compression reached at
0.25, 0.5, 1 and 2 N/mm² (the median, not the mean: some beds give way or hold at
~50 kPa by chance; seed 3's bed of 2026-12-14 midday, 317 particles, reached
0.25 N/mm² at 3.26 % on the embedded engine's 1 thread, 3.99 % on 2, 5.56 % at half
the plate speed and 5.81 % on LAMMPS: +56 % in one seed, which a three-seed mean
cannot absorb). At this size (n_edge 7, ~320 particles) a paired run is
chaotic: the same bed pressed by the embedded engine on 1 and on 2 threads differs
by 3.0 % (SD over six seeds), LAMMPS from it by -3.0 % +- 1.5 % (mean +- SE, SD
3.6 %, six seeds, single seeds -7.8 ... +0.5 %; benchmarks/HISTORY.md); halving the
time step or the plate speed moves the embedded curve by up to 9 % at this size.
10 % is the measured offset (-3.0 %) plus about three standard errors of a
three-seed median (1.16 x the mean's: 2.4 %). What it catches is a wrong stiffness,
wall or plate: Hertz contacts compress as (p / E)^(2/3), so a modulus off by 2x
would move the compression above the loose top by ~37 %. It does not see the
damping: LAMMPS' own Tsuji fit (a restitution of 0.65 for 0.5) moved the mean by
-3.0 %, within chaos; the pair test above is the one that catches that."""
PRESSURES = (0.25e6, 0.5e6, 1e6, 2e6)
PRESS_TO = 1.1 * PRESSURES[-1]
"""The presses of the comparison stop just past its highest pressure, Pa."""
WEIGHT_TOL = 0.02
"""As tests/test_packing.py: a drained bed rests, up to the last particles' creep."""


def _lammps_sim(box_side=12 * R, **kw):
    law = make_law(**kw)
    dt = stable_time_step(R, RHO, law)
    return LammpsSimulation(Box(box_side, box_side, 200 * R), law, RHO, dt,
                            EngineSettings(skin=0.1 * R), side_wall_forces=True)


@needs_lammps
def test_one_pair_rebounds_with_the_set_restitution():
    sim = _lammps_sim()
    v0 = 0.1
    z = 100 * R
    sim.lmp.command("unfix vwgrav")  # a free pair
    sim.add(np.array([[5 * R, 6 * R, z], [7.2 * R, 6 * R, z]]), np.full(2, R),
            np.full(2, 0.9 * R), np.array([[v0, 0, 0], [-v0, 0, 0]]))
    for _ in range(40):
        sim.run(50)
        if sim.v[0, 0] < 0 and np.linalg.norm(sim.x[0] - sim.x[1]) > 2 * R:
            break
    e = -sim.v[0, 0] / v0
    assert e == pytest.approx(0.5, rel=RESTITUTION_TOLERANCE)


@needs_lammps
def test_a_lift_adds_its_speed_to_every_particle():
    """A tap (packing's taps) on LAMMPS: every vertical velocity grows by the lift."""
    sim = _lammps_sim()
    sim.add(np.array([[6 * R, 6 * R, 100 * R], [4 * R, 6 * R, 50 * R]]), np.full(2, R),
            np.full(2, 0.9 * R), np.array([[0.01, 0, 0], [0, 0, -0.02]]))
    sim.lift(0.08)
    assert sim.v == pytest.approx(np.array([[0.01, 0, 0.08], [0, 0, 0.06]]), abs=1e-15)


@needs_lammps
def test_the_tsuji_fit_as_handed_to_lammps_gives_the_exact_alpha():
    from virtualwheel.dem.contact import tsuji_alpha
    from virtualwheel.dem.lammps_engine import TSUJI_FIT, lammps_restitution

    for e in (0.35, 0.5, 0.9):
        ep = lammps_restitution(e)
        assert sum(c * ep ** k for k, c in enumerate(TSUJI_FIT)) == pytest.approx(
            tsuji_alpha(e), rel=1e-9)
    assert lammps_restitution(0.5) == pytest.approx(0.297, abs=0.002)
    with pytest.raises(ValueError, match="beyond what LAMMPS' tsuji fit reaches"):
        lammps_restitution(0.2)  # alpha 1.64: the fit ends at 1.27


@needs_lammps
def test_a_drained_bed_rests_on_floor_and_walls():
    """The embedded engine's drained bed on LAMMPS: floor and side walls carry its weight
    (the same check as tests/test_packing.py, the same tolerance)."""
    mix = mix_of(parse_marking("A46K5V"))
    bed = pour(mix, np.random.default_rng(1), PackingSettings(n_edge=6, frames=0))
    dt = stable_time_step(float(bed.checkpoint.radii.min()), mix.particle_density, mix.law)
    sim = LammpsSimulation(Box(bed.side, bed.side, bed.side * 4), mix.law,
                           mix.particle_density, dt,
                           EngineSettings(skin=0.05 * mix.mean_particle_diameter),
                           side_wall_forces=True)
    sim.restore(bed.checkpoint)
    sim.run(5000)
    st = sim.run(40000)
    weight = float(sim.mass.sum()) * sim.settings.gravity
    assert st.floor_force + st.side_wall_vertical_force == pytest.approx(weight, rel=WEIGHT_TOL)
    assert st.floor_force > 0.5 * weight


STATIC_OVERLAP_TOL = 1e-3
"""A sphere settled on a floor: the damped oscillation about the static overlap
(period ~240 steps, the amplitude halved every half period at e = 0.5) has died out
to far below this after 20 000 steps."""


@pytest.mark.parametrize("name", ["embedded", "lammps"])
def test_a_sphere_rests_on_a_steel_floor_as_hertz_says(name):
    """A bond particle at rest on a steel floor under gravity, in both engines: the
    overlap is Hertz's static one, delta = (3 m g / (4 E* sqrt(R)))^(2/3), with E* of
    bond on steel (LAMMPS handed the wall material that gives it,
    lammps_engine.wall_material_for_lammps)."""
    from virtualwheel.dem.contact import ContactLaw, ContactMaterial, effective_moduli

    if name == "lammps" and not lammps_available():
        pytest.skip("the lammps extra is not installed")
    bond, steel = ContactMaterial(6.2e9, 0.3), ContactMaterial(210e9, 0.3)
    law = ContactLaw(bond, steel)
    dt = stable_time_step(R, RHO, law)
    sim = engine_factory(name)(Box(12 * R, 12 * R, 200 * R), law, RHO, dt,
                               EngineSettings(skin=0.1 * R))
    sim.add(np.array([[6 * R, 6 * R, R]]), np.full(1, R), np.full(1, 0.9 * R))
    sim.run(20000)
    e_star, _ = effective_moduli(bond, steel)
    m = RHO * 4 / 3 * np.pi * R ** 3
    delta = (3 * m * sim.settings.gravity / (4 * e_star * np.sqrt(R))) ** (2 / 3)
    assert R - sim.x[0, 2] == pytest.approx(delta, rel=STATIC_OVERLAP_TOL)


def test_lammps_walls_get_the_two_materials_moduli():
    """LAMMPS' wall mixing, E* = E/(2(1-nu²)) and G* = E/(4(2-nu)(1+nu)) of the one
    material it is given, applied to the material the backend hands it, gives the
    two-material E* and G* (here of unequal Poisson ratios too)."""
    from virtualwheel.dem.contact import ContactLaw, ContactMaterial, effective_moduli
    from virtualwheel.dem.lammps_engine import wall_material_for_lammps

    for particle, wall in ((ContactMaterial(6.2e9, 0.3), ContactMaterial(210e9, 0.3)),
                           (ContactMaterial(6.2e9, 0.2), ContactMaterial(70e9, 0.35)),
                           (ContactMaterial(6.2e9, 0.3), ContactMaterial(6.2e9, 0.3))):
        m = wall_material_for_lammps(ContactLaw(particle, wall))
        e_star, g_star = effective_moduli(particle, wall)
        nu = m.poisson_ratio
        assert m.youngs_modulus / (2 * (1 - nu * nu)) == pytest.approx(e_star, rel=1e-12)
        assert m.youngs_modulus / (4 * (2 - nu) * (1 + nu)) == pytest.approx(g_star, rel=1e-12)
    # a wall of the particles' own material is handed that material
    assert (m.youngs_modulus, m.poisson_ratio) == pytest.approx((6.2e9, 0.3), rel=1e-12)


@needs_lammps
def test_both_engines_press_a_bed_alike():
    mix = mix_of(parse_marking("A60K5V"))
    rel = []
    for seed in (1, 2, 3):
        bed = pour(mix, np.random.default_rng(seed), PackingSettings(n_edge=7, frames=0))
        curves = []
        for name in ("embedded", "lammps"):
            r = press(bed, CompressionSettings(levels_of_max_percent=(),
                                               pressure_limit=PRESS_TO),
                      engine=engine_factory(name))
            assert r.stop_reason == "pressure limit"
            rec = r.record
            curves.append(np.interp(PRESSURES, np.maximum.accumulate(rec.pressure),
                                    rec.compression_percent))
        rel.append(np.mean(curves[1] / curves[0] - 1.0))
    assert abs(float(np.median(rel))) < PRESS_TOLERANCE, rel


FEWER_RECORDS = """\
[compression]
record_every = "0.2 %"
keep_every = "0.2 %"
"""
"""A record (a LAMMPS run of its own) every 0.2 % instead of 0.02 % (the default reading,
pairs, presses on past no stop): the two-rank files are tested, not the curve's
resolution."""


@needs_lammps
def test_press_on_two_mpi_ranks_writes_the_usual_files(tmp_path):
    out = tmp_path / "p"
    env = dict(os.environ)
    env.pop("VIRTUALWHEEL_MPI_CHILD", None)
    config = tmp_path / "fewer-records.toml"
    config.write_text(FEWER_RECORDS)
    res = subprocess.run([sys.executable, "-m", "virtualwheel.cli", "press", "A60K5V",
                          "--n-edge", "5", "--engine", "lammps", "--np", "2", "--quiet",
                          "--config", str(config), "--out", str(out)],
                         capture_output=True, text=True, env=env, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads((out / "press.json").read_text())
    assert summary["results"]["max_feasible_compression_percent"] > 0
    assert summary["engine"] == "lammps" and summary["mpi_ranks"] == 2
    assert res.stdout.count("maximum feasible compression") == 1  # rank 0 alone speaks
    assert (out / "compression.csv").stat().st_size > 0
    assert len(list((out / "snapshots").glob("*.npz"))) == 6


def test_without_lammps_the_engine_says_how_to_install(monkeypatch):
    import virtualwheel.dem.lammps_engine as le

    monkeypatch.setitem(sys.modules, "lammps", None)  # import lammps now fails
    with pytest.raises(le.LammpsUnavailableError, match=r'pip install "virtualwheel\[lammps\]"'):
        le._load_lammps()
