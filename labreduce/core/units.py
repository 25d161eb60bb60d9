"""The package's one pint unit registry, and helpers to cross the unit boundary.

Inputs, kernel files and reports carry units; computations inside use plain SI floats. Convert at the edge with
:func:`to_si` / :func:`from_si`.
"""
from __future__ import annotations

import math
import re
from typing import Any

import pint

from labreduce.core.errors import InputError

ureg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
ureg.define("barg = bar = barg")  # gauge bar: the numerical value is read as a pressure difference
ureg.define("percent_ = 0.01 = pct")
Q_ = ureg.Quantity

# Unit spellings used in sheet headers (suffixes after the last underscore).
HEADER_UNITS = {
    "g": "g", "mg": "mg", "kg": "kg", "ug": "ug",
    "um": "um", "mm": "mm", "m": "m", "cm": "cm", "nm": "nm",
    "m_s": "m/s", "mm_s": "mm/s", "km_h": "km/h",
    "kg_m3": "kg/m^3", "g_cm3": "g/cm^3", "g_ml": "g/ml",
    "Pa": "Pa", "kPa": "kPa", "bar": "bar", "barg": "barg", "mbar": "mbar",
    "C": "degC", "K": "K",
    "deg": "deg", "rad": "rad",
    "s": "s", "min": "min", "h": "h", "d": "day",
    "m3_s": "m^3/s", "m3_h": "m^3/h", "l_min": "l/min", "Nm3_h": "m^3/h",
    "g_s": "g/s", "kg_s": "kg/s", "g_min": "g/min", "kg_h": "kg/h",
    "J_m2": "J/m^2", "m2_J": "m^2/J",
    "mN": "mN", "N": "N",
    "GPa": "GPa", "MPa": "MPa",
}


def parse_unit(text: str) -> pint.Unit:
    """Parse a unit string; raises ``pint.errors.UndefinedUnitError`` when unknown."""
    return ureg.Unit(text)


def to_si(value, unit: str) -> float:
    """Convert ``value`` given in ``unit`` to a plain float in SI base units."""
    return float(Q_(value, unit).to_base_units().magnitude)


def from_si(value: float, unit: str) -> float:
    """Convert a plain SI float to ``unit`` (e.g. metres to ``"um"``)."""
    q = Q_(1.0, unit).to_base_units()
    return float(value / q.magnitude)


def convert(value, from_unit: str, to_unit: str) -> float:
    """Convert between two compatible units; raises ``pint.DimensionalityError`` otherwise."""
    return float(Q_(value, from_unit).to(to_unit).magnitude)


# ------------------------------------------------------------------------------ user-given unit strings
# pint evaluates a unit string as arithmetic ("(9**9**9) m" never returns): every unit string read from an input
# is checked against this grammar first, and only then handed to pint.
#
#   unit     := product (("/") product)*
#   product  := power (("*" | "·" | " ") power)*
#   power    := atom (("^" | "**") exponent | SUPERSCRIPT)?      (m^2, m**-1, m², m⁻¹)
#   atom     := NAME | "1" | "(" unit ")"        (at most MAX_UNIT_DEPTH parentheses deep)
#   exponent := an optional sign and a number of at most 2 digits (and 12 decimals), |exponent| <= MAX_UNIT_POWER
#
# NAME is a unit name with an optional prefix (letters, µ, Ω, °, %, and digits after the first letter: "m3" and
# "um" are names pint then looks up). No other number, operator or character is accepted.

MAX_UNIT_LENGTH = 64
MAX_UNIT_DEPTH = 2
MAX_UNIT_POWER = 12

_UNIT_TOKEN = re.compile(r"\s*(?:(?P<name>[A-Za-zµμΩ°%][A-Za-z0-9_µμΩ°]*)|(?P<sup>⁻?[¹²³⁴⁵⁶⁷⁸⁹])"
                         r"|(?P<num>[+-]?\d{1,2}(?:\.\d{1,12})?)|(?P<op>\*\*|[*/^()·]))")


