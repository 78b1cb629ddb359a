"""The engine's big work arrays, carved from blocks that may lie on huge pages.

The force loop reads each pair's partner j from seven arrays (x, v, w, radius,
mass, force, torque) ~800 particles ahead of i, and i's own values and the list
besides: about a hundred 4 KiB pages in use at once, as many as the first-level
TLB holds, and a step sweeps some two thousand. On 2 MiB pages an array of the
benchmark bed lies on one or two. numpy asks the kernel for transparent huge pages
(``madvise``) for allocations of 4 MiB or more, which is what the THP setting
``madvise`` (this machine's, and Debian's and Ubuntu's default) needs to give them
(``always`` gives them to any big enough region, ``never`` to none). The engine's
arrays are smaller, so :func:`pooled` allocates several at once in such a block,
aligned to 2 MiB. Measured side by side on the 16 793-particle benchmark bed
(benchmarks/HISTORY.md, "Engine throughput"), results bitwise the same: the force computation
alone x1.03-1.05, the whole engine x1.03-1.04 on 1 thread and x0.98-1.04 on 2.

Each array keeps its block alive (numpy's ``base``): nothing is freed or reused
by hand. Untouched padding is never faulted in, so a block costs at most one
partly used huge page more than its arrays.
"""

from __future__ import annotations

import numpy as np

__all__ = ["pooled", "HUGE_PAGE", "NUMPY_HUGE_PAGE_THRESHOLD", "POOL_MIN_BYTES"]

HUGE_PAGE = 2 << 20
"""Bytes of a transparent huge page on x86-64 and most arm64 kernels."""
NUMPY_HUGE_PAGE_THRESHOLD = 4 << 20
"""numpy marks an allocation for huge pages (madvise MADV_HUGEPAGE) from this size on
(numpy/_core/src/multiarray/alloc.c)."""
POOL_MIN_BYTES = 1 << 20
"""Below this many bytes in all, the arrays are allocated one by one: a small run
fits the caches, and a block would cost a whole huge page."""
ALIGN = 64
"""Each array starts on a cache line."""


def pooled(specs: list[tuple[tuple[int, ...], np.dtype | type]]) -> list[np.ndarray]:
    """Empty C-contiguous arrays of the given (shape, dtype), carved from one block
    aligned to a huge page when they need ``POOL_MIN_BYTES`` or more together."""
    sizes = [int(np.prod(shape, dtype=np.int64)) * np.dtype(dt).itemsize for shape, dt in specs]
    padded = [-(-s // ALIGN) * ALIGN for s in sizes]
    total = sum(padded)
    if total < POOL_MIN_BYTES:
        return [np.empty(shape, dt) for shape, dt in specs]
    block = np.empty(max(total + HUGE_PAGE, NUMPY_HUGE_PAGE_THRESHOLD), np.uint8)
    offset = -block.ctypes.data % HUGE_PAGE
    out = []
    for (shape, dt), size, room in zip(specs, sizes, padded):
        out.append(block[offset:offset + size].view(dt).reshape(shape))
        offset += room
    return out
