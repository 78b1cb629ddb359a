"""Configuration files: round trip of the defaults, and one-line errors naming the key."""

import tomllib

import pytest
from hypothesis import given, strategies as st

from virtualwheel.config import ConfigError, RunConfig, config_from_dict, load_config, show_config
from virtualwheel.quantities import UNITS, QuantityError, parse_quantity
from virtualwheel.units import HOUR, MM, MINUTE


def test_the_shown_defaults_read_back_as_the_defaults():
    cfg = config_from_dict(tomllib.loads(show_config()))
    assert cfg == RunConfig()


def test_quantities_with_units():
    cfg = config_from_dict({
        "firing": {"time": "10 h", "specific_bonding_force": "500 N/mm²"},
        "dressing": {"depth": "0.1 mm", "dresser_speed": "200 mm/min", "weakening": False},
        "compression": {"levels_of_max": ["0 %", "50 %"], "pressure_limit": "5000 psi"},
        "recipe": {"grain_fraction": "50 %"},
        "run": {"compression": "4 %"},
        "grains": {"mean": "0.3 mm", "sigma": "0.01 mm", "min": "0.28 mm", "max": "0.33 mm"},
        "mould": {"youngs_modulus": "70 GPa", "poisson_ratio": 0.33},
    })
    assert cfg.mould.youngs_modulus == pytest.approx(70e9) and cfg.mould.poisson_ratio == 0.33
    assert cfg.firing.time == pytest.approx(10 * HOUR)
    assert cfg.firing.specific_bonding_force == pytest.approx(500e6)
    assert cfg.dressing.depth == pytest.approx(0.1 * MM) and cfg.dressing.depth_percent is None
    assert cfg.dressing.dresser_speed == pytest.approx(200 * MM / MINUTE)
    assert cfg.compression.levels_of_max_percent == (0.0, 50.0)
    assert cfg.compression.pressure_limit == pytest.approx(5000 * 6894.757)
    assert cfg.recipe.grain_fraction == pytest.approx(0.5)
    assert cfg.run.compression_percent == 4.0 and cfg.run.compression_of_max_percent is None
    assert cfg.grains.distribution().d_mean == pytest.approx(0.3 * MM)


@pytest.mark.parametrize("data, words", [
    ({"firing": {"tme": "20 h"}}, "[firing] tme: unknown key"),
    ({"firng": {}}, "unknown section [firng]"),
    ({"firing": {"time": "20 mm"}}, "[firing] time: unit 'mm' does not fit a time"),
    ({"firing": {"time": 20}}, "[firing] time: 20 needs a unit"),
    ({"dressing": {"lead": "-0.1 mm"}}, "[dressing] dressing lead -0.0001 must be positive"),
    ({"dressing": {"depth": "deep"}}, "[dressing] depth: 'deep' is neither"),
    ({"recipe": {"grain_fraction": "120 %"}}, "[recipe] grain_fraction: '120 %' is not a fraction"),
    ({"recipe": {"grain_fraction": "60 %", "bond_fraction": "50 %"}}, "[recipe] grain + bond"),
    ({"packing": {"n_edge": 2.5}}, "[packing] n_edge: expected a whole number"),
    ({"dressing": {"weakening": "yes"}}, "[dressing] weakening: expected true or false"),
    ({"sample": {"marking": "Q46K5V"}}, "[sample]"),
    ({"grains": {"mean": "0.3 mm"}}, "[grains] give all four"),
    ({"compression": {"inertial_number": -1.0}}, "[compression] inertial_number"),
    ({"compression": {"core_criterion": "walls"}}, "[compression] core_criterion"),
    ({"mould": {"poisson_ratio": 0.7}}, "[mould] Poisson ratio 0.7"),
    ({"mould": {"youngs_modulus": "-1 GPa"}}, "[mould] Young's modulus"),
])
def test_errors_name_the_key(data, words):
    with pytest.raises(ConfigError) as err:
        config_from_dict(data, "my.toml")
    msg = str(err.value)
    assert msg.startswith("my.toml: ") and words in msg and "\n" not in msg


def test_files(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[dressing]\ndepth = "30 %"\n')
    assert load_config(f).dressing.depth_percent == 30.0
    f.write_text("[dressing\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)
    with pytest.raises(ConfigError, match="no such configuration file"):
        load_config(tmp_path / "missing.toml")


@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False), st.sampled_from(
    [(k, u) for k, units in UNITS.items() for u in units]))
def test_any_number_with_a_unit_of_its_kind_parses(x, kind_unit):
    kind, unit = kind_unit
    assert parse_quantity(f"{x!r} {unit}", kind) == pytest.approx(x * UNITS[kind][unit])


@given(st.text(max_size=20))
def test_any_text_parses_or_fails_cleanly(text):
    try:
        parse_quantity(text, "length")
    except QuantityError as exc:
        assert "\n" not in str(exc)
