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


# x3p as written in the field: files made here with x3pio (tests/validation/README.md)
PIXEL = (3.67889e-6, 3.68027e-6)
"""An Alicona InfiniteFocus scan's pixel (m): 0.04 % off square."""
STRIPES = (0.128e-6, 0.315e-6)
"""A MountainsMap export's pixel (m): 2.5x off square."""


def _heights(shape=(40, 60), seed=0):
    z = np.random.default_rng(seed).normal(0.0, 2e-6, shape)
    z[3, 4] = z[10, 20] = np.nan
    return z


@pytest.mark.parametrize("z_type, increment, resolution", [
    ("FLOAT64", None, 0.0), ("FLOAT32", None, 1e-12), ("INT32", 1e-10, 0.5e-10),
    ("INT16", 1e-9, 0.5e-9)])
def test_x3p_heights_as_floats_or_integers_with_their_increment(tmp_path, z_type, increment,
                                                                resolution):
    import x3pio

    z = _heights()
    f = tmp_path / f"{z_type}.x3p"
    x3pio.write(f, z, x_scale=PIXEL[0], y_scale=PIXEL[1], z_type=x3pio.DataType[z_type],
                **({"z_scale": increment} if increment else {}))
    s = read_surface(f)
    assert (s.dx, s.dy) == PIXEL and s.shape == z.shape
    assert np.array_equal(np.isnan(s.heights), np.isnan(z))  # masked points: not measured
    ok = np.isfinite(z)
    assert np.max(np.abs(s.heights[ok] - z[ok])) <= resolution + 1e-18


def test_x3p_point_lists_on_a_grid_and_the_x3ptools_layout_are_read(tmp_path):
    import x3pio
    from validation.make_surfaces import x3ptools_layout

    z = _heights((30, 25), seed=1)
    plain = tmp_path / "stripes.x3p"
    x3pio.write(plain, z, x_scale=STRIPES[0], y_scale=STRIPES[1])
    tools = read_surface(x3ptools_layout(plain, tmp_path / "land.x3p"))
    assert (tools.dx, tools.dy) == STRIPES
    assert np.array_equal(tools.heights, read_surface(plain).heights, equal_nan=True)
    j, i = np.nonzero(np.isfinite(z))
    pts = np.column_stack([i * STRIPES[0], j * STRIPES[1], z[j, i]])
    x3pio.write_points(tmp_path / "points.x3p", pts)
    listed = read_surface(tmp_path / "points.x3p")
    assert listed.dx == pytest.approx(STRIPES[0], rel=1e-9)
    assert listed.dy == pytest.approx(STRIPES[1], rel=1e-9)
    assert np.array_equal(listed.heights, z, equal_nan=True)


def test_x3p_files_that_are_no_surface_are_refused_in_one_line(tmp_path):
    import zipfile

    import x3pio

    x3pio.write(tmp_path / "profile.x3p", np.zeros(50), x_scale=1e-6)
    x3pio.write(tmp_path / "ok.x3p", np.zeros((4, 4)), x_scale=1e-6, y_scale=1e-6)
    with zipfile.ZipFile(tmp_path / "ok.x3p") as zin, \
            zipfile.ZipFile(tmp_path / "changed.x3p", "w") as zout:
        for name in zin.namelist():
            data = zin.read(name)
            zout.writestr(name, data.replace(b"<SizeX>4", b"<SizeX>4 ") if name == "main.xml"
                          else data)
    x3pio.write_points(tmp_path / "scatter.x3p", np.array([[0.0, 0.0, 1.0], [1e-6, 0.0, 1.0],
                                                          [0.3e-6, 1e-6, 1.0],
                                                          [1e-6, 1e-6, 1.0]]))
    for name, words in (("profile.x3p", "a profile"), ("changed.x3p", "checksum"),
                        ("scatter.x3p", "not on a regular grid")):
        with pytest.raises(TopographyError, match=words) as err:
            read_surface(tmp_path / name)
        assert "\n" not in str(err.value) and name in str(err.value)
