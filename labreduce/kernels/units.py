"""Units of kernel files: pint unit strings to SI factors and dimensions, compared with a tolerance.

Parameters and validity ranges are written as value + unit string; everything inside labreduce is plain SI floats.
Dimensions are pint dimensionality dicts over ``[mass]``, ``[length]``, ``[time]`` (``{}`` is dimensionless).
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from labreduce.core.units import Q_, check_unit_string

DIMENSIONLESS_ALIASES = {"", "-", "1", "dimensionless", "none"}


def is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def unit_text(u) -> str:
    return "" if u is None else str(u).strip()


def unit_factor(unit: str) -> float:
    """SI value of one ``unit`` (multiplicative units only); raises on an unknown unit."""
    u = unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return 1.0
    q = Q_(1.0, check_unit_string(u))  # the grammar first: pint evaluates unit strings as arithmetic
    if not q._is_multiplicative:
        raise ValueError(f"offset unit '{u}' not allowed for a parameter")
    return float(q.to_base_units().magnitude)


def scale_exact(value: float, factor: float) -> float:
    """value × factor, dividing by the reciprocal when it is a whole number (80 µm -> 8e-05, not
    7.999999999999999e-05), so decimal prefixes convert to the nearest float."""
    if 0 < abs(factor) < 1:
        r = 1.0 / factor
        rr = round(r)
        if rr != 0 and abs(r - rr) <= 1e-9 * abs(r):
            return value / rr
    return value * factor


def parse_dimension(unit: str) -> dict:
    """Pint dimensionality of ``unit`` as a plain dict (``{}`` for dimensionless); raises on an unknown unit."""
    u = unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return {}
    q = Q_(1.0, check_unit_string(u))
    return {k: float(v) for k, v in dict(q.dimensionality).items() if v != 0}


def to_si(value: float, unit: str) -> float:
    u = unit_text(unit)
    if u.lower() in DIMENSIONLESS_ALIASES:
        return float(value)
    q = Q_(1.0, check_unit_string(u))
    if not q._is_multiplicative:  # degC and the like: let pint add the offset
        return float(Q_(value, u).to_base_units().magnitude)
    return float(scale_exact(float(value), float(q.to_base_units().magnitude)))


def same_dimension(a: Mapping, b: Mapping, tol: float = 1e-5) -> bool:
    """Equal dimensions. The tolerance (relative, 1e-5) lets a unit written with a fitted exponent rounded to six
    significant digits (``kg*s^0.751235*m^-2.13``) match the full-precision exponent it was written from."""
    keys = set(a) | set(b)
    return all(abs(float(a.get(k, 0.0)) - float(b.get(k, 0.0))) <= tol * max(1.0, abs(float(b.get(k, 0.0))))
               for k in keys)


def format_dimension(d: Mapping) -> str:
    if not d:
        return "dimensionless"
    sym = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[temperature]": "K"}
    parts = []
    for k, v in d.items():
        v = float(v)
        p = sym.get(k, k)
        parts.append(p if v == 1 else f"{p}^{v:g}")
    return " ".join(parts)

