"""The shipped data-entry workbooks in templates/ match the schemas (rerun scripts/write_templates.py if not)."""
from pathlib import Path

import openpyxl
import pytest

from labreduce import kinds

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"
KINDS = [k for k in kinds.discover().values() if k.schema is not None]


@pytest.mark.parametrize("kind", KINDS, ids=[k.name for k in KINDS])
def test_shipped_template_matches_schema(kind):
    path = TEMPLATES / f"{kind.name}_template.xlsx"
    assert path.is_file(), f"missing {path}: run scripts/write_templates.py"
    wb = openpyxl.load_workbook(path, read_only=True)
    assert wb.sheetnames == ["instructions"] + [s.name for s in kind.schema.sheets]
    for s in kind.schema.sheets:
        header = next(wb[s.name].iter_rows(min_row=1, max_row=1, values_only=True))
        assert list(header) == [c.header for c in s.columns]


@pytest.mark.parametrize("kind", KINDS, ids=[k.name for k in KINDS])
def test_template_command_writes_a_readable_workbook(kind, tmp_path, capsys):
    from conftest import run_cli

    out = tmp_path / f"{kind.name}.xlsx"
    code, _, err = run_cli("template", kind.name, "-o", out, capsys=capsys)
    assert code == 0, err
    wb = openpyxl.load_workbook(out, read_only=True)
    assert wb.sheetnames[0] == "instructions"


def test_written_workbooks_are_byte_reproducible(tmp_path):
    """Generators and templates give identical bytes on rerun (fixed zip times), so SHA-256s stay put."""
    import time

    import pandas as pd

    from labreduce.readers.workbook import write_template, write_workbook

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
