"""The grain finder of measured surfaces on a simulated one, where the truth is
known (issue 7, item 4): run the chain, take the dressed surface's height map as if
measured, find its grains, and compare them with the particles that form the
surface, and the layer measures from the map with those from the particle list.

    python benchmarks/finder_on_simulated.py [--marking A80K5V] [--n-edge 12]
"""

import argparse
import time
from dataclasses import replace

import numpy as np

from virtualwheel.config import RunConfig
from virtualwheel.grain_finder import find_grains
from virtualwheel.io.topography import MeasuredSurface
from virtualwheel.measures import GrainTips, layer_measures
from virtualwheel.pipeline import run_wheel
from virtualwheel.preprocess import PreprocessSettings, preprocess

ap = argparse.ArgumentParser()
ap.add_argument("--marking", default="A80K5V")
ap.add_argument("--n-edge", type=int, default=12)
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--threads", type=int, default=2)
a = ap.parse_args()

t0 = time.perf_counter()
cfg = RunConfig()
cfg = replace(cfg, sample=replace(cfg.sample, marking=a.marking, seed=a.seed),
              packing=replace(cfg.packing, n_edge=a.n_edge),
              run=replace(cfg.run, threads=a.threads))
m = run_wheel(cfg).measures
hm = m.height_map
# as measured: no tilt, noise or spikes to remove; the holes (no particle) filled
ready, _ = preprocess(MeasuredSurface(hm.heights, hm.spacing, "simulated"),
                      PreprocessSettings(spike_mads=None, level="none"))
d = m.mean_grain_diameter
found, bond = find_grains(ready, d)
fx, fy = found.x + hm.origin[0], found.y + hm.origin[1]
t = m.tips
dist = np.hypot(fx[:, None] - t.x[None, :], fy[:, None] - t.y[None, :])
visible = (dist < 0.5 * t.radius[None, :]) & (np.abs(found.tip[:, None] - t.tip[None, :]) < 0.1 * d)
print(f"{a.marking}, n_edge {a.n_edge}, seed {a.seed}: {found.count} peaks found, "
      f"{visible.any(axis=1).mean():.2f} of them a particle's tip within d/10 "
      f"({time.perf_counter() - t0:.0f} s)")
mine = GrainTips(x=fx, y=fy, tip=found.tip, centre_z=found.centre_z, radius=found.radius)
print("| layer | grains in the layer: particles / found | recall | mean protrusion (um): "
      "particles / found | mean pore volume (1e-3 mm³): particles / found |")
print("|---|---|---|---|---|")
for name in ("standard", "alternative"):
    true = getattr(m, name)
    mm = layer_measures(hm, mine, true.surface_depth, hm.area)
    idx = np.flatnonzero(true.in_layer)
    rec = (np.hypot(fx[:, None] - t.x[idx][None, :], fy[:, None] - t.y[idx][None, :])
           < 0.5 * t.radius[idx][None, :]).any(axis=0).mean()
    print(f"| {name} | {true.grain_count} / {mm.grain_count} | {rec:.2f} | "
          f"{true.mean_protrusion * 1e6:.1f} / {mm.mean_protrusion * 1e6:.1f} | "
          f"{true.mean_pore_volume * 1e12:.3f} / {mm.mean_pore_volume * 1e12:.3f} |")
