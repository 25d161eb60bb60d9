"""Issue 18, silent loss: stale sheet dimensions, hidden and near-duplicate sheets, hidden rows, non-physical
settings and angles, mass balances outside physical bounds."""
from __future__ import annotations

import openpyxl
import pytest

from conftest import RAW
from integrity_helpers import patch_dimension, save_rows, sheet_rows
from labreduce.core.errors import InputError
from labreduce.kinds.cyclone.schema import read_cyclone
from labreduce.kinds.impact.schema import SCHEMA, read_impact
from labreduce.physics.breakage import cutoff_sieve
from labreduce.readers.workbook import read_workbook


@pytest.fixture(scope="module")
def rows():
    return sheet_rows()


def test_a_stale_dimension_does_not_cut_the_sheet(rows, tmp_path):
    p = save_rows(rows, tmp_path / "stale.xlsx")
    patch_dimension(p, "A1:N10")
    n_data = sum(1 for r in rows["runs"][1:] if any(v is not None for v in r))
    assert n_data > 20
    book = read_workbook(p, SCHEMA)
    assert len(book["runs"]) == n_data
    assert book["runs"]["run_id"].iloc[-1] == rows["runs"][-1][0]


def test_a_hidden_near_duplicate_sheet_is_refused_naming_both(rows, tmp_path):
    stale = [list(r) for r in rows["runs"]]
    for r in stale[1:]:
        r[11] = r[11] * 100  # m_feed_g a hundred times off
    rows2 = {"runs": rows["runs"], "runs ": stale, "materials": rows["materials"]}
    p = save_rows(rows2, tmp_path / "twin.xlsx", hidden=("runs ",))
    with pytest.raises(InputError) as e:
        read_workbook(p, SCHEMA)
    assert "'runs'" in str(e.value) and "'runs '" in str(e.value) and "hidden" in str(e.value)
    rows3 = {"Runs": rows["runs"], "runs  ": stale, "materials": rows["materials"]}
    with pytest.raises(InputError, match="'Runs' and 'runs  '"):
        read_workbook(save_rows(rows3, tmp_path / "case.xlsx"), SCHEMA)


def test_a_hidden_schema_sheet_is_refused_and_other_hidden_sheets_are_flagged(rows, tmp_path):
    p = save_rows({"runs": rows["runs"], "materials": rows["materials"]}, tmp_path / "h.xlsx", hidden=("runs",))
    with pytest.raises(InputError, match="hidden"):
        read_workbook(p, SCHEMA)
    p = save_rows({**rows, "scratch": [["a"], [1]]}, tmp_path / "s.xlsx", hidden=("scratch",))
    book = read_workbook(p, SCHEMA)
    assert [f.kind for f in book.flags if "scratch" in f.where] == ["hidden_sheet"]


def test_hidden_rows_are_flagged_by_number(rows, tmp_path):
    p = save_rows(rows, tmp_path / "hr.xlsx", hidden_rows={"runs": [3, 7]})
    book = read_workbook(p, SCHEMA)
    f = [f for f in book.flags if f.kind == "hidden_rows"]
    assert len(f) == 1 and "3, 7" in f[0].message
    assert len(book["runs"]) == len(rows["runs"]) - 1  # still read: nothing is dropped in silence


def test_grams_under_a_kg_header_is_a_mass_balance_error_naming_the_column(rows, tmp_path):
    runs = [list(r) for r in rows["runs"]]
    runs[0][11] = "m_feed_kg"
    p = save_rows({**rows, "runs": runs}, tmp_path / "kg.xlsx")
    with pytest.raises(InputError) as e:
        read_impact(p)
    msg = str(e.value)
    assert "column 'm_feed_g'" in msg and "m_feed_kg" in msg and "physical bounds" in msg and "row 2" in msg


def test_the_bundled_campaign_passes_the_mass_balance_bound(raw_data):
    assert len(read_impact(raw_data / "impact").runs) > 200


def test_cutoff_steps_below_one_is_refused():
    assert cutoff_sieve(355, steps=2) < 355
    for bad in (0, -1, 1.5):
        with pytest.raises(ValueError, match="cutoff_steps"):
            cutoff_sieve(355, steps=bad)


def test_a_grazing_angle_is_refused_naming_the_column(rows, tmp_path):
    runs = [list(r) for r in rows["runs"]]
    runs[1][9] = 1e-12
    p = save_rows({**rows, "runs": runs}, tmp_path / "angle.xlsx")
    with pytest.raises(InputError) as e:
        read_impact(p)
    assert "column 'angle_deg'" in str(e.value) and "row 2" in str(e.value)


def test_cutoff_steps_zero_in_the_settings_sheet_is_refused(rows, tmp_path):
    runs = [list(r) for r in rows["runs"]]
    for r in runs[1:]:
        r[6] = None  # cut-off derived from cutoff_steps
    p = save_rows({**rows, "runs": runs, "settings": [["setting", "value"], ["cutoff_steps", "0"]]},
                  tmp_path / "steps.xlsx")
    with pytest.raises(InputError, match="cutoff_steps"):
        read_impact(p)


def test_cyclone_grams_under_a_kg_header_is_a_mass_balance_error_naming_the_column(tmp_path):
    wb = openpyxl.load_workbook(RAW / "cyclone" / "size_series_20ms.xlsx")
    ws = wb["passes"]
    header = [c.value for c in ws[1]]
    ws.cell(row=1, column=header.index("m_feed_g") + 1, value="m_feed_kg")
    p = tmp_path / "kg.xlsx"
    wb.save(p)
    read_cyclone(RAW / "cyclone" / "size_series_20ms.xlsx")  # the bundled workbook passes the bound
    with pytest.raises(InputError) as e:
        read_cyclone(p)
    msg = str(e.value)
    assert "column 'm_feed_g'" in msg and "m_feed_kg" in msg and "physical bounds" in msg and "row 2" in msg
