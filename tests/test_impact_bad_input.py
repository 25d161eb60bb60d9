"""Bad impact input: exit code 2, one line naming file, sheet, row and column; nothing written."""
from pathlib import Path

import pandas as pd
import pytest

from conftest import run_cli

BASE_RUNS = pd.DataFrame([
    {"run_id": "a1", "material": "F-CLC", "washed": "true", "tester": "SPIT", "feed_lo_um": 355, "feed_hi_um": 400,
     "cutoff_um": "", "velocity_m_s": 8, "pressure_barg": "", "angle_deg": 90, "impact_no": 1, "m_feed_g": 6.0,
     "m_mother_g": 5.94, "m_debris_g": 0.05},
    {"run_id": "a2", "material": "F-CLC", "washed": "true", "tester": "SPIT", "feed_lo_um": 355, "feed_hi_um": 400,
     "cutoff_um": "", "velocity_m_s": 14, "pressure_barg": "", "angle_deg": 90, "impact_no": 1, "m_feed_g": 6.0,
     "m_mother_g": 5.85, "m_debris_g": 0.13},
    {"run_id": "a3", "material": "F-CLC", "washed": "true", "tester": "SIT", "feed_lo_um": 355, "feed_hi_um": 400,
     "cutoff_um": 300, "velocity_m_s": "", "pressure_barg": 1.0, "angle_deg": 90, "impact_no": 1, "m_feed_g": 3.0,
     "m_mother_g": 2.9, "m_debris_g": 0.09},
])
MATERIALS = pd.DataFrame([{"material": "F-CLC", "density_kg_m3": 3300}])
CALIB = pd.DataFrame([{"feed_lo_um": 355, "feed_hi_um": 400, "pressure_barg": p, "velocity_m_s": v}
                      for p, v in ((0.1, 18.0), (2.0, 40.0), (4.0, 59.0))])


def make_book(d: Path, runs=None, materials=None, calib=None) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    (runs if runs is not None else BASE_RUNS).to_csv(d / "runs.csv", index=False)
    (materials if materials is not None else MATERIALS).to_csv(d / "materials.csv", index=False)
    (calib if calib is not None else CALIB).to_csv(d / "sit_calibration.csv", index=False)
    return d


def test_base_book_is_valid(tmp_path, capsys):
    code, out, err = run_cli("reduce", "impact", make_book(tmp_path / "ok"), "--json", capsys=capsys)
    assert code == 0, err


def _mut(col, row, value):
    r = BASE_RUNS.copy().astype(object)
    r.loc[row, col] = value
    return r


