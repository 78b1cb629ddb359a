"""Make the synthetic, measurement-like wheel surfaces of tests/validation/.

A surface of known truth: grains of a grit-80 silicon carbide wheel (sizes drawn
from the project's Table 2 row, docs/model.md §2) as spheres standing out of a flat
bond level at random, non-overlapping places, each protruding by a known height;
then what a digital microscope adds to it: a tilt of the sample, measurement
noise, points not measured (at random and where the flank is too steep for the
optics), and spikes. Every number is a named setting below. Deterministic: the
same seed gives byte-identical arrays.

    python tests/validation/make_surfaces.py [--out tests/validation]

Writes surface_clean.x3p (the truth), surface_measured.x3p / .xyz / .csv (the
same surface, measured), grains_truth.csv (one row per grain).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from virtualwheel.io.atomic import atomic_open, atomic_path
from virtualwheel.mix import mix_of
from virtualwheel.spec import parse_marking
from virtualwheel.units import MM

SEED = 2026
MARKING = "C80K5V"
"""The paper measured SiC wheels of grit 60 and 80 (its study)."""
SIZE_X, SIZE_Y = 2.0 * MM, 1.5 * MM
"""Measured field (m)."""
SPACING = 10e-6
"""Grid spacing (m): ~d_mean / 16 for grit 80, a 10x objective's lateral sampling."""
GRAINS_PER_MM2 = 18.0
"""Grains standing out of the bond: the order of the paper's static grain counts
for grit 80 (~1000-2000 per cm², docs/model.md §9)."""
PROTRUSION_OF_D = (0.05, 0.45)
"""Protrusion heights above the bond level, uniform in this range of d (-)."""
BOND_ROUGHNESS = 1.5e-6
"""RMS of the bond level's own roughness (m), smoothed over ~3 grid spacings."""
TILT_X, TILT_Y = 0.006, -0.003
"""Sample tilt (slope, -): 0.34° and 0.17°, a levelling that a plane fit removes."""
NOISE = 0.8e-6
"""Measurement noise RMS (m)."""
MISSING_FRACTION = 0.01
"""Share of points not measured at random."""
STEEP_SLOPE = 1.7
"""Points where the surface is steeper than this slope (~60°) are not measured, as
on an optical instrument whose numerical aperture cannot see steep flanks."""
SPIKE_FRACTION = 0.001
"""Share of points replaced by spikes (outliers) ..."""
SPIKE_HEIGHT = 60e-6
"""... of up to this height (m), either sign."""


def grains(rng: np.random.Generator):
    """Grain centres (x, y, z), radii and protrusions, non-overlapping in plan."""
    dist = mix_of(parse_marking(MARKING)).grains
    n_want = int(round(GRAINS_PER_MM2 * (SIZE_X / MM) * (SIZE_Y / MM)))
    out: list[tuple[float, float, float, float, float]] = []
    tries = 0
    while len(out) < n_want and tries < 100 * n_want:
        tries += 1
        d = float(np.clip(rng.normal(dist.d_mean, dist.sigma), dist.d_min, dist.d_max))
        r = 0.5 * d
        x, y = rng.uniform(0, SIZE_X), rng.uniform(0, SIZE_Y)
        if any((x - gx) ** 2 + (y - gy) ** 2 < (r + gr) ** 2 for gx, gy, _, gr, _ in out):
            continue
        protrusion = rng.uniform(*PROTRUSION_OF_D) * d
        out.append((x, y, protrusion - r, r, protrusion))  # centre below the bond level
    return np.array(out)


