"""The shipped data-entry workbooks in templates/ match the schemas (rerun scripts/write_templates.py if not), and
help the person filling them in (issue 19): frozen headers, dropdowns and ranges, examples on their own sheet, so
that a blank template reduces to "no data rows" instead of reducing the example as data."""
from pathlib import Path

import openpyxl
import pytest

from labreduce import kinds
from labreduce.kinds.impact.schema import MIN_ANGLE_DEG
from labreduce.readers.template import EXAMPLE_SHEET, write_template

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"
KINDS = [k for k in kinds.discover().values() if k.has_schema]


def _sheets(kind) -> list[str]:
    extra = [EXAMPLE_SHEET] if any(s.example_rows for s in kind.schema.sheets) else []
    return ["instructions"] + [s.name for s in kind.schema.sheets] + extra


@pytest.mark.parametrize("kind", KINDS, ids=[k.name for k in KINDS])
def test_shipped_template_matches_schema(kind, tmp_path):
    path = TEMPLATES / f"{kind.name}_template.xlsx"
    assert path.is_file(), f"missing {path}: run scripts/write_templates.py"
    assert path.read_bytes() == write_template(tmp_path / "t.xlsx", kind.schema).read_bytes(), \
        "templates/ is stale: run scripts/write_templates.py"
    wb = openpyxl.load_workbook(path)
    assert wb.sheetnames == _sheets(kind)
    for s in kind.schema.sheets:
        ws = wb[s.name]
        assert [c.value for c in ws[1]] == [c.header for c in s.columns]
        assert ws.max_row == 1  # nothing under the header: the examples are not data
        assert ws.freeze_panes == "A2"
    text = " ".join(str(c.value) for row in wb["instructions"].iter_rows() for c in row if c.value is not None)
    assert "default nan" not in text  # a blank default is not printed


def _validations(ws) -> dict[str, object]:
    """Header -> the data validation covering row 2 of its column."""
    heads = {c.column_letter: c.value for c in ws[1]}
    out = {}
    for dv in ws.data_validations.dataValidation:
        for rng in dv.sqref.ranges:
            col = rng.coord.split(":")[0].rstrip("0123456789")
            assert rng.coord.endswith("1001")  # the validation covers the data rows
            out[heads[col]] = dv
    return out


def test_impact_template_has_dropdowns_and_ranges():
    wb = openpyxl.load_workbook(TEMPLATES / "impact_template.xlsx")
    v = _validations(wb["runs"])
    assert v["tester"].type == "list" and v["tester"].formula1 == '"SPIT,SIT"'
    assert v["washed"].type == "list" and v["washed"].formula1 == '"TRUE,FALSE"'
    assert v["material"].formula1 == "materials!$A$2:$A$1001" and v["material"].errorStyle == "warning"
    a = v["angle_deg"]
    # the range is the schema's own bound (a grazing angle below MIN_ANGLE_DEG is refused on reading too)
    assert (a.type, a.operator, a.formula1, a.formula2) == ("decimal", "between", f"{MIN_ANGLE_DEG:g}", "90")
    assert v["m_feed_g"].operator == "greaterThan" and v["m_feed_g"].formula1 == "0"
    assert v["impact_no"].type == "whole"
    assert "run_id" not in v  # free text


def test_jet_template_phase_dropdown():
    wb = openpyxl.load_workbook(TEMPLATES / "jet_template.xlsx")
    assert _validations(wb["weighings"])["phase"].formula1 == '"porous,jet"'


def test_examples_are_on_their_own_sheet():
    kind = kinds.get("impact")
    ws = openpyxl.load_workbook(TEMPLATES / "impact_template.xlsx")[EXAMPLE_SHEET]
    values = [[c.value for c in row] for row in ws.iter_rows()]
    runs = kind.schema.sheets[0]
    i = values.index([c.header for c in runs.columns])
    ex = runs.example_rows[0]
    assert values[i + 1] == [ex.get(c.header) for c in runs.columns]


@pytest.mark.parametrize("kind", KINDS, ids=[k.name for k in KINDS])
def test_blank_template_reduces_to_no_data_rows(kind, tmp_path, capsys):
    from conftest import run_cli

    out = tmp_path / f"{kind.name}.xlsx"
    code, _, err = run_cli("template", kind.name, "-o", out, capsys=capsys)
    assert code == 0, err
    code, _, err = run_cli("reduce", kind.name, out, capsys=capsys)
    assert code == 2 and "no data rows under the header" in err and "example" in err, err


def test_written_workbooks_are_byte_reproducible(tmp_path):
    """Generators and templates give identical bytes on rerun (fixed zip times), so SHA-256s stay put."""
    import time

    import pandas as pd

    from labreduce.readers.workbook import write_workbook

    df = pd.DataFrame({"a": [1.0, 2.5], "b": ["x", "y"]})
    a = write_workbook(tmp_path / "a.xlsx", {"s": df}).read_bytes()
    time.sleep(1.1)  # zip times have a 2 s resolution; cross a tick boundary at least sometimes
    b = write_workbook(tmp_path / "b.xlsx", {"s": df}).read_bytes()
    assert a == b
    kind = KINDS[0]
    t1 = write_template(tmp_path / "t1.xlsx", kind.schema).read_bytes()
    time.sleep(1.1)
    t2 = write_template(tmp_path / "t2.xlsx", kind.schema).read_bytes()
    assert t1 == t2
