"""The results schema: one key per quantity, its unit in its name, values read by hand."""

import ast
from pathlib import Path

import numpy as np
import pytest
from conftest import sphere_lattice

from virtualwheel import schema
from virtualwheel.measuring.areal import areal_parameters
from virtualwheel.measuring.layers import layer_measures

SUFFIX_UNITS = {"_s": "s", "_mm_s": "mm/s", "_kg_m3": "kg/m³", "_pa": "Pa", "_mm": "mm", "_mm2": "mm²", "_mm3": "mm³", "_mm3_per_mm2": "mm³/mm²",
                "_per_cm2": "1/cm²", "_per_mm2": "1/mm²", "_um": "µm", "_n": "N", "_psi": "PSI", "_n_mm2": "N/mm²",
                "_percent": "%"}
"""A key's suffix and the unit it names (the longest suffix that fits decides)."""
R = 1.0e-4


def _suffix_unit(key: str) -> str | None:
    fits = [s for s in SUFFIX_UNITS if key.endswith(s)]
    return SUFFIX_UNITS[max(fits, key=len)] if fits else None


def test_every_key_is_in_one_section_only():
    keys = [f.key for fields in schema.SECTIONS.values() for f in fields]
    assert len(keys) == len(set(keys)) == len(schema.ALL_FIELDS)


@pytest.mark.parametrize("f", list(schema.ALL_FIELDS.values()), ids=lambda f: f.key)
def test_a_key_names_its_unit(f):
    # the suffix says the unit; a key without one is a pure number, a count or a text
    want = _suffix_unit(f.key)
    assert f.unit == (want if want is not None else f.unit), f.key
    if want is None:
        assert f.unit in ("1", ""), f.key


def test_an_unknown_key_is_named():
    with pytest.raises(KeyError, match="no field 'grain_count'"):
        schema.field("grain_count")


def _lattice_layer(n=4, depth=0.5 * R):
    """n x n touching spheres of radius R at height 0 (tips at R), spacing 2R."""
    hm, tips = sphere_lattice(n, R, R / 40)
    return hm, layer_measures(hm, tips, depth, area=(2 * R * n) ** 2)


def test_a_layer_record_in_the_papers_units_by_hand():
    hm, lay = _lattice_layer()
    rec = schema.layer_record(lay, 2 * R, bonding=3.5, histogram=True)
    assert rec["surface_depth_mm"] == pytest.approx(0.05, rel=1e-12)
    assert rec["surface_height_mm"] == pytest.approx(0.1, rel=1e-12)
    assert rec["static_grain_count"] == 16
    # 16 grains on (0.8 mm)² = 0.0064 cm²
    assert rec["static_grain_count_per_cm2"] == pytest.approx(16 / 0.0064, rel=1e-12)
    assert rec["mean_protrusion_mm"] == pytest.approx(0.05, rel=1e-12)
    assert rec["median_protrusion_mm"] == pytest.approx(0.05, rel=1e-12)
    assert rec["mean_protrusion_of_d_mean"] == pytest.approx(0.25, rel=1e-12)
    assert rec["mean_pore_volume_mm3"] == pytest.approx(np.mean(lay.pore_volume) / 1e-9,
                                                        rel=1e-12)
    assert rec["surface_bonding_strength_n"] == 3.5
    hist = rec["protrusion_histogram"]
    assert hist["counts"].sum() == 16 and hist["counts"][-1] == 16  # all at the layer's top
    assert set(rec) - {"protrusion_histogram"} == {f.key for f in schema.LAYER_FIELDS}


def test_an_areal_record_in_micrometres():
    x = np.linspace(0.0, 1e-3, 101)
    z = np.tile(np.where(x < 5e-4, 1e-6, -1e-6), (11, 1))  # a step of ±1 µm
    a = areal_parameters(z, 1e-5)
    rec = schema.areal_record(a)
    assert rec["Sa_um"] == pytest.approx(a.Sa * 1e6, rel=1e-15)
    assert rec["Sz_um"] == pytest.approx(2.0, rel=1e-3)
    assert set(rec) == {f.key for f in schema.AREAL_FIELDS}


SCHEMA_KEYS = (set(schema.ALL_FIELDS) | {f.key for f in schema.CURVE_FIELDS}
               | {f.key for f in schema.READING_FIELDS})
"""Every key of the schema: its sections and its two tables (the press curve, the
reading stops)."""
PACKAGE = Path(schema.__file__).parent
NOT_RESULTS = ("states", "checkpoints.py", "packing.py", "config.py")
"""Files whose keys name the attributes of typed states and settings in SI (the state
files' and checkpoints' metadata, the configuration's sections), not results."""


def _constants(tree) -> list:
    """The string constants of a module, less its ``__all__``."""
    skip = {id(c) for n in ast.walk(tree) if isinstance(n, ast.Assign)
            and any(getattr(t, "id", None) == "__all__" for t in n.targets)
            for c in ast.walk(n.value)}
    return [n for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and id(n) not in skip]


def test_the_findings_and_figures_read_only_keys_of_the_schema():
    units = tuple(SUFFIX_UNITS)
    for name in ("findings.py", "study_figures.py", "html.py"):
        tree = ast.parse((PACKAGE / "report" / name).read_text(encoding="utf-8"))
        keys = {n.value for n in _constants(tree)
                if n.value.endswith(units) and " " not in n.value}
        unknown = keys - SCHEMA_KEYS
        assert not unknown, (name, sorted(unknown))


def _written_keys(tree) -> list:
    """The string keys a module writes: of dict displays and of item assignments."""
    out = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Dict):
            out += [k for k in n.keys if isinstance(k, ast.Constant)]
        elif isinstance(n, ast.Assign):
            out += [t.slice for t in n.targets if isinstance(t, ast.Subscript)
                    and isinstance(t.slice, ast.Constant)]
    return out


def test_no_results_key_is_written_outside_the_schema():
    """Every result reaches its file or table through the schema's records: no module
    writes one of its keys itself (but the derived columns, computed by definition
    from the table where it is read). Keys of one word (grit, seed, label, necks)
    also name things that are not results, and are not looked for."""
    derived = {f.key for f in schema.DERIVED_FIELDS}
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if path.name == "schema.py" or rel.parts[0] in NOT_RESULTS:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        found += [f"{rel}:{k.lineno}: {k.value}" for k in _written_keys(tree)
                  if k.value in SCHEMA_KEYS - derived and "_" in k.value]
    assert not found, found


def test_the_outputs_page_lists_the_schema_as_it_is():
    page = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text("utf-8")
    assert schema.fields_table().rstrip("\n") in page
