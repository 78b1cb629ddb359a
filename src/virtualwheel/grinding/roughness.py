"""Profile roughness as a metrologist computes it (docs/model.md §11).

A profile z(y) across the grinding direction, sampled at spacing h, is split by the
Gaussian filter of ISO 16610-21 into its mean line (the waviness) and the
roughness r = z - mean line. The filter's weighting function is
s(u) = exp(-pi (u / (alpha lambda_c))²) / (alpha lambda_c), alpha = sqrt(ln 2 / pi),
so that a sine of wavelength lambda_c keeps half its amplitude in the mean line.
Half a cut-off is left out at each end (where the filter would reach past the
profile), and the evaluation length is a whole number of sampling lengths (the
cut-off, ISO 4288: five where the profile is long enough). Then (ISO 4287):
Ra = mean |r|, Rq = sqrt(mean r²), Rz = the mean over the sampling lengths of the
highest peak plus the deepest valley within each, Rt = max r - min r.

The cut-off follows ISO 4288's table for periodic-free (ground) profiles from the
profile's Ra: 0.08 mm below Ra 0.02 µm, 0.25 mm to 0.1 µm, 0.8 mm to 2 µm, 2.5 mm to
10 µm, 8 mm above; :func:`iso_cutoff` picks it, starting from 0.8 mm as the standard
does; where the profile is too short for it, the longest cut-off that fits is used
and both are reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ProfileRoughness", "gaussian_mean_line", "profile_roughness", "iso_cutoff",
           "GAUSS_ALPHA", "ISO_4288_CUTOFFS", "SAMPLING_LENGTHS"]

GAUSS_ALPHA = math.sqrt(math.log(2.0) / math.pi)
"""alpha of ISO 16610-21's Gaussian weighting function (50 % transmission at lambda_c)."""
ISO_4288_CUTOFFS = ((0.02e-6, 0.08e-3), (0.1e-6, 0.25e-3), (2.0e-6, 0.8e-3),
                    (10.0e-6, 2.5e-3), (math.inf, 8.0e-3))
"""(Ra up to, m; cut-off lambda_c, m): ISO 4288 for non-periodic profiles."""
SAMPLING_LENGTHS = 5
"""Sampling lengths in the evaluation length (ISO 4288's default)."""


@dataclass(frozen=True)
class ProfileRoughness:
    """Roughness parameters of profiles (m), averaged over the profiles given."""

    Ra: float
    Rq: float
    Rz: float
    Rt: float
    cutoff: float  # lambda_c, m
    sampling_lengths: int
    profiles: int


def gaussian_mean_line(z: np.ndarray, spacing: float, cutoff: float) -> np.ndarray:
    """The Gaussian filter's mean line of profiles ``z`` (..., n), each sampled at
    ``spacing``; valid away from the ends by half a cut-off (see the module docstring)."""
    z = np.asarray(z, float)
    half = int(math.ceil(round(cutoff / spacing, 6)))
    u = np.arange(-half, half + 1) * spacing
    s = np.exp(-np.pi * (u / (GAUSS_ALPHA * cutoff)) ** 2)
    s /= s.sum()  # the discrete weights sum to one, as the integral does
    from scipy.ndimage import convolve1d

    return convolve1d(z, s, axis=-1, mode="nearest")


def profile_roughness(z: np.ndarray, spacing: float, cutoff: float) -> ProfileRoughness:
    """Ra, Rq, Rz and Rt of profiles ``z`` (profiles, n) across the grinding direction,
    averaged over the profiles, for the cut-off ``cutoff`` (m)."""
    z = np.atleast_2d(np.asarray(z, float))
    if not np.all(np.isfinite(z)):
        raise ValueError("a profile holds points that were not measured")
    n = z.shape[1]
    edge = int(math.ceil(round(0.5 * cutoff / spacing, 6)))  # round: 0.4 mm / 2 µm is 200
    per = int(round(cutoff / spacing))
    lengths = min(SAMPLING_LENGTHS, (n - 2 * edge) // per)
    if lengths < 1:
        raise ValueError(f"a profile of {n * spacing:.3g} m is shorter than two cut-offs of "
                         f"{cutoff:.3g} m (one to evaluate, half of one at each end)")
    r = z - gaussian_mean_line(z, spacing, cutoff)
    start = edge + ((n - 2 * edge) - lengths * per) // 2  # the evaluated part, centred
    r = r[:, start:start + lengths * per]
    blocks = r.reshape(len(r), lengths, per)
    rz = np.mean(blocks.max(axis=2) - blocks.min(axis=2), axis=1)
    return ProfileRoughness(Ra=float(np.mean(np.abs(r))), Rq=float(np.mean(np.sqrt(np.mean(
        r * r, axis=1)))), Rz=float(np.mean(rz)), Rt=float(np.mean(r.max(1) - r.min(1))),
        cutoff=float(cutoff), sampling_lengths=int(lengths), profiles=len(r))


def iso_cutoff(z: np.ndarray, spacing: float) -> tuple[float, float]:
    """(the cut-off used, the one ISO 4288 asks for) for profiles ``z``: start at 0.8
    mm, measure Ra, and move to the cut-off of its range until the two agree. A
    profile too short for the cut-off asked for (two of them: one evaluated, half of
    one at each end) is evaluated with the longest that fits, and the two differ."""
    n = np.atleast_2d(z).shape[1]
    fits = [c for _, c in ISO_4288_CUTOFFS if n * spacing >= 2.0 * c]
    if not fits:
        raise ValueError(f"a profile of {n * spacing:.3g} m is shorter than two of the "
                         f"shortest cut-off, {ISO_4288_CUTOFFS[0][1]:.3g} m")
    cutoff = min(0.8e-3, max(fits))
    for _ in range(len(ISO_4288_CUTOFFS)):
        ra = profile_roughness(z, spacing, cutoff).Ra
        want = next(c for top, c in ISO_4288_CUTOFFS if ra <= top)
        if want == cutoff:
            return cutoff, want
        if want not in fits:  # longer than the profile allows: the longest that fits
            return max(fits), want
        cutoff = want
    return cutoff, want
