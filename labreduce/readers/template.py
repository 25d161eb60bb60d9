"""The blank data-entry workbook of a schema (``labreduce template KIND``, ``templates/*.xlsx``), issue 19.

What the workbook does for the person filling it in:

- an ``instructions`` sheet: every sheet and column with its unit, range, choices and default;
- one sheet per table with its header row frozen and nothing else: a blank template reduces to "no runs", never
  to the example as data;
- the example rows on their own ``example`` sheet (a sheet no schema reads);
- data validation (openpyxl): dropdowns for columns with choices (tester, phase, ...) and for booleans, a dropdown
  of the ``materials`` sheet's names for a ``material`` column (a warning, not a refusal: a material may be
  described in the campaign's characterisation instead), and value ranges for numbers with bounds (angles 0 to
  90°, masses >= 0, ...). The reader checks all of this again: validation only helps typing.

The bytes are the same on every run (fixed document dates and zip member times).
"""
from __future__ import annotations

import math
from datetime import datetime
from pathlib import Path

from labreduce.core.io import atomic_path
from labreduce.core.units import HEADER_UNITS
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema
from labreduce.readers.workbook import _fix_zip_times as fix_zip_times  # the one zip-time fixer of the package

EXAMPLE_SHEET = "example"
DATA_ROWS = 1000  # rows of each data sheet that carry the validation
FIXED_TIME = datetime(2020, 1, 1)


def _letter(j: int) -> str:
    """Column letter of 1-based column ``j``."""
    s = ""
    while j:
        j, r = divmod(j - 1, 26)
        s = chr(65 + r) + s
    return s


def _blank_default(v) -> bool:
    return v is None or (isinstance(v, float) and math.isnan(v))


def column_notes(c: Column) -> list[str]:
    """What the instructions say about a column beyond its description (never "default nan")."""
    notes = []
    if not c.required or c.blank_ok:
        notes.append("may be blank" if c.blank_ok else "optional")
    if not _blank_default(c.default):
        notes.append(f"default {c.default}")
    if c.choices:
        notes.append("one of " + "/".join(map(str, c.choices)))
    if c.kind == "bool":
        notes.append("TRUE or FALSE")
    if c.bounds_text():
        notes.append(c.bounds_text())
    return notes


def _validation(c: Column, sheet_names: set[str]):
    """The openpyxl DataValidation of a column, or None."""
    from openpyxl.worksheet.datavalidation import DataValidation  # third-party, lazy: only templates need it

    if c.choices:
        return DataValidation(type="list", formula1='"' + ",".join(map(str, c.choices)) + '"', allow_blank=True,
                              error=f"{c.header}: one of {', '.join(map(str, c.choices))}", errorTitle=c.header)
    if c.kind == "bool":
        return DataValidation(type="list", formula1='"TRUE,FALSE"', allow_blank=True, errorTitle=c.header,
                              error=f"{c.header}: TRUE or FALSE")
    if c.name == "material" and "materials" in sheet_names:
        return DataValidation(type="list", formula1=f"materials!$A$2:$A${DATA_ROWS + 1}", allow_blank=True,
                              errorStyle="warning", errorTitle=c.header,
                              error="not in the 'materials' sheet: its density must come from the campaign's "
                                    "characterisation folder")
    if c.kind in ("float", "int") and (c.min is not None or c.max is not None):
        kind = "whole" if c.kind == "int" else "decimal"
        text = f"{c.header}: {c.bounds_text()}"
        if c.min is not None and c.max is not None:
            return DataValidation(type=kind, operator="between", formula1=f"{c.min:g}", formula2=f"{c.max:g}",
                                  allow_blank=True, errorTitle=c.header, error=text)
        op, bound = (("greaterThan" if c.min_exclusive else "greaterThanOrEqual"), c.min) if c.min is not None \
            else (("lessThan" if c.max_exclusive else "lessThanOrEqual"), c.max)
        return DataValidation(type=kind, operator=op, formula1=f"{bound:g}", allow_blank=True, errorTitle=c.header,
                              error=text)
    return None


