"""LAMMPS and LIGGGHTS particle files: text dumps and data files (atom_style sphere).

A **text dump** (``dump custom``) holds one or more frames::

    ITEM: TIMESTEP
    1000
    ITEM: NUMBER OF ATOMS
    2
    ITEM: BOX BOUNDS pp pp fm
    0.0 0.0086
    0.0 0.0086
    0.0 0.0172
    ITEM: ATOMS id type x y z vx vy vz radius
    1 1 0.001 0.002 0.0003 0 0 0 0.00017
    ...

The columns may come in any order and any extra column is kept. Positions are
``x y z``, unwrapped ``xu yu zu`` or scaled ``xs ys zs``; sizes ``radius`` or
``diameter``. A **data file** (``read_data``/``write_data``, atom_style sphere)
has a header (``N atoms``, ``T atom types``, ``xlo xhi`` ...) and the sections
``Atoms # sphere`` (``id type diameter density x y z [ix iy iz]``) and
optionally ``Velocities`` (``id vx vy vz wx wy wz``); ``Masses`` is skipped.

Values are read and written in the file's own units. LIGGGHTS and this package
write SI (``units si``); a file in other length units is scaled where it is
turned into a snapshot. Every fault of a file is a :class:`LammpsFileError` naming
the file and the line. This module knows files only; a frame becomes a pressed
snapshot in :mod:`virtualwheel.states.frames`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from .atomic import atomic_path

__all__ = ["ParticleFrame", "LammpsFileError", "read_dump", "write_dump", "read_data",
           "write_data", "read_particles", "LENGTH_UNITS", "SQUARE_TOLERANCE"]

INTEGER_COLUMNS = frozenset({"id", "type", "mol", "ix", "iy", "iz", "proc", "procp1"})
"""Dump columns that LAMMPS writes as integers; every other column is read as float."""

POSITION_COLUMNS = (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs"))
"""Position columns in the order they are looked for: plain, unwrapped, scaled."""

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
"""Length units a file can be read in, to metres (LIGGGHTS' units si: m)."""

DATA_ATOM_COLUMNS = ("id", "type", "diameter", "density", "x", "y", "z")
"""The Atoms line of atom_style sphere; three image flags may follow."""
DATA_VELOCITY_COLUMNS = ("id", "vx", "vy", "vz", "omegax", "omegay", "omegaz")
DATA_HEADER_COUNTS = frozenset(
    ["atoms", "bonds", "angles", "dihedrals", "impropers", "ellipsoids", "lines",
     "triangles", "bodies"]
    + [f"{k} types" for k in ("atom", "bond", "angle", "dihedral", "improper")]
    + [f"extra {k} per atom" for k in ("bond", "angle", "dihedral", "improper", "special")])
"""The count lines of a data file's header (LAMMPS' read_data); only atoms matter here."""
"""The Velocities line of atom_style sphere."""

SQUARE_TOLERANCE = 1e-6
"""Relative difference of the box's x and y extents below which it is square."""


class LammpsFileError(ValueError):
    """A dump or data file that cannot be read; the message names file and line."""


@dataclass(frozen=True)
class ParticleFrame:
    """The particles of one dump frame or data file, in the file's units.

    ``columns`` maps each column name to an (N,) array in the file's order
    (integer columns int64, the rest float64); ``box`` is (3, 2): the lower and
    upper bound along x, y, z; ``boundary`` the dump's boundary flags (e.g.
    ``"pp pp fm"``) or None.
    """

    timestep: int
    box: np.ndarray
    columns: dict[str, np.ndarray]
    boundary: str | None = None
    source: str = field(default="", compare=False)

    @property
    def count(self) -> int:
        """Rows of the frame (its columns are of one length; a dump need not have
        an ``id`` column)."""
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def ids(self) -> np.ndarray:
        return self._need(("id",))[0]

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) centres; scaled coordinates are turned into box coordinates."""
        for names in POSITION_COLUMNS:
            if all(n in self.columns for n in names):
                p = np.column_stack([self.columns[n] for n in names]).astype(float)
                if names[0] == "xs":
                    p = self.box[:, 0] + p * (self.box[:, 1] - self.box[:, 0])
                return p
        raise LammpsFileError(f"{self.source}: no position columns (expected x y z, "
                              f"xu yu zu or xs ys zs; found {' '.join(self.columns)})")

    @property
    def radii(self) -> np.ndarray:
        if "radius" in self.columns:
            return self.columns["radius"].astype(float)
        if "diameter" in self.columns:
            return 0.5 * self.columns["diameter"].astype(float)
        raise LammpsFileError(f"{self.source}: no radius or diameter column (found "
                              f"{' '.join(self.columns)})")

    def _need(self, names: tuple[str, ...]) -> list[np.ndarray]:
        missing = [n for n in names if n not in self.columns]
        if missing:
            raise LammpsFileError(f"{self.source}: missing column {', '.join(missing)} "
                                  f"(found {' '.join(self.columns)})")
        return [self.columns[n] for n in names]


# ---------------------------------------------------------------------------- lines
class _Lines:
    """A file's lines with their numbers, for messages that name the line."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.text = path.read_text(encoding="utf-8", errors="strict").splitlines()
        except FileNotFoundError:
            raise LammpsFileError(f"{path}: no such file") from None
        except (UnicodeDecodeError, IsADirectoryError, PermissionError) as exc:
            raise LammpsFileError(f"{path}: not a readable text file ({exc})") from None
        self.pos = 0

    def at_end(self) -> bool:
        return self.pos >= len(self.text)

    def where(self, offset: int = 0) -> str:
        return f"{self.path}:{self.pos + offset + 1}"

    def next(self, what: str) -> str:
        if self.at_end():
            raise LammpsFileError(f"{self.path}:{self.pos + 1}: the file ends where {what} "
                                  "was expected (truncated?)")
        line = self.text[self.pos]
        self.pos += 1
        return line

    def fail(self, message: str, offset: int = -1) -> LammpsFileError:
        return LammpsFileError(f"{self.where(offset)}: {message}")


