"""The indentation experiment kind (``characterisation/indentation/``): Oliver-Pharr analysis of nano-indentation
load-displacement curves into E and H per indent and per material (thesis Section 2.3.4, Table 2-5).

- :mod:`.schema`: what is read (the instrument exports) and the settings;
- :mod:`.reduction`: Eqs 2-1 to 2-4 and the curve analysis, pure functions;
- :mod:`.result`: :class:`IndentationResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plots.

- :mod:`.entry`: ``reduce_indentation`` and the ``labreduce reduce indentation`` options.

This module registers the kind by reference (nothing of the kind is imported until it is used).
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.indentation.entry"

KIND = register(ExperimentKind(
    name="indentation", title="Nano-indentation: Young's modulus and hardness (Oliver-Pharr)",
    reduce=f"{_ENTRY}:reduce_indentation", schema=None,  # instrument exports, no data-entry workbook
    folder="characterisation/indentation", order=6, add_arguments=f"{_ENTRY}:add_arguments",
    settings_from_args=f"{_ENTRY}:settings_from_args",
    help="Fit the unloading branch of every load-displacement curve (CSV/TXT per indent, or one XLSX sheet per "
         "indent) with the Oliver-Pharr power law and compute S, h_c, A (Eq 2-2), E_r (Eq 2-1), E (Eq 2-3) and "
         "H (Eq 2-4); mean and CV per material (Table 2-5). Curves with a negative unloading slope or pop-ins are "
         "flagged and excluded.",
    extra={"path_help": "a load-displacement export (CSV/TXT per indent, or XLSX with one sheet per indent) or a "
                        "folder of them (material sub-folders allowed)",
           "settings": f"{_ENTRY}:KNOWN_SETTINGS", "measures_materials": True}))

__all__ = ["reduce_indentation", "IndentationResult", "KIND"]
__getattr__ = forward_attributes(_ENTRY, ("reduce_indentation", "IndentationResult"))
