"""How long may FIRE's time step grow? One pour (the same bed before the drain for
every variant: the fill uses no FIRE), then for each longest FIRE step (a fraction
of the smallest particle's Rayleigh time; 0.2 = the run's own step, FIRE at a fixed
step as before) the press with the paper's levels (0-100 % of the maximum feasible
compression) and the relaxation of the levels taken above the quasi-static
inertial number; with ``--drain-too`` the drain before it as well. Prints the steps
each part took and what the bed and the levels came to, for RESULTS.md.

    python benchmarks/validation/fire_step.py --fire 0.2 0.5 --drain-too
    python benchmarks/validation/fire_step.py --top-of out/press/snapshots/m100.npz --fire 0.2 0.5

``--top-of SNAPSHOT`` instead relaxes that snapshot (the positions of a pressed
level, put in at rest) at its held plate with each longest FIRE step: does a
long step hold where the contacts are stiffest? Prints steps, the plate pressure
after the relaxation and how far the variants' particles end apart.

Takes about 45 min on 2 cores (one pour, then a drain per FIRE step; 2026-12-14
03:00-03:46).
"""

import argparse
import time
from dataclasses import replace

import numpy as np

from virtualwheel.compression import CompressionSettings, press, relax_at_plate
from virtualwheel.convergence import summarise
from virtualwheel.dem.engine import Box, EngineSettings, Simulation, stable_time_step
from virtualwheel.states.snapshot import load_snapshot
from virtualwheel.mix import mix_of
from virtualwheel.packing import PackingSettings, pour
from virtualwheel.spec import parse_marking
from virtualwheel.units import N_PER_MM2, PSI

ap = argparse.ArgumentParser()
ap.add_argument("--marking", default="C46K5V")
ap.add_argument("--n-edge", type=int, default=25)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--fire", type=float, nargs="+", default=[0.2, 0.35, 0.5])
ap.add_argument("--drain-too", action="store_true",
                help="give the drain the same longest FIRE step (its default: its own step)")
ap.add_argument("--levels-of-max", type=float, nargs="+",
                default=[0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100])
ap.add_argument("--top-of", help="relax this snapshot file instead (see above)")
a = ap.parse_args()

mix = mix_of(parse_marking(a.marking))


def engine_with(fraction):
    def make(box, law, rho, dt, settings):
        return Simulation(box, law, rho, dt, replace(settings, fire_time_step_fraction=fraction))
    return make


def relax_snapshot(path: str) -> None:
    snap, _ = load_snapshot(path)
    cs = CompressionSettings()
    dt = stable_time_step(float(snap.radii.min()), mix.particle_density, mix.law,
                          cs.time_step_fraction)
    box = Box(lx=snap.side, ly=snap.side, ceiling=4 * snap.plate_height)
    print(f"{path}: {snap.count} particles, c {snap.compression_percent:.3f} %, "
          f"{snap.pressure / N_PER_MM2:.3f} N/mm² as pressed", flush=True)
    ends = {}
    for fraction in a.fire:
        sim = Simulation(box, mix.law, mix.particle_density, dt,
                         EngineSettings(skin=cs.skin_fraction * mix.mean_particle_diameter,
                                        threads=a.threads, fire_time_step_fraction=fraction))
        sim.add(snap.positions, snap.radii, snap.grain_radii)
        t = time.perf_counter()
        steps = relax_at_plate(sim, snap.plate_height, cs.relax_energy_ratio,
                               cs.max_relax_steps, mix.mean_particle_diameter)
        sim.quench = False
        p = sim.run(1).plate_force / snap.side ** 2
        st = sim.state()
        ends[fraction] = st.positions
        gap = np.abs(st.positions - ends[a.fire[0]]).max() / mix.mean_particle_diameter
        print(f"  FIRE up to {fraction:g} T_R: {steps} steps ({time.perf_counter() - t:.0f} s), "
              f"plate {p / N_PER_MM2:.3f} N/mm², {len(sim.contact_pairs()[0])} contacts, "
              f"largest position difference from {a.fire[0]:g} T_R {gap:.2e} d", flush=True)


if a.top_of:
    relax_snapshot(a.top_of)
    raise SystemExit
print(f"{a.marking}, n_edge {a.n_edge}, seed {a.seed}, threads {a.threads}", flush=True)


def drained_bed(engine):
    t0 = time.perf_counter()
    bed = pour(mix, np.random.default_rng(a.seed), PackingSettings(n_edge=a.n_edge, frames=0),
               threads=a.threads, engine=engine)
    return bed, time.perf_counter() - t0


shared = None if a.drain_too else drained_bed(Simulation)  # the drain at its own step
for fraction in a.fire:
    engine = engine_with(fraction)
    bed, t_bed = drained_bed(engine) if a.drain_too else shared
    settings = replace(CompressionSettings(), levels_of_max_percent=tuple(a.levels_of_max))
    t1 = time.perf_counter()
    r = press(bed, settings, threads=a.threads, engine=engine)
    t_press = time.perf_counter() - t1
    s = summarise(f"{fraction:g}", a.seed, r)
    relaxed = {x.label: x.relaxation_steps for x in r.snapshots if x.relaxation_steps}
    low = {x.label: (len(x.contacts), int((x.contact_counts() == 0).sum())) for x in r.snapshots
           if x.label in ("m0", "m10", "m20", "m30")}
    print(f"\nFIRE up to {fraction:g} T_R: drained in {bed.drain_steps} steps, "
          f"pour {bed.wall_seconds['pour']:.0f} s, drain {bed.wall_seconds['drain']:.0f} s; "
          f"press {s.steps} steps, relaxations {relaxed}, press + relaxations "
          f"{t_press:.0f} s (bed {t_bed:.0f} s)", flush=True)
    print("  c at 0.5/1/2/4 N/mm² (%): " + " / ".join(f"{c:.3f}" for c in s.compression_at)
          + f"; max {s.max_percent:.3f} % at {s.max_pressure / PSI:.0f} PSI", flush=True)
    print("  contacts, particles without one: "
          + ", ".join(f"{k} {c} / {n}" for k, (c, n) in low.items()), flush=True)
