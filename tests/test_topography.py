"""Reading measured surfaces: the validation files in every format give the same
height map; a bad file is one line naming it."""

from pathlib import Path

import numpy as np
import pytest

from virtualwheel.states.topography import TopographyError, read_surface

DATA = Path(__file__).parent / "validation"
SPACING = 10e-6  # m, as tests/validation/README.md says


def test_the_formats_agree():
    x3p = read_surface(DATA / "surface_measured.x3p")
    csv = read_surface(DATA / "surface_measured.csv")
    xyz = read_surface(DATA / "surface_measured.xyz")
    assert x3p.shape == csv.shape == xyz.shape == (150, 200)
    for s in (x3p, csv, xyz):
        assert s.spacing == pytest.approx(SPACING, rel=1e-9)
    assert np.array_equal(np.isnan(x3p.heights), np.isnan(csv.heights))
    assert np.array_equal(np.isnan(x3p.heights), np.isnan(xyz.heights))
    ok = np.isfinite(x3p.heights)
    # the text files hold heights to 1e-6 mm = 1 nm
    assert np.max(np.abs(csv.heights[ok] - x3p.heights[ok])) < 0.6e-9
    assert np.max(np.abs(xyz.heights[ok] - x3p.heights[ok])) < 0.6e-9
    assert 0.96 < x3p.measured_fraction < 0.98
    assert read_surface(DATA / "surface_clean.x3p").measured_fraction == 1.0


@pytest.mark.parametrize("name, text, words", [
    ("a.csv", "1,2\n3,x\n", "a.csv:2: not a number"),
    ("b.csv", "# spacing 0.01 mm\n1,2\n3\n", "b.csv:3: 1 values"),
    ("c.csv", "1,2\n3,4\n", "no grid spacing"),
    ("d.xyz", "0 0 1\n1 0 1\n", "expected lines of x y z"),
    ("e.xyz", "0 0 1\n1 0 1\n0 1 1\n1.3 1 1\n", "not on a regular grid"),
    ("f.txt", "0 0 1 2\n", "expected lines of x y z"),
    ("g.x3p", "not a zip", "not a readable x3p"),
    ("h.dat", "", "unknown surface format"),
    ("i.csv", "# spacing 0.01 mm\n,\n,\n", "no point was measured"),
])
def test_a_bad_file_is_one_line(tmp_path, name, text, words):
    f = tmp_path / name
    f.write_text(text)
    with pytest.raises(TopographyError, match=words) as err:
        read_surface(f)
    assert "\n" not in str(err.value) and name in str(err.value)


def test_a_missing_file_and_the_optional_reader(tmp_path):
    with pytest.raises(TopographyError, match="no such file"):
        read_surface(tmp_path / "missing.x3p")
    f = tmp_path / "scan.vk4"
    f.write_bytes(b"\0" * 64)
    import importlib.util

    if importlib.util.find_spec("surfalize") is None:
        with pytest.raises(TopographyError, match=r"virtualwheel\[measured\]"):
            read_surface(f)
    else:
        with pytest.raises(TopographyError, match="not a readable .vk4"):
            read_surface(f)
