"""VTK, tables and atomic writes."""

import base64
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from virtualwheel.io.atomic import atomic_open
from virtualwheel.io.tables import write_csv, write_json
from virtualwheel.io.vtk import write_pvd, write_vtp


def _decode(el):
    raw = base64.b64decode(el.text)
    n = int(np.frombuffer(raw[:8], np.uint64)[0])
    dtype = {"Float32": np.float32, "Float64": np.float64, "Int32": np.int32,
             "Int64": np.int64, "UInt8": np.uint8}[el.get("type")]
    assert n == len(raw) - 8
    return np.frombuffer(raw[8:], dtype)


def test_vtp_roundtrip(tmp_path, rng):
    pts = rng.random((7, 3))
    rad = rng.random(7).astype(np.float32)
    lines = np.array([[0, 1], [2, 5]])
    f = tmp_path / "p.vtp"
    write_vtp(f, pts, {"radius": rad, "n": np.arange(7)}, lines, {"neck": np.array([0.1, 0.2])})
    root = ET.parse(f).getroot()
    piece = root.find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == "7" and piece.get("NumberOfLines") == "2"
    arrays = {a.get("Name"): a for a in root.iter("DataArray")}
    assert np.allclose(_decode(root.find("PolyData/Piece/Points/DataArray")).reshape(-1, 3), pts)
    assert np.array_equal(_decode(arrays["radius"]), rad)
    lines_conn = _decode(root.find("PolyData/Piece/Lines/DataArray"))
    assert lines_conn.tolist() == [0, 1, 2, 5]
    neck = _decode(root.find("PolyData/Piece/CellData/DataArray"))
    assert neck.tolist() == [0] * 7 + [0.1, 0.2]  # verts first, then lines


def test_vtp_refuses_mismatched_data(tmp_path):
    with pytest.raises(ValueError, match="radius"):
        write_vtp(tmp_path / "x.vtp", np.zeros((3, 3)), {"radius": np.zeros(2)})


def test_pvd_lists_files(tmp_path):
    write_pvd(tmp_path / "s.pvd", [(0.0, "frames/a.vtp"), (1.5, "frames/b.vtp")])
    ds = ET.parse(tmp_path / "s.pvd").getroot().findall("Collection/DataSet")
    assert [(d.get("timestep"), d.get("file")) for d in ds] == [("0", "frames/a.vtp"),
                                                                ("1.5", "frames/b.vtp")]


def test_csv_and_json(tmp_path):
    write_csv(tmp_path / "t.csv", {"a": np.array([1.0, 2.5]), "b": np.array([3, 4])})
    assert (tmp_path / "t.csv").read_text().splitlines() == ["a,b", "1,3", "2.5,4"]
    write_json(tmp_path / "t.json", {"x": np.float64(np.nan), "y": np.arange(2)})
    assert json.loads((tmp_path / "t.json").read_text()) == {"x": None, "y": [0, 1]}


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write("half")
            raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_vti_holds_the_image(tmp_path, rng):
    from virtualwheel.io.vtk import write_vti

    h = rng.random((3, 4))
    write_vti(tmp_path / "s.vti", (0.5, 0.25, 0.0), 0.1, h.shape, {"height": h})
    root = ET.parse(tmp_path / "s.vti").getroot()
    img = root.find("ImageData")
    assert img.get("WholeExtent") == "0 3 0 2 0 0" and img.get("Spacing") == "0.1 0.1 0.1"
    assert np.array_equal(_decode(root.find("ImageData/Piece/PointData/DataArray")), h.ravel())
    with pytest.raises(ValueError, match="shape"):
        write_vti(tmp_path / "t.vti", (0, 0, 0), 0.1, (2, 2), {"height": h})


