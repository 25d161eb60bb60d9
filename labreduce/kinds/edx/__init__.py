"""The edx experiment kind (``characterisation/edx/``): element mass fractions per spectrum into the mean
composition and the Mn/O mass ratio per material against the stoichiometric manganese oxides (thesis Section
2.3.1, Table 2-1).

- :mod:`.schema`: the data-entry workbook and reading it (statistics rows, material names);
- :mod:`.reduction`: atomic masses, stoichiometry, mixture inversion and the spectra checks, pure functions;
- :mod:`.result`: :class:`EdxResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plot.

- :mod:`.entry`: ``reduce_edx`` and the ``labreduce reduce edx`` option.

This module registers the kind by reference (nothing of the kind is imported until it is used).
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.edx.entry"

KIND = register(ExperimentKind(
    name="edx", title="EDX composition and Mn/O ratio", reduce=f"{_ENTRY}:reduce_edx",
    schema="labreduce.kinds.edx.schema:SCHEMA", folder="characterisation/edx", order=7,
    add_arguments=f"{_ENTRY}:add_arguments", settings_from_args=f"{_ENTRY}:settings_from_args",
    help="Average element mass fractions over spectra and compare the Mn/O mass ratio with the stoichiometric "
         "manganese oxides (Table 2-1).",
    extra={"settings": f"{_ENTRY}:DEFAULT_SETTINGS", "measures_materials": True}))

__all__ = ["reduce_edx", "EdxResult", "SCHEMA", "KIND"]
__getattr__ = forward_attributes(_ENTRY, ("reduce_edx", "EdxResult", "SCHEMA"))
