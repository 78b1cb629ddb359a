"""The marking parser: the paper's and ISO 525's examples, errors, and properties."""

import pytest
from hypothesis import example, given, settings, strategies as st

from virtualwheel.spec import (ABRASIVES, BONDS, GRIT_RANGE, STRUCTURE_RANGE, MarkingError,
                               parse_marking)


@pytest.mark.parametrize("marking, fields", [
    ("A46K5V", ("", "A", 46, "K", 5, "V", "")),
    ("C30L5V", ("", "C", 30, "L", 5, "V", "")),
    ("51A46K5VBE", ("51", "A", 46, "K", 5, "V", "BE")),
    ("40A 60 K 7 V A1", ("40", "A", 60, "K", 7, "V", "A1")),
    ("a46kv", ("", "A", 46, "K", None, "V", "")),
    ("CBN100N5V", ("", "CBN", 100, "N", 5, "V", "")),
    ("WA 80 H 8 V", ("", "WA", 80, "H", 8, "V", "")),
])
def test_examples(marking, fields):
    s = parse_marking(marking)
    assert (s.prefix, s.abrasive_code, s.grit, s.grade, s.structure, s.bond.code, s.suffix) == fields


def test_materials_of_the_example():
    s = parse_marking("C30L5V")
    assert s.abrasive.name == "silicon carbide"
    assert s.bond.youngs_modulus == 6.2e9
    assert s.target_grain_fraction == pytest.approx(0.54)  # 2 (32 - 5) %


@pytest.mark.parametrize("marking, words", [
    ("Q46K5V", ["'Q' is not an abrasive", "A, C, CBN, D, Z"]),
    ("A5K5V", ["grit 5 is out of range", "8-1200"]),
    ("A K 5 V", ["'K' is not a grit"]),
    ("A46", ["the end of the marking is not a grade"]),
    ("A46K", ["is not a bond"]),
    ("A46K25V", ["structure 25 is out of range", "0 (dense) ... 18 (open)"]),
    ("A46K5X", ["'X' is not a bond", "V, B, E, M, R"]),
    ("A46K5V#", ["'#' is not allowed"]),
    ("", ["empty wheel marking"]),
])
def test_errors_name_the_field(marking, words):
    with pytest.raises(MarkingError) as e:
        parse_marking(marking)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg


_abrasives = st.sampled_from(sorted(ABRASIVES))
_bonds = st.sampled_from(sorted(BONDS))


@given(prefix=st.one_of(st.just(""), st.integers(1, 99).map(str)), abrasive=_abrasives,
       grit=st.integers(*GRIT_RANGE), grade=st.sampled_from("ABCDEFGHIJKLMNOPQRSTUVWXYZ"),
       structure=st.one_of(st.none(), st.integers(*STRUCTURE_RANGE)), bond=_bonds,
       suffix=st.one_of(st.just(""), st.text("ABEFX0123456789", min_size=1, max_size=3)
                        .filter(lambda t: not t[0].isdigit())),
       sep=st.sampled_from(["", " "]))
@settings(max_examples=400, deadline=None)
def test_generated_markings_parse_back(prefix, abrasive, grit, grade, structure, bond, suffix, sep):
    parts = [prefix + abrasive if not sep else prefix, abrasive if sep else "", str(grit), grade,
             "" if structure is None else str(structure), bond, suffix]
    if sep and prefix:
        parts = [prefix, abrasive] + parts[2:]
    elif sep:
        parts = [abrasive] + parts[2:]
    else:
        parts = [prefix + abrasive] + parts[2:]
    text = sep.join(p for p in parts if p)
    s = parse_marking(text)
    assert (s.prefix, s.abrasive_code, s.grit, s.grade, s.structure, s.bond.code) == \
        (prefix, abrasive, grit, grade, structure, bond)
    assert s.suffix == suffix


@given(st.text(max_size=20))
@example("Z²")  # a digit to str.isdigit(), not to int(): found by this test on CI
@example("A4²6K5V")
@example("A٤6K5V")  # an Arabic-Indic digit
@settings(max_examples=500, deadline=None)
def test_any_text_parses_or_fails_cleanly(text):
    try:
        parse_marking(text)
    except MarkingError as e:
        assert "\n" not in str(e)
