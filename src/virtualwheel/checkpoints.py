"""Checkpoints of long runs: a pour or a press saves its whole state now and then,
so that a killed run resumes where it stopped.

Stages take a :class:`Checkpoints` the way they take a progress callback, and call
:meth:`Checkpoints.maybe` at the top of their loops, where the state is complete:
the engine's exact checkpoint (neighbour list, tangential histories, FIRE's state),
the stage's own counters and lists, the random generator's state. Saving only reads
the state, so a run that saves goes on exactly as one that does not, and a resumed
run ends with the same results, bit for bit, for the same seed and thread count.

The file is ``<folder>/checkpoint.npz``, replaced atomically (written under a
temporary name, renamed into place): one JSON string ``meta`` with the format
version, the digest of the job's inputs, the stage, its scalars and where each array
lies, and one byte array ``blob`` holding the arrays one after another. One member
for ~100 arrays: a ~150-particle bed's checkpoint (~94 arrays) took 5.3 ms to save
as one .npz member per array and takes 2.4 ms as one blob, most of it the fsync.
Strings and floats go through JSON exactly (Python writes the shortest
repr that reads back to the same float). Nothing is pickled.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from .io.atomic import atomic_path
from .io.npz import NPZ_READ_ERRORS, read_npz

__all__ = ["Checkpoints", "CheckpointError", "Saved", "DEFAULT_INTERVAL_S", "CHECKPOINT_FILE",
           "pack", "unpack", "pack_list", "unpack_list"]

CHECKPOINT_FORMAT = 4
"""Version of the checkpoint file; a file of another version is refused (2: the
engine's parameters hold FIRE's time step and its bounds, 22 values instead of 20;
3: and where the plate was when the walls' candidates were chosen, 24 values;
4: the arrays in one byte array instead of one member each)."""
BLOB_ALIGN = 64
"""Each array starts on a multiple of this many bytes of the blob (a cache line, and
any dtype's alignment), so that it is read back as a view, not copied."""
CHECKPOINT_FILE = "checkpoint.npz"
DEFAULT_INTERVAL_S = 60.0
"""Wall seconds between checkpoints: at most a minute of work is lost, and saving
(~0.1 s for a 17 000-particle bed) costs well under 1 % of the run."""


class CheckpointError(ValueError):
    """A checkpoint that cannot be used; the message names the file."""


@dataclass(frozen=True)
class Saved:
    """What a checkpoint file holds."""

    stage: str
    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]


class Checkpoints:
    """Where a job saves its state, and how often.

    ``digest`` identifies the job's inputs: a checkpoint written by another job is
    refused on loading. ``interval_s`` = 0 saves at every call of :meth:`maybe`
    (for tests); None never saves. ``writes`` False: this process takes the state
    when it is due (with the others that run the job together: MPI ranks) but
    leaves the file to the one that writes it.
    """

    def __init__(self, folder: str | os.PathLike, digest: str,
                 interval_s: float | None = DEFAULT_INTERVAL_S,
                 clock: Callable[[], float] = time.monotonic, writes: bool = True):
        if interval_s is not None and not interval_s >= 0:
            raise ValueError(f"checkpoint interval {interval_s!r} s must be >= 0")
        self.folder = Path(folder)
        self.digest = digest
        self.interval_s = interval_s
        self._clock = clock
        self._last = clock()
        self.writes = writes
        self.saves = 0

    @property
    def path(self) -> Path:
        return self.folder / CHECKPOINT_FILE

    def maybe(self, stage: str, state: Callable[[], tuple[dict, dict[str, np.ndarray]]],
              agree: Callable[[bool], bool] = bool) -> None:
        """Save ``state()`` (meta, arrays) if the interval has passed. ``agree`` makes
        that one decision of all the processes that run the job (the engine's
        ``any_rank``), for a ``state()`` they must take together."""
        if self.interval_s is None:
            return
        if not agree(self._clock() - self._last >= self.interval_s):
            return
        meta, arrays = state()
        if self.writes:
            self.save(stage, meta, arrays)
        else:
            self._last = self._clock()

    def save(self, stage: str, meta: dict, arrays: dict[str, np.ndarray]) -> None:
        index, blob = _bundle(arrays)
        head = {"format": CHECKPOINT_FORMAT, "digest": self.digest, "stage": stage,
                "meta": meta, "arrays": index}
        with atomic_path(self.path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, meta=np.array(json.dumps(head)), blob=blob)
        self._last = self._clock()
        self.saves += 1

    def load(self) -> Saved | None:
        """The saved state, or None if there is none."""
        if not self.path.exists():
            return None
        where = str(self.path)
        try:
            arrays = read_npz(self.path)
        except NPZ_READ_ERRORS as exc:
            raise CheckpointError(f"{where}: not a readable checkpoint ({exc})") from None
        try:
            head = json.loads(str(arrays.pop("meta")))
            fmt, digest, stage, meta = head["format"], head["digest"], head["stage"], head["meta"]
        except (KeyError, TypeError, ValueError):
            raise CheckpointError(f"{where}: no valid 'meta' entry: not a virtualwheel "
                                  "checkpoint, or a damaged one") from None
        if fmt != CHECKPOINT_FORMAT:
            raise CheckpointError(f"{where}: checkpoint format {fmt!r}, this version reads "
                                  f"{CHECKPOINT_FORMAT}")
        if digest != self.digest:
            raise CheckpointError(f"{where}: written by a run with other settings or another "
                                  "version of virtualwheel; it cannot be resumed by this one")
        try:
            unbundled = _unbundle(head["arrays"], arrays["blob"])
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise CheckpointError(f"{where}: not a readable checkpoint (its arrays do not "
                                  f"match their index: {exc})") from None
        return Saved(stage=str(stage), meta=meta, arrays=unbundled)

    def clear(self, *also: str) -> None:
        """Remove the checkpoint, the files ``also`` beside it and what a save killed
        half-way left (its temporary file): the run finished. Nothing, where this
        process does not write."""
        if not self.writes:
            return
        parts = self.folder.glob(f".{CHECKPOINT_FILE}.*.part") if self.folder.is_dir() else ()
        for p in (self.path, *(self.folder / name for name in also), *parts):
            p.unlink(missing_ok=True)
        try:
            self.folder.rmdir()
        except OSError:
            pass


