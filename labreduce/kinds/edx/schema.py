"""The EDX data-entry workbook (one row per spectrum, element mass fractions in wt%) and reading it.

An EDX export's own statistics rows (Mean, Std. deviation, Max., Min.) are skipped, and spectra without a
material take the workbook's file or folder name (both flagged).
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from labreduce.core.errors import Flag
from labreduce.kinds.edx.reduction import ELEMENTS
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema

SCHEMA = WorkbookSchema(
    kind="edx",
    instructions="""One row per EDX spectrum: element mass fractions in wt% (the EDX software's 'Weight %').
Columns named by element symbol (Mn, O, C, Fe, ...). A blank or absent element means not detected (0 wt%).
An optional 'Total' column is checked against the sum.""",
    sheets=(Sheet("edx", description="element mass fractions per spectrum, wt%", unique=("material", "spectrum"),
                  columns=(Column("material", kind="str", required=False, blank_ok=True,
                                  description="material name, e.g. F-CLC (default: the workbook's file or "
                                              "folder name)"),
                           Column("spectrum", kind="str", description="spectrum label"),
                           *(Column(el, min=0, max=100, required=el in ("Mn", "O"), blank_ok=el not in ("Mn", "O"),
                                    default=None if el in ("Mn", "O") else 0.0, description=f"{el}, wt%")
                             for el in ELEMENTS),
                           Column("Total", min=0, max=200, required=False, blank_ok=True,
                                  description="total wt% as exported (checked)")),
                  example_rows=({"material": "F-CLC", "spectrum": "Spectrum 1", "Mn": 57.5, "O": 29.0, "C": 5.0,
                                 "Fe": 4.0, "Al": 1.5, "Si": 1.2, "K": 0.8, "Ti": 0.5, "P": 0.3, "Na": 0.2},)),),
)

#: spectrum labels of the statistics rows EDX software appends to its spectrum tables
STATISTICS_LABELS = {"mean", "average", "std deviation", "std. deviation", "standard deviation", "sd", "std",
                     "max", "min", "maximum", "minimum", "sum", "total"}


def drop_statistics_rows(df: pd.DataFrame) -> tuple[pd.DataFrame, list[Flag]]:
    """The sheet without the export's own statistics rows (an info flag lists them)."""
    stat = df["spectrum"].astype(str).str.strip().str.lower().str.rstrip(".").isin(STATISTICS_LABELS)
    if not stat.any():
        return df, []
    flag = Flag("statistics_rows_skipped", Path(df.attrs["file"]).name,
                "rows " + ", ".join(str(int(x)) for x in df.loc[stat, "_row"]) +
                " are the export's own statistics (" + ", ".join(df.loc[stat, "spectrum"]) +
                "), not spectra; skipped", level="info")
    attrs = dict(df.attrs)
    df = df[~stat].reset_index(drop=True)
    df.attrs.update(attrs)
    return df, [flag]


def fill_material(df: pd.DataFrame, workbook: str | Path, path: str | Path) -> list[Flag]:
    """Give spectra without a material the workbook's name (file stem or folder name; ``?`` when the workbook is
    the folder that was asked for), in place; an info flag says so."""
    if not df["material"].isna().any():
        return []
    f = Path(workbook)
    name = f.stem if f.is_file() else f.name
    if Path(path).resolve() == f.resolve() and f.is_dir():
        name = "?"
    df["material"] = df["material"].fillna(name)
    return [Flag("material_from_name", Path(df.attrs["file"]).name,
                 f"no material column/value: spectra grouped as '{name}'", level="info")]