def _wheel(rng):
    from virtualwheel.compression import make_snapshot
    from virtualwheel.dressing import dress
    from virtualwheel.firing import fire

    r = 1e-4
    g = np.arange(6) * 1.9 * r + r
    X, Y, Z = np.meshgrid(g, g, g[:4], indexing="ij")
    pos = np.stack([X.ravel(), Y.ravel(), Z.ravel()], 1) + rng.normal(0, 0.01 * r, (X.size, 3))
    n = len(pos)
    snap = make_snapshot("m100", None, 100.0, 3.0, 1e6, 8 * r, 12 * r, np.arange(n), pos,
                         np.full(n, r), np.full(n, r / 1.0639))
    return dress(fire(snap))


def test_fired_and_dressed_files_round_trip(tmp_path, rng):
    from virtualwheel.compression import make_snapshot
    from virtualwheel.firing import FiringSettings, fire
    from virtualwheel.states.stages import load_dressed, load_fired, load_stage, save_dressed, save_fired

    d = _wheel(rng)
    save_fired(tmp_path / "f.npz", d.fired)
    save_dressed(tmp_path / "d.npz", d)
    assert load_stage(tmp_path / "f.npz") == "fired" and load_stage(tmp_path / "d.npz") == "dressed"
    f2 = load_fired(tmp_path / "f.npz")
    assert np.array_equal(f2.radii, d.fired.radii) and np.array_equal(f2.neck_radii,
                                                                      d.fired.neck_radii)
    assert f2.settings == d.fired.settings and f2.growth_factor == d.fired.growth_factor
    d2 = load_dressed(tmp_path / "d.npz")
    assert np.array_equal(d2.state, d.state) and d2.cut_height == d.cut_height
    assert np.array_equal(d2.bonding_force, d.bonding_force) and d2.settings == d.settings
    # with a bond bridge the necks are more than the snapshot's contacts: kept with them
    s = d.fired.snapshot
    apart = make_snapshot(s.label, None, 100.0, 3.0, 1e6, s.plate_height, s.side, s.ids,
                          s.positions * 2.02 / 1.9, s.radii, s.grain_radii)  # gaps ~0.02 r
    bridged = fire(apart, FiringSettings(bridge_tolerance=0.05))
    assert bridged.bridged_necks > 0 and len(bridged.necks) > len(apart.contacts)
    save_fired(tmp_path / "b.npz", bridged)
    b2 = load_fired(tmp_path / "b.npz")
    assert np.array_equal(b2.necks, bridged.necks) and np.array_equal(b2.neck_radii,
                                                                      bridged.neck_radii)
    assert np.array_equal(b2.neck_plane_distances, bridged.neck_plane_distances)
    assert (b2.bridged_necks, b2.raised_necks) == (bridged.bridged_necks, bridged.raised_necks)


def test_stage_files_refuse_the_wrong_stage_and_damage(tmp_path, rng):
    from virtualwheel.states.snapshot import SnapshotFormatError, save_snapshot
    from virtualwheel.states.stages import load_dressed, load_fired, save_fired

    d = _wheel(rng)
    save_snapshot(tmp_path / "p.npz", d.fired.snapshot)
    with pytest.raises(SnapshotFormatError, match="not a fired one"):
        load_fired(tmp_path / "p.npz")
    save_fired(tmp_path / "f.npz", d.fired)
    with pytest.raises(SnapshotFormatError, match="not a dressed one"):
        load_dressed(tmp_path / "f.npz")
    raw = (tmp_path / "f.npz").read_bytes()
    (tmp_path / "cut.npz").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(SnapshotFormatError, match="not a readable snapshot"):
        load_fired(tmp_path / "cut.npz")


def test_x3p_reads_back_in_x3pio(tmp_path, rng):
    import x3pio

    from virtualwheel.measuring.wheel import measure
    from virtualwheel.states.topography import write_x3p

    m = measure(_wheel(rng))
    write_x3p(tmp_path / "s.x3p", m.height_map.heights, m.height_map.spacing, "test",
              "test", software_probe=True)
    x3p = x3pio.read(tmp_path / "s.x3p")
    z = x3p.layers[0].z
    assert z.shape == m.height_map.shape
    ok = np.isfinite(m.height_map.heights)
    assert np.allclose(z[ok], m.height_map.heights[ok], rtol=1e-12, atol=0)
    assert np.all(np.isnan(z[~ok]))