def _number(text: str, kind: type, lines: _Lines, what: str, offset: int = -1):
    try:
        v = kind(text)
    except ValueError:
        raise lines.fail(f"{text!r} is not {'an integer' if kind is int else 'a number'} "
                         f"({what})", offset) from None
    if kind is float and not math.isfinite(v):
        raise lines.fail(f"{text!r} is not a finite number ({what})", offset)
    return v


def _table(lines: _Lines, n: int, names: tuple[str, ...], what: str,
           allow_extra: int = 0) -> dict[str, np.ndarray]:
    """``n`` rows of whitespace-separated values, one per column name (``allow_extra``
    more columns, e.g. image flags, are accepted and dropped)."""
    first = lines.pos
    rows = lines.text[first:first + n]
    if len(rows) < n:
        lines.pos = len(lines.text)
        raise LammpsFileError(f"{lines.path}:{len(lines.text)}: {what} ends after "
                              f"{len(rows)} of {n} rows (truncated?)")
    width = len(names)
    try:
        values = np.array([r.split() for r in rows], dtype=float) if n else \
            np.zeros((0, width))
        ok = values.ndim == 2 and width <= values.shape[1] <= width + allow_extra
    except ValueError:
        ok = False
    if not ok or not np.all(np.isfinite(values)):
        # the slow path, only to name the faulty line
        for k, r in enumerate(rows):
            parts = r.split()
            if not width <= len(parts) <= width + allow_extra:
                raise LammpsFileError(
                    f"{lines.path}:{first + k + 1}: expected {width} values "
                    f"({' '.join(names)}) in {what}, found {len(parts)}")
            for name, text in zip(names, parts):
                lines.pos = first + k + 1
                _number(text, float, lines, f"column {name!r} of {what}")
        raise LammpsFileError(f"{lines.path}:{first + 1}: {what}: rows of unequal length")
    lines.pos = first + n
    out = {}
    for c, name in enumerate(names):
        col = values[:, c]
        if name in INTEGER_COLUMNS:
            as_int = col.astype(np.int64)
            if not np.array_equal(as_int, col):
                k = int(np.flatnonzero(as_int != col)[0])
                raise LammpsFileError(f"{lines.path}:{first + k + 1}: {col[k]!r} in column "
                                      f"{name!r} of {what} is not an integer")
            col = as_int
        out[name] = col
    return out


