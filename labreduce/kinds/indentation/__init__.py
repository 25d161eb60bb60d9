"""The indentation experiment kind (``characterisation/indentation/``): Oliver-Pharr analysis of nano-indentation
load-displacement curves into E and H per indent and per material (thesis Section 2.3.4, Table 2-5).

- :mod:`.schema`: what is read (the instrument exports) and the settings;
- :mod:`.reduction`: Eqs 2-1 to 2-4 and the curve analysis, pure functions;
- :mod:`.result`: :class:`IndentationResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plots.

Importing the package registers the kind and its ``labreduce reduce indentation`` options.
"""
from __future__ import annotations

from pathlib import Path

from labreduce.kinds.indentation.reduction import analyse_curve
from labreduce.kinds.indentation.result import IndentationResult
from labreduce.kinds.indentation.schema import KNOWN_SETTINGS, SCHEMA, check_settings, read_curves
from labreduce.kinds.registry import ExperimentKind, register

__all__ = ["reduce_indentation", "IndentationResult", "KIND"]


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


KIND = register(ExperimentKind(
    name="indentation", title="Nano-indentation: Young's modulus and hardness (Oliver-Pharr)",
    reduce=reduce_indentation, schema=SCHEMA, folder="characterisation/indentation", order=6,
    add_arguments=add_arguments, settings_from_args=settings_from_args,
    help="Fit the unloading branch of every load-displacement curve (CSV/TXT per indent, or one XLSX sheet per "
         "indent) with the Oliver-Pharr power law and compute S, h_c, A (Eq 2-2), E_r (Eq 2-1), E (Eq 2-3) and "
         "H (Eq 2-4); mean and CV per material (Table 2-5). Curves with a negative unloading slope or pop-ins are "
         "flagged and excluded.",
    extra={"path_help": "a load-displacement export (CSV/TXT per indent, or XLSX with one sheet per indent) or a "
                        "folder of them (material sub-folders allowed)",
           "settings": lambda: set(KNOWN_SETTINGS), "measures_materials": True}))
