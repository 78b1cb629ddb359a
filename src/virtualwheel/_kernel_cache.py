"""Numba's on-disk kernel cache, kept true to the package's sources.

numba (``cache=True``) checks a cached kernel only against the source file that
defines it. A kernel that calls a compiled function of another module (the force
loop of ``dem/kernels.py`` inlines the contact law of ``dem/contact_force.py``) keeps the
callee's old code after the callee's file alone has changed: a silently stale
kernel (an edited and then restored contact law goes on running in the force loop).
So before the engine's first simulation in a process
(:func:`ensure_current_kernel_caches`, called by ``dem.engine.Simulation``; nothing is
done at import) the package hashes all of its Python sources and, where the hash
differs from the one its caches were built with, removes the caches (numba
recompiles on the next call; a removed file is a cache miss for a process that still
holds the index, not an error). Only the engine's kernels call into another module;
the others are checked by numba against their own file.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent
"""The package's folder, whose sources and caches are checked."""
STAMP_NAME = "numba-sources.sha1"
"""File in the package's top ``__pycache__`` holding the hash the caches belong to."""


def sources_digest(root: Path) -> str:
    """SHA-1 over the relative paths and contents of every ``.py`` file under ``root``."""
    h = hashlib.sha1()
    for path in sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def drop_stale_kernel_caches(root: Path) -> bool:
    """Remove numba's cache files (``*.nbi``, ``*.nbc``) under ``root`` unless they
    were built from the sources there now; returns whether it removed them. Does
    nothing where the package's folder cannot be written (an installed copy whose
    caches numba keeps elsewhere)."""
    digest = sources_digest(root)
    stamp = root / "__pycache__" / STAMP_NAME
    try:
        if stamp.read_text().strip() == digest:
            return False
    except OSError:
        pass
    try:
        for cache in root.rglob("__pycache__/*.nb[ic]"):
            cache.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_name(f"{STAMP_NAME}.{os.getpid()}.tmp")
        tmp.write_text(digest + "\n")
        os.replace(tmp, stamp)
    except OSError:
        return False
    return True


_checked: set[Path] = set()


def ensure_current_kernel_caches(root: Path = PACKAGE_ROOT) -> None:
    """:func:`drop_stale_kernel_caches` once per process and folder."""
    if root not in _checked:
        drop_stale_kernel_caches(root)
        _checked.add(root)
