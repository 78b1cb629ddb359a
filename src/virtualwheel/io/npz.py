"""Reading .npz files (snapshots, stage files, checkpoints, surface maps) whatever
state they are in: a damaged one is one error naming the file."""

from __future__ import annotations

import os
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

__all__ = ["NPZ_READ_ERRORS", "read_npz"]

NPZ_READ_ERRORS = (zipfile.BadZipFile, zlib.error, struct.error, ValueError, OSError,
                   EOFError, KeyError, NotImplementedError, RuntimeError, MemoryError,
                   OverflowError)
"""What numpy and zipfile raise for a truncated, corrupted or foreign .npz: a bad zip
directory, a bad CRC or deflate stream (zlib.error is neither an OSError nor a
ValueError), a compression method or encryption flag flipped into one zipfile does
not support (NotImplementedError, RuntimeError), an array header flipped into an
absurd size (MemoryError, OverflowError), an object array (refused: nothing is
unpickled). Found by flipping bits at random (tests/test_faults.py)."""


def read_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Every array of the file, read in full (so that damage shows here)."""
    with np.load(Path(path), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}
