"""The synthetic surfaces kept in tests/validation/ are what their script makes."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).parent / "validation"


@pytest.fixture(scope="module")
def remade(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("make_surfaces", HERE / "make_surfaces.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path_factory.mktemp("remade")
    mod.main(["--out", str(out)])
    return out, mod


@pytest.mark.parametrize("name", ["surface_measured.csv", "surface_measured.xyz",
                                  "grains_truth.csv"])
def test_text_files_are_the_scripts(remade, name):
    out, _ = remade
    assert (out / name).read_bytes() == (HERE / name).read_bytes()


@pytest.mark.parametrize("name", ["surface_clean.x3p", "surface_measured.x3p"])
def test_x3p_files_hold_the_scripts_heights(remade, name):
    import x3pio

    out, _ = remade
    kept, new = (x3pio.read(p / name).layers[0] for p in (HERE, out))
    assert np.array_equal(kept.z, new.z, equal_nan=True)  # x3p zips carry a date: compare data
    assert kept.spacing == pytest.approx(new.spacing)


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
