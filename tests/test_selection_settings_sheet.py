"""A bad model-selection value in a workbook's 'settings' sheet is exit 2 naming file, sheet, row and column
(impact, jet, cyclone)."""
import pandas as pd
import pytest

from conftest import RAW, run_cli


def _sheets(book):
    import openpyxl

    wb = openpyxl.load_workbook(book)
    return {ws.title: pd.DataFrame(list(ws.values)[1:], columns=list(ws.values)[0]) for ws in wb.worksheets}


@pytest.mark.parametrize("kind, book, setting, value", [
    ("impact", "impact/impact_F-CLC_washed.xlsx", "model_selection", "smallest"),
    ("impact", "impact/impact_F-CLC_washed.xlsx", "selection_alpha", "0.7"),
    ("jet", None, "model_selection", "smallest"),
    ("jet", None, "selection_criterion", "bic"),
    ("cyclone", None, "model_selection", "smallest"),
])
def test_bad_selection_setting_in_the_settings_sheet(tmp_path, capsys, kind, book, setting, value):
    from labreduce.readers.workbook import write_workbook

    src = RAW / book if book else sorted((RAW / kind).glob("*.xlsx"))[0]
    sheets = _sheets(src)
    old = sheets.get("settings")
    row = pd.DataFrame({"setting": [setting], "value": [value]})
    sheets["settings"] = row if old is None else pd.concat([old, row], ignore_index=True)
    dest = tmp_path / kind / src.name
    dest.parent.mkdir()
    write_workbook(dest, sheets)
    code, out, err = run_cli("reduce", kind, dest.parent, capsys=capsys)
    assert code == 2
    n = 2 if old is None else len(old) + 2
    assert f"file {dest}" in err and "sheet 'settings'" in err and f"row {n}" in err and "column 'value'" in err
    assert repr(value) in err
