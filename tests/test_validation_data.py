"""The synthetic surfaces kept in tests/validation/ are what their script makes.

The kept files were made on one machine; the script, rerun here, may run on another
processor, whose vectorised math (numpy picks its SIMD loops by the processor's
instruction set) differs in the last bits: on an AMD EPYC machine 21 458 of the
30 000 heights of surface_clean.x3p came out different from an Intel machine's,
by at most 1.2e-19 m (a few units in the last place of heights ~1e-4 m; the same
differences come here with numpy's AVX loops switched off, ``make test-other-cpu``).
So the heights are compared within tolerances stated below, not bit for bit."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent / "validation"

HEIGHT_TOL_OF_RANGE = 1e-12
"""x3p heights agree to this share of the surface's height range (0.8-1.6e-4 m, so
~1e-16 m): three orders above the last-bit differences measured between processors
(1.2e-19 m), nine below the 0.8 µm noise that the tests of the measured path work
against."""
TEXT_DIGITS = {"surface_measured.csv": (6,), "surface_measured.xyz": (4, 4, 6),
               "grains_truth.csv": (6, 6, 6, 6, 6)}
"""Decimals the script writes in each column (mm). A value that another processor
computes 1e-19 m away can round to the neighbouring last digit if it lies on a
rounding tie: so the text files agree to one unit of their last written digit."""


@pytest.fixture(scope="module")
def remade(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("make_surfaces", HERE / "make_surfaces.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path_factory.mktemp("remade")
    mod.main(["--out", str(out)])
    return out, mod


def _table(path: Path) -> np.ndarray:
    """A kept text file's numbers, an empty CSV cell as NaN, the comment skipped."""
    if path.suffix == ".xyz":
        return np.loadtxt(path, comments="#", ndmin=2)
    # the first line: the CSV grid's '#' comment, or the truth's column names
    return np.genfromtxt(path, delimiter=",", skip_header=1, ndmin=2)


@pytest.mark.parametrize("name", sorted(TEXT_DIGITS))
def test_text_files_are_the_scripts(remade, name):
    out, _ = remade
    kept, new = (p / name for p in (HERE, out))
    # the first line (the grid's comment, the truth's column names) is text, exact
    assert kept.read_text().splitlines()[0] == new.read_text().splitlines()[0]
    a, b = _table(kept), _table(new)
    assert a.shape == b.shape
    # the same points not measured (a point steeper than the optics' limit would move
    # across only if its slope lay within ~1e-15 of it)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    unit = np.resize(10.0 ** -np.array(TEXT_DIGITS[name], float), a.shape[1])
    # one unit of the last digit (1e-9 of it more for the parse's rounding to binary)
    assert np.all((np.abs(a - b) <= unit * (1 + 1e-9)) | np.isnan(a))


@pytest.mark.parametrize("name", ["surface_clean.x3p", "surface_measured.x3p"])
def test_x3p_files_hold_the_scripts_heights(remade, name):
    import x3pio

    out, _ = remade
    kept, new = (x3pio.read(p / name).layers[0] for p in (HERE, out))
    # x3p zips carry a date: compare the data
    assert np.array_equal(np.isnan(kept.z), np.isnan(new.z))
    ok = ~np.isnan(kept.z)
    tol = HEIGHT_TOL_OF_RANGE * np.ptp(kept.z[ok])
    assert np.max(np.abs(kept.z[ok] - new.z[ok])) <= tol
    assert kept.spacing == pytest.approx(new.spacing, rel=1e-12)


def test_the_truth_is_what_the_readme_says():
    g = np.loadtxt(HERE / "grains_truth.csv", delimiter=",", skiprows=1)
    assert len(g) == 54
    d = 2 * g[:, 3]
    assert np.all((g[:, 4] >= 0.05 * d - 1e-9) & (g[:, 4] <= 0.45 * d + 1e-9))
    # no two grains overlap in plan
    dx = g[:, None, 0] - g[None, :, 0]
    dy = g[:, None, 1] - g[None, :, 1]
    gap = np.hypot(dx, dy) - (g[:, None, 3] + g[None, :, 3])
    assert np.all(gap[~np.eye(len(g), dtype=bool)] >= 0)
    m = np.genfromtxt(HERE / "surface_measured.csv", delimiter=",", skip_header=1)
    assert m.shape == (150, 200) and 0.02 < np.isnan(m).mean() < 0.04
