"""The entry of the ``indentation`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/indentation/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

from labreduce.kinds.indentation.reduction import analyse_curve
from labreduce.kinds.indentation.result import IndentationResult
from labreduce.kinds.indentation.schema import KNOWN_SETTINGS, SCHEMA, check_settings, read_curves

__all__ = ["reduce_indentation", "IndentationResult"]


def reduce_indentation(path: str | Path, **settings) -> IndentationResult:
    """Read every load-displacement export under ``path`` and run the Oliver-Pharr analysis on each.

    Settings (see :data:`~labreduce.kinds.indentation.reduction.DEFAULT_SETTINGS`): ``k_ind``, ``epsilon``,
    ``beta``, ``E_ind_GPa``, ``nu_ind``, ``nu``, fit range, pop-in detection, ``exclude_pop_ins``,
    ``reference_load_mN``; plus ``instrument_max_load_mN``.
    """
    s, unknown, max_load_N = check_settings(settings)
    curves = read_curves(path, max_load_N)
    result = IndentationResult(kind="indentation", settings={**s, "instrument_max_load_mN": max_load_N * 1e3},
                               flags=unknown)
    seen = set()
    for c in curves:
        if c.file not in seen:
            result.files.append(Path(c.file))
            seen.add(c.file)
        result.flags.extend(c.flags)
        r, fl = analyse_curve(c, s)
        result.indents.append(r)
        result.curves.append(c)
        result.flags.extend(fl)
    return result


def add_arguments(p) -> None:
    """``labreduce reduce indentation`` options: the Oliver-Pharr constants."""
    g = p.add_argument_group("Oliver-Pharr constants (the thesis gives none; defaults: ideal Berkovich diamond)")
    g.add_argument("--nu", type=float, metavar="NU", help="sample Poisson ratio (default 0.25)")
    g.add_argument("--k-ind", type=float, metavar="K", help="area function A = K h_c^2 (default 24.5)")
    g.add_argument("--E-ind", type=float, metavar="GPA", help="indenter modulus (default 1141 GPa)")
    g.add_argument("--nu-ind", type=float, metavar="NU", help="indenter Poisson ratio (default 0.07)")
    g.add_argument("--reference-load", type=float, metavar="MN",
                   help="maximum load whose indents give the material's E and H (default 25 mN, as the thesis)")
    g.add_argument("--keep-pop-ins", action="store_true", help="keep indents with pop-ins in the means")


def settings_from_args(args) -> dict:
    s = {}
    for attr, key in (("nu", "nu"), ("k_ind", "k_ind"), ("E_ind", "E_ind_GPa"), ("nu_ind", "nu_ind"),
                      ("reference_load", "reference_load_mN")):
        v = getattr(args, attr, None)
        if v is not None:
            s[key] = v
    if getattr(args, "keep_pop_ins", False):
        s["exclude_pop_ins"] = False
    return s
