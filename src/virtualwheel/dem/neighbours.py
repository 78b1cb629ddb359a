"""Neighbour search: a cell list builds a polydisperse Verlet half list with skin.

A pair (i, j > i) is listed when |x_i - x_j| < R_i + R_j + skin. The list stays
valid until some particle has moved more than skin / 2 since it was built
(the engine checks that every step). Cells are cubes of side >= 2 R_max + skin,
so the 27 cells around a particle hold all its candidates (on particles sorted by
cell, the 13 after its own and its own).

Compiled kernels are private; :func:`build_half_list`, :func:`transfer_history`,
:func:`cell_order` and the helpers :func:`pair_rows`, :func:`take_rows` and
:func:`touching_pairs` are the entry points.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from .errors import NeighbourBufferFullError

__all__ = ["build_half_list", "transfer_history", "cell_order", "pair_rows", "take_rows",
           "touching_pairs"]

U1 = np.uint64(1)  # an unsigned one, for unsigned indices (see kernels.py)

ROW_SLOTS = 16
"""Slots per particle in the list build's single scan, one of them the scratch slot of
the branchless writes (_scan_row, _scan_cell_sorted): room for 15 partners. A pressed
bed has at most 11 partners j > i within the cut-off (the ~16 800-particle benchmark
bed, mean 3.2)."""


@numba.njit(cache=True)
def _bin(x, lo, cell, dims):
    """Cell index of every particle and particles sorted by cell (counting sort)."""
    n = x.shape[0]
    ncell = dims[0] * dims[1] * dims[2]
    cid = np.empty(n, np.int64)
    counts = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        ix = min(max(int((x[i, 0] - lo[0]) / cell), 0), dims[0] - 1)
        iy = min(max(int((x[i, 1] - lo[1]) / cell), 0), dims[1] - 1)
        iz = min(max(int((x[i, 2] - lo[2]) / cell), 0), dims[2] - 1)
        c = (iz * dims[1] + iy) * dims[0] + ix
        cid[i] = c
        counts[c + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    order = np.empty(n, np.int64)
    fill = counts[:-1].copy()
    for i in range(n):
        c = cid[i]
        order[fill[c]] = i
        fill[c] += 1
    return cid, counts, order


@numba.njit(cache=True, inline="always")
def _cell_of(c, dims):
    """(ix, iy, iz) of cell c."""
    return c % dims[0], (c // dims[0]) % dims[1], c // (dims[0] * dims[1])


@numba.njit(cache=True)
def _scan_row(i, x, radius, skin, dims, cid, cstart, order, rows, pos, slots):
    """Partners j > i of particle i within its cut-off, in the 27 cells around it,
    written from ``rows[pos]``; returns their count. Every candidate is written where
    the next partner goes (slot ``min(m, slots - 1)``) and counted if it is one: no
    branch to miss. The row is complete when the count is below ``slots``."""
    ix, iy, iz = _cell_of(cid[i], dims)
    xi = x[i, 0]
    yi = x[i, 1]
    zi = x[i, 2]
    ri = radius[i]
    iu = np.uint64(i)
    last = slots - 1
    m = 0
    jx0 = max(ix - 1, 0)
    jx1 = min(ix + 1, dims[0] - 1)
    for jz in range(max(iz - 1, 0), min(iz + 2, dims[2])):
        for jy in range(max(iy - 1, 0), min(iy + 2, dims[1])):
            # the three cells along x are consecutive: their particles too
            row = (jz * dims[1] + jy) * dims[0]
            for q in range(cstart[row + jx0], cstart[row + jx1 + 1]):
                j = order[q]
                dx = xi - x[j, 0]
                dy = yi - x[j, 1]
                dz = zi - x[j, 2]
                rc = ri + radius[j] + skin
                rows[pos + min(m, last)] = j
                m += (j > iu) & (dx * dx + dy * dy + dz * dz < rc * rc)
    return m


@numba.njit(cache=True)
def _scan_cell_sorted(c, x, radius, skin, dims, cstart, rows, slots, counts):
    """The rows of the particles of cell c, for particles sorted by cell
    (``order[q] == q``): every particle of a cell before c, and of c before i, has
    j < i, so only the half of the 27 cells from c on are scanned, from i + 1 on,
    and a candidate is its own place in the order (no look-up). The rows come out
    as the full scan gives them (the same pairs in the same order). Each candidate is
    written without a branch, as in _scan_row, and the cell's coordinates (three
    integer divisions) are found once per cell, not per particle. The list build of
    the benchmark bed, against the build of one branching scan per particle, in turns:
    x1.38 on 1 thread, x1.32 on 2, the same list (benchmarks/HISTORY.md, "Engine
    throughput")."""
    ix, iy, iz = _cell_of(c, dims)
    jx0 = max(ix - 1, 0)
    jx1 = min(ix + 1, dims[0] - 1)
    last = slots - 1
    for i in range(cstart[c], cstart[c + 1]):
        xi = x[i, 0]
        yi = x[i, 1]
        zi = x[i, 2]
        ri = radius[i]
        pos = i * np.uint64(slots)
        m = 0
        for jz in range(iz, min(iz + 2, dims[2])):
            for jy in range(iy if jz == iz else max(iy - 1, 0), min(iy + 2, dims[1])):
                row = (jz * dims[1] + jy) * dims[0]
                q0 = cstart[row + jx0]
                if jz == iz and jy == iy:
                    q0 = i + U1
                for j in range(q0, cstart[row + jx1 + 1]):
                    dx = xi - x[j, 0]
                    dy = yi - x[j, 1]
                    dz = zi - x[j, 2]
                    rc = ri + radius[j] + skin  # as _scan_row sums it: the same list
                    rows[pos + np.uint64(min(m, last))] = j
                    m += dx * dx + dy * dy + dz * dz < rc * rc
        counts[i] = m


@numba.njit(cache=True, parallel=True)
def _scan(x, radius, skin, cid, cstart, order, dims, rows, slots, counts, in_order):
    """The half list row of every particle i: its partners' count in ``counts[i]``,
    the first ``slots - 1`` of them (all when the count is below ``slots``) in
    ``rows[i * slots:]``."""
    n = x.shape[0]
    if in_order:
        for c in prange(cstart.shape[0] - 1):
            _scan_cell_sorted(c, x, radius, skin, dims, cstart, rows, slots, counts)
        return
    for i in prange(n):
        counts[i] = _scan_row(i, x, radius, skin, dims, cid, cstart, order, rows,
                              i * slots, slots)


@numba.njit(cache=True, parallel=True)
def _compact(rows, slots, counts, start, nbr):
    """Row i of ``rows`` (``slots`` wide, ``counts[i]`` used) to ``nbr[start[i]:]``."""
    for i in prange(counts.shape[0]):
        for m in range(counts[i]):
            nbr[start[i] + m] = rows[i * slots + m]


@numba.njit(cache=True)
def _bounds(x, radius):
    """Lowest and highest coordinate along each axis, and the largest radius, in one
    pass (numpy's reductions along the first axis of an (N, 3) array took ~1 ms for
    17 000 particles)."""
    lo = x[0].copy()
    hi = x[0].copy()
    rmax = radius[0]
    for i in range(1, x.shape[0]):
        for d in range(3):
            lo[d] = min(lo[d], x[i, d])
            hi[d] = max(hi[d], x[i, d])
        rmax = max(rmax, radius[i])
    return lo, hi, rmax


def _grid(x: np.ndarray, radius: np.ndarray, skin: float):
    lo, hi, rmax = _bounds(x, radius)
    lo -= 1e-12
    hi += 1e-12
    cell = 2.0 * float(rmax) + skin
    dims = np.maximum(((hi - lo) / cell).astype(np.int64), 1)
    # cap the cell count: far-flung particles (e.g. a pour) must not explode memory
    while int(np.prod(dims)) > 8 * max(len(x), 1) + 1000:
        cell *= 1.5
        dims = np.maximum(((hi - lo) / cell).astype(np.int64), 1)
    return lo, cell, dims


def build_half_list(x: np.ndarray, radius: np.ndarray, skin: float,
                    max_neighbours: int = 64) -> tuple[np.ndarray, np.ndarray]:
    """Half neighbour list (start (N+1,), partners (K,)) of particles at ``x``.

    Raises :class:`NeighbourBufferFullError` if some particle has more than
    ``max_neighbours`` partners within its cut-off, which only happens when the
    packing has collapsed (overlaps far beyond any physical contact).
    """
    n = len(x)
    start = np.zeros(n + 1, np.int64)
    if n == 0:
        return start, np.zeros(0, np.int64)
    lo, cell, dims = _grid(x, radius, skin)
    cid, cstart, order = _bin(x, lo, cell, dims)
    # the engine sorts the particles by cell before it builds a list: then half the
    # cells need scanning (_scan_cell_sorted)
    in_order = bool(np.array_equal(order, np.arange(n)))
    # unsigned, so that numba indexes through them without a negative-index fix-up
    cstart, order = cstart.view(np.uint64), order.view(np.uint64)
    # one scan into rows of ROW_SLOTS slots, packed afterwards; a second scan into
    # wider rows only when some row is longer (counting first, then filling, cost two)
    counts = np.empty(n, np.int64)
    slots = ROW_SLOTS
    while True:
        rows = np.empty(n * slots, np.uint64)
        _scan(x, radius, skin, cid, cstart, order, dims, rows, slots, counts, in_order)
        worst = int(counts.max())
        if worst > max_neighbours:
            i = int(counts.argmax())
            raise NeighbourBufferFullError(
                f"particle {i} has {worst} neighbours within its cut-off (limit "
                f"{max_neighbours}): the packing has collapsed; reduce the time step or "
                "the plate speed")
        if worst < slots:
            break
        slots = worst + 1
    np.cumsum(counts, out=start[1:])
    nbr = np.empty(int(start[-1]), np.int64)
    _compact(rows, slots, counts, start, nbr)
    return start, nbr


@numba.njit(cache=True, parallel=True)
def _pair_rows(start, rows):
    for i in prange(start.shape[0] - 1):
        for k in range(start[i], start[i + 1]):
            rows[k] = i


def pair_rows(start: np.ndarray) -> np.ndarray:
    """Each listed pair's i (uint64): ``np.repeat(arange(n), diff(start))``, compiled
    (numpy's took 0.3 ms for the 54 000 pairs of 17 000 particles)."""
    rows = np.empty(int(start[-1]), np.uint64)
    _pair_rows(start, rows)
    return rows


@numba.njit(cache=True)
def _touching(x, radius, start, nbr, i_out, j_out, d_out):
    m = 0
    for i in range(start.shape[0] - 1):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            # written whether it touches or not, kept if it does: no branch to miss
            i_out[m] = i
            j_out[m] = j
            d_out[m] = d
            m += d < radius[i] + radius[j]
    return m


def touching_pairs(x: np.ndarray, radius: np.ndarray, start: np.ndarray,
                   nbr: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The listed pairs that touch: (i, j, centre distance), in list order (compiled:
    numpy's version took 4-6 ms for the 54 000 pairs of 17 000 particles, and the
    press asks twice at every record)."""
    k = len(nbr)
    i_out, j_out, d_out = np.empty(k, np.int64), np.empty(k, np.int64), np.empty(k)
    m = _touching(x, radius, start, nbr, i_out, j_out, d_out)
    return i_out[:m].copy(), j_out[:m].copy(), d_out[:m].copy()


@numba.njit(cache=True, parallel=True)
def _take_rows(src, order, dst):
    """dst[i] = src[order[i]] for 2-D arrays (rows of any width)."""
    for i in prange(order.shape[0]):
        for d in range(src.shape[1]):
            dst[i, d] = src[order[i], d]


def take_rows(a: np.ndarray, order: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``a[order]`` along the first axis, a new C-contiguous array or ``out`` (numpy's
    fancy indexing of the engine's nine per-particle arrays took ~2 ms for 17 000)."""
    src = np.ascontiguousarray(a).reshape(len(a), -1)
    shape = (len(order),) + a.shape[1:]
    if out is None:
        out = np.empty(shape, a.dtype)
    elif out.shape != shape or out.dtype != a.dtype or not out.flags.c_contiguous:
        raise ValueError(f"take_rows: out must be a C-contiguous {a.dtype} array of shape "
                         f"{shape}")
    _take_rows(src, np.ascontiguousarray(order, dtype=np.int64), out.reshape(len(order), -1))
    return out


def cell_order(x: np.ndarray, radius: np.ndarray, skin: float) -> np.ndarray:
    """A permutation that sorts particles by cell, for memory locality."""
    if len(x) == 0:
        return np.zeros(0, np.int64)
    lo, cell, dims = _grid(x, radius, skin)
    _, _, order = _bin(x, lo, cell, dims)
    return order


@numba.njit(cache=True, parallel=True)
def _transfer(old_start, old_nbr, old_shear, new_start, new_nbr, new_shear, old_of_new,
              swapped):
    n = new_start.shape[0] - 1
    for i in prange(n):
        oi = old_of_new[i]
        for k in range(new_start[i], new_start[i + 1]):
            new_shear[k, 0] = 0.0
            new_shear[k, 1] = 0.0
            new_shear[k, 2] = 0.0
            oj = old_of_new[new_nbr[k]]
            if oi < 0 or oj < 0:
                continue
            a, b, sign = oi, oj, 1.0
            if b < a:
                a, b, sign = oj, oi, swapped
            for q in range(old_start[a], old_start[a + 1]):
                if old_nbr[q] == b:
                    new_shear[k, 0] = sign * old_shear[q, 0]
                    new_shear[k, 1] = sign * old_shear[q, 1]
                    new_shear[k, 2] = sign * old_shear[q, 2]
                    break


def transfer_history(old_start: np.ndarray, old_nbr: np.ndarray, old_shear: np.ndarray,
                     new_start: np.ndarray, new_nbr: np.ndarray,
                     old_of_new: np.ndarray, odd: bool = True) -> np.ndarray:
    """Contact histories of a new list, carried over from the old one.

    ``old_of_new[i]`` is the old index of new particle i (-1 for a new particle).
    ``odd``: the history of (j, i) is minus that of (i, j) (the tangential one, of
    v_i - v_j); else the same (the rolling one, of (w_i - w_j) x n).
    """
    new_shear = np.empty((len(new_nbr), 3))
    _transfer(old_start, old_nbr, old_shear, new_start, new_nbr, new_shear,
              np.ascontiguousarray(old_of_new, dtype=np.int64), -1.0 if odd else 1.0)
    return new_shear
