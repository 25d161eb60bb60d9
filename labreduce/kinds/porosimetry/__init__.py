"""The porosimetry experiment kind (``characterisation/porosimetry/``): mercury porosimetry summaries into the
envelope (particle), skeletal and bulk density and the porosity per material (thesis Table 2-4).

- :mod:`.schema`: the data-entry workbook (one row per run);
- :mod:`.reduction`: the density relations and the per-run reduction, pure functions;
- :mod:`.result`: :class:`PorosimetryResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plot.

- :mod:`.entry`: ``reduce_porosimetry``.

This module registers the kind by reference (nothing of the kind is imported until it is used).
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.porosimetry.entry"

KIND = register(ExperimentKind(
    name="porosimetry", title="Mercury porosimetry: particle density and porosity",
    reduce=f"{_ENTRY}:reduce_porosimetry", schema="labreduce.kinds.porosimetry.schema:SCHEMA",
    folder="characterisation/porosimetry", order=5,
    help="Reduce mercury porosimetry summaries (one row per run) into envelope, skeletal and bulk density and "
         "porosity per material (Table 2-4).",
    extra={"settings": f"{_ENTRY}:DEFAULT_SETTINGS", "measures_materials": True}))

__all__ = ["reduce_porosimetry", "PorosimetryResult", "SCHEMA", "KIND"]
__getattr__ = forward_attributes(_ENTRY, ("reduce_porosimetry", "PorosimetryResult", "SCHEMA"))
