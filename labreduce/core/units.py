"""The package's one pint unit registry, and helpers to cross the unit boundary.

Inputs, kernel files and reports carry units; computations inside use plain SI floats. Convert at the edge with
:func:`to_si` / :func:`from_si`.
"""
from __future__ import annotations

import pint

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
