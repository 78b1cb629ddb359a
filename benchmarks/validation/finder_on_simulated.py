"""The grain finder of measured surfaces on a simulated one, where the truth is
known: run the chain, take the dressed surface's height map as if
measured, measure it with the code of ``virtualwheel measure FILE``
(``measured.measure_surface``: prepare, find the grains, the layer measures), and
compare the grains found with the particles that form the surface, and the layer
measures from the map with those from the particle list.

    python benchmarks/validation/finder_on_simulated.py [--marking A80K5V] [--n-edge 12]
        [--seed 0]

Three versions of the map, each measured: "clean" (its holes, where no particle
is, filled; nothing else done), "as measured" (what a microscope would give:
tilt, noise, spikes, points not measured, ``tests/validation/make_surfaces.measured``;
prepared with the default settings: plane levelling, spike filter, filling), the
same levelled by the grains' envelope (``--level envelope``), and "as measured,
tilt known" (the same less its tilt, prepared without levelling: what the
levelling costs).

Takes about 7 min on 2 cores (one run of the chain at n_edge 25, then the finder;
2026-12-14).
"""

import argparse
import importlib.util
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from virtualwheel.config import RunConfig
from virtualwheel.measuring.wheel import MeasureSettings
from virtualwheel.states.topography import MeasuredSurface
from virtualwheel.measuring.measured_surface import measure_surface
from virtualwheel.pipeline import run_wheel
from virtualwheel.measuring.preparation import PreprocessSettings

MATCH_PLAN = 0.5
"""A grain found matches a particle if its tip lies within this many radii of the
particle's centre in plan."""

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
spec = importlib.util.spec_from_file_location(
    "make_surfaces", Path(__file__).parents[2] / "tests/validation/make_surfaces.py")
make = importlib.util.module_from_spec(spec)
spec.loader.exec_module(make)
raw = make.measured(hm.heights, np.random.default_rng(a.seed), hm.spacing)
ny, nx = raw.shape
tilt = make.TILT_X * (np.arange(nx) * hm.spacing)[None, :] \
    + make.TILT_Y * (np.arange(ny) * hm.spacing)[:, None]
versions = (("clean", hm.heights, PreprocessSettings(spike_mads=None, level="none")),
            ("as measured", raw, PreprocessSettings()),
            ("as measured, envelope levelling", raw, PreprocessSettings(level="envelope")),
            ("as measured, tilt known", raw - tilt, PreprocessSettings(level="none")))
d = m.mean_grain_diameter
t = m.tips
shown = np.isin(m.tip_particles, np.unique(hm.owner[hm.owner >= 0]))  # own a node of the map
print(f"{a.marking}, n_edge {a.n_edge}, seed {a.seed}: {shown.sum()} particles in the map, "
      f"chain {time.perf_counter() - t0:.0f} s")
print("| map | layer | grains in the layer: particles / found | recall / precision | "
      "mean protrusion (µm): particles / found | "
      "mean pore volume (1e-3 mm³): particles / found |")
print("|---|---|---|---|---|---|")
for version, z, prep in versions:
    # the same two surface depths as the particle list's measures
    s = measure_surface(MeasuredSurface(z, hm.spacing, "simulated"), d,
                        MeasureSettings(alternative_depth=m.alternative.surface_depth), prep)
    found = s.tips
    fx, fy = found.x + hm.origin[0], found.y + hm.origin[1]

    def matches(sel_found, sel_true):
        near = np.hypot(fx[sel_found][:, None] - t.x[sel_true][None, :],
                        fy[sel_found][:, None] - t.y[sel_true][None, :]) \
            < MATCH_PLAN * t.radius[sel_true][None, :]
        return near.any(axis=0).mean(), near.any(axis=1).mean()

    _, precision = matches(np.ones(found.count, bool), shown)
    print(f"| {version}: {found.count} found, precision {precision:.2f} | | | | | |")
    for name in ("standard", "alternative"):
        true, mine = getattr(m, name), getattr(s, name)
        recall, precision = matches(mine.in_layer, true.in_layer)
        print(f"| | {name} | {true.grain_count} / {mine.grain_count} | {recall:.2f} / "
              f"{precision:.2f} | {true.mean_protrusion * 1e6:.1f} / "
              f"{mine.mean_protrusion * 1e6:.1f} | {true.mean_pore_volume * 1e12:.3f} / "
              f"{mine.mean_pore_volume * 1e12:.3f} |")
print(f"({time.perf_counter() - t0:.0f} s in all)")
