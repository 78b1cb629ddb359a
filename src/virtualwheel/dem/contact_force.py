"""The contact law of ``dem/contact.py``, compiled for the embedded engine's force loop.

One pair, on scalars: vectors are passed as components so that the law inlines into
the compiled loop of ``dem/kernels.py``. Apart from ``dem/contact.py`` so that the
law's parameters (which the LAMMPS backend shares) import no compiler.
"""

from __future__ import annotations

import math

import numba

__all__ = ["FASTMATH", "hertz_mindlin"]

FASTMATH = {"contract", "arcp", "nsz", "afn", "reassoc"}
"""LLVM fast-math flags of the force loop: fused multiply-add, reciprocals,
re-association. NaN and infinity semantics are kept ("nnan", "ninf" are not
set), so the engine's non-finite checks stay valid."""


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def hertz_mindlin(delta, nx, ny, nz, vrx, vry, vrz, sx, sy, sz,
                  r_eff, m_eff, e_star, g_star, alpha, mu, dt, f_pull):
    """Force of the law on body i for one contact (see module docstring).

    ``n`` points from j to i, ``vr`` is the velocity of i's contact point relative
    to j's, ``s`` the tangential displacement history, ``f_pull`` the contact's DMT
    pull-off force 4 pi gamma R* (0 without cohesion). Returns the force on i
    (fx, fy, fz), its tangential part, the normal force (negative: attraction), and
    the updated history.
    """
    sqrt_rd = math.sqrt(r_eff * delta)
    kn = (4.0 / 3.0) * e_star * sqrt_rd
    kt = 8.0 * g_star * sqrt_rd
    eta_n = alpha * math.sqrt(m_eff * kn)
    # eta_t = alpha sqrt(2/3 m* k_t) = eta_n sqrt(2/3 k_t/k_n), k_t/k_n = 6 G*/E*: one
    # square root less per contact (the constant one is hoisted out of the loop)
    eta_t = eta_n * math.sqrt(4.0 * g_star / e_star)
    vn = vrx * nx + vry * ny + vrz * nz
    # the repulsion (damping never pulls), less the adhesion; friction is bounded by
    # the repulsion plus the pull-off (LAMMPS' DMT: |F_ne + 2 F_pulloff|), which is
    # the repulsion alone without cohesion
    f_rep = max(kn * delta - eta_n * vn, 0.0)
    fn = f_rep - f_pull
    # tangential relative velocity
    vtx = vrx - vn * nx
    vty = vry - vn * ny
    vtz = vrz - vn * nz
    # keep the history in the tangent plane (projection, as LAMMPS' gran/*/history)
    sn = sx * nx + sy * ny + sz * nz
    sx -= sn * nx
    sy -= sn * ny
    sz -= sn * nz
    sx += vtx * dt
    sy += vty * dt
    sz += vtz * dt
    ftx = -kt * sx - eta_t * vtx
    fty = -kt * sy - eta_t * vty
    ftz = -kt * sz - eta_t * vtz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    fmax = mu * (f_rep + f_pull)
    # sliding: the force at the Coulomb limit, the history consistent with it
    # (LAMMPS/LIGGGHTS convention). Written as selects, not a branch, so that the
    # compiler can vectorise a loop over contacts; where it slides, ft2 > 0 and
    # kt > 0 since delta > 0 (the values where it does not slide are discarded)
    slide = ft2 > fmax * fmax
    scale = fmax / math.sqrt(ft2) if slide else 1.0
    ftx *= scale
    fty *= scale
    ftz *= scale
    inv_kt = 1.0 / kt
    sx = -(ftx + eta_t * vtx) * inv_kt if slide else sx
    sy = -(fty + eta_t * vty) * inv_kt if slide else sy
    sz = -(ftz + eta_t * vtz) * inv_kt if slide else sz
    fx = fn * nx + ftx
    fy = fn * ny + fty
    fz = fn * nz + ftz
    return fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz
