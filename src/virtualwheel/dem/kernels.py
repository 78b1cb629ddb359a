"""Compiled kernels of the particle engine. Private: call them through engine.py.

Array conventions (SI): positions, velocities, angular velocities (N, 3) in m,
m/s, rad/s; radii (N,) m; masses (N,) kg. The neighbour list is a half list in
compressed rows: the partners j > i of particle i are ``nbr_j[nbr_start[i]:
nbr_start[i+1]]`` and ``nbr_i`` repeats each i for its pairs (all three uint64);
``shear`` (K, 3) holds each listed pair's tangential history and ``roll`` (K, 3) its
rolling history (zero where the pair does not touch), ``touched`` (K,) uint8 whether
it touched. Walls (index: 0 floor z = 0, 1 plate z = h, 2/3 x = 0 / x = Lx, 4/5 y = 0 /
y = Ly) keep histories per particle in ``wall_shear`` and ``wall_roll`` (N, 6, 3).
Without rolling resistance ``roll`` and ``wall_roll`` are None: numba then compiles
the kernels without its code (it prunes a branch on an argument that is None), so
that the engine without it runs as fast as before it was added (measured with the
rolling code behind a flag read at run time: x0.95-0.96 on an n_edge 15 bed, against
0.99 compiled out; benchmarks/RESULTS.md).

Indices read from arrays (the list, the block's pair records, the wall candidates,
the deferred reactions' targets) and loop counters that start at a value read from
an array are unsigned (uint64): numba then skips the fix-up of negative indices that
it otherwise emits at every access through a signed index it cannot prove
non-negative (measured side by side: x1.14 on the whole engine for the pair loops,
x1.07 more for the integrator's). Mixing them with signed integers would make numba
compute in floating point, so the constants they meet are unsigned too (U1 ...).

The kernels take the (N, 3) arrays but index flat views of them (``flat``),
component d of row i at 3 i + d: through a 2-D index numba multiplies i by the row
length it reads from memory, at every access (an ``imul`` and often a reload of
the spilled length; measured side by side: x1.05 on the pair loop).

Every parallel loop runs over a fixed list of chunks of particles (contiguous
index ranges; the engine sorts particles by cell, so most pairs fall inside one
chunk). A chunk writes the forces of its own particles; reactions on particles of
later chunks are deferred and added afterwards in chunk order. The result is the
same from run to run for a given chunk count (= thread count). One kernel serves
serial (one chunk) and parallel runs; with one chunk the per-step kernels call the
chunk's work directly instead of through a parallel loop, whose launch costs
~1.4 us even on one thread (2.7 us on two; benchmarks/HISTORY.md): two or more a
step, which is ~0.2 % of a step of the benchmark bed but ~5-10 % of one of a
bed of a few hundred particles (the tests', a small study's). Measured side by
side (bitwise the same): a 488-particle bed x1.03 on 1 thread (medians of 20 and
30 rounds), the benchmark bed x1.03 on 1 and x1.05 on 2 (16 rounds, the rounds on
2 threads ranging 0.73-1.29: no more than "not slower"). A chunk's work is a called
function, not inlined: inlined into the parallel loop, the kick-drift's made the
benchmark bed x0.96-0.97 on 2 threads (20 rounds; a null test then gave 1.01).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from .contact_force import FASTMATH, hertz_mindlin, rolling_resistance

# indices into the parameter vector ``prm``
P_DT = 0
P_ESTAR = 1
P_GSTAR = 2
P_ALPHA = 3
P_MU = 4
P_ESTAR_W = 5
P_GSTAR_W = 6
P_MU_W = 7
P_GZ = 8
P_LX = 9
P_LY = 10
P_PLATE_Z = 11
P_PLATE_V = 12
P_PLATE_ON = 13
P_SIDES_ON = 14
P_HALF_SKIN = 15
P_PULL = 16  # 4 pi gamma: a pair's DMT pull-off over its R* (N/m); 0 without cohesion.
# Checkpoints saved while this slot held the box's ceiling (a slot since freed) may
# carry it here: the engine sets it from its own law after a restore
P_QUENCH = 17  # 0: none, 1: FIRE relaxation (velocity mixing and quenching)
P_FIRE_ALPHA = 18  # FIRE mixing parameter, evolves during the run
P_FIRE_POSITIVE = 19  # FIRE: steps since the power was last negative
P_FIRE_DT_MIN = 20  # FIRE: the time step stays within [P_FIRE_DT_MIN, P_FIRE_DT_MAX];
P_FIRE_DT_MAX = 21  # P_DT is FIRE's current one while it runs
P_PLATE_REF = 22  # the plate's height when the walls' candidates were chosen
P_PLATE_SLACK = 23  # how far the plate may move from there before the list is rebuilt
P_MU_ROLL = 24  # the rolling friction mu_r of every contact; 0: no rolling resistance.
P_SLIDE_ELASTIC = 25  # 1: LIGGGHTS' sliding rule (the spring alone held), 0: LAMMPS'.
# Checkpoints saved before these slots were added have 24: the engine sets them from
# its law
N_PARAMS = 26

# FIRE (Bitzek et al., PRL 97 (2006) 170201), their parameters
FIRE_ALPHA_START = 0.1
FIRE_F_ALPHA = 0.99
FIRE_N_MIN = 5
FIRE_F_INC = 1.1
FIRE_F_DEC = 0.5

N_WALLS = 6

BLOCK = 64
"""Touching pairs per block of the force loop: the block (25 fields, 14 kB) leaves
most of the first-level cache (48 kB here) to the particles' values. Measured side
by side, with the arrays on huge pages: 64 against 256 x1.13, 1.05, 1.10 on 1
thread and x1.02, 0.95, 1.06 on 2 (results bitwise the same); 32 like 64 (x1.02 /
x0.99), 128 against 64 x1.00 / x0.89; 512 1.8x slower (benchmarks/HISTORY.md,
"Engine throughput")."""
# fields of a block: the law's inputs, then its results; beside it (``blk_k``) each
# pair's list index k (written by the touch test), its i and its j (by the gather,
# so that the sums read neither the list nor the radii again)
(B_DX, B_DY, B_DZ, B_RI, B_RJ, B_MI, B_MJ, B_VX, B_VY, B_VZ, B_WX, B_WY, B_WZ,
 B_SX, B_SY, B_SZ, B_FX, B_FY, B_FZ, B_CX, B_CY, B_CZ, B_NSX, B_NSY, B_NSZ) = range(25)
# with rolling resistance, besides: i's angular velocity less j's and the rolling
# history in, the rolling torque on i and the new history out
(B_OX, B_OY, B_OZ, B_RX, B_RY, B_RZ, B_MX, B_MY, B_MZ, B_NRX, B_NRY, B_NRZ) = range(25, 37)
BLOCK_FIELDS = 37
STRIDE = BLOCK + 8
"""Distance between a block's fields (values): BLOCK padded by one cache line, so
that the same pair's fields do not lie a multiple of 4 KiB apart (a load then
waits, falsely, for a store to another field whose address has the same low 12
bits: "4K aliasing")."""
# fields of a block of wall contacts (the same array): the law's inputs (overlap,
# the velocity of the contact point, the history, the particle's radius and mass),
# then its results
(W_DELTA, W_VX, W_VY, W_VZ, W_SX, W_SY, W_SZ, W_R, W_M, W_FX, W_FY, W_FZ, W_CX, W_CY, W_CZ,
 W_NSX, W_NSY, W_NSZ) = range(18)
# with rolling resistance, as the pairs' (a wall does not turn)
(W_OX, W_OY, W_OZ, W_RX, W_RY, W_RZ, W_MX, W_MY, W_MZ, W_NRX, W_NRY, W_NRZ) = range(18, 30)
# unsigned constants for unsigned indices (see the module docstring)
U0 = np.uint64(0)
U1 = np.uint64(1)
U2 = np.uint64(2)
U3 = np.uint64(3)
U18 = np.uint64(3 * N_WALLS)
U_BLOCK = np.uint64(BLOCK)

# status codes returned by run_steps
DONE = 0
NEED_REBUILD = 1
NON_FINITE = 2

# indices into the statistics vector returned by run_steps
S_STEPS = 0
S_PLATE_FZ = 1  # summed over steps: vertical force of the particles on the plate (N)
S_FLOOR_FZ = 2  # summed over steps: vertical force of the particles on the floor (N)
S_SIDES_FZ = 3  # summed over steps: vertical force of the particles on the side walls
S_BAD = 4  # index of the offending particle for NON_FINITE
S_TIME = 5  # simulated time of the steps (s): FIRE changes the time step
N_STATS = 6


@numba.njit(cache=True, inline="always")
def flat(a):
    """A flat view of a C-contiguous array (see the module docstring)."""
    return a.reshape(a.size)


@numba.njit(cache=True, inline="always")
def _wall_frame(wl, lx, ly, hz):
    """Wall wl as (axis, sign, offset): a point p lies sign p[axis] + offset from it,
    and its inward normal is sign e_axis."""
    if wl == 0:
        return 2, 1.0, 0.0
    if wl == 1:
        return 2, -1.0, hz
    if wl == 2:
        return 0, 1.0, 0.0
    if wl == 3:
        return 0, -1.0, lx
    if wl == 4:
        return 1, 1.0, 0.0
    return 1, -1.0, ly


@numba.njit(cache=True, inline="always", fastmath=FASTMATH)
def _store_results(b, q, f0, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz):
    """The law's results for contact q into block b, from field f0 on: the force,
    n x F_t, the new history (the order of B_FX ... B_NSZ and of W_FX ... W_NSZ)."""
    b[f0 * STRIDE + q] = fx
    b[(f0 + 1) * STRIDE + q] = fy
    b[(f0 + 2) * STRIDE + q] = fz
    b[(f0 + 3) * STRIDE + q] = ny * ftz - nz * fty
    b[(f0 + 4) * STRIDE + q] = nz * ftx - nx * ftz
    b[(f0 + 5) * STRIDE + q] = nx * fty - ny * ftx
    b[(f0 + 6) * STRIDE + q] = sx
    b[(f0 + 7) * STRIDE + q] = sy
    b[(f0 + 8) * STRIDE + q] = sz


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _pair_law(b, q, e_star, g_star, alpha, mu, dt, pull, elastic):
    """The contact law on pair q of block ``b`` (inputs B_DX ... B_SZ) under the
    sliding rule ``elastic``; returns its normal, R* and the law's results
    (contact_force.hertz_mindlin)."""
    dx = b[B_DX * STRIDE + q]
    dy = b[B_DY * STRIDE + q]
    dz = b[B_DZ * STRIDE + q]
    ri = b[B_RI * STRIDE + q]
    rj = b[B_RJ * STRIDE + q]
    rsum = ri + rj
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    mi = b[B_MI * STRIDE + q]
    mj = b[B_MJ * STRIDE + q]
    msum = mi + mj
    inv_r = 1.0 / r
    # one division for 1/(Ri + Rj) and 1/(mi + mj), independent of r's square root
    inv = 1.0 / (rsum * msum)
    nx = dx * inv_r
    ny = dy * inv_r
    nz = dz * inv_r
    delta = rsum - r
    # contact-point velocity of i relative to j: v_i - v_j - (R_i w_i + R_j w_j) x n
    wx = b[B_WX * STRIDE + q]
    wy = b[B_WY * STRIDE + q]
    wz = b[B_WZ * STRIDE + q]
    vrx = b[B_VX * STRIDE + q] - (wy * nz - wz * ny)
    vry = b[B_VY * STRIDE + q] - (wz * nx - wx * nz)
    vrz = b[B_VZ * STRIDE + q] - (wx * ny - wy * nx)
    r_eff = ri * rj * (msum * inv)
    m_eff = mi * mj * (rsum * inv)
    return (nx, ny, nz, r_eff) + hertz_mindlin(
        delta, nx, ny, nz, vrx, vry, vrz,
        b[B_SX * STRIDE + q], b[B_SY * STRIDE + q], b[B_SZ * STRIDE + q],
        r_eff, m_eff, e_star, g_star, alpha, mu, dt, pull * r_eff, elastic)


@numba.njit(cache=True, inline="always", fastmath=FASTMATH)
def _store_rolling(b, q, f0, mx, my, mz, rx, ry, rz):
    """The rolling torque and new history of contact q into block b from field f0
    (B_MX ... B_NRZ, W_MX ... W_NRZ)."""
    b[f0 * STRIDE + q] = mx
    b[(f0 + 1) * STRIDE + q] = my
    b[(f0 + 2) * STRIDE + q] = mz
    b[(f0 + 3) * STRIDE + q] = rx
    b[(f0 + 4) * STRIDE + q] = ry
    b[(f0 + 5) * STRIDE + q] = rz


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _law_block(b, nt, e_star, g_star, alpha, mu, dt, pull):
    """The contact law on the ``nt`` pairs of one block ``b``: field f of pair q at
    ``b[f * STRIDE + q]``, inputs B_DX ... B_SZ, results B_FX ... B_NSZ. The loop reads
    and writes one array at fixed distances, so the compiler vectorises it (4 pairs
    per instruction with AVX2)."""
    for q in range(nt):
        nx, ny, nz, r_eff, fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
            _pair_law(b, q, e_star, g_star, alpha, mu, dt, pull, False)
        # n x F_t: the torque on i is -R_i n x F_t, on j -R_j n x F_t
        _store_results(b, q, B_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _law_elastic_block(b, nt, e_star, g_star, alpha, mu, dt, pull):
    """_law_block under LIGGGHTS' sliding rule (a loop of its own: the rule is a
    constant in each, so that the default's stays as it was)."""
    for q in range(nt):
        nx, ny, nz, r_eff, fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
            _pair_law(b, q, e_star, g_star, alpha, mu, dt, pull, True)
        _store_results(b, q, B_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _law_rolling_block(b, nt, e_star, g_star, alpha, mu, dt, pull, mu_r, elastic):
    """_law_block with rolling resistance: inputs B_OX ... B_RZ too, results B_MX ...
    B_NRZ too. A loop of its own, so that the law without it stays as it was."""
    for q in range(nt):
        nx, ny, nz, r_eff, fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
            _pair_law(b, q, e_star, g_star, alpha, mu, dt, pull, elastic)
        _store_results(b, q, B_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)
        mx, my, mz, rx, ry, rz = rolling_resistance(
            nx, ny, nz, b[B_OX * STRIDE + q], b[B_OY * STRIDE + q], b[B_OZ * STRIDE + q],
            b[B_RX * STRIDE + q], b[B_RY * STRIDE + q], b[B_RZ * STRIDE + q],
            r_eff, kt, eta_t, mu_r, f_bound, dt, elastic)
        _store_rolling(b, q, B_MX, mx, my, mz, rx, ry, rz)


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _chunk_forces(c, x, v, w, radius, mass, nbr_start, nbr_i, nbr_j, shear, roll, touched,
                  wall_shear, wall_roll, near, near_start, chunks, defer_j, defer_f, blk_k,
                  blk, wall_force, force, torque, prm):
    """The forces of chunk c (see compute_forces); returns its count of deferred
    reactions."""
    x, v, w, shear = flat(x), flat(v), flat(w), flat(shear)
    force, torque = flat(force), flat(torque)
    dt = prm[P_DT]
    e_star = prm[P_ESTAR]
    g_star = prm[P_GSTAR]
    alpha = prm[P_ALPHA]
    mu = prm[P_MU]
    pull = prm[P_PULL]
    mu_r = prm[P_MU_ROLL]
    elastic = prm[P_SLIDE_ELASTIC] != 0.0
    b = blk[c]
    bk = blk_k[c]
    lo = chunks[c]
    hi = chunks[c + 1]
    hi_u = np.uint64(hi)
    nd = U0
    for k in range(N_WALLS):
        for d in range(3):
            wall_force[c, k, d] = 0.0
    for i in range(U3 * np.uint64(lo), U3 * hi_u):
        force[i] = 0.0
        torque[i] = 0.0
    k = np.uint64(nbr_start[lo])
    ke = np.uint64(nbr_start[hi])
    while k < ke:
        # (1) the list indices of the next touching pairs (at most BLOCK) of the
        # chunk's listed pairs, found without a branch on contact (a mispredicted
        # branch per pair stalls the pipeline: measured 3x slower). Only k is kept:
        # storing the distance vector and the radii too, for every listed pair,
        # cost more than finding them again for the touching ones (measured x1.03-
        # 1.08 on the force loop)
        nt = U0
        while k < ke and nt < U_BLOCK:
            i = nbr_i[k]
            j = nbr_j[k]
            i3 = U3 * i
            j3 = U3 * j
            dx = x[i3] - x[j3]
            dy = x[i3 + U1] - x[j3 + U1]
            dz = x[i3 + U2] - x[j3 + U2]
            rsum = radius[i] + radius[j]
            touch = dx * dx + dy * dy + dz * dz < rsum * rsum
            bk[nt] = k
            nt += np.uint64(touch)
            # a pair that stops touching loses its history (a branch almost never
            # taken costs nothing)
            if touched[k] > touch:
                k3 = U3 * k
                shear[k3] = 0.0
                shear[k3 + U1] = 0.0
                shear[k3 + U2] = 0.0
                if roll is not None:
                    _clear_rolling(roll, k)
            touched[k] = touch
            k += U1
        # (2) what the law needs, contiguous; each pair's i and j beside it for (4)
        for q in range(nt):
            kk = bk[q]
            i = nbr_i[kk]
            j = nbr_j[kk]
            bk[STRIDE + q] = i
            bk[2 * STRIDE + q] = j
            i3 = U3 * i
            j3 = U3 * j
            k3 = U3 * kk
            ri = radius[i]
            rj = radius[j]
            b[B_DX * STRIDE + q] = x[i3] - x[j3]
            b[B_DY * STRIDE + q] = x[i3 + U1] - x[j3 + U1]
            b[B_DZ * STRIDE + q] = x[i3 + U2] - x[j3 + U2]
            b[B_RI * STRIDE + q] = ri
            b[B_RJ * STRIDE + q] = rj
            b[B_MI * STRIDE + q] = mass[i]
            b[B_MJ * STRIDE + q] = mass[j]
            b[B_VX * STRIDE + q] = v[i3] - v[j3]
            b[B_VY * STRIDE + q] = v[i3 + U1] - v[j3 + U1]
            b[B_VZ * STRIDE + q] = v[i3 + U2] - v[j3 + U2]
            b[B_WX * STRIDE + q] = ri * w[i3] + rj * w[j3]
            b[B_WY * STRIDE + q] = ri * w[i3 + U1] + rj * w[j3 + U1]
            b[B_WZ * STRIDE + q] = ri * w[i3 + U2] + rj * w[j3 + U2]
            b[B_SX * STRIDE + q] = shear[k3]
            b[B_SY * STRIDE + q] = shear[k3 + U1]
            b[B_SZ * STRIDE + q] = shear[k3 + U2]
        # (3) the law
        if roll is not None:
            _gather_rolling(b, bk, nt, w, roll)
            _law_rolling_block(b, nt, e_star, g_star, alpha, mu, dt, pull, mu_r, elastic)
        elif elastic:
            _law_elastic_block(b, nt, e_star, g_star, alpha, mu, dt, pull)
        else:
            _law_block(b, nt, e_star, g_star, alpha, mu, dt, pull)
        # (4) the forces on i, the reactions on j (deferred beyond the chunk)
        for q in range(nt):
            kk = bk[q]
            i = bk[STRIDE + q]
            j = bk[2 * STRIDE + q]
            i3 = U3 * i
            j3 = U3 * j
            k3 = U3 * kk
            ri = b[B_RI * STRIDE + q]
            rj = b[B_RJ * STRIDE + q]
            shear[k3] = b[B_NSX * STRIDE + q]
            shear[k3 + U1] = b[B_NSY * STRIDE + q]
            shear[k3 + U2] = b[B_NSZ * STRIDE + q]
            fx = b[B_FX * STRIDE + q]
            fy = b[B_FY * STRIDE + q]
            fz = b[B_FZ * STRIDE + q]
            cx = b[B_CX * STRIDE + q]
            cy = b[B_CY * STRIDE + q]
            cz = b[B_CZ * STRIDE + q]
            force[i3] += fx
            force[i3 + U1] += fy
            force[i3 + U2] += fz
            torque[i3] -= ri * cx
            torque[i3 + U1] -= ri * cy
            torque[i3 + U2] -= ri * cz
            if j < hi_u:
                force[j3] -= fx
                force[j3 + U1] -= fy
                force[j3 + U2] -= fz
                torque[j3] -= rj * cx
                torque[j3 + U1] -= rj * cy
                torque[j3 + U2] -= rj * cz
            else:
                defer_j[c, nd] = j
                defer_f[c, nd, 0] = -fx
                defer_f[c, nd, 1] = -fy
                defer_f[c, nd, 2] = -fz
                defer_f[c, nd, 3] = -rj * cx
                defer_f[c, nd, 4] = -rj * cy
                defer_f[c, nd, 5] = -rj * cz
                nd += U1
        if roll is not None:
            nd = _scatter_rolling(c, b, bk, nt, hi_u, roll, torque, defer_j, defer_f, nd)
    _chunk_walls(c, x, v, w, radius, mass, wall_shear, wall_roll, near, near_start, b, bk,
                 wall_force, force, torque, prm)
    return nd


@numba.njit(cache=True)
def _clear_rolling(roll, k):
    roll[k, 0] = 0.0
    roll[k, 1] = 0.0
    roll[k, 2] = 0.0


@numba.njit(cache=True)
def _gather_rolling(b, bk, nt, w, roll):
    """The rolling law's inputs of a block's pairs (their k, i, j in ``bk``): i's
    angular velocity less j's (``w`` a flat view), the rolling history."""
    roll = flat(roll)
    for q in range(nt):
        i3 = U3 * bk[STRIDE + q]
        j3 = U3 * bk[2 * STRIDE + q]
        k3 = U3 * bk[q]
        b[B_OX * STRIDE + q] = w[i3] - w[j3]
        b[B_OY * STRIDE + q] = w[i3 + U1] - w[j3 + U1]
        b[B_OZ * STRIDE + q] = w[i3 + U2] - w[j3 + U2]
        b[B_RX * STRIDE + q] = roll[k3]
        b[B_RY * STRIDE + q] = roll[k3 + U1]
        b[B_RZ * STRIDE + q] = roll[k3 + U2]


@numba.njit(cache=True)
def _scatter_rolling(c, b, bk, nt, hi_u, roll, torque, defer_j, defer_f, nd):
    """The rolling torques of a block's pairs added (M on i, -M on j: deferred, as a
    reaction with no force, beyond the chunk) and their histories kept; returns the
    count of deferred reactions (``torque`` a flat view)."""
    roll = flat(roll)
    for q in range(nt):
        i3 = U3 * bk[STRIDE + q]
        j = bk[2 * STRIDE + q]
        j3 = U3 * j
        k3 = U3 * bk[q]
        roll[k3] = b[B_NRX * STRIDE + q]
        roll[k3 + U1] = b[B_NRY * STRIDE + q]
        roll[k3 + U2] = b[B_NRZ * STRIDE + q]
        mx = b[B_MX * STRIDE + q]
        my = b[B_MY * STRIDE + q]
        mz = b[B_MZ * STRIDE + q]
        torque[i3] += mx
        torque[i3 + U1] += my
        torque[i3 + U2] += mz
        if j < hi_u:
            torque[j3] -= mx
            torque[j3 + U1] -= my
            torque[j3 + U2] -= mz
        else:
            defer_j[c, nd] = j
            defer_f[c, nd, 0] = 0.0
            defer_f[c, nd, 1] = 0.0
            defer_f[c, nd, 2] = 0.0
            defer_f[c, nd, 3] = -mx
            defer_f[c, nd, 4] = -my
            defer_f[c, nd, 5] = -mz
            nd += U1
    return nd


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _wall_law_block(b, nt, nx, ny, nz, e_star, g_star, alpha, mu, dt, mu_r, elastic):
    """The contact law on the ``nt`` contacts with one wall (inward normal n) of
    block ``b``: fields W_DELTA ... W_M in, W_FX ... W_NSZ out; vectorised as
    _law_block is. A wall is a body of infinite radius and mass: R* and m* are the
    particle's. With rolling resistance (``mu_r`` > 0) a loop of its own, as the
    pairs', W_OX ... W_RZ in and W_MX ... W_NRZ out too; under LIGGGHTS' sliding rule
    (``elastic``) another, as the pairs'."""
    if mu_r > 0.0:
        for q in range(nt):
            fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
                _wall_law(b, q, nx, ny, nz, e_star, g_star, alpha, mu, dt, elastic)
            _store_results(b, q, W_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)
            mx, my, mz, rx, ry, rz = rolling_resistance(
                nx, ny, nz, b[W_OX * STRIDE + q], b[W_OY * STRIDE + q], b[W_OZ * STRIDE + q],
                b[W_RX * STRIDE + q], b[W_RY * STRIDE + q], b[W_RZ * STRIDE + q],
                b[W_R * STRIDE + q], kt, eta_t, mu_r, f_bound, dt, elastic)
            _store_rolling(b, q, W_MX, mx, my, mz, rx, ry, rz)
        return
    if elastic:
        for q in range(nt):
            fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
                _wall_law(b, q, nx, ny, nz, e_star, g_star, alpha, mu, dt, True)
            _store_results(b, q, W_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)
        return
    for q in range(nt):
        fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound = \
            _wall_law(b, q, nx, ny, nz, e_star, g_star, alpha, mu, dt, False)
        # n x F_t: the torque on the particle is -R n x F_t
        _store_results(b, q, W_FX, nx, ny, nz, fx, fy, fz, ftx, fty, ftz, sx, sy, sz)


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def _wall_law(b, q, nx, ny, nz, e_star, g_star, alpha, mu, dt, elastic):
    """The contact law on wall contact q of block ``b`` under the sliding rule
    ``elastic`` (no cohesion: a mould is released)."""
    return hertz_mindlin(
        b[W_DELTA * STRIDE + q], nx, ny, nz,
        b[W_VX * STRIDE + q], b[W_VY * STRIDE + q], b[W_VZ * STRIDE + q],
        b[W_SX * STRIDE + q], b[W_SY * STRIDE + q], b[W_SZ * STRIDE + q],
        b[W_R * STRIDE + q], b[W_M * STRIDE + q], e_star, g_star, alpha, mu, dt, 0.0,
        elastic)


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _wall_sums(c, wl, b, bk, nt, wall_shear, wall_roll, wall_force, force, torque):
    """The results of a block of contacts with wall wl (particle ``bk[q]``) added to
    the particles and the wall, in block order."""
    wl3 = U3 * np.uint64(wl)
    for q in range(nt):
        i = bk[q]
        i3 = U3 * i
        h = U18 * i + wl3
        ri = b[W_R * STRIDE + q]
        fx = b[W_FX * STRIDE + q]
        fy = b[W_FY * STRIDE + q]
        fz = b[W_FZ * STRIDE + q]
        wall_shear[h] = b[W_NSX * STRIDE + q]
        wall_shear[h + U1] = b[W_NSY * STRIDE + q]
        wall_shear[h + U2] = b[W_NSZ * STRIDE + q]
        force[i3] += fx
        force[i3 + U1] += fy
        force[i3 + U2] += fz
        wall_force[c, wl, 0] -= fx
        wall_force[c, wl, 1] -= fy
        wall_force[c, wl, 2] -= fz
        torque[i3] -= ri * b[W_CX * STRIDE + q]
        torque[i3 + U1] -= ri * b[W_CY * STRIDE + q]
        torque[i3 + U2] -= ri * b[W_CZ * STRIDE + q]
    if wall_roll is not None:
        _wall_rolling_sums(b, bk, nt, wl3, wall_roll, torque)


@numba.njit(cache=True)
def _wall_rolling_sums(b, bk, nt, wl3, wall_roll, torque):
    """The rolling torques of a block of contacts with a wall added to the particles,
    their histories kept (``torque`` a flat view)."""
    wall_roll = flat(wall_roll)
    for q in range(nt):
        i3 = U3 * bk[q]
        h = U18 * bk[q] + wl3
        wall_roll[h] = b[W_NRX * STRIDE + q]
        wall_roll[h + U1] = b[W_NRY * STRIDE + q]
        wall_roll[h + U2] = b[W_NRZ * STRIDE + q]
        torque[i3] += b[W_MX * STRIDE + q]
        torque[i3 + U1] += b[W_MY * STRIDE + q]
        torque[i3 + U2] += b[W_MZ * STRIDE + q]


@numba.njit(cache=True)
def _gather_wall_rolling(b, nt, i3, h, keep, w, wall_roll):
    """The rolling law's inputs of a wall contact (``w`` a flat view, ``h`` the flat
    index of its history); a candidate that does not touch (``keep`` 0) loses it."""
    wall_roll = flat(wall_roll)
    rx = wall_roll[h] * keep
    ry = wall_roll[h + U1] * keep
    rz = wall_roll[h + U2] * keep
    wall_roll[h] = rx
    wall_roll[h + U1] = ry
    wall_roll[h + U2] = rz
    b[W_OX * STRIDE + nt] = w[i3]
    b[W_OY * STRIDE + nt] = w[i3 + U1]
    b[W_OZ * STRIDE + nt] = w[i3 + U2]
    b[W_RX * STRIDE + nt] = rx
    b[W_RY * STRIDE + nt] = ry
    b[W_RZ * STRIDE + nt] = rz


@numba.njit(cache=True, fastmath=FASTMATH, error_model="numpy")
def _chunk_walls(c, x, v, w, radius, mass, wall_shear, wall_roll, near, near_start, b, bk,
                 wall_force, force, torque, prm):
    """The forces between chunk c's particles and the walls. Wall wl looks only at
    its candidates ``near[near_start[c * N_WALLS + wl]:near_start[c * N_WALLS + wl +
    1]]``, the particles that can come within R + skin of it before the list is
    rebuilt (the engine chooses them); a particle cannot cross that zone in one
    step, so a history is still cleared as its contact ends. As the pairs, without a
    branch on contact: a candidate that does not touch loses its history (zero
    unless its contact has just ended) and its record is written but not counted;
    the law runs on the block (``b``, particles in ``bk``) vectorised. Particle by
    particle, with a branch per wall and the law on scalars, the benchmark bed's
    2 500 candidates take 0.14 ms a step; this way 0.05-0.08 ms (measured in turns,
    with blocks of 256; benchmarks/HISTORY.md). ``x, v, w, force, torque`` are flat
    views."""
    dt = prm[P_DT]
    alpha = prm[P_ALPHA]
    e_star_w = prm[P_ESTAR_W]
    g_star_w = prm[P_GSTAR_W]
    mu_w = prm[P_MU_W]
    mu_r = prm[P_MU_ROLL] if wall_roll is not None else 0.0
    elastic = prm[P_SLIDE_ELASTIC] != 0.0
    plate_v = prm[P_PLATE_V]
    wall_shear = flat(wall_shear)
    for wl in range(N_WALLS):
        q0 = near_start[c * N_WALLS + wl]
        q1 = near_start[c * N_WALLS + wl + 1]
        if q1 == q0:
            continue
        # the distance of x from the wall is sign x[axis] + offset; n = sign e_axis
        axis, sign, offset = _wall_frame(wl, prm[P_LX], prm[P_LY], prm[P_PLATE_Z])
        ax = np.uint64(axis)
        nx = sign if axis == 0 else 0.0
        ny = sign if axis == 1 else 0.0
        nz = sign if axis == 2 else 0.0
        wvz = plate_v if wl == 1 else 0.0
        wl3 = U3 * np.uint64(wl)
        nt = U0
        for q in range(q0, q1):
            i = near[q]
            i3 = U3 * i
            h = U18 * i + wl3
            ri = radius[i]
            delta = ri - (sign * x[i3 + ax] + offset)
            touch = delta > 0.0
            keep = 1.0 if touch else 0.0
            sx = wall_shear[h] * keep
            sy = wall_shear[h + U1] * keep
            sz = wall_shear[h + U2] * keep
            wall_shear[h] = sx
            wall_shear[h + U1] = sy
            wall_shear[h + U2] = sz
            wxi = ri * w[i3]
            wyi = ri * w[i3 + U1]
            wzi = ri * w[i3 + U2]
            bk[nt] = i
            b[W_DELTA * STRIDE + nt] = delta
            b[W_VX * STRIDE + nt] = v[i3] - (wyi * nz - wzi * ny)
            b[W_VY * STRIDE + nt] = v[i3 + U1] - (wzi * nx - wxi * nz)
            b[W_VZ * STRIDE + nt] = v[i3 + U2] - wvz - (wxi * ny - wyi * nx)
            b[W_SX * STRIDE + nt] = sx
            b[W_SY * STRIDE + nt] = sy
            b[W_SZ * STRIDE + nt] = sz
            b[W_R * STRIDE + nt] = ri
            b[W_M * STRIDE + nt] = mass[i]
            if wall_roll is not None:
                _gather_wall_rolling(b, nt, i3, h, keep, w, wall_roll)
            nt += np.uint64(touch)
            if nt == U_BLOCK:
                _wall_law_block(b, nt, nx, ny, nz, e_star_w, g_star_w, alpha, mu_w, dt, mu_r,
                                elastic)
                _wall_sums(c, wl, b, bk, nt, wall_shear, wall_roll, wall_force, force, torque)
                nt = U0
        _wall_law_block(b, nt, nx, ny, nz, e_star_w, g_star_w, alpha, mu_w, dt, mu_r,
                        elastic)
        _wall_sums(c, wl, b, bk, nt, wall_shear, wall_roll, wall_force, force, torque)


@numba.njit(cache=True, parallel=True)
def compute_forces(x, v, w, radius, mass, nbr_start, nbr_i, nbr_j, shear, roll, touched,
                   wall_shear, wall_roll, near, near_start, chunks, defer_j, defer_f, defer_n,
                   blk_k, blk, wall_force, force, torque, prm):
    """Contact forces and torques on every particle; wall forces per chunk.

    Chunk c owns particles chunks[c] <= i < chunks[c+1] and writes their forces
    directly. The reaction on a partner j beyond its range is kept in
    ``defer_j[c], defer_f[c]`` (count ``defer_n[c]``) and added afterwards, in
    chunk order. ``wall_force`` (C, 6, 3) receives the force of the particles on
    each wall, per chunk. ``touched[k]`` is 1 where listed pair k touched at the
    last force computation (or may have a history); ``nbr_i[k]`` is pair k's i.
    ``near`` (uint64) lists the particles that may come near each wall, chunk c's
    for wall w from ``near_start[c * N_WALLS + w]`` (engine.wall_candidates).

    A chunk goes through its listed pairs as one flat run, in blocks of at most
    BLOCK touching pairs: (1) find the touching pairs, (2) gather what the law
    needs into the block ``blk[c]``, (3) the law on the block, vectorised, (4) add
    the forces; then the walls of its particles. The sums are made in list order,
    so the result is the same from run to run for a given chunk count.
    """
    nchunks = chunks.shape[0] - 1
    if nchunks == 1:  # one thread: no parallel launch (module docstring)
        defer_n[0] = _chunk_forces(0, x, v, w, radius, mass, nbr_start, nbr_i, nbr_j,
                                   shear, roll, touched, wall_shear, wall_roll, near,
                                   near_start, chunks, defer_j, defer_f, blk_k, blk,
                                   wall_force, force, torque, prm)
    else:
        for c in prange(nchunks):
            defer_n[c] = _chunk_forces(c, x, v, w, radius, mass, nbr_start, nbr_i, nbr_j,
                                       shear, roll, touched, wall_shear, wall_roll, near,
                                       near_start, chunks, defer_j, defer_f, blk_k, blk,
                                       wall_force, force, torque, prm)
    force, torque = flat(force), flat(torque)
    for c in range(nchunks):
        for q in range(defer_n[c]):
            j3 = U3 * defer_j[c, q]
            force[j3] += defer_f[c, q, 0]
            force[j3 + U1] += defer_f[c, q, 1]
            force[j3 + U2] += defer_f[c, q, 2]
            torque[j3] += defer_f[c, q, 3]
            torque[j3 + U1] += defer_f[c, q, 4]
            torque[j3 + U2] += defer_f[c, q, 5]


@numba.njit(cache=True)
def has_history(shear, roll, out):
    """out[k] = 1 where pair k has a non-zero tangential or rolling history, else 0."""
    for k in range(shear.shape[0]):
        out[k] = (shear[k, 0] != 0.0) | (shear[k, 1] != 0.0) | (shear[k, 2] != 0.0) \
            | (roll[k, 0] != 0.0) | (roll[k, 1] != 0.0) | (roll[k, 2] != 0.0)


@numba.njit(cache=True)
def first_lost(x, v, w, radius, lx, ly, zmax, sides_on):
    """The first particle that has left the box (beyond a radius past a wall, or
    above ``zmax``) or has a non-finite position or velocity; -1 if none. Tested
    without branches: NaN fails every comparison, and s - s is NaN for an infinite
    s."""
    for i in range(x.shape[0]):
        r = radius[i]
        inside = (x[i, 2] >= -r) & (x[i, 2] <= zmax)
        if sides_on:
            inside &= (x[i, 0] >= -r) & (x[i, 0] <= lx + r) \
                & (x[i, 1] >= -r) & (x[i, 1] <= ly + r)
        s = v[i, 0] + v[i, 1] + v[i, 2] + w[i, 0] + w[i, 1] + w[i, 2]
        if not (inside & (s - s == 0.0)):
            return i
    return -1


@numba.njit(cache=True, inline="always")
def _half_kick(i3, v, w, force, torque, im, ii, half, gz):
    """v += h (F/m + g), w += h T/I for the particle at i3 = 3 i of the flat views,
    with h the kick's time."""
    v[i3] += half * force[i3] * im
    v[i3 + U1] += half * force[i3 + U1] * im
    v[i3 + U2] += half * (force[i3 + U2] * im + gz)
    w[i3] += half * torque[i3] * ii
    w[i3 + U1] += half * torque[i3 + U1] * ii
    w[i3 + U2] += half * torque[i3 + U2] * ii


@numba.njit(cache=True, parallel=True)
def _kick_drift(x, v, w, force, torque, inv_mass, inv_inertia, x_ref, chunks, flags,
                prm, kicks):
    """``kicks`` half kicks (2: the previous step's second and this step's first, on
    the same forces) and a drift; per chunk, flag a list rebuild.

    A non-finite displacement asks for one too (NaN fails every comparison), and the
    engine checks the particles (first_lost) before it rebuilds and at a run's start
    and end: a particle cannot leave the box, nor blow up, without moving more than
    skin / 2, so testing that here, every step, is not needed (it had cost a third
    of this loop: 9.2 against 6.3 ns per particle)."""
    nchunks = chunks.shape[0] - 1
    x, v, w, x_ref = flat(x), flat(v), flat(w), flat(x_ref)
    force, torque = flat(force), flat(torque)
    dt = prm[P_DT]
    half = 0.5 * dt * kicks
    gz = prm[P_GZ]
    half_skin2 = prm[P_HALF_SKIN] ** 2
    if nchunks == 1:  # one thread: no parallel launch (module docstring)
        _kick_drift_chunk(0, x, v, w, force, torque, inv_mass, inv_inertia, x_ref, chunks,
                          flags, dt, half, gz, half_skin2)
        return
    for c in prange(nchunks):
        _kick_drift_chunk(c, x, v, w, force, torque, inv_mass, inv_inertia, x_ref, chunks,
                          flags, dt, half, gz, half_skin2)


@numba.njit(cache=True)
def _kick_drift_chunk(c, x, v, w, force, torque, inv_mass, inv_inertia, x_ref, chunks,
                      flags, dt, half, gz, half_skin2):
    """_kick_drift on chunk c (flat views)."""
    rebuild = False
    for i in range(np.uint64(chunks[c]), np.uint64(chunks[c + 1])):
        i3 = U3 * i
        _half_kick(i3, v, w, force, torque, inv_mass[i], inv_inertia[i], half, gz)
        x[i3] += dt * v[i3]
        x[i3 + U1] += dt * v[i3 + U1]
        x[i3 + U2] += dt * v[i3 + U2]
        ddx = x[i3] - x_ref[i3]
        ddy = x[i3 + U1] - x_ref[i3 + U1]
        ddz = x[i3 + U2] - x_ref[i3 + U2]
        rebuild |= not (ddx * ddx + ddy * ddy + ddz * ddz <= half_skin2)
    flags[c, 0] = rebuild


@numba.njit(cache=True, parallel=True)
def _kick(v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power, prm):
    """Second half kick; flags non-finite values. Returns the chunk sums of the power
    F.v + T.w and of |v|², |F|², |w|², |T|² in ``power`` (C, 5) for FIRE."""
    nchunks = chunks.shape[0] - 1
    v, w, force, torque = flat(v), flat(w), flat(force), flat(torque)
    half = 0.5 * prm[P_DT]
    gz = prm[P_GZ]
    if nchunks == 1:  # one thread: no parallel launch (module docstring)
        _kick_chunk(0, v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power,
                    half, gz)
        return
    for c in prange(nchunks):
        _kick_chunk(c, v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power,
                    half, gz)


@numba.njit(cache=True)
def _kick_chunk(c, v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power, half,
                gz):
    """_kick on chunk c (flat views)."""
    bad = -1
    # the chunk's sums in registers, stored once: the chunks' rows of ``power``
    # share a cache line, which two threads adding to it per particle would
    # pass back and forth
    s_p = 0.0
    s_v2 = 0.0
    s_f2 = 0.0
    s_w2 = 0.0
    s_t2 = 0.0
    for i in range(np.uint64(chunks[c]), np.uint64(chunks[c + 1])):
        i3 = U3 * i
        _half_kick(i3, v, w, force, torque, inv_mass[i], inv_inertia[i], half, gz)
        fz = force[i3 + U2] + gz / inv_mass[i]
        p_ = 0.0
        v2 = 0.0
        f2 = 0.0
        w2 = 0.0
        t2 = 0.0
        fi = (force[i3], force[i3 + U1], fz)
        vi = (v[i3], v[i3 + U1], v[i3 + U2])
        wi = (w[i3], w[i3 + U1], w[i3 + U2])
        ti = (torque[i3], torque[i3 + U1], torque[i3 + U2])
        for d in range(3):
            p_ += vi[d] * fi[d] + wi[d] * ti[d]
            v2 += vi[d] * vi[d]
            f2 += fi[d] * fi[d]
            w2 += wi[d] * wi[d]
            t2 += ti[d] * ti[d]
        s_p += p_
        s_v2 += v2
        s_f2 += f2
        s_w2 += w2
        s_t2 += t2
        if not (math.isfinite(vi[0]) and math.isfinite(vi[1]) and math.isfinite(vi[2])
                and math.isfinite(wi[0]) and math.isfinite(wi[1])
                and math.isfinite(wi[2])):
            bad = np.int64(i)
    power[c, 0] = s_p
    power[c, 1] = s_v2
    power[c, 2] = s_f2
    power[c, 3] = s_w2
    power[c, 4] = s_t2
    flags[c, 1] = bad


@numba.njit(cache=True, parallel=True)
def _fire_mix(v, w, force, torque, inv_mass, chunks, power, prm):
    """FIRE: mix velocities towards the force direction and lengthen the time step
    while the power stays positive; where it turns negative, stop all motion and
    shorten the time step."""
    nchunks = chunks.shape[0] - 1
    v, w, force, torque = flat(v), flat(w), flat(force), flat(torque)
    p_ = 0.0
    v2 = 0.0
    f2 = 0.0
    w2 = 0.0
    t2 = 0.0
    for c in range(nchunks):
        p_ += power[c, 0]
        v2 += power[c, 1]
        f2 += power[c, 2]
        w2 += power[c, 3]
        t2 += power[c, 4]
    gz = prm[P_GZ]
    if p_ < 0.0:
        prm[P_FIRE_ALPHA] = FIRE_ALPHA_START
        prm[P_FIRE_POSITIVE] = 0.0
        prm[P_DT] = max(prm[P_DT] * FIRE_F_DEC, prm[P_FIRE_DT_MIN])
        if nchunks == 1:  # one thread: no parallel launch (module docstring)
            _fire_stop_chunk(0, v, w, chunks)
        else:
            for c in prange(nchunks):
                _fire_stop_chunk(c, v, w, chunks)
        return
    a = prm[P_FIRE_ALPHA]
    sv = a * math.sqrt(v2 / f2) if f2 > 0.0 else 0.0
    sw = a * math.sqrt(w2 / t2) if t2 > 0.0 else 0.0
    if nchunks == 1:
        _fire_mix_chunk(0, v, w, force, torque, inv_mass, chunks, gz, a, sv, sw)
    else:
        for c in prange(nchunks):
            _fire_mix_chunk(c, v, w, force, torque, inv_mass, chunks, gz, a, sv, sw)
    prm[P_FIRE_POSITIVE] += 1.0
    if prm[P_FIRE_POSITIVE] > FIRE_N_MIN:
        prm[P_FIRE_ALPHA] = a * FIRE_F_ALPHA
        prm[P_DT] = min(prm[P_DT] * FIRE_F_INC, prm[P_FIRE_DT_MAX])


@numba.njit(cache=True)
def _fire_stop_chunk(c, v, w, chunks):
    """FIRE's stop on chunk c (flat views)."""
    for k in range(U3 * np.uint64(chunks[c]), U3 * np.uint64(chunks[c + 1])):
        v[k] = 0.0
        w[k] = 0.0


@numba.njit(cache=True)
def _fire_mix_chunk(c, v, w, force, torque, inv_mass, chunks, gz, a, sv, sw):
    """FIRE's velocity mixing on chunk c (flat views)."""
    for i in range(np.uint64(chunks[c]), np.uint64(chunks[c + 1])):
        gzm = gz / inv_mass[i]
        for d in range(3):
            k = U3 * i + np.uint64(d)
            f = force[k] + (gzm if d == 2 else 0.0)
            v[k] = (1.0 - a) * v[k] + sv * f
            w[k] = (1.0 - a) * w[k] + sw * torque[k]


@numba.njit(cache=True)
def run_steps(nsteps, resume_force, x, v, w, force, torque, radius, mass, inv_mass,
              inv_inertia, x_ref, nbr_start, nbr_i, nbr_j, shear, roll, touched, wall_shear,
              wall_roll, near, near_start, chunks, defer_j, defer_f, defer_n, blk_k, blk,
              wall_force, flags, power, prm, stats):
    """Advance up to ``nsteps`` velocity-Verlet steps.

    Returns (status, steps done). On NEED_REBUILD the particles have drifted but
    no force has been computed: check them (one may have left the box or gone
    non-finite; see _kick_drift), rebuild the list and call again with
    ``resume_force`` true. ``prm[P_PLATE_Z]`` moves with the plate; a plate that
    moved more than ``prm[P_PLATE_SLACK]`` from ``prm[P_PLATE_REF]`` needs a rebuild
    too (the walls' candidates were chosen for a plate within that distance).
    """
    nchunks = chunks.shape[0] - 1
    quench = prm[P_QUENCH] != 0.0
    pending = False  # the previous step's second half kick, fused into the next drift
    for s in range(nsteps):
        if not (s == 0 and resume_force):
            _kick_drift(x, v, w, force, torque, inv_mass, inv_inertia, x_ref, chunks, flags,
                        prm, 2.0 if pending else 1.0)
            pending = False
            need = 0
            if prm[P_PLATE_ON] != 0.0:
                prm[P_PLATE_Z] += prm[P_DT] * prm[P_PLATE_V]
                need = int(abs(prm[P_PLATE_Z] - prm[P_PLATE_REF]) > prm[P_PLATE_SLACK])
            for c in range(nchunks):
                need |= flags[c, 0]
            if need:
                return NEED_REBUILD, s
        compute_forces(x, v, w, radius, mass, nbr_start, nbr_i, nbr_j, shear, roll, touched,
                       wall_shear, wall_roll, near, near_start, chunks, defer_j, defer_f,
                       defer_n, blk_k, blk, wall_force, force, torque, prm)
        for c in range(nchunks):
            stats[S_PLATE_FZ] += wall_force[c, 1, 2]
            stats[S_FLOOR_FZ] += wall_force[c, 0, 2]
            for wl in range(2, N_WALLS):
                stats[S_SIDES_FZ] += wall_force[c, wl, 2]
        stats[S_STEPS] += 1
        stats[S_TIME] += prm[P_DT]
        if quench:
            _kick(v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power, prm)
            for c in range(nchunks):
                if flags[c, 1] >= 0:
                    stats[S_BAD] = flags[c, 1]
                    return NON_FINITE, s + 1
            _fire_mix(v, w, force, torque, inv_mass, chunks, power, prm)
        else:
            pending = True
    if pending:
        _kick(v, w, force, torque, inv_mass, inv_inertia, chunks, flags, power, prm)
        for c in range(nchunks):
            if flags[c, 1] >= 0:
                stats[S_BAD] = flags[c, 1]
                return NON_FINITE, nsteps
    return DONE, nsteps
