"""Fill a written template's data sheets with its schema's example rows (what a person copying the `example`
sheet does), for tests that reduce a template (issue 19: a blank template holds no data)."""
from __future__ import annotations

from pathlib import Path

import openpyxl


def fill_from_examples(path: Path, schema) -> Path:
    wb = openpyxl.load_workbook(path)
    for s in schema.sheets:
        ws = wb[s.name]
        for i, ex in enumerate(s.example_rows, start=2):
            for j, c in enumerate(s.columns, start=1):
                if c.header in ex:
                    ws.cell(row=i, column=j, value=ex[c.header])
    wb.save(path)
    return path
