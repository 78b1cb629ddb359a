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
