"""The porosimetry experiment kind (``characterisation/porosimetry/``): mercury porosimetry summaries into the
envelope (particle), skeletal and bulk density and the porosity per material (thesis Table 2-4).

- :mod:`.schema`: the data-entry workbook (one row per run);
- :mod:`.reduction`: the density relations and the per-run reduction, pure functions;
- :mod:`.result`: :class:`PorosimetryResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plot.

Importing the package registers the kind.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce.core.result import merge_settings
from labreduce.kinds.porosimetry.reduction import DEFAULT_SETTINGS, reduce_runs
from labreduce.kinds.porosimetry.result import PorosimetryResult
from labreduce.kinds.porosimetry.schema import SCHEMA
from labreduce.kinds.registry import ExperimentKind, register
from labreduce.readers.workbook import find_workbooks, read_workbook

__all__ = ["reduce_porosimetry", "PorosimetryResult", "SCHEMA", "KIND"]


def reduce_porosimetry(path: str | Path, **settings) -> PorosimetryResult:
    """Reduce porosimetry summary workbooks (an .xlsx, a folder of ``porosimetry.csv``, or a folder of them)."""
    s, unknown = merge_settings(settings, DEFAULT_SETTINGS, "porosimetry")
    result = PorosimetryResult(kind="porosimetry", settings=s, flags=unknown)
    rows = []
    for f in find_workbooks(path, SCHEMA):
        wb = read_workbook(f, SCHEMA)
        result.files.extend(wb.files)
        result.flags.extend(wb.flags)
        runs, flags = reduce_runs(wb["porosimetry"], s)
        rows += runs
        result.flags.extend(flags)
    result.runs = pd.DataFrame(rows)
    return result


KIND = register(ExperimentKind(
    name="porosimetry", title="Mercury porosimetry: particle density and porosity", reduce=reduce_porosimetry,
    schema=SCHEMA, folder="characterisation/porosimetry", order=5,
    help="Reduce mercury porosimetry summaries (one row per run) into envelope, skeletal and bulk density and "
         "porosity per material (Table 2-4).",
    extra={"settings": lambda: set(DEFAULT_SETTINGS), "measures_materials": True}))
