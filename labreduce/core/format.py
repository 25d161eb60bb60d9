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
from pathlib import Path

import numpy as np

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
