"""Generators of hostile workbooks for the integrity tests (issue 18). They write their files with openpyxl and
zipfile and compute the truth (row counts, names) themselves, without labreduce."""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import openpyxl

ROOT = Path(__file__).resolve().parents[1]
IMPACT_SRC = ROOT / "raw_data" / "impact" / "impact_F-CLC_nonwashed.xlsx"


def sheet_rows(src: Path = IMPACT_SRC) -> dict[str, list[list]]:
    wb = openpyxl.load_workbook(src, data_only=True)
    return {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}


def save_rows(rows: dict[str, list[list]], dest: Path, hidden: tuple[str, ...] = (),
              hidden_rows: dict[str, list[int]] | None = None) -> Path:
    wb = openpyxl.Workbook()
    wb.remove(wb.active)
    for name, data in rows.items():
        ws = wb.create_sheet(name)
        for r in data:
            ws.append(r)
        for row in ws.iter_rows():
            for cell in row:
                if isinstance(cell.value, str) and cell.value.startswith("="):
                    cell.data_type = "s"  # text that looks like a formula (an injection attempt), not a formula
        if name in hidden:
            ws.sheet_state = "hidden"
        for r in (hidden_rows or {}).get(name, []):
            ws.row_dimensions[r].hidden = True
    dest.parent.mkdir(parents=True, exist_ok=True)
    wb.save(dest)
    return dest


def patch_dimension(path: Path, ref: str = "A1:N10") -> None:
    """Rewrite every worksheet's ``<dimension ref=...>`` to ``ref`` (a stale size, as export tools write)."""
    with zipfile.ZipFile(path) as z:
        items = [(i.filename, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in items:
            if name.startswith("xl/worksheets/sheet"):
                data, n = re.subn(rb'<dimension ref="[^"]*"\s*/>', f'<dimension ref="{ref}"/>'.encode(), data)
                assert n == 1, name
            z.writestr(name, data)
