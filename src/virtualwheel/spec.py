"""Wheel specification: an ISO 525 marking -> a typed, frozen :class:`WheelSpec`.

A marking reads ``[prefix] abrasive grit grade [structure] bond [suffix]``
(docs/model.md §1), e.g. ``A46K5V``, ``C30L5V``, ``51A46K5VBE``, ``40A 60 K 7 V A1``.
Spaces between fields are allowed and ignored; letters may be given in lower case.

Material defaults carry their source. All values are SI (Pa, kg/m³).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = [
    "ABRASIVES",
    "BONDS",
    "Abrasive",
    "Bond",
    "MarkingError",
    "WheelSpec",
    "parse_marking",
    "grain_fraction_of_structure",
    "structure_for_grain_fraction",
]

GRIT_RANGE = (8, 1200)
"""Sieve numbers ISO 525 / FEPA F and ANSI B74.12 define for bonded abrasives."""

STRUCTURE_RANGE = (0, 18)
"""Structure numbers in use: 0 (dense) ... 18 (open), docs/model.md §1."""


class MarkingError(ValueError):
    """A wheel marking that cannot be read; the message names the field at fault."""


@dataclass(frozen=True)
class Abrasive:
    """An abrasive grain material."""

    code: str
    name: str
    density: float  # kg/m³
    youngs_modulus: float  # Pa
    poisson_ratio: float
    source: str


@dataclass(frozen=True)
class Bond:
    """A bond material; only the vitrified bond carries DEM properties."""

    code: str
    name: str
    density: float | None  # kg/m³
    youngs_modulus: float | None  # Pa
    poisson_ratio: float | None
    source: str

    @property
    def is_modelled(self) -> bool:
        return self.youngs_modulus is not None


_CORUNDUM = Abrasive(
    "A", "aluminium oxide (corundum)", 3950.0, 400e9, 0.3,
    "density: typical handbook value for fused alumina (3.95 g/cm³, docs/model.md §1); modulus and Poisson ratio: the paper's Table 1 "
    "(400 GPa, 0.3; the paper's value for the grain)",
)
_SIC = Abrasive(
    "C", "silicon carbide", 3210.0, 400e9, 0.3,
    "density: handbook value (3.21 g/cm³, docs/model.md §1); modulus: the paper's "
    "Table 1 (400 GPa, SiC)",
)
_CBN = Abrasive(
    "CBN", "cubic boron nitride", 3480.0, 909e9, 0.12,
    "density: handbook value (3.48 g/cm³, docs/model.md §1); modulus 909 GPa and "
    "Poisson ratio 0.12: typical published values for polycrystalline cBN grains",
)
_DIAMOND = Abrasive(
    "D", "diamond", 3520.0, 1050e9, 0.1,
    "density: handbook value (3.52 g/cm³, docs/model.md §1); modulus 1050 GPa, "
    "Poisson ratio 0.1: the usual values for single-crystal diamond",
)
_ZIRCONIA_ALUMINA = Abrasive(
    "Z", "zirconia alumina", 4300.0, 350e9, 0.3,
    "density 4.3 g/cm³ and modulus 350 GPa: typical values for 25-40 % ZrO2 "
    "eutectic alumina; only the density enters the model",
)

ABRASIVES: dict[str, Abrasive] = {
    # aluminium oxide and its maker variants (white, pink, regular, semi-friable ...)
    "A": _CORUNDUM, "WA": _CORUNDUM, "PA": _CORUNDUM, "RA": _CORUNDUM,
    "SA": _CORUNDUM, "DA": _CORUNDUM, "MA": _CORUNDUM,
    # silicon carbide: black, green
    "C": _SIC, "GC": _SIC, "SC": _SIC,
    # cubic boron nitride
    "CBN": _CBN, "CB": _CBN, "B": _CBN,
    # diamond
    "D": _DIAMOND, "SD": _DIAMOND,
    # zirconia alumina
    "Z": _ZIRCONIA_ALUMINA, "ZA": _ZIRCONIA_ALUMINA,
}

_VITRIFIED = Bond(
    "V", "vitrified", 2400.0, 6.2e9, 0.3,
    "modulus 6.2 GPa and Poisson ratio 0.3: the paper's Table 1 (clay, its ref. [29]); "
    "density 2.4 g/cm³: typical vitrified bond glass, docs/model.md §1 (a setting)",
)

BONDS: dict[str, Bond] = {
    "V": _VITRIFIED,
    "B": Bond("B", "resinoid", None, None, None, "ISO 525; not modelled"),
    "E": Bond("E", "shellac", None, None, None, "ISO 525; not modelled"),
    "M": Bond("M", "metal", None, None, None, "ISO 525; not modelled"),
    "R": Bond("R", "rubber", None, None, None, "ISO 525; not modelled"),
}

_ABRASIVE_LIST = "A, C, CBN, D, Z (also WA, PA, GC, SC, CB, B, SD, ZA)"


@dataclass(frozen=True)
class WheelSpec:
    """A parsed wheel marking."""

    marking: str
    abrasive: Abrasive
    abrasive_code: str
    grit: int
    grade: str
    structure: int | None
    bond: Bond
    prefix: str = ""
    suffix: str = ""

    @property
    def target_grain_fraction(self) -> float | None:
        """Grain volume fraction the structure number stands for (Malkin), or None."""
        if self.structure is None:
            return None
        return grain_fraction_of_structure(self.structure)


def grain_fraction_of_structure(structure: int) -> float:
    """V_g = 2 (32 - S) % (Malkin & Guo, Grinding Technology, 2nd ed., 2008, §2.2)."""
    return 0.02 * (32 - structure)


def structure_for_grain_fraction(grain_fraction: float) -> float:
    """The structure number S = 32 - V_g / 2 that a grain fraction matches (V_g in %)."""
    return 32.0 - 100.0 * grain_fraction / 2.0


def _is_number(token: str) -> bool:
    """ASCII digits only: str.isdigit() also takes '²', which int() refuses."""
    return token.isascii() and token.isdigit()


def _is_letters(token: str) -> bool:
    return token.isascii() and token.isalpha()


_TOKEN = re.compile(r"\s*(\d+|[A-Z]+|\S)", re.ASCII)


def _tokens(text: str) -> list[str]:
    """Split into runs of digits, runs of letters, and single other characters."""
    out = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:  # only trailing whitespace is left
            break
        out.append(m.group(1))
        pos = m.end()
    return out


def _what(toks: list[str], i: int) -> str:
    """The token at ``i`` quoted, or 'the end of the marking'."""
    return repr(toks[i]) if i < len(toks) else "the end of the marking"


def _fail(marking: str, message: str) -> MarkingError:
    return MarkingError(f"marking {marking!r}: {message}")


def parse_marking(marking: str) -> WheelSpec:
    """Parse an ISO 525 wheel marking.

    Raises :class:`MarkingError` with a one-line message that names the field at
    fault and what that field allows.
    """
    if not isinstance(marking, str) or not marking.strip():
        raise MarkingError("empty wheel marking: expected e.g. 'A46K5V'")
    text = marking.strip().upper()
    toks = _tokens(text)
    bad = [t for t in toks if not (_is_number(t) or _is_letters(t))]
    if bad:
        raise _fail(marking, f"{bad[0]!r} is not allowed: a marking holds letters, digits and spaces")
    i = 0
    prefix = ""
    if _is_number(toks[i]):
        prefix = toks[i]
        i += 1
    if i >= len(toks):
        raise _fail(marking, f"no abrasive after the prefix: expected {_ABRASIVE_LIST}")
    abrasive_code = toks[i]
    if abrasive_code not in ABRASIVES:
        raise _fail(marking, f"{abrasive_code!r} is not an abrasive: expected {_ABRASIVE_LIST}")
    i += 1
    if i >= len(toks) or not _is_number(toks[i]):
        raise _fail(marking, f"{_what(toks, i)} is not a grit: expected a sieve number "
                    f"{GRIT_RANGE[0]}-{GRIT_RANGE[1]} after the abrasive")
    grit = int(toks[i])
    if not GRIT_RANGE[0] <= grit <= GRIT_RANGE[1]:
        raise _fail(marking, f"grit {grit} is out of range: expected {GRIT_RANGE[0]}-{GRIT_RANGE[1]}")
    i += 1
    if i >= len(toks) or not _is_letters(toks[i]):
        raise _fail(marking, f"{_what(toks, i)} is not a grade: expected one letter "
                    "A (soft) ... Z (hard)")
    letters = toks[i]
    grade = letters[0]
    rest = letters[1:]
    i += 1
    structure: int | None = None
    if not rest and i < len(toks) and _is_number(toks[i]):
        structure = int(toks[i])
        if not STRUCTURE_RANGE[0] <= structure <= STRUCTURE_RANGE[1]:
            raise _fail(marking, f"structure {structure} is out of range: expected "
                        f"{STRUCTURE_RANGE[0]} (dense) ... {STRUCTURE_RANGE[1]} (open)")
        i += 1
    if not rest:
        if i >= len(toks) or not _is_letters(toks[i]):
            raise _fail(marking, f"{_what(toks, i)} is not a bond: expected "
                        f"{', '.join(BONDS)} (vitrified, resinoid, shellac, metal, rubber)")
        rest = toks[i]
        i += 1
    bond_code = rest[0]
    if bond_code not in BONDS:
        raise _fail(marking, f"{bond_code!r} is not a bond: expected {', '.join(BONDS)} "
                    "(vitrified, resinoid, shellac, metal, rubber)")
    suffix = rest[1:] + "".join(toks[i:])
    return WheelSpec(
        marking=marking.strip(),
        abrasive=ABRASIVES[abrasive_code],
        abrasive_code=abrasive_code,
        grit=grit,
        grade=grade,
        structure=structure,
        bond=BONDS[bond_code],
        prefix=prefix,
        suffix=suffix,
    )