def _check_ids(cols: dict[str, np.ndarray], where: str) -> None:
    ids = cols.get("id")
    if ids is not None and len(np.unique(ids)) != len(ids):
        raise LammpsFileError(f"{where}: atom ids repeat")


# ---------------------------------------------------------------------------- dumps
def _iter_dump(path: Path) -> Iterator[ParticleFrame]:
    lines = _Lines(path)
    while not lines.at_end():
        if not lines.text[lines.pos].strip():
            lines.pos += 1
            continue
        head = lines.next("ITEM: TIMESTEP")
        if head.strip() != "ITEM: TIMESTEP":
            raise lines.fail(f"expected 'ITEM: TIMESTEP', found {head.strip()[:60]!r}")
        timestep = _number(lines.next("the timestep").strip(), int, lines, "the timestep")
        head = lines.next("ITEM: NUMBER OF ATOMS")
        if head.strip() != "ITEM: NUMBER OF ATOMS":
            raise lines.fail(f"expected 'ITEM: NUMBER OF ATOMS', found {head.strip()[:60]!r}")
        n = _number(lines.next("the number of atoms").strip(), int, lines,
                    "the number of atoms")
        if n < 0:
            raise lines.fail(f"{n} atoms: expected a count >= 0")
        head = lines.next("ITEM: BOX BOUNDS").split()
        if head[:3] != ["ITEM:", "BOX", "BOUNDS"]:
            raise lines.fail(f"expected 'ITEM: BOX BOUNDS', found {' '.join(head)[:60]!r}")
        flags = head[3:]
        if flags[:3] == ["xy", "xz", "yz"]:
            raise lines.fail("a triclinic box is not supported: the mould is a cuboid")
        boundary = " ".join(flags) if flags else None
        box = np.zeros((3, 2))
        for d in range(3):
            parts = lines.next(f"the {'xyz'[d]} bounds").split()
            if len(parts) != 2:
                raise lines.fail(f"expected two {'xyz'[d]} bounds, found {len(parts)} values")
            box[d] = [_number(t, float, lines, f"{'xyz'[d]} bound") for t in parts]
            if box[d, 1] <= box[d, 0]:
                raise lines.fail(f"the {'xyz'[d]} bounds {box[d, 0]} {box[d, 1]} are empty")
        head = lines.next("ITEM: ATOMS").split()
        if head[:2] != ["ITEM:", "ATOMS"] or len(head) < 3:
            raise lines.fail(f"expected 'ITEM: ATOMS' and column names, found "
                             f"{' '.join(head)[:60]!r}")
        names = _unique_names(head[2:])
        at = lines.where(-1)
        cols = _table(lines, n, names, f"the frame of timestep {timestep}")
        _check_ids(cols, at)
        yield ParticleFrame(timestep=timestep, box=box, columns=cols, boundary=boundary,
                            source=f"{path} (timestep {timestep})")


def _unique_names(names: list[str]) -> tuple[str, ...]:
    """Column names with repeats made unique: LIGGGHTS' examples write ``id type type
    x y z``; the second ``type`` is kept as ``type_2``."""
    out: list[str] = []
    for n in names:
        k, name = 1, n
        while name in out:
            k += 1
            name = f"{n}_{k}"
        out.append(name)
    return tuple(out)


