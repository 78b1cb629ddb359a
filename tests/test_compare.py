"""Two surfaces side by side (compare.py): the rows' differences, the shared depth
axis, and one line for a folder that is not a run's or a measurement's."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from virtualwheel.measuring.compare import (COMPARED_MEASURES, ComparisonRow, compare_surfaces,
                                  surface_from_file, surface_from_output)
from virtualwheel.mix import mix_of
from virtualwheel.spec import parse_marking

DATA = Path(__file__).parent / "validation"
D = mix_of(parse_marking("C80K5V")).grains.d_mean


def test_differences_by_hand():
    assert ComparisonRow("m", "mm", 2.0, 3.0).difference == 1.0
    assert ComparisonRow("m", "mm", 2.0, 3.0).relative_percent == 50.0
    assert ComparisonRow("m", "mm", -2.0, -3.0).relative_percent == -50.0
    # a skewness across zero has a difference, no relative one; a missing value neither
    assert ComparisonRow("Ssk", "1", -1.0, 2.0).difference == 3.0
    assert ComparisonRow("Ssk", "1", -1.0, 2.0).relative_percent is None
    assert ComparisonRow("F", "N", 2.0, None).difference is None


def test_a_measured_file_on_the_depth_axis():
    """The map's depths are measured from the highest grain tip; the grain count
    against depth reaches every grain found; every row is there, a surface beside
    itself differs by nothing."""
    s = surface_from_file(DATA / "surface_clean.x3p", D)
    assert s.kind == "measured" and s.grain_diameter == D
    # the highest tip is the top of the highest grain, so no node lies far above it
    # (at most the rounding of the sphere fit's top; 0.1 µm is a tenth of the noise
    # of the measured version)
    assert s.depth.min() > -0.1e-6 and s.depth.min() < 1e-6
    depth, grains = s.depth_curve
    found = s.summary["grains_found"] / (s.summary["height_map"]["area_mm2"] * 1e-6)
    assert grains[-1] == pytest.approx(found) and np.all(np.diff(grains) >= 0)
    rows = compare_surfaces(s, s)
    assert len(rows) == len(COMPARED_MEASURES)
    for r in rows:
        assert r.difference in (0.0, None), r


def test_a_folder_that_is_not_an_output_is_one_line(tmp_path):
    with pytest.raises(ValueError, match="no summary.json"):
        surface_from_output(tmp_path)
    shutil.copy(DATA / "surface_clean.x3p", tmp_path / "surface.x3p")
    (tmp_path / "summary.json").write_text('{"standard": ')
    with pytest.raises(ValueError, match="not a readable summary"):
        surface_from_output(tmp_path)
    (tmp_path / "summary.json").write_text(json.dumps({"marking": "A46K5V"}))
    with pytest.raises(ValueError, match="lacks 'standard'"):
        surface_from_output(tmp_path)
