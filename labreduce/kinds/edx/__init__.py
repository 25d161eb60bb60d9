"""The edx experiment kind (``characterisation/edx/``): element mass fractions per spectrum into the mean
composition and the Mn/O mass ratio per material against the stoichiometric manganese oxides (thesis Section
2.3.1, Table 2-1).

- :mod:`.schema`: the data-entry workbook and reading it (statistics rows, material names);
- :mod:`.reduction`: atomic masses, stoichiometry, mixture inversion and the spectra checks, pure functions;
- :mod:`.result`: :class:`EdxResult` (tables, figures, report sections, JSON, material properties);
- :mod:`.figures`: its plot.

Importing the package registers the kind and its ``labreduce reduce edx`` option.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce.core.errors import InputError
from labreduce.core.result import merge_settings
from labreduce.kinds.edx.reduction import DEFAULT_SETTINGS, MN_O_DEFINITIONS, check_spectra, spectra_table
from labreduce.kinds.edx.result import EdxResult
from labreduce.kinds.edx.schema import SCHEMA, drop_statistics_rows, fill_material
from labreduce.kinds.registry import ExperimentKind, register
from labreduce.readers.workbook import find_workbooks, read_workbook

__all__ = ["reduce_edx", "EdxResult", "SCHEMA", "KIND"]


def reduce_edx(path: str | Path, **settings) -> EdxResult:
    """Reduce EDX spectra workbooks (an .xlsx, a folder holding ``edx.csv``, or a folder of them)."""
    s, unknown = merge_settings(settings, DEFAULT_SETTINGS, "edx")
    if s["mn_o_ratio"] not in MN_O_DEFINITIONS:
        raise InputError("unknown Mn/O ratio definition", field="mn_o_ratio",
                         expected=" or ".join(MN_O_DEFINITIONS), got=s["mn_o_ratio"])
    result = EdxResult(kind="edx", settings=s, flags=unknown)
    frames = []
    for f in find_workbooks(path, SCHEMA, "EDX"):
        wb = read_workbook(f, SCHEMA)
        result.files.extend(wb.files)
        result.flags.extend(wb.flags)
        df, skipped = drop_statistics_rows(wb["edx"])
        result.flags += skipped
        result.flags += fill_material(df, f, path)
        result.flags += check_spectra(df, s)
        frames.append(spectra_table(df))
    result.spectra = pd.concat(frames, ignore_index=True)
    result.spectra["Mn_O"] = result.spectra["Mn"] / result.spectra["O"]
    return result


def add_arguments(p) -> None:
    """``labreduce reduce edx`` option: the headline Mn/O definition."""
    p.add_argument("--ratio", choices=MN_O_DEFINITIONS,
                   help="headline Mn/O definition (default mean_of_ratios; both are reported)")


def settings_from_args(args) -> dict:
    v = getattr(args, "ratio", None)
    return {"mn_o_ratio": v} if v else {}


KIND = register(ExperimentKind(
    name="edx", title="EDX composition and Mn/O ratio", reduce=reduce_edx, schema=SCHEMA,
    folder="characterisation/edx", order=7, add_arguments=add_arguments, settings_from_args=settings_from_args,
    help="Average element mass fractions over spectra and compare the Mn/O mass ratio with the stoichiometric "
         "manganese oxides (Table 2-1).",
    extra={"settings": lambda: set(DEFAULT_SETTINGS), "measures_materials": True}))