CASES = {
    "missing column": (BASE_RUNS.drop(columns=["m_debris_g"]), None, None, None, "m_debris_g", "missing column"),
    "text in numeric cell": (_mut("m_feed_g", 1, "six"), None, None, 3, "m_feed_g", "text in a numeric cell"),
    "negative mass": (_mut("m_mother_g", 0, -1.0), None, None, 2, "m_mother_g", "negative"),
    "mass gain beyond resolution": (_mut("m_debris_g", 1, 0.3), None, None, 3, "m_debris_g", "exceeds the feed"),
    "unknown material": (_mut("material", 2, "X-CLC"), None, None, 4, "material", "unknown material"),
    "angle zero": (_mut("angle_deg", 0, 0), None, None, 2, "angle_deg", "out of range"),
    "angle above 90": (_mut("angle_deg", 1, 120), None, None, 3, "angle_deg", "out of range"),
    "duplicate run_id": (_mut("run_id", 2, "a1"), None, None, 4, "run_id", "duplicated"),
    "SIT pressure outside calibration": (_mut("pressure_barg", 2, 5.0), None, None, 4, "pressure_barg",
                                         "outside the calibration"),
    "unknown tester": (_mut("tester", 0, "drop"), None, None, 2, "tester", "not allowed"),
    "feed cut not in sieve series": (_mut("feed_lo_um", 0, 357), None, None, 2, "feed_lo_um", "cut-off sieve"),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_names_file_sheet_row_column(name, tmp_path, capsys):
    runs, mats, calib, row, col, words = CASES[name]
    book = make_book(tmp_path / "book", runs, mats, calib)
    out = tmp_path / "out"
    code, stdout, err = run_cli("reduce", "impact", book, "--out", out, capsys=capsys)
    assert code == 2
    line = err.strip()
    assert line.count("\n") == 0 and "Traceback" not in line
    assert "runs.csv" in line
    assert "sheet 'runs'" in line
    if row is not None:
        assert f"row {row}," in line
    assert f"column '{col}'" in line
    assert words in line
    assert not out.exists()


def test_missing_sheet_and_non_workbook(tmp_path, capsys):
    book = make_book(tmp_path / "b")
    (book / "runs.csv").unlink()
    code, _, err = run_cli("reduce", "impact", book, capsys=capsys)
    assert code == 2 and "no impact workbook found" in err and "runs.csv" in err
    fake = tmp_path / "fake.xlsx"
    fake.write_text("run_id,material\n1,2\n")
    code, _, err = run_cli("reduce", "impact", fake, capsys=capsys)
    assert code == 2 and "not a valid .xlsx" in err and "fake.xlsx" in err


def test_unit_in_header_is_converted(tmp_path, capsys):
    r = BASE_RUNS.copy()
    r["m_feed_mg"] = r.pop("m_feed_g") * 1000
    from labreduce.kinds.impact import reduce

    a = reduce(make_book(tmp_path / "g"))
    b = reduce(make_book(tmp_path / "mg", runs=r))
    assert list(a.runs["R"]) == pytest.approx(list(b.runs["R"]), rel=1e-12)
    assert any(f.kind == "unit_converted" for f in b.flags)


def test_row_order_does_not_change_the_fit(tmp_path):
    from labreduce.kinds.impact import reduce
    from conftest import RAW

    res = reduce(RAW / "impact" / "impact_F-CLC_washed.xlsx")
    from labreduce.readers.workbook import read_workbook
    from labreduce.kinds.impact import SCHEMA

    wb = read_workbook(RAW / "impact" / "impact_F-CLC_washed.xlsx", SCHEMA)
    d = tmp_path / "shuffled"
    d.mkdir()
    for name, df in wb.sheets.items():
        df.drop(columns=["_row"]).sample(frac=1, random_state=3).to_csv(d / f"{name}.csv", index=False)
    res2 = reduce(d)
    f1 = next(f for f in res.fits if f.washed)
    f2 = next(f for f in res2.fits if f.washed)
    assert f2.slope == pytest.approx(f1.slope, rel=1e-9)
    assert f2.b_sp == pytest.approx(f1.b_sp, rel=1e-6)


def test_formula_without_cached_value_is_refused_not_evaluated(tmp_path, capsys):
    import openpyxl

    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "runs"
    ws.append(["run_id", "material", "washed", "tester", "feed_lo_um", "feed_hi_um", "velocity_m_s", "m_feed_g",
               "m_mother_g", "m_debris_g"])
    ws.append(["a", "F-CLC", True, "SPIT", 355, 400, 8, 6, "=6-0.05", 0.05])
    m = wb.create_sheet("materials")
    m.append(["material", "density_kg_m3"])
    m.append(["F-CLC", 3300])
    f = tmp_path / "formula.xlsx"
    wb.save(f)
    code, _, err = run_cli("reduce", "impact", f, capsys=capsys)
    assert code == 2
    assert "formula without a cached value" in err and "row 2" in err and "column 'm_mother_g'" in err


def test_density_from_the_campaign_characterisation_when_not_typed(tmp_path, capsys):
    """A material missing from sheet 'materials' takes the density measured in characterisation/ (issue 11)."""
    from conftest import RAW

    camp = tmp_path / "campaign"
    (camp / "impact").mkdir(parents=True)
    (camp / "characterisation").symlink_to(RAW / "characterisation", target_is_directory=True)
    book = camp / "impact" / "book"
    make_book(book)
    (book / "materials.csv").unlink()
    from labreduce.kinds.impact import reduce
    from labreduce.kinds.materials import load_materials

    res = reduce(camp / "impact")
    rho = load_materials(camp)["F-CLC"].value("density")
    assert res.runs["density_kg_m3"].iloc[0] == pytest.approx(rho, rel=1e-12)
    assert any(f.kind == "density_from_registry" for f in res.flags)
    # without a characterisation folder the material stays unknown, and says where it looked
    lone = tmp_path / "lone"
    make_book(lone)
    (lone / "materials.csv").unlink()
    code, _, err = run_cli("reduce", "impact", lone, capsys=capsys)
    assert code == 2 and "unknown material" in err
