"""LAMMPS/LIGGGHTS dumps and data files: round trips, foreign layouts, faults named by
line, and beds from them fired, dressed and measured."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

from virtualwheel.cli import EXIT_USAGE, main
from virtualwheel.compression import make_snapshot
from virtualwheel.states.frames import frame_to_snapshot, snapshot_to_frame
from virtualwheel.io.lammps_files import (LammpsFileError, ParticleFrame, read_data, read_dump,
                                          read_particles, write_data, write_dump)

DATA = Path(__file__).parent / "data"
LIGGGHTS_DUMP = DATA / "liggghts_press.dump"
SHELL = 1.1  # any shell factor R_p / R_g >= 1


def _frame(rng, n=5, timestep=7, extra=True) -> ParticleFrame:
    cols = {"radius": rng.uniform(1e-4, 2e-4, n), "id": rng.permutation(n).astype(np.int64) + 1,
            "z": rng.uniform(0, 1e-3, n), "x": rng.uniform(0, 1e-3, n),
            "y": rng.uniform(0, 1e-3, n), "type": np.ones(n, np.int64)}
    if extra:
        cols["c_stress[1]"] = rng.normal(size=n)
    box = np.array([[0.0, 1e-3], [0.0, 1e-3], [-1e-4, 2e-3]])
    return ParticleFrame(timestep=timestep, box=box, columns=cols, boundary="pp pp fm")


def _same(a: ParticleFrame, b: ParticleFrame) -> None:
    assert a.timestep == b.timestep and a.boundary == b.boundary
    assert np.array_equal(a.box, b.box)
    assert list(a.columns) == list(b.columns)
    for k in a.columns:
        assert np.array_equal(a.columns[k], b.columns[k]), k  # full precision: exact


def test_dump_round_trip_keeps_every_column_exactly(tmp_path, rng):
    frames = [_frame(rng), _frame(rng, n=3, timestep=9)]
    write_dump(tmp_path / "a.dump", frames)
    back = read_dump(tmp_path / "a.dump")
    assert len(back) == 2
    for a, b in zip(frames, back):
        _same(a, b)
    assert back[0].columns["id"].dtype == np.int64
    # read_particles takes the last frame unless told
    assert read_particles(tmp_path / "a.dump").timestep == 9
    assert read_particles(tmp_path / "a.dump", frame=0).timestep == 7


def test_columns_in_any_order_scaled_and_diameter(tmp_path):
    text = ("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp ff\n"
            "0 2\n0 4\n1 3\nITEM: ATOMS diameter zs ys id xs\n"
            "0.5 0.5 0.25 2 0.5\n0.2 0 1 1 1\n")
    (tmp_path / "s.dump").write_text(text)
    fr = read_dump(tmp_path / "s.dump")[0]
    # scaled coordinates: x = lo + s (hi - lo)
    assert np.allclose(fr.positions, [[1.0, 1.0, 2.0], [2.0, 4.0, 1.0]])
    assert np.allclose(fr.radii, [0.25, 0.1])
    assert list(fr.ids) == [2, 1]


def test_liggghts_layout_with_a_repeated_column():
    frames = read_dump(LIGGGHTS_DUMP)
    assert [f.timestep for f in frames] == [0, 100000]
    fr = frames[-1]
    assert "type_2" in fr.columns and fr.count == 318
    assert fr.radii.min() > 0 and fr.positions.shape == (318, 3)


def test_a_dump_without_ids_counts_its_rows(tmp_path):
    """Found by the fuzz test below (2026-12-14): with the ``id`` column renamed, the
    frame said it had 0 rows while its columns held 31."""
    text = (DATA / "liggghts_press.dump").read_text().replace(
        "ITEM: ATOMS id type", "ITEM: ATOMS serial type", 1)
    (tmp_path / "n.dump").write_text(text)
    fr = read_dump(tmp_path / "n.dump")[0]
    assert fr.count == 318 == len(fr.columns["serial"])
    with pytest.raises(LammpsFileError, match="id"):
        fr.ids  # noqa: B018 (the property raises)


BAD_DUMPS = [
    # (text, the line named, words in the message)
    ("ITEM: TIMESTEP\nx\n", 2, "not an integer"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMZ\n", 3, "NUMBER OF ATOMS"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n",
     8, "truncated"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
     "ITEM: ATOMS id x y z radius\n1 0.1 0.1 0.1 0.1\n2 0.2 0.2 0.1\n", 11, "expected 5 values"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
     "ITEM: ATOMS id x y z radius\n1 0.1 0.1 0.1 0.1\n2 0.2 abc 0.1 0.1\n", 11, "'abc'"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
     "ITEM: ATOMS id x y z radius\n1 0.1 0.1 0.1 0.1\n", 10, "1 of 3 rows"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
     "ITEM: ATOMS id x y z radius\n1.5 0.1 0.1 0.1 0.1\n", 10, "not an integer"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n",
     5, "triclinic"),
]


@pytest.mark.parametrize("text,line,words", BAD_DUMPS)
def test_a_bad_dump_is_one_error_naming_the_line(tmp_path, text, line, words):
    p = tmp_path / "bad.dump"
    p.write_text(text)
    with pytest.raises(LammpsFileError) as e:
        read_dump(p)
    assert f"{p}:{line}:" in str(e.value) and words in str(e.value)
    assert "\n" not in str(e.value)


def test_a_missing_column_is_named(tmp_path, rng):
    fr = _frame(rng)
    cols = {k: v for k, v in fr.columns.items() if k != "radius"}
    write_dump(tmp_path / "m.dump", [ParticleFrame(1, fr.box, cols)])
    with pytest.raises(LammpsFileError, match="no radius or diameter column"):
        frame_to_snapshot(read_dump(tmp_path / "m.dump")[0], SHELL)


def test_data_file_round_trip_with_velocities(tmp_path, rng):
    fr = _frame(rng, extra=False)
    n = fr.count
    cols = dict(fr.columns, vx=rng.normal(size=n), vy=rng.normal(size=n),
                vz=rng.normal(size=n), omegax=rng.normal(size=n), omegay=rng.normal(size=n),
                omegaz=rng.normal(size=n))
    fr = ParticleFrame(0, fr.box, cols)
    write_data(tmp_path / "a.data", fr, density=3690.0)
    back = read_data(tmp_path / "a.data")
    assert np.array_equal(back.box, fr.box)
    assert np.array_equal(back.ids, fr.ids)
    assert np.array_equal(back.positions, fr.positions)
    assert np.array_equal(back.radii, fr.radii)  # diameter = 2 r is exact in binary
    assert np.all(back.columns["density"] == 3690.0)
    for k in ("vx", "omegaz"):
        assert np.array_equal(back.columns[k], cols[k])


def test_a_lammps_written_data_file_reads(tmp_path):
    # the layout write_data of LAMMPS produces: counts, Masses absent for sphere,
    # image flags after the coordinates, Velocities in another order of ids
    text = ("LAMMPS data file via write_data, version 22 Jul 2025, timestep = 0, units = si\n\n"
            "2 atoms\n1 atom types\n\n0 0.001 xlo xhi\n0 0.001 ylo yhi\n0 0.002 zlo zhi\n\n"
            "Atoms # sphere\n\n2 1 0.0002 2500 0.0005 0.0005 0.0003 0 0 0\n"
            "1 1 0.0004 2500 0.0002 0.0002 0.0002 0 0 0\n\nVelocities\n\n"
            "1 0 0 -1 0 0 0\n2 0 0 -2 0 0 0\n")
    (tmp_path / "l.data").write_text(text)
    fr = read_particles(tmp_path / "l.data")
    assert list(fr.ids) == [2, 1]
    assert np.allclose(fr.radii, [1e-4, 2e-4])
    assert list(fr.columns["vz"]) == [-2.0, -1.0]  # matched by id


@pytest.mark.parametrize("text,words", [
    ("t\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # atomic\n\n", "style 'atomic'"),
    ("t\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n\nAtoms # sphere\n\n", "lacks zlo zhi"),
    ("t\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n"
     "1 1 0.1 1 0.5 0.5 0.5\n", "1 of 2 rows"),
    ("t\n\n2 atoms\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nBonds\n\n", "'Bonds'"),
    ("t\n\n2 atomz\n", "unknown header line"),
])
def test_a_bad_data_file_is_one_error(tmp_path, text, words):
    (tmp_path / "b.data").write_text(text)
    with pytest.raises(LammpsFileError, match=words):
        read_data(tmp_path / "b.data")


def test_snapshot_through_dump_and_data_is_the_same_bed(tmp_path, rng):
    pos = np.array([[1.0, 1.0, 1.0], [1.9, 1.0, 1.0], [1.0, 1.9, 1.0], [3.0, 3.0, 1.0]]) * 1e-4
    r = np.array([0.5, 0.5, 0.5, 0.4]) * 1e-4
    snap = make_snapshot("t", None, None, 3.0, 1e5, 2e-4, 4e-4, np.arange(4), pos, r, r / SHELL)
    write_dump(tmp_path / "s.dump", [snapshot_to_frame(snap)])
    back = frame_to_snapshot(read_dump(tmp_path / "s.dump")[0], shell_factor=2.0)
    assert np.array_equal(back.positions, snap.positions)
    assert np.array_equal(back.grain_radii, snap.grain_radii)  # the file's column wins
    assert np.array_equal(back.contacts, snap.contacts) and len(snap.contacts) == 2
    assert back.side == snap.side
    write_data(tmp_path / "s.data", snapshot_to_frame(snap), density=3000.0)
    via_data = frame_to_snapshot(read_data(tmp_path / "s.data"), shell_factor=SHELL)
    assert np.array_equal(via_data.positions, snap.positions)
    assert np.allclose(via_data.grain_radii, snap.grain_radii, rtol=1e-15)


def test_length_units_and_a_non_square_box(tmp_path, rng):
    fr = _frame(rng)
    mm = ParticleFrame(fr.timestep, fr.box * 1e3,
                       dict(fr.columns, **{k: fr.columns[k] * 1e3 for k in "xyz"},
                            radius=fr.columns["radius"] * 1e3))
    a = frame_to_snapshot(fr, SHELL)
    b = frame_to_snapshot(mm, SHELL, length_unit="mm")
    assert np.allclose(a.positions, b.positions, rtol=1e-12)
    # the box's lower bounds become the walls and floor
    assert np.allclose(a.positions[:, 2] - 1e-4, fr.positions[np.argsort(fr.ids), 2])
    wide = ParticleFrame(1, np.array([[0, 2e-3], [0, 1e-3], [0, 1e-3]]), fr.columns)
    with pytest.raises(LammpsFileError, match="must be square"):
        frame_to_snapshot(wide, SHELL)


VALID = (DATA / "liggghts_press.dump").read_text().splitlines()[:40]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                   HealthCheck.function_scoped_fixture])
@given(st.data())
def test_fuzzed_dumps_read_or_fail_cleanly(tmp_path, data):
    """Lines dropped, duplicated, cut or replaced: the reader reads the file or raises
    LammpsFileError with one line, never anything else."""
    lines = list(VALID[:9 + 5]) if data.draw(st.booleans()) else list(VALID)
    lines[3] = str(len(lines) - 9)  # the count matches the rows kept
    for _ in range(data.draw(st.integers(1, 4))):
        k = data.draw(st.integers(0, len(lines) - 1))
        op = data.draw(st.sampled_from(["drop", "dup", "cut", "token", "garbage"]))
        if op == "drop":
            del lines[k]
        elif op == "dup":
            lines.insert(k, lines[k])
        elif op == "cut":
            lines[k] = lines[k][:data.draw(st.integers(0, max(len(lines[k]) - 1, 0)))]
        elif op == "token":
            parts = lines[k].split() or [""]
            parts[data.draw(st.integers(0, len(parts) - 1))] = data.draw(
                st.sampled_from(["nan", "inf", "-1", "1e999", "x", "", "ITEM:", "0x1F"]))
            lines[k] = " ".join(parts)
        else:
            lines[k] = data.draw(st.text(max_size=20))
        if not lines:
            break
    p = tmp_path / "f.dump"
    p.write_bytes(("\n".join(lines) + "\n").encode("utf-8", "replace"))
    try:
        frames = read_dump(p)
    except LammpsFileError as exc:
        assert "\n" not in str(exc) and str(p) in str(exc)
        return
    for fr in frames:
        assert all(len(c) == fr.count for c in fr.columns.values())
        assert np.all(np.isfinite(fr.box))


def test_run_from_the_liggghts_dump_writes_a_summary(tmp_path):
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["run", "A60K5V", "--from-dump", str(LIGGGHTS_DUMP),
                                    "--dressing", "20%", "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    s = json.loads((out / "summary.json").read_text())
    assert s["compression"]["particle_count"] == 318
    assert s["source"] == str(LIGGGHTS_DUMP)
    for layer in ("standard", "alternative"):
        assert s[layer]["static_grain_count_per_cm2"] > 0
    assert (out / "surface.x3p").stat().st_size > 0
    assert "not known (a bed from a file)" in res.output  # no compression for a foreign bed


def test_fire_from_a_dump_and_convert(tmp_path):
    r = CliRunner()
    res = r.invoke(main, ["fire", "--from-dump", str(LIGGGHTS_DUMP), "--marking", "A60K5V",
                          "--frame", "0", "--out", str(tmp_path / "f")])
    assert res.exit_code == 0, res.output
    info = json.loads((tmp_path / "f" / "fire.json").read_text())
    assert info["particles"] == 318 and info["necks"] > 0
    # dump -> snapshot -> data -> snapshot: the same bed
    assert r.invoke(main, ["convert", str(LIGGGHTS_DUMP), str(tmp_path / "s.npz"),
                           "--marking", "A60K5V"]).exit_code == 0
    assert r.invoke(main, ["convert", str(tmp_path / "s.npz"), str(tmp_path / "s.data"),
                           "--marking", "A60K5V"]).exit_code == 0
    a = read_particles(tmp_path / "s.data")
    b = read_dump(LIGGGHTS_DUMP)[-1]
    # exact on any machine, though the kept dump was made on another: the path is
    # decimal parsing and printing (correctly rounded) and IEEE-754 + - x (the same
    # bits on every x86-64 processor), no vectorised math whose last bits differ
    assert np.array_equal(np.sort(a.positions[:, 2]), np.sort(b.positions[:, 2]))
    res = r.invoke(main, ["convert", str(tmp_path / "s.npz"), str(tmp_path / "s.txt")])
    assert res.exit_code == EXIT_USAGE and ".dump" in res.output


@pytest.mark.parametrize("args,words", [
    (["fire"], "one of them"),
    (["fire", "--from-dump", "nope.dump"], "no such file"),
    (["run", "A60K5V", "--from-dump", str(LIGGGHTS_DUMP), "--frame", "5"], "frame 5"),
])
def test_bad_dump_input_is_one_line(args, words, tmp_path):
    res = CliRunner().invoke(main, args + ["--out", str(tmp_path)])
    assert res.exit_code == EXIT_USAGE, res.output
    assert words in res.output and "Traceback" not in res.output
