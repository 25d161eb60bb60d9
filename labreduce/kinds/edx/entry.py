"""The entry of the ``edx`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/edx/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce.core.errors import InputError
from labreduce.core.result import merge_settings
from labreduce.kinds.edx.reduction import DEFAULT_SETTINGS, MN_O_DEFINITIONS, check_spectra, spectra_table
from labreduce.kinds.edx.result import EdxResult
from labreduce.kinds.edx.schema import SCHEMA, drop_statistics_rows, fill_material
from labreduce.readers.workbook import find_workbooks, read_workbook

__all__ = ["reduce_edx", "EdxResult", "SCHEMA"]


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
