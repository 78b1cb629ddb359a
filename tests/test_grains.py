"""Grain sizes (Table 2), sampling, interpolation, extrapolation and Equation 1."""

import numpy as np
import pytest
from scipy import stats

from virtualwheel.grains import (GRIT_TABLE_MM, GrainSizeDistribution, GrainSizeError,
                                 GritExtrapolationWarning, Recipe, composite_density,
                                 composite_radius, grain_distribution)
from virtualwheel.units import MM


@pytest.mark.parametrize("grit", sorted(GRIT_TABLE_MM))
def test_table_rows_are_used_as_printed(grit):
    d = grain_distribution(grit)
    mean, dmax, dmin, sigma = GRIT_TABLE_MM[grit]
    assert (d.d_mean / MM, d.d_max / MM, d.d_min / MM, d.sigma / MM) == pytest.approx(
        (mean, dmax, dmin, sigma), rel=1e-12)


def test_log_log_interpolation_between_rows():
    d = grain_distribution(50)  # between 46 and 54
    lo, hi = GRIT_TABLE_MM[46][0], GRIT_TABLE_MM[54][0]
    t = np.log(50 / 46) / np.log(54 / 46)
    assert d.d_mean / MM == pytest.approx(np.exp((1 - t) * np.log(lo) + t * np.log(hi)), rel=1e-12)
    assert GRIT_TABLE_MM[54][0] < d.d_mean / MM < GRIT_TABLE_MM[46][0]


def test_extrapolation_warns_and_follows_the_power_law():
    with pytest.warns(GritExtrapolationWarning):
        d = grain_distribution(120)
    # the power law fitted to Table 2: d_mean ~ 0.85 mm (M/20)^-1.18
    assert d.d_mean / MM == pytest.approx(0.85 * (120 / 20) ** -1.18, rel=0.05)
    assert d.d_min < d.d_mean < d.d_max


def test_sampling_is_truncated_normal_and_seeded():
    d = grain_distribution(46)
    a = d.sample(20000, np.random.default_rng(1))
    b = d.sample(20000, np.random.default_rng(1))
    c = d.sample(20000, np.random.default_rng(2))
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert a.min() >= d.d_min and a.max() <= d.d_max
    lo, hi = (d.d_min - d.d_mean) / d.sigma, (d.d_max - d.d_mean) / d.sigma
    ref = stats.truncnorm(lo, hi, loc=d.d_mean, scale=d.sigma)
    # KS test at a generous level: a wrong distribution fails by far
    assert stats.kstest(a, ref.cdf).pvalue > 1e-3
    assert d.mean_cube() == pytest.approx(np.mean(a ** 3), rel=2e-3)


def test_user_distribution_is_checked():
    with pytest.raises(GrainSizeError):
        GrainSizeDistribution(d_mean=0.3e-3, sigma=0.01e-3, d_min=0.31e-3, d_max=0.4e-3)
    with pytest.raises(GrainSizeError):
        GrainSizeDistribution(d_mean=-1.0, sigma=1.0, d_min=1.0, d_max=1.0)


def test_equation_1_composite_radius_and_density():
    r = Recipe()
    assert r.shell_factor == pytest.approx(1.0639, abs=1e-4)  # docs/model.md §3
    assert composite_radius(1.0, r) == pytest.approx((1 + 10 / 49) ** (1 / 3))
    # volume-weighted: 49 parts grain, 10 parts bond
    assert composite_density(3950.0, 2400.0, r) == pytest.approx((49 * 3950 + 10 * 2400) / 59)
    with pytest.raises(GrainSizeError):
        Recipe(grain_fraction=0.8, bond_fraction=0.3)
