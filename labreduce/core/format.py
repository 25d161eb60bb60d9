"""The one number format of every report.

Every number a report prints (table cells, paragraph text written by a reduction, the settings table, the campaign
summary) goes through :func:`fmt_number`, so the PDF never disagrees with the JSON the CLI prints except by the one,
documented rounding. Reductions that write numbers into :class:`~labreduce.reports.Paragraph` text must call it
too (``f"slope {fmt_number(fit.slope)}"``), never ``f"{x:.3f}"``.

The rule
--------
* ``None``, NaN -> ``"–"`` (en dash); ``±inf`` -> ``"inf"`` / ``"-inf"``.
* ``bool`` -> ``"yes"`` / ``"no"``; integers (Python or numpy) -> all digits, no separator.
* floats are rounded to ``sig`` significant digits (default 4) with round-half-even on the binary value (Python's
  ``format(x, ".4g")``), trailing zeros dropped. Magnitudes in [1e-3, 1e5) print in positional notation
  (``0.01234``, ``1234``, ``1.5``); others in scientific notation with a Unicode exponent, ``1.234×10⁻⁵``.
* The minus sign is ASCII ``-`` so a reader can search the PDF for what the JSON says.
"""
from __future__ import annotations

import math
import numbers
import re
from fractions import Fraction
from pathlib import Path

import numpy as np

from labreduce.core.units import HEADER_UNITS, ureg

DEFAULT_SIG = 4
_SUPERSCRIPT = str.maketrans("0123456789-+", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺")


def fmt_number(value, sig: int = DEFAULT_SIG) -> str:
    """Format one number for a report (see the module docstring for the rule).

    Parameters
    ----------
    value : float, int, bool, numpy scalar or None
        The number. Anything else is returned as ``str(value)``.
    sig : int
        Significant digits of floats (default 4).

    Returns
    -------
    str
        e.g. ``fmt_number(0.0123456) == "0.01235"``, ``fmt_number(1.5e-7) == "1.5×10⁻⁷"``,
        ``fmt_number(12) == "12"``, ``fmt_number(float("nan")) == "–"``.
    """
    if value is None:
        return "–"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (numbers.Integral, np.integer)):
        return str(int(value))
    if not isinstance(value, (numbers.Real, np.floating)):
        return str(value)
    v = float(value)
    if math.isnan(v):
        return "–"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    if v == 0.0:
        return "0"
    mantissa, _, exp = f"{v:.{sig - 1}e}".partition("e")
    e = int(exp)
    if -3 <= e < 5:
        s = f"{v:.{sig}g}"
        if "e" in s:  # rounding carried across a power of ten, e.g. 99999.5 with sig=4
            s = f"{float(s):.0f}"
        return s
    if "." in mantissa:
        mantissa = mantissa.rstrip("0").rstrip(".")
    return f"{mantissa}×10{str(e).translate(_SUPERSCRIPT)}"


def fmt_interval(lo, hi, sig: int = DEFAULT_SIG) -> str:
    """A confidence interval as ``[lo, hi]`` with :func:`fmt_number` on both ends."""
    return f"[{fmt_number(lo, sig)}, {fmt_number(hi, sig)}]"


def fmt_pm(value, err, sig: int = DEFAULT_SIG) -> str:
    """``value ± err`` with :func:`fmt_number` on both (``err`` = a standard error or half-width)."""
    if err is None or (isinstance(err, float) and math.isnan(err)):
        return fmt_number(value, sig)
    return f"{fmt_number(value, sig)} ± {fmt_number(err, sig)}"


def fmt_value(value, sig: int = DEFAULT_SIG) -> str:
    """Any setting-like value: numbers via :func:`fmt_number`, lists joined, dicts as ``k=v``, paths by name."""
    if isinstance(value, (list, tuple, np.ndarray)):
        return ", ".join(fmt_value(v, sig) for v in value)
    if isinstance(value, dict):
        return ", ".join(f"{k}={fmt_value(v, sig)}" for k, v in value.items())
    if isinstance(value, Path):
        return value.name
    if value is None or isinstance(value, (numbers.Number, np.generic)):
        return fmt_number(value, sig)
    return str(value)


# ------------------------------------------------------------------------------------------------ units, labels
#
# One way to print a unit (issue 19): pint's pretty format ("kg/m³", "m³/s", "µm", "1/m⁰⋅⁷/s"), dimensionless as
# "-", exponents rounded to sensible values (a fitted exponent 0.825806 prints as 0.826, 0.6999999 as 0.7).
# core.units parses unit text; this module only prints.

_DIMENSIONLESS = {"", "-", "–", "1", "dimensionless", "[-]", "none", "si"}
_EXPONENT_DECIMALS = 3


def _round_exponent(e: float):
    """An exponent as printed: an integer, a fraction with a denominator up to 10 when within 10⁻⁴ of one
    (as a 3-decimal float), else rounded to 3 decimals."""
    if abs(e - round(e)) < 1e-6:
        return int(round(e))
    f = Fraction(e).limit_denominator(10)
    if abs(float(f) - e) < 1e-4:
        return round(float(f), _EXPONENT_DECIMALS)
    return round(e, _EXPONENT_DECIMALS)


