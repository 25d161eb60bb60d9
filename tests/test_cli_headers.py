"""Issue 19: a mistyped header gets "did you mean ..." with the closest expected names and the header that was
not recognised (one helper, labreduce.core.names, used by the workbook reader of every kind)."""
from __future__ import annotations

import openpyxl

from conftest import ROOT, run_cli
from labreduce.core.names import closest, did_you_mean

RAW = ROOT / "raw_data"


def test_closest_names():
    heads = ["m_feed_g", "m_mother_g", "m_debris_g", "velocity_m_s"]
    assert closest("m_fed_g", heads)[0] == "m_feed_g"
    assert closest("VELOCITY_M_S", heads) == ["velocity_m_s"]  # case does not count
    assert did_you_mean("zzz", heads) == ""
    assert did_you_mean("m_debri_g", heads).startswith("did you mean 'm_debris_g'")


def _renamed(tmp_path, book: str, sheet: str, old: str, new: str):
    wb = openpyxl.load_workbook(book)
    ws = wb[sheet]
    cell = next(c for c in ws[1] if c.value == old)
    cell.value = new
    out = tmp_path / "book.xlsx"
    wb.save(out)
    return out, cell.column_letter


def test_mistyped_required_header_names_itself_and_the_closest(tmp_path, capsys):
    book, _ = _renamed(tmp_path, RAW / "impact" / "impact_F-CLC_washed.xlsx", "runs", "m_feed_g", "m_fed_g")
    code, _, err = run_cli("reduce", "impact", book, capsys=capsys)
    assert code == 2
    assert "header 'm_fed_g' not recognised" in err and "did you mean 'm_feed_g'" in err
    assert "sheet 'runs'" in err and "column 'm_fed_g'" in err and "Traceback" not in err


def test_mistyped_header_in_another_kind(tmp_path, capsys):
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "porosimetry"
    import csv

    rows = list(csv.reader(open(RAW / "characterisation" / "porosimetry" / "porosimetry.csv", encoding="utf-8")))
    rows[0] = [("materal" if h == "material" else h) for h in rows[0]]
    for r in rows:
        ws.append(r)
    wb.save(tmp_path / "p.xlsx")
    code, _, err = run_cli("reduce", "porosimetry", tmp_path / "p.xlsx", capsys=capsys)
    assert code == 2 and "header 'materal' not recognised" in err and "did you mean 'material'" in err


def test_mistyped_optional_header_is_a_warning_with_the_suggestion(tmp_path):
    from labreduce import kinds
    from labreduce.readers.workbook import read_workbook

    book, _ = _renamed(tmp_path, RAW / "impact" / "impact_F-CLC_washed.xlsx", "runs", "angle_deg", "angel_deg")
    [flag] = [f for f in read_workbook(book, kinds.get("impact").schema).flags if f.kind == "ignored_columns"]
    assert flag.level == "warning" and "'angel_deg': did you mean 'angle_deg'?" in flag.message


def test_unknown_setting_and_kind_suggest(capsys):
    code, _, err = run_cli("run", RAW, "--out", "/nonexistent-out", "--set", "model_selektion=full", capsys=capsys)
    assert code == 2 and "did you mean 'model_selection'" in err
    import pytest

    import labreduce
    with pytest.raises(labreduce.InputError, match="did you mean 'impact'"):
        labreduce.reduce("impakt", RAW / "impact")
