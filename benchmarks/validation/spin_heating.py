"""Where a pressed bed's spins stop staying still: the explicit damping's edge.

The force loop takes the damping from the half-step velocity, so a mode whose damping
rate D exceeds ~2 / dt grows (contact.damping_step_factor). A bed of (grit, seed) is
poured (a pour variant of press_sensitivity.py, --variant; its law) and pressed to
its densest reading's stop (``contacts-pairs``); that state is put at rest under its
held plate with restitution e and run for --time at multiples of the engine's own
step for e. Printed per run: dt x Simulation.highest_damping_rate() and the spins'
kinetic energy (J) at the first and the last of ten windows. Past the edge the spins heat without end: the
energy grows or holds orders of magnitude above the still bed's.

    python benchmarks/validation/spin_heating.py --grit 20 --seed 0 --n-edge 15 \\
        --restitutions 0.5 0.1 --steps 0.5 1 1.25 1.66

(1.66 at e = 0.1 is the step of the two-body factor used before, 0.34 / 0.205.)
About 1.5 min on one thread for the command above with its bed cached (n_edge 15);
the results are in benchmarks/RESULTS.md and benchmarks/HISTORY.md.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from virtualwheel.compression import CompressionSettings, press
from virtualwheel.dem.engine import Box, EngineSettings, Simulation, stable_time_step

sys.path.insert(0, str(Path(__file__).parent))
from press_sensitivity import _bed  # noqa: E402  (the same cached beds)

WINDOWS = 10


def spin_energy(sim: Simulation) -> float:
    inertia = 0.4 * sim.mass * sim.radius ** 2
    return float(0.5 * np.sum(inertia * np.sum(sim.w ** 2, axis=1)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--grit", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-edge", type=int, default=15)
    ap.add_argument("--variant", default="steel",
                    help="a pour variant of press_sensitivity.py (its bed and law)")
    ap.add_argument("--restitutions", type=float, nargs="+", default=[0.5, 0.1])
    ap.add_argument("--steps", type=float, nargs="+", default=[0.5, 1.0, 1.25, 1.66],
                    help="multiples of the engine's own step for each restitution")
    ap.add_argument("--time", type=float, default=1.4e-3, help="simulated seconds a run")
    ap.add_argument("--out", default="benchmarks/out/sensitivity")
    a = ap.parse_args()
    bed = _bed(a.variant, a.grit, a.seed, a.n_edge, 1, Path(a.out))
    r = press(bed, CompressionSettings(press_on_to_every_reading=True,
                                       keep_reading_states=True))
    stop = r.reading_stop("contacts-pairs")
    snap = stop.snapshot
    mix = bed.mix
    print(f"{a.variant}, grit {a.grit} seed {a.seed}: the contacts-pairs stop at "
          f"{stop.compression_percent:.2f} %, {len(snap.positions)} particles")
    print("| e | step / own | dt (s) | dt D_max | spin energy, first window (J) | last (J) |")
    print("|---|---|---|---|---|---|")
    for e in a.restitutions:
        law = replace(mix.law, restitution=e)
        own = stable_time_step(float(snap.radii.min()), mix.particle_density, law)
        for k in a.steps:
            dt = k * own
            sim = Simulation(Box(snap.side, snap.side, 4 * snap.plate_height), law,
                             mix.particle_density, dt,
                             EngineSettings(skin=0.1 * mix.mean_particle_diameter))
            sim.add(snap.positions, snap.radii, snap.grain_radii)
            sim.set_plate(snap.plate_height, 0.0)
            rate = sim.highest_damping_rate()
            steps = max(int(a.time / dt / WINDOWS), 1)
            energies = []
            for _ in range(WINDOWS):
                sim.run(steps)
                energies.append(spin_energy(sim))
            print(f"| {e:g} | {k:g} | {dt:.3g} | {dt * rate:.2f} | {energies[0]:.2g} | "
                  f"{energies[-1]:.2g} |", flush=True)


if __name__ == "__main__":
    main()