def _instructions(wb, schema: WorkbookSchema) -> None:
    from openpyxl.styles import Font  # third-party, lazy: only templates need it

    ws = wb.active
    ws.title = "instructions"
    ws["A1"] = f"labreduce data-entry workbook: {schema.kind}"
    ws["A1"].font = Font(bold=True, size=14)
    lines = schema.instructions.strip().splitlines() + [
        "", f"Fill in one row per record under the header of each sheet. The '{EXAMPLE_SHEET}' sheet shows filled-in "
        "rows; it is never read.", "Dropdowns and ranges help typing; labreduce checks every value again."]
    r = 3
    for line in lines:
        ws.cell(row=r, column=1, value=line)
        r += 1
    r += 1
    for s in schema.sheets:
        ws.cell(row=r, column=1, value=f"Sheet '{s.name}'" + ("" if s.required else " (optional)")).font = Font(bold=True)
        r += 1
        if s.description:
            ws.cell(row=r, column=1, value=s.description)
            r += 1
        for c in s.columns:
            notes = column_notes(c)
            ws.cell(row=r, column=2, value=c.header)
            ws.cell(row=r, column=3, value=HEADER_UNITS.get(c.unit, c.unit) if c.unit else "-")
            ws.cell(row=r, column=4, value=c.description + (f" ({'; '.join(notes)})" if notes else ""))
            r += 1
        r += 1
    for col, width in (("A", 30), ("B", 22), ("D", 90)):
        ws.column_dimensions[col].width = width


def _header(ws, row: int, s: Sheet) -> None:
    from openpyxl.comments import Comment  # third-party, lazy: only templates need it
    from openpyxl.styles import Font, PatternFill

    fill = PatternFill("solid", fgColor="DDEBF7")
    for j, c in enumerate(s.columns, start=1):
        cell = ws.cell(row=row, column=j, value=c.header)
        cell.font = Font(bold=True)
        cell.fill = fill
        if c.description:
            cell.comment = Comment(c.description, "labreduce")
        ws.column_dimensions[_letter(j)].width = max(12, len(c.header) + 2)


def _data_sheet(wb, s: Sheet, sheet_names: set[str]) -> None:
    ws = wb.create_sheet(s.name)
    _header(ws, 1, s)
    ws.freeze_panes = "A2"
    for j, c in enumerate(s.columns, start=1):
        dv = _validation(c, sheet_names)
        if dv is not None:
            dv.add(f"{_letter(j)}2:{_letter(j)}{DATA_ROWS + 1}")
            ws.add_data_validation(dv)


def _example_sheet(wb, schema: WorkbookSchema) -> None:
    from openpyxl.styles import Font  # third-party, lazy: only templates need it

    shown = [s for s in schema.sheets if s.example_rows]
    if not shown:
        return
    ws = wb.create_sheet(EXAMPLE_SHEET)
    ws.cell(row=1, column=1, value="Examples of filled-in rows, sheet by sheet. This sheet is never read: enter "
                                   "data in the sheets named above each block.").font = Font(italic=True)
    r = 3
    for s in shown:
        ws.cell(row=r, column=1, value=f"sheet '{s.name}'").font = Font(bold=True)
        _header(ws, r + 1, s)
        for i, ex in enumerate(s.example_rows, start=r + 2):
            for j, c in enumerate(s.columns, start=1):
                if c.header in ex:
                    ws.cell(row=i, column=j, value=ex[c.header])
        r += len(s.example_rows) + 3


def write_template(dest: str | Path, schema: WorkbookSchema) -> Path:
    """Write the blank data-entry workbook of ``schema``: instructions, one empty sheet per table (frozen header,
    data validation), and the ``example`` sheet. Reruns give identical bytes."""
    import openpyxl  # third-party, lazy: only templates need it

    wb = openpyxl.Workbook()
    _instructions(wb, schema)
    names = {s.name for s in schema.sheets}
    for s in schema.sheets:
        _data_sheet(wb, s, names)
    _example_sheet(wb, schema)
    wb.properties.creator = "labreduce"
    wb.properties.created = FIXED_TIME
    wb.properties.modified = FIXED_TIME
    with atomic_path(dest, suffix=".xlsx") as tmp:
        wb.save(tmp)
        fix_zip_times(tmp)
    return Path(dest)