def _bundle(arrays: dict[str, np.ndarray]) -> tuple[list, np.ndarray]:
    """The arrays as one byte array, and the index [name, dtype, shape, offset] of each."""
    index, parts, end = [], [], 0
    for name, a in arrays.items():
        a = np.asarray(a, order="C")  # (np.ascontiguousarray makes a 0-d array 1-d)
        if a.dtype.hasobject:
            raise TypeError(f"checkpoint array {name!r} holds Python objects")
        index.append([name, a.dtype.str, list(a.shape), end])
        parts.append((end, a))
        end += -(-a.nbytes // BLOB_ALIGN) * BLOB_ALIGN
    blob = np.zeros(end, np.uint8)
    for start, a in parts:
        blob[start:start + a.nbytes] = a.reshape(-1).view(np.uint8)
    return index, blob


def _unbundle(index: list, blob: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`_bundle`'s arrays back, as views of ``blob``; an index that does not fit
    the blob raises ValueError."""
    if blob.dtype != np.uint8 or blob.ndim != 1:
        raise ValueError(f"the blob is {blob.dtype} of shape {blob.shape}")
    out = {}
    for name, dtype, shape, start in index:
        dt = np.dtype(dtype)
        if dt.hasobject or not 0 <= start <= blob.size:
            raise ValueError(f"array {name!r}: dtype {dtype!r} at byte {start}")
        size = dt.itemsize * math.prod(shape)
        if any(n < 0 for n in shape) or start + size > blob.size:
            raise ValueError(f"array {name!r} of shape {shape} runs past the blob's end")
        out[str(name)] = blob[start:start + size].view(dt).reshape(shape)
    return out


def pack(obj: Any, prefix: str) -> dict[str, np.ndarray]:
    """The fields of a flat dataclass as arrays named ``prefix + field``: arrays as
    they are, numbers, strings and booleans as 0-d arrays; a None field is left out."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if v is not None:
            out[prefix + f.name] = np.asarray(v)
    return out


def unpack(cls: type, arrays, prefix: str):
    """The dataclass ``cls`` from :func:`pack`'s arrays (a dict, or an open .npz); a
    field left out takes its default, or None."""
    kw = {}
    names = set(arrays.keys())
    for f in dataclasses.fields(cls):
        a = arrays[prefix + f.name] if prefix + f.name in names else None
        if a is None:
            kw[f.name] = None if f.default is dataclasses.MISSING else f.default
        elif a.ndim == 0:
            kw[f.name] = a.item()
        else:
            kw[f.name] = a
    return cls(**kw)


def pack_list(items: Iterable[Any], prefix: str) -> dict[str, np.ndarray]:
    """:func:`pack` for each item, under ``prefix<k>.``; the count under ``prefix#``."""
    out: dict[str, np.ndarray] = {}
    n = 0
    for n, item in enumerate(items, start=1):
        out.update(pack(item, f"{prefix}{n - 1}."))
    out[prefix + "#"] = np.asarray(n)
    return out


def unpack_list(cls: type, arrays: dict[str, np.ndarray], prefix: str) -> list:
    return [unpack(cls, arrays, f"{prefix}{k}.") for k in range(int(arrays[prefix + "#"]))]
