"""Make ``liggghts_press.dump``: a small pressed bed written the way LIGGGHTS' examples
dump granular runs (``dump custom ... id type type x y z ix iy iz vx vy vz fx fy fz
omegax omegay omegaz radius``, units si), for the tests of reading foreign beds.

    python tests/data/make_liggghts_dump.py

The bed is virtualwheel's own (A60K5V, n_edge 7, seed 1, 1 thread), pressed to its
maximum feasible compression; the first frame is the bed before the press (0 % of
the maximum), the second the bed at the maximum. The box is the mould: x, y in [0, L],
z from the floor to the plate. Velocities, forces and image flags are written as
zeros (a snapshot does not keep them); the columns are what the reader must cope
with: the repeated ``type``, extra columns, the radius last.
"""

from pathlib import Path

import numpy as np

from virtualwheel.compression import CompressionSettings
from virtualwheel.io.lammps_files import ParticleFrame, write_dump
from virtualwheel.packing import PackingSettings
from virtualwheel.pipeline import PressJob, run_press

COLUMNS = ("id type type_2 x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz "
           "radius").split()

job = PressJob(marking="A60K5V", seed=1, threads=1, packing=PackingSettings(n_edge=7),
               compression=CompressionSettings(levels_of_max_percent=(0.0, 100.0)))
outcome = run_press(job)
frames = []
for step, snap in enumerate(s for s in outcome.compression.snapshots if s.label != "max"):
    n = snap.count
    cols = {name: np.zeros(n) for name in COLUMNS}
    cols["id"] = snap.ids.astype(np.int64) + 1
    cols["type"] = cols["type_2"] = np.ones(n, np.int64)
    for d, a in enumerate("xyz"):
        cols[a] = snap.positions[:, d]
    cols["radius"] = snap.radii
    box = np.array([[0.0, snap.side], [0.0, snap.side], [0.0, snap.plate_height]])
    frames.append(ParticleFrame(timestep=100000 * step, box=box, columns=cols,
                                boundary="ff ff ff"))
    print(f"frame {step}: {snap.label}, {n} particles, {snap.compression_percent:.3f} %")
out = Path(__file__).with_name("liggghts_press.dump")
write_dump(out, frames)
# LIGGGHTS writes the repeated column under its own name
text = out.read_text().replace("ITEM: ATOMS id type type_2 ", "ITEM: ATOMS id type type ")
out.write_text(text)
print(f"{out}: {out.stat().st_size} bytes")
