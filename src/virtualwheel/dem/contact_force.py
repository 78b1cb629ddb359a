"""The contact law of ``dem/contact.py``, compiled for the embedded engine's force loop.

One pair, on scalars: vectors are passed as components so that the law inlines into
the compiled loop of ``dem/kernels.py``. Apart from ``dem/contact.py`` so that the
law's parameters (which the LAMMPS backend shares) import no compiler.
"""

from __future__ import annotations

import math

import numba

__all__ = ["FASTMATH", "hertz_mindlin", "rolling_resistance", "spring_slider"]

FASTMATH = {"contract", "arcp", "nsz", "afn", "reassoc"}
"""LLVM fast-math flags of the force loop: fused multiply-add, reciprocals,
re-association. NaN and infinity semantics are kept ("nnan", "ninf" are not
set), so the engine's non-finite checks stay valid."""


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def spring_slider(nx, ny, nz, ux, uy, uz, sx, sy, sz, k, eta, fmax, dt, elastic):
    """A tangential spring-dashpot with a Coulomb slider, and its history.

    ``u`` is the tangential velocity that stretches the spring, ``s`` the spring's
    extension, kept in the tangent plane of ``n`` (projection, as LAMMPS'
    gran/*/history), ``k`` and ``eta`` its stiffness and damping, ``fmax`` the
    slider's limit. Returns the force and the new extension. ``elastic`` false
    (LAMMPS' rule, gran/hertz/history and pair granular): the force -k s - eta u
    capped at fmax, the extension the one consistent with the capped force. True
    (LIGGGHTS' rule, tangential_model_history): the spring alone is held to fmax and
    rescaled to it, without damping while it slides; sticking, -k s - eta u. The
    callers pass ``elastic`` as a constant, so the compiler drops the other rule.
    Mindlin's friction and the rolling resistance are both this element
    (docs/model.md §4).
    """
    sn = sx * nx + sy * ny + sz * nz
    sx -= sn * nx
    sy -= sn * ny
    sz -= sn * nz
    sx += ux * dt
    sy += uy * dt
    sz += uz * dt
    fex = -k * sx
    fey = -k * sy
    fez = -k * sz
    fx = fex - eta * ux
    fy = fey - eta * uy
    fz = fez - eta * uz
    # what the slider holds: the whole force (LAMMPS) or the spring's (LIGGGHTS)
    hx = fex if elastic else fx
    hy = fey if elastic else fy
    hz = fez if elastic else fz
    h2 = hx * hx + hy * hy + hz * hz
    # written as selects, not a branch, so that the compiler can vectorise a loop over
    # contacts; where it slides, h2 > 0 and k > 0 since delta > 0 (the values where it
    # does not slide are discarded)
    slide = h2 > fmax * fmax
    scale = fmax / math.sqrt(h2) if slide else 1.0
    fx = hx * scale if slide else fx
    fy = hy * scale if slide else fy
    fz = hz * scale if slide else fz
    inv_k = 1.0 / k
    damped = 0.0 if elastic else eta  # the damping the history takes back
    sx = -(fx + damped * ux) * inv_k if slide else sx
    sy = -(fy + damped * uy) * inv_k if slide else sy
    sz = -(fz + damped * uz) * inv_k if slide else sz
    return fx, fy, fz, sx, sy, sz


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def hertz_mindlin(delta, nx, ny, nz, vrx, vry, vrz, sx, sy, sz,
                  r_eff, m_eff, e_star, g_star, alpha, mu, dt, f_pull, elastic):
    """Force of the law on body i for one contact (see module docstring).

    ``n`` points from j to i, ``vr`` is the velocity of i's contact point relative
    to j's, ``s`` the tangential displacement history, ``f_pull`` the contact's DMT
    pull-off force 4 pi gamma R* (0 without cohesion), ``elastic`` the sliding rule
    (spring_slider). Returns the force on i
    (fx, fy, fz), its tangential part, the normal force (negative: attraction), the
    updated history, and what the rolling resistance takes from the contact: the
    tangential stiffness and damping and the normal force that bounds friction.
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
    f_bound = f_rep + f_pull
    # tangential relative velocity
    vtx = vrx - vn * nx
    vty = vry - vn * ny
    vtz = vrz - vn * nz
    ftx, fty, ftz, sx, sy, sz = spring_slider(nx, ny, nz, vtx, vty, vtz, sx, sy, sz,
                                              kt, eta_t, mu * f_bound, dt, elastic)
    fx = fn * nx + ftx
    fy = fn * ny + fty
    fz = fn * nz + ftz
    return fx, fy, fz, ftx, fty, ftz, fn, sx, sy, sz, kt, eta_t, f_bound


@numba.njit(cache=True, inline="always", fastmath=FASTMATH, error_model="numpy")
def rolling_resistance(nx, ny, nz, ox, oy, oz, rx, ry, rz, r_eff, kt, eta_t, mu_r,
                       f_bound, dt, elastic):
    """The rolling resistance's torque on body i for one contact, and its history.

    ``o`` is i's angular velocity less j's, ``r`` the rolling displacement: a
    spring-dashpot-slider (LAMMPS' ``rolling sds``; Luding, Granular Matter 10 (2008)
    235) on the rolling velocity u = R* o x n, with Mindlin's tangential stiffness
    and damping (so that the rotational stiffness is k_t R*², as Iwashita & Oda,
    J. Eng. Mech. 124 (1998) 285, and LIGGGHTS' epsd2) and the limit mu_r times the
    normal force, a torque of at most mu_r R* F_n (Ai et al., Powder Technol. 206
    (2011) 269). The torque on i is R* n x F_r, on j its opposite: a couple, so
    momentum and angular momentum are kept; the spring stores what it takes and the
    damper dissipates (F_r . u is the power the couple takes from the spins).
    """
    ux = r_eff * (oy * nz - oz * ny)
    uy = r_eff * (oz * nx - ox * nz)
    uz = r_eff * (ox * ny - oy * nx)
    fx, fy, fz, rx, ry, rz = spring_slider(nx, ny, nz, ux, uy, uz, rx, ry, rz,
                                           kt, eta_t, mu_r * f_bound, dt, elastic)
    mx = r_eff * (ny * fz - nz * fy)
    my = r_eff * (nz * fx - nx * fz)
    mz = r_eff * (nx * fy - ny * fx)
    return mx, my, mz, rx, ry, rz
