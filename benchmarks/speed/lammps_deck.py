"""Where the LAMMPS backend's time goes: a plain LAMMPS deck on the standard bed, then
the same deck with each thing the backend does differently switched on alone, then
the backend itself, all on the same bed, law and steps.

    python benchmarks/speed/lammps_deck.py [--steps 3000] [--out benchmarks/out/deck]
    mpirun -np 2 python benchmarks/speed/lammps_deck.py --ranks-label 2 ...

The bed is throughput.py's (benchmarks/out/bed-25.npz, A46K5V at n_edge 25, ~16 800
particles; poured here with the embedded engine if missing). Every case pours nothing:
it reads the bed, puts the plate 0.02 mean diameters into its top moving down at
0.2 m/s, runs 200 steps to settle the contacts, then ``--steps`` steps timed. The
plain deck: the backend's contact law and wall law (``granular_model``), box walls
by ``fix wall/gran`` without ``contacts``, the plate a ``fix wall/gran/region`` with
``contacts`` (the force is read from it), ``neighbor 3e-5 bin``, ``neigh_modify delay
0 every 1 check yes``, a box exactly the mould's, one ``run``. The variants, each the
plain deck plus one difference:

- ``ave_time``: ``fix ave/time 1 1 1`` over ``compute reduce sum`` of every wall's
  force, every step (the backend's force record until 2026-12-22, which now sums the
  floor's and the plate's alone; the reduce reads each wall's ``contacts`` array, so
  this case has them too);
- ``contacts``: ``contacts`` on the floor and side walls too (the backend: the floor);
- ``skin``: the backend's skin, 0.05 mean diameters;
- ``margin``: the backend's box, 5 % of the side beyond each wall;
- ``chunks``: the steps as ``run 20 post no`` calls (the press records every 20 steps
  at its slowest; each ``run`` sets up again: a neighbour build and a force pass);
- ``backend``: :class:`LammpsSimulation` itself, ``run(20)`` calls as the press makes.

The cases run ``--repeats`` rounds, every other round in reverse order (the first
LAMMPS of a process ran slower), and each case's best round is reported. Writes
``<out>/deck-<ranks>.json`` (particle-steps per second per case, every round) and
prints a table for benchmarks/RESULTS.md. Takes ~6 min on one rank and ~3 min on two
on 2 cores (3000 steps, 7 cases, two rounds); as ``make bench-engines`` runs it
(plain and backend, 20 000 steps, three rounds) ~14 and ~7 min.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PLATE_SPEED = 0.2  # m/s, as throughput.py
PLAIN_SKIN = 3e-5  # m, the plain deck's
CHUNK = 20  # steps per run call: the press's MIN_RECORD_STEPS
SETTLE = 200
CASES = ("plain", "ave_time", "contacts", "skin", "margin", "chunks", "backend")


def standard_bed():
    """(checkpoint, side, mix) of benchmarks/out/bed-25.npz, poured if missing."""
    from virtualwheel.checkpoints import pack, unpack
    from virtualwheel.dem.engine import EngineCheckpoint
    from virtualwheel.mix import mix_of
    from virtualwheel.packing import PackingSettings, pour
    from virtualwheel.spec import parse_marking

    mix = mix_of(parse_marking("A46K5V"))
    path = ROOT / "benchmarks" / "out" / "bed-25.npz"
    if not path.exists():
        bed = pour(mix, np.random.default_rng(0), PackingSettings(n_edge=25, frames=0),
                   threads=2)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, side=bed.side, **pack(bed.checkpoint, ""))
    z = np.load(path)
    return unpack(EngineCheckpoint, z, ""), float(z["side"]), mix


def bed_data_file(cp, side: float, mix) -> Path:
    """The bed as a LAMMPS data file, written once, read by every deck (rank 0 writes
    it under a name all ranks know; the others wait for it)."""
    from virtualwheel.dem.lammps_engine import is_root
    from virtualwheel.io.lammps_files import ParticleFrame, write_data

    data = Path(tempfile.gettempdir()) / f"vw-deck-bed-{cp.ids.size}.data"
    if is_root() and not data.exists():
        cols = {"id": cp.ids + 1, "type": np.ones(len(cp.ids), np.int64),
                "x": cp.positions[:, 0], "y": cp.positions[:, 1], "z": cp.positions[:, 2],
                "radius": cp.radii}
        box = np.array([[0.0, side], [0.0, side], [0.0, 4 * side]])
        tmp = data.with_suffix(".tmp")
        write_data(tmp, ParticleFrame(0, box, cols), mix.particle_density)
        os.replace(tmp, data)
    while not data.exists():
        time.sleep(0.1)
    return data


def _deck(case: str, cp, side: float, mix, data: str, steps: int,
          skin: float | None = None):
    """Run one deck case on a fresh LAMMPS; particle-steps per second. ``skin`` (m):
    instead of the case's."""
    from virtualwheel.dem.engine import stable_time_step
    from virtualwheel.dem.lammps_engine import _load_lammps, granular_model

    lmp = _load_lammps().lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    law = mix.law
    dt = stable_time_step(float(cp.radii.min()), mix.particle_density, law)
    d = mix.mean_particle_diameter
    if skin is None:
        skin = 0.05 * d if case == "skin" else PLAIN_SKIN
    m = 0.05 * side if case == "margin" else 0.0
    ceiling = 4 * side
    wall = f"granular {granular_model(law, wall=True)}"
    walls_contacts = " contacts" if case == "contacts" else ""
    top = float(np.max(cp.positions[:, 2] + cp.radii))
    z0 = top - 0.02 * d
    cmds = f"""
        units si
        atom_style sphere
        atom_modify map array
        boundary f f f
        newton off
        comm_modify vel yes
        processors * * 1
        region box block {-m!r} {side + m!r} {-m!r} {side + m!r} {-m!r} {ceiling!r}
        create_box 1 box
        read_data {data} add merge
        neighbor {skin!r} bin
        neigh_modify delay 0 every 1 check yes
        pair_style granular
        pair_coeff * * {granular_model(law)}
        timestep {dt!r}
        fix grav all gravity 9.81 vector 0 0 -1
        fix nve all nve/sphere
        fix floor all wall/gran {wall} zplane 0.0 NULL{walls_contacts}
        fix xw all wall/gran {wall} xplane 0.0 {side!r}{walls_contacts}
        fix yw all wall/gran {wall} yplane 0.0 {side!r}{walls_contacts}
        variable pz equal {z0!r}-{PLATE_SPEED * dt!r}*step
        region plate plane 0.0 0.0 0.0 0.0 0.0 -1.0 side in move NULL NULL v_pz units box
        fix plate all wall/gran/region {wall} region plate contacts
        thermo_modify lost error
    """
    for line in cmds.strip().splitlines():
        lmp.command(line.strip())
    if case == "ave_time":
        names = []
        for fix in ("floor", "xw", "yw", "plate"):
            if fix != "plate":  # the reduce needs each wall's contacts array
                lmp.command(f"unfix {fix}")
                plane = {"floor": "zplane 0.0 NULL", "xw": f"xplane 0.0 {side!r}",
                         "yw": f"yplane 0.0 {side!r}"}[fix]
                lmp.command(f"fix {fix} all wall/gran {wall} {plane} contacts")
            lmp.command(f"compute c{fix} all reduce sum f_{fix}[4]")
            names.append(f"c_c{fix}")
        lmp.command("fix avg all ave/time 1 1 1 " + " ".join(names) + " ave running")
    lmp.command(f"run {SETTLE}")
    t = time.perf_counter()
    if case == "chunks":
        for _ in range(steps // CHUNK):
            lmp.command(f"run {CHUNK} post no")
    else:
        lmp.command(f"run {steps}")
    wall_s = time.perf_counter() - t
    n = lmp.get_natoms()
    lmp.close()
    return n * (steps // CHUNK * CHUNK if case == "chunks" else steps) / wall_s


def _backend(cp, side: float, mix, steps: int) -> float:
    from virtualwheel.dem.engine import Box, EngineSettings, stable_time_step
    from virtualwheel.dem.lammps_engine import LammpsSimulation

    dt = stable_time_step(float(cp.radii.min()), mix.particle_density, mix.law)
    sim = LammpsSimulation(Box(side, side, 4 * side), mix.law, mix.particle_density, dt,
                           EngineSettings(skin=0.05 * mix.mean_particle_diameter))
    sim.restore(cp)
    top = float(np.max(sim.x[:, 2] + sim.radius))
    sim.set_plate(top - 0.02 * mix.mean_particle_diameter, -PLATE_SPEED)
    sim.run(SETTLE)
    t = time.perf_counter()
    for _ in range(steps // CHUNK):
        sim.run(CHUNK)
    rate = sim.count * (steps // CHUNK * CHUNK) / (time.perf_counter() - t)
    sim.close()
    return rate


def main() -> None:
    from virtualwheel.dem.lammps_engine import is_root

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--repeats", type=int, default=2,
                    help="rounds through the cases; each case's best round is reported")
    ap.add_argument("--ranks-label", default="1", help="for the file name (under mpirun)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "out" / "deck")
    a = ap.parse_args()
    cp, side, mix = standard_bed()
    data = bed_data_file(cp, side, mix)
    rows: dict[str, float] = {}
    rounds: dict[str, list[float]] = {}
    for k in range(a.repeats):
        cases = a.cases.split(",")
        for case in (cases if k % 2 == 0 else cases[::-1]):  # each round in turn reversed
            rate = (_backend(cp, side, mix, a.steps) if case == "backend"
                    else _deck(case, cp, side, mix, str(data), a.steps))
            rounds.setdefault(case, []).append(rate)
            rows[case] = max(rounds[case])
            if is_root():
                print(f"round {k + 1} {case:>9}: {rate:.3e} particle-steps/s", flush=True)
    if is_root():
        a.out.mkdir(parents=True, exist_ok=True)
        info = {"date": time.strftime("%Y-%m-%d %H:%M"), "ranks": a.ranks_label,
                "steps": a.steps, "particles": int(cp.ids.size),
                "particle_steps_per_s": rows, "rounds": rounds}
        (a.out / f"deck-{a.ranks_label}.json").write_text(json.dumps(info, indent=1))
        print("| case | particle-steps/s | of plain |\n|---|---|---|")
        for case, rate in rows.items():
            print(f"| {case} | {rate:.3e} | {rate / rows['plain']:.2f} |")


if __name__ == "__main__":
    main()
