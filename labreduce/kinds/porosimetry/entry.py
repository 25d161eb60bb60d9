"""The entry of the ``porosimetry`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/porosimetry/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce.core.result import merge_settings
from labreduce.kinds.porosimetry.reduction import DEFAULT_SETTINGS, reduce_runs
from labreduce.kinds.porosimetry.result import PorosimetryResult
from labreduce.kinds.porosimetry.schema import SCHEMA
from labreduce.readers.workbook import find_workbooks, read_workbook

__all__ = ["reduce_porosimetry", "PorosimetryResult", "SCHEMA"]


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