class _UnitGrammar:
    def __init__(self, text: str):
        self.text = text
        self.tokens: list[tuple[str, str]] = []
        pos, s = 0, text.rstrip()
        while pos < len(s):
            m = _UNIT_TOKEN.match(s, pos)
            if not m or m.end() == pos:
                raise ValueError(f"unexpected character {s[pos:].lstrip()[:1]!r}")
            kind = m.lastgroup
            gap = m.start(kind) > pos  # blanks between two atoms multiply ("kg m")
            if gap and self.tokens and kind in ("name", "num") or gap and kind == "op" and m.group(kind) == "(":
                if self.tokens and self.tokens[-1][0] != "op" or self.tokens and self.tokens[-1][1] == ")":
                    self.tokens.append(("op", "*"))
            self.tokens.append((kind, m.group(kind)))
            pos = m.end()
        self.i = 0

    def peek(self) -> tuple[str, str] | None:
        return self.tokens[self.i] if self.i < len(self.tokens) else None

    def take(self) -> tuple[str, str]:
        t = self.peek()
        if t is None:
            raise ValueError("unit ends early")
        self.i += 1
        return t

    def unit(self, depth: int) -> None:
        self.product(depth)
        while self.peek() == ("op", "/"):
            self.take()
            self.product(depth)

    def product(self, depth: int) -> None:
        self.power(depth)
        while self.peek() in (("op", "*"), ("op", "·")):
            self.take()
            self.power(depth)

    def power(self, depth: int) -> None:
        self.atom(depth)
        if self.peek() is not None and self.peek()[0] == "sup":  # m², m⁻¹
            self.take()
            return
        if self.peek() in (("op", "^"), ("op", "**")):
            self.take()
            kind, val = self.take()
            if kind != "num" or abs(float(val)) > MAX_UNIT_POWER:
                raise ValueError(f"exponent {val!r} is not a number within ±{MAX_UNIT_POWER}")

    def atom(self, depth: int) -> None:
        kind, val = self.take()
        if kind == "name":
            return
        if kind == "num" and val == "1":
            return
        if (kind, val) == ("op", "("):
            if depth >= MAX_UNIT_DEPTH:
                raise ValueError(f"parentheses nested more than {MAX_UNIT_DEPTH} deep")
            self.unit(depth + 1)
            if self.take() != ("op", ")"):
                raise ValueError("unbalanced parentheses")
            return
        raise ValueError(f"{val!r} where a unit name was expected")


def check_unit_string(text: Any, what: str = "unit") -> str:
    """Check a unit string from an input file against the unit grammar (above) before pint parses it.

    Returns the stripped text; raises :class:`~labreduce.core.errors.InputError` (exit 2, caller adds the
    location with ``.located(...)``) for anything else: numbers, arithmetic, deep parentheses, huge powers.
    Whether the names exist is pint's question, asked afterwards.
    """
    if not isinstance(text, str):
        raise InputError(f"{what} is not text", expected="a unit such as m/s or kg/m^3", got=text)
    s = text.strip()
    if len(s) > MAX_UNIT_LENGTH:
        raise InputError(f"{what} longer than {MAX_UNIT_LENGTH} characters", expected="a unit such as m/s",
                         got=s[:40] + "...")
    if not s:
        return s
    try:
        g = _UnitGrammar(s)
        g.unit(0)
        if g.peek() is not None:
            raise ValueError(f"unexpected {g.peek()[1]!r}")
    except ValueError as e:
        raise InputError(f"{what} is not a unit expression ({e})", expected="unit names with prefixes, powers "
                         "(^2, **-1), * and / (for example kg/m^3, m^2/J, 1/s)", got=s) from None
    return s


_QUANTITY = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d{1,3})?)\s*(.*?)\s*$", re.S)


def check_quantity_string(text: Any, what: str = "quantity") -> tuple[float, str]:
    """Split a user-given quantity (``"300 um"``, ``"2.5e-3 m"``) into a number and a checked unit string
    (:func:`check_unit_string`), never letting pint evaluate the text; InputError otherwise."""
    m = _QUANTITY.match(text) if isinstance(text, str) and len(text) <= 2 * MAX_UNIT_LENGTH else None
    if not m:
        raise InputError(f"{what} is not a number with a unit", expected="for example 300 um or 2.5 mm",
                         got=str(text)[:80])
    value = float(m.group(1))
    if not math.isfinite(value):
        raise InputError(f"{what} is not finite", expected="a finite number", got=text)
    return value, check_unit_string(m.group(2), what=f"unit of the {what}")