def format_unit(unit) -> str:
    """A unit as every report prints it: pint's pretty format with µm, superscript exponents and rounded
    non-integer exponents; dimensionless as ``"-"``.

    Parameters
    ----------
    unit : str or pint.Unit
        e.g. ``"kg/m^3"``, ``"um"``, ``"m^-0.7*s^-1"``, ``"kg*s^0.825806*m^-1.88709"``.

    Returns
    -------
    str
        ``"kg/m³"``, ``"µm"``, ``"1/m⁰⋅⁷/s"``, ``"kg·s⁰⋅⁸²⁶/m¹⋅⁸⁸⁷"``; text pint cannot read is returned as given
        (with ``um`` written ``µm``).
    """
    if unit is None:
        return "-"
    if not isinstance(unit, str):
        unit = str(unit)
    text = unit.strip()
    if text.lower() in _DIMENSIONLESS:
        return "-"
    if text in ("%", "percent", "pct"):
        return "%"
    text = text.replace("µ", "u").replace("μ", "u")
    try:
        u = ureg.Unit(text)
    except Exception:  # noqa: BLE001 - "m3/s": a power written without its caret
        try:
            u = ureg.Unit(re.sub(r"(?<=[A-Za-z])(\d+)", r"^\1", text))
        except Exception:  # noqa: BLE001 - anything pint cannot read is printed as written
            return unit.strip()
    items = {name: _round_exponent(float(e)) for name, e in u._units.items()}
    items = {k: v for k, v in items.items() if v != 0}
    if not items:
        return "-"
    expr = "*".join(f"{k}**{v}" for k, v in items.items())
    out = format(ureg.Unit(expr), "~P")
    return out.replace("μ", "µ") or "-"


_ACRONYMS = {"cv": "CV", "psd": "PSD", "pbm": "PBM", "dem": "DEM", "cfd": "CFD", "edx": "EDX", "aic": "AIC",
             "aicc": "AICc", "bic": "BIC", "rss": "RSS", "se": "SE", "ci": "CI", "ci95": "95 % CI", "sd": "SD",
             "id": "ID", "bet": "BET", "r2": "R²", "n": "n"}
_SYMBOLS = {"sigma_g", "d_max", "e_a", "e_b", "b_sp", "v_p0", "x_prime"}  # symbols whose suffix is no unit
_IDENTIFIER = re.compile(r"^[a-z][a-z0-9]*(_[A-Za-z0-9]+)+$")


def split_unit_suffix(key: str) -> tuple[str, str]:
    """``"envelope_density_kg_m3"`` -> ``("envelope_density", "kg/m^3")`` by the sheet-header suffix convention
    (:data:`labreduce.core.units.HEADER_UNITS`); no known suffix -> ``(key, "")``."""
    parts = str(key).split("_")
    for n in (2, 1):
        if len(parts) > n and "_".join(parts[-n:]) in HEADER_UNITS:
            return "_".join(parts[:-n]), HEADER_UNITS["_".join(parts[-n:])]
    return str(key), ""


def label(identifier: str) -> str:
    """A raw identifier as a reader's label: ``envelope_density_cv`` -> ``"envelope density CV"``; text that is
    not a snake_case identifier (``"D[4,3]"``, ``"v_p0"`` symbols with one short part) is returned as given."""
    s = str(identifier)
    # a first part of one or two letters is a symbol with a subscript (R_bb, c_cyc, E_cv, v_p0), not words
    if s in _SYMBOLS or not _IDENTIFIER.match(s) or len(s.split("_")[0]) <= 2:
        return s
    return " ".join(_ACRONYMS.get(w.lower(), w) for w in s.split("_"))


def column_label(key: str) -> str:
    """A column or quantity key with its unit: ``"gas_velocity_m_s"`` -> ``"gas velocity [m/s]"``; a key
    without a unit suffix gets only its :func:`label`."""
    name, unit = split_unit_suffix(key)
    if not unit or name == key or key in _SYMBOLS:
        return label(key)
    return f"{label(name)} [{format_unit(unit)}]"


def fmt_measured(value, err=None, lo=None, hi=None) -> str:
    """A result as people read it: rounded to its uncertainty (GUM 7.2.6: the uncertainty to two significant
    digits, the value to the same decimal place). ``err`` is a standard error; without it, the half-width of the
    interval ``[lo, hi]``; without either, :func:`fmt_number`. The JSON keeps the exact numbers.

    ``fmt_measured(0.09999, 0.012) == "0.100 ± 0.012"``; ``fmt_measured(2345.6, 120) == "2350 ± 120"``;
    ``fmt_measured(1.2e-5, 3.4e-7) == "(1.200 ± 0.034)×10⁻⁵"``.
    """
    if err is None and lo is not None and hi is not None and _finite(lo) and _finite(hi):
        err = abs(float(hi) - float(lo)) / 2
    if not (_finite(value) and _finite(err)) or float(err) <= 0:
        return fmt_number(value)
    v, u = float(value), float(err)
    e_u = math.floor(math.log10(u)) - 1  # the decimal place of the uncertainty's second digit
    e_v = math.floor(math.log10(abs(v))) if v != 0 else e_u
    if -3 <= e_v < 5 and e_u >= -6:
        places = max(0, -e_u)
        return f"{round(v, -e_u):.{places}f} ± {round(u, -e_u):.{places}f}"
    scale = 10.0 ** e_v
    places = max(0, e_v - e_u)
    sup = str(e_v).translate(_SUPERSCRIPT)
    return f"({v / scale:.{places}f} ± {u / scale:.{places}f})×10{sup}"


def _finite(x) -> bool:
    return isinstance(x, (numbers.Real, np.floating)) and not isinstance(x, bool) and math.isfinite(float(x))
