"""The findings check: a made-up study that follows the paper is judged reproduced,
one that breaks a trend is judged not, and a missing sweep is 'not tested'."""

import numpy as np
import pandas as pd
import pytest

from virtualwheel.report.findings import check_findings

GRITS = (20, 46, 60, 80)
LEVELS = tuple(float(x) for x in range(0, 101, 10))
SWEEP = (5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0)
def max_compression(grit):
    """% : growing for finer grits, 8 % for grit 80 (the paper: at least 7)."""
    return 6.0 + 2.0 * (grit - 20) / 60


def _row(grit, level, depth, layer, **over):
    size = 20.0 / grit  # coarser grit, bigger grain
    c_max = max_compression(grit)
    c = c_max * level / 100.0
    s = 1.0 / (1.0 + np.exp(-(level - 50.0) / 10.0))  # S-shaped in the level
    knee = min(c, 3.0) / 3.0  # rises to 3 %, then stays
    row = {
        "grit": grit, "seed": 0, "level_of_max_percent": level, "compression_percent": c,
        "pressure_psi": 2750.0 * (level / 100.0) ** 2 + 1.0,
        "dressing": f"{depth:g} %", "dressing_depth_of_d_mean_percent": depth,
        "surface_depth_definition": layer,
        "max_feasible_compression_percent": c_max,
        "mean_bonding_strength_n": 300.0 * size**2 * (0.2 + c / c_max),
        "static_grain_count_per_cm2": (100.0 + 600.0 * s) / size + depth,
        "mean_protrusion_mm": 0.3 * size * (0.5 + 0.5 * knee) / (1.0 + 0.01 * depth),
        "mean_pore_volume_mm3": 0.01 * size**3 * (1.5 - 0.5 * knee) / (1.0 + 0.01 * depth),
        "surface_bonding_strength_n": 100.0 * size**2 * (1.0 + 0.01 * depth),
    }
    row.update(over)
    return row


def paper_like(sweep=True, **over) -> pd.DataFrame:
    rows = [_row(g, lv, 10.0, layer, **over) for g in GRITS for lv in LEVELS
            for layer in ("standard", "alternative")]
    if sweep:
        rows += [_row(g, 100.0, d, "alternative", **over) for g in GRITS for d in SWEEP
                 if d != 10.0]
    return pd.DataFrame(rows)


def verdicts(table):
    return {f.statement: f.verdict for f in check_findings(table)}


def test_a_paper_like_study_reproduces_every_finding():
    v = verdicts(paper_like())
    assert set(v.values()) == {"reproduced"}, v
    assert len(v) == 17


def test_the_findings_that_hold_by_construction_are_marked():
    """Bonding ~ R², protrusion and pores ~ d, grains per area ~ 1/d²: marked, and the
    informative ones counted apart."""
    from virtualwheel.report.findings import informative

    found = check_findings(paper_like())
    marked = {f.statement for f in found if f.by_construction}
    assert marked == {"bonding strength grows with particle size",
                      "protrusion falls with finer grit", "pore volume falls with finer grit",
                      "grain count is highest for the finest grit",
                      "measured wheels: more grains in the surface for grit 80 than 60 "
                      "(Figure 29)",
                      "measured wheels: lower protrusion for grit 80 than 60 (Figure 30)"}
    assert len(informative(found)) == len(found) - len(marked) == 11


def test_a_count_that_falls_over_the_first_third_is_no_s():
    """Halving from 0 to 20 % of the maximum and then rising steeply in the middle is
    not the paper's S, which is steady at the beginning; it still grows: partly."""
    t = paper_like()
    lv = t.level_of_max_percent
    s = 1.0 / (1.0 + np.exp(-(lv - 50.0) / 10.0))
    dip = np.where(lv == 20.0, -0.5, 0.0)
    t["static_grain_count_per_cm2"] = 400.0 * (1.0 + dip) + 600.0 * s
    assert verdicts(t)["grain count grows with compression in an S-shaped curve"] == "partly"


def test_pore_volume_that_keeps_falling_does_not_stay():
    t = paper_like()
    t["mean_pore_volume_mm3"] = 0.01 / (1.0 + t.compression_percent)
    assert verdicts(t)["pore volume falls until about 3 % compression, then stays"] == "not"


def test_a_fall_beyond_30_percent_that_turns_is_partly():
    """Protrusion falling from 30 to 50 % of dressing and recovering at 60 %: partly."""
    t = paper_like()
    depth = t.dressing.str.rstrip(" %").astype(float)
    bump = np.select([depth == 40.0, depth == 50.0, depth == 60.0], [-0.02, -0.04, 0.05], 0.0)
    t["mean_protrusion_mm"] = 0.1 * (1.0 + bump)
    v = verdicts(t)
    assert v["deeper dressing lowers protrusion beyond about 30 %"] == "partly"


def test_the_maximum_feasible_compression_by_grit():
    """A maximum that does not depend on the grit (ours, elastic spheres in a mould
    scaled with d) reproduces neither statement; seeds' spread is in the evidence."""
    t = paper_like()
    t["max_feasible_compression_percent"] = 5.0
    v = verdicts(t)
    assert v["maximum feasible compression grows for finer grits"] == "not"
    assert v["grits 70 and 80 reach at least 7 % compression (their protrusion maximum, "
             "Figure 22)"] == "not"
    two = pd.concat([paper_like(), paper_like().assign(seed=1)])
    two.loc[two.seed == 1, "max_feasible_compression_percent"] += 0.2
    f = {x.statement: x for x in check_findings(two)}
    evidence = f["maximum feasible compression grows for finer grits"].evidence
    assert "80: 8.10 ± 0.14" in evidence and "over 2 seeds" in evidence


def test_a_low_pressure_is_only_partly_reproduced():
    t = paper_like()
    t["pressure_psi"] /= 3.0  # rises, but to 920 PSI
    v = verdicts(t)
    assert v["pressure rises with compression, reaching 2500-3000 PSI at the maximum"] == "partly"


def test_reversed_grit_trend_is_not_reproduced():
    t = paper_like()
    t["mean_protrusion_mm"] = t["mean_protrusion_mm"] * (t.grit / 20.0) ** 2  # finer: higher
    assert verdicts(t)["protrusion falls with finer grit"] == "not"


@pytest.mark.parametrize("shape, verdict", [("linear", "partly"), ("falling", "not")])
def test_grain_count_shape(shape, verdict):
    t = paper_like()
    lv = t.level_of_max_percent
    t["static_grain_count_per_cm2"] = (100.0 + 6.0 * lv) if shape == "linear" else 700 - 6 * lv
    v = verdicts(t)
    assert v["grain count grows with compression in an S-shaped curve"] == verdict


def test_protrusion_that_keeps_rising_does_not_stay():
    t = paper_like()
    t["mean_protrusion_mm"] = 0.1 + 0.05 * t.compression_percent
    assert verdicts(t)["protrusion rises until about 3 % compression, then stays"] == "not"


def test_no_sweep_is_not_tested():
    v = verdicts(paper_like(sweep=False))
    for k in ("deeper dressing raises surface bonding strength",
              "deeper dressing raises grain count"):
        assert v[k] == "not tested"