def read_dump(path: str | os.PathLike) -> list[ParticleFrame]:
    """Every frame of a text dump, in file order."""
    frames = list(_iter_dump(Path(path)))
    if not frames:
        raise LammpsFileError(f"{path}: no frame in the file (empty?)")
    return frames


def _fmt(name: str, col: np.ndarray) -> str:
    return "%d" if name in INTEGER_COLUMNS or col.dtype.kind in "iu" else "%.17g"


def write_dump(path: str | os.PathLike, frames: Iterable[ParticleFrame]) -> None:
    """Write frames as a text dump (values to full double precision), atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        for fr in frames:
            names = list(fr.columns)
            fh.write(f"ITEM: TIMESTEP\n{int(fr.timestep)}\nITEM: NUMBER OF ATOMS\n"
                     f"{fr.count}\nITEM: BOX BOUNDS {fr.boundary or 'ff ff ff'}\n")
            for lo, hi in fr.box:
                fh.write(f"{float(lo)!r} {float(hi)!r}\n")
            fh.write(f"ITEM: ATOMS {' '.join(names)}\n")
            if fr.count:
                fmt = " ".join(_fmt(n, fr.columns[n]) for n in names)
                np.savetxt(fh, np.column_stack([fr.columns[n] for n in names]), fmt=fmt)


# ---------------------------------------------------------------------------- data files
def read_data(path: str | os.PathLike) -> ParticleFrame:
    """A LAMMPS data file of atom_style sphere; velocities joined if present."""
    path = Path(path)
    lines = _Lines(path)
    lines.next("the title line")
    counts: dict[str, int] = {}
    box = np.full((3, 2), np.nan)
    # header: until the first section name
    while not lines.at_end():
        raw = lines.text[lines.pos].split("#")[0].strip()
        if not raw:
            lines.pos += 1
            continue
        parts = raw.split()
        if parts[0][0].isalpha():
            break
        lines.pos += 1
        if len(parts) == 4 and parts[2:] in (["xlo", "xhi"], ["ylo", "yhi"], ["zlo", "zhi"]):
            d = "xyz".index(parts[2][0])
            box[d] = [_number(t, float, lines, f"{parts[2]} {parts[3]}") for t in parts[:2]]
            if box[d, 1] <= box[d, 0]:
                raise lines.fail(f"the {'xyz'[d]} bounds {box[d, 0]} {box[d, 1]} are empty")
        elif parts[3:] == ["xy", "xz", "yz"]:
            raise lines.fail("a triclinic box is not supported: the mould is a cuboid")
        elif " ".join(parts[1:]) in DATA_HEADER_COUNTS:
            key = " ".join(parts[1:])
            counts[key] = _number(parts[0], int, lines, key)
        else:
            raise lines.fail(f"unknown header line {raw[:60]!r}")
    if "atoms" not in counts:
        raise LammpsFileError(f"{path}: no 'N atoms' line in the header")
    if np.isnan(box).any():
        missing = [f"{a}lo {a}hi" for d, a in enumerate("xyz") if np.isnan(box[d]).any()]
        raise LammpsFileError(f"{path}: the header lacks {', '.join(missing)}")
    n = counts["atoms"]
    cols: dict[str, np.ndarray] = {}
    while not lines.at_end():
        raw = lines.text[lines.pos].strip()
        if not raw:
            lines.pos += 1
            continue
        name, _, style = raw.partition("#")
        name, style = name.strip(), style.strip()
        lines.pos += 1
        _skip_blank(lines)
        if name == "Atoms":
            if style and style != "sphere":
                raise lines.fail(f"atom style {style!r} is not supported: expected sphere",
                                 offset=-2)
            at = lines.where()
            atoms = _table(lines, n, DATA_ATOM_COLUMNS, "the Atoms section", allow_extra=3)
            _check_ids(atoms, at)
            cols.update(atoms)
        elif name == "Velocities":
            if "id" not in cols:
                raise lines.fail("Velocities before Atoms", offset=-2)
            vel = _table(lines, n, DATA_VELOCITY_COLUMNS, "the Velocities section")
            order = _match_ids(cols["id"], vel["id"], lines)
            for k in DATA_VELOCITY_COLUMNS[1:]:
                cols[k] = vel[k][order]
        elif name == "Masses":
            _table(lines, counts.get("atom types", 0), ("type", "mass"), "the Masses section")
        else:
            raise lines.fail(f"section {name[:40]!r} is not supported (expected Atoms, "
                             "Velocities, Masses)", offset=-2)
    if "id" not in cols:
        raise LammpsFileError(f"{path}: no Atoms section")
    return ParticleFrame(timestep=0, box=box, columns=cols, boundary=None, source=str(path))


def _skip_blank(lines: _Lines) -> None:
    while not lines.at_end() and not lines.text[lines.pos].strip():
        lines.pos += 1


def _match_ids(ids: np.ndarray, other: np.ndarray, lines: _Lines) -> np.ndarray:
    """Indices into ``other`` that put it in the order of ``ids``."""
    order = np.argsort(other)
    pos = np.searchsorted(other[order], ids)
    pos = np.clip(pos, 0, len(other) - 1)
    if len(ids) and not np.array_equal(other[order][pos], ids):
        raise lines.fail("the Velocities section's ids are not the Atoms section's", offset=0)
    return order[pos]


def write_data(path: str | os.PathLike, frame: ParticleFrame, density: float | np.ndarray,
               title: str = "virtualwheel particles (units si, atom_style sphere)") -> None:
    """Write a data file of atom_style sphere from ``frame`` (positions, radii, ids,
    types if present, velocities if present), atomically."""
    n = frame.count
    ids = frame.ids
    types = frame.columns.get("type", np.ones(n, np.int64))
    x = frame.positions
    dens = np.broadcast_to(np.asarray(density, float), (n,))
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(f"{title}\n\n{n} atoms\n{int(types.max()) if n else 1} atom types\n\n")
        for d, a in enumerate("xyz"):
            fh.write(f"{float(frame.box[d, 0])!r} {float(frame.box[d, 1])!r} {a}lo {a}hi\n")
        fh.write("\nAtoms # sphere\n\n")
        np.savetxt(fh, np.column_stack([ids, types, 2.0 * frame.radii, dens, x]),
                   fmt="%d %d %.17g %.17g %.17g %.17g %.17g")
        if all(k in frame.columns for k in ("vx", "vy", "vz")):
            w = [frame.columns.get(k, np.zeros(n)) for k in ("omegax", "omegay", "omegaz")]
            vel = np.column_stack([ids, *(frame.columns[k] for k in ("vx", "vy", "vz")), *w])
            fh.write("\nVelocities\n\n")
            np.savetxt(fh, vel, fmt="%d" + " %.17g" * 6)


# ---------------------------------------------------------------------------- snapshots
def read_particles(path: str | os.PathLike, frame: int = -1) -> ParticleFrame:
    """A dump's frame (``frame`` as a list index: -1 the last) or a data file, by its
    content: a dump starts with 'ITEM: TIMESTEP'."""
    p = Path(path)
    try:
        with open(p, encoding="utf-8", errors="replace") as fh:
            first = fh.readline().strip()
    except FileNotFoundError:
        raise LammpsFileError(f"{p}: no such file") from None
    except OSError as exc:
        raise LammpsFileError(f"{p}: not readable ({exc})") from None
    if first != "ITEM: TIMESTEP":
        return read_data(p)
    frames = read_dump(p)
    try:
        return frames[frame]
    except IndexError:
        raise LammpsFileError(f"{p}: frame {frame} does not exist (the file has "
                              f"{len(frames)})") from None