def clean_surface(g: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Height map (ny, nx) in m: the bond level and the grain caps above it."""
    nx, ny = int(SIZE_X / SPACING), int(SIZE_Y / SPACING)
    x = (np.arange(nx) + 0.5) * SPACING
    y = (np.arange(ny) + 0.5) * SPACING
    bond = rng.normal(0.0, 1.0, (ny, nx))
    kernel = np.exp(-0.5 * (np.arange(-6, 7) / 3.0) ** 2)
    kernel /= kernel.sum()
    for axis in (0, 1):
        bond = np.apply_along_axis(np.convolve, axis, bond, kernel, mode="same")
    z = bond / bond.std() * BOND_ROUGHNESS
    X, Y = np.meshgrid(x, y)
    for gx, gy, gz, r, _ in g:
        rr = r * r - (X - gx) ** 2 - (Y - gy) ** 2
        inside = rr > 0
        z[inside] = np.maximum(z[inside], gz + np.sqrt(rr[inside]))
    return z


BOND_WAVES = (0.23e-3, 0.17e-3)
"""Wavelengths (m) along x and y of the analytic bond of :func:`sampled_surface`."""


def sampled_surface(g: np.ndarray, dx: float, dy: float) -> np.ndarray:
    """The grains ``g`` on an analytic bond (BOND_ROUGHNESS x sin x cos, no random
    nodes), sampled at node spacings ``dx`` and ``dy`` over the field: the same
    surface on any grid, square or not, for twins that differ by their sampling alone."""
    nx, ny = int(round(SIZE_X / dx)), int(round(SIZE_Y / dy))
    X, Y = np.meshgrid((np.arange(nx) + 0.5) * dx, (np.arange(ny) + 0.5) * dy)
    z = BOND_ROUGHNESS * np.sin(2 * np.pi * X / BOND_WAVES[0]) \
        * np.cos(2 * np.pi * Y / BOND_WAVES[1])
    for gx, gy, gz, r, _ in g:
        rr = r * r - (X - gx) ** 2 - (Y - gy) ** 2
        inside = rr > 0
        z[inside] = np.maximum(z[inside], gz + np.sqrt(rr[inside]))
    return z


def measured(z: np.ndarray, rng: np.random.Generator, spacing: float = SPACING,
             spacing_y: float | None = None) -> np.ndarray:
    """What the instrument gives: tilt, noise, spikes, points not measured (NaN);
    ``spacing`` along x, ``spacing_y`` along y (None: the same)."""
    ny, nx = z.shape
    dy = spacing if spacing_y is None else spacing_y
    gy, gx = np.gradient(z, dy, spacing)
    steep = np.hypot(gx, gy) > STEEP_SLOPE
    X, Y = np.meshgrid(np.arange(nx) * spacing, np.arange(ny) * dy)
    m = z + TILT_X * X + TILT_Y * Y + rng.normal(0.0, NOISE, z.shape)
    spikes = rng.random(z.shape) < SPIKE_FRACTION
    m[spikes] += rng.uniform(-SPIKE_HEIGHT, SPIKE_HEIGHT, int(spikes.sum()))
    m[steep | (rng.random(z.shape) < MISSING_FRACTION)] = np.nan
    return m


def x3ptools_layout(source: Path, out: Path, folder: str = "land") -> Path:
    """``source`` (an x3p file) repacked as R's x3ptools lays its files out: everything
    inside one folder of the zip, main.xml's root ``<ISO5436>`` without a namespace,
    a ``mask.png`` beside the data (its colours mark regions for annotation, not
    points not measured) and no checksum file."""
    import re
    import zipfile

    with zipfile.ZipFile(source) as zin, atomic_open(out, "wb") as fh:
        with zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as zout:
            for name in zin.namelist():
                data = zin.read(name)
                if name == "main.xml":
                    text = re.sub(r"<p:ISO5436_2[^>]*>", "<ISO5436>", data.decode("utf-8"))
                    data = text.replace("</p:ISO5436_2>", "</ISO5436>").encode("utf-8")
                if name != "md5checksum.hex":
                    zout.writestr(f"{folder}/{name}", data)
            zout.writestr(f"{folder}/bindata/mask.png", PNG_1X1)
    return out


PNG_1X1 = bytes.fromhex("89504e470d0a1a0a0000000d4948445200000001000000010802000000907753"
                        "de0000000c4944415408d763f8ffff3f0005fe02fea7d6a5d70000000049454e44"
                        "ae426082")
"""A 1 x 1 RGB PNG image, x3ptools' mask as a stand-in."""


def _x3p(path: Path, z: np.ndarray, comment: str) -> None:
    import x3pio

    meta = x3pio.Metadata(creator="virtualwheel tests/validation/make_surfaces.py",
                          comment=comment)
    with atomic_path(path) as tmp:
        x3pio.write(tmp, z, x_scale=SPACING, y_scale=SPACING, metadata=meta)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(Path(__file__).parent))
    out = Path(ap.parse_args(argv).out)
    rng = np.random.default_rng(SEED)
    g = grains(rng)
    z = clean_surface(g, rng)
    m = measured(z, rng)
    _x3p(out / "surface_clean.x3p", z, f"synthetic {MARKING} surface, seed {SEED}: the truth")
    _x3p(out / "surface_measured.x3p", m, f"synthetic {MARKING} surface, seed {SEED}, "
         "tilted, noisy, with spikes and points not measured")
    ny, nx = m.shape
    with atomic_open(out / "surface_measured.csv", "w", newline="") as fh:
        fh.write(f"# height z in mm on a {nx} x {ny} grid, spacing {SPACING / MM:g} mm; "
                 "rows are y, columns x; an empty cell is not measured\n")
        w = csv.writer(fh)
        for row in m / MM:
            w.writerow(["" if np.isnan(v) else f"{v:.6f}" for v in row])
    with atomic_open(out / "surface_measured.xyz", "w") as fh:
        fh.write("# x y z in mm; points not measured are left out\n")
        for j in range(ny):
            for i in range(nx):
                if not np.isnan(m[j, i]):
                    fh.write(f"{(i + 0.5) * SPACING / MM:.4f} {(j + 0.5) * SPACING / MM:.4f} "
                             f"{m[j, i] / MM:.6f}\n")
    with atomic_open(out / "grains_truth.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["x_mm", "y_mm", "centre_z_mm", "radius_mm", "protrusion_mm"])
        for row in g / MM:
            w.writerow([f"{v:.6f}" for v in row])
    print(f"{len(g)} grains, {nx} x {ny} grid, {np.isnan(m).mean() * 100:.1f} % not measured, "
          f"into {out}/")


if __name__ == "__main__":
    main()
