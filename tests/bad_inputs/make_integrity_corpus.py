#!/usr/bin/env python
"""Write the issue-18 part of the bad-input corpus (tests/bad_inputs/integrity/...) and integrity_manifest.json.

Same case format as make_corpus.py (``expect``: error | warning | ok | any; ``contains``; ``where``; ``flag``): silent
loss (stale sheet dimensions, hidden and near-duplicate sheets, hidden rows, grams under a kg header), non-physical
values, text that crashed the layout or the plots, unit-string and nesting bombs, formula injection. Every file is
written here from the bundled raw_data or by hand; rerun after changing it:

    python tests/bad_inputs/make_integrity_corpus.py
"""
from __future__ import annotations

import os

os.environ.setdefault("SOURCE_DATE_EPOCH", "1577836800")  # kernel files carry a fixed creation time

import copy
import json
import re
import shutil
import sys
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from integrity_helpers import patch_dimension, save_rows, sheet_rows  # noqa: E402

ROOT = HERE.parents[1]
RAW = ROOT / "raw_data"
OUT = HERE / "integrity"
CASES: list[dict] = []
FIXED_TIME = (2020, 1, 1, 0, 0, 0)


def case(path: Path, command, expect="error", contains=(), where=(), flag=None, note=""):
    CASES.append({"path": path.relative_to(HERE).as_posix(), "command": list(command), "expect": expect,
                  "contains": list(contains), "where": list(where), "flag": flag, "note": note})


def _fixed(path: Path) -> Path:
    """Fixed zip times and document dates: regenerating reproduces the committed bytes."""
    with zipfile.ZipFile(path) as z:
        members = [(i.filename, z.read(i)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in members:
            if name == "docProps/core.xml":
                data = re.sub(rb"(<dcterms:(created|modified)[^>]*>)[^<]*", rb"\g<1>2020-01-01T00:00:00Z", data)
            info = zipfile.ZipInfo(name, date_time=FIXED_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
    return path


def _set(rows, sheet, column, value, only=None):
    h = rows[sheet][0]
    j = h.index(column)
    for i, r in enumerate(rows[sheet][1:], start=1):
        if only is None or i in only:
            r[j] = value(r[j]) if callable(value) else value
    return rows


def workbook_cases():
    d = OUT / "impact"
    base = sheet_rows(RAW / "impact" / "impact_F-CLC_nonwashed.xlsx")
    cmd = ["reduce", "impact", "{path}"]

    def wb(name, rows, **kw):
        return _fixed(save_rows(rows, d / f"{name}.xlsx", **kw))

    p = wb("stale_dimension", copy.deepcopy(base))
    patch_dimension(p, "A1:N10")
    _fixed(p)
    case(p, cmd, expect="ok", note="<dimension ref='A1:N10'> over 60 rows: read to the real last row")
    stale = copy.deepcopy(base["runs"])
    for r in stale[1:]:
        r[11] = r[11] * 100
    p = wb("hidden_twin_sheet", {"runs": base["runs"], "runs ": stale, "materials": base["materials"]},
           hidden=("runs ",))
    case(p, cmd, contains=["differ only in case", "'runs '", "hidden"], where=["sheet"],
         note="a hidden stale copy 'runs ' beside 'runs'")
    p = wb("hidden_runs_sheet", copy.deepcopy(base), hidden=("runs",))
    case(p, cmd, contains=["hidden"], where=["sheet"])
    p = wb("hidden_rows", copy.deepcopy(base), hidden_rows={"runs": [3, 4]})
    case(p, cmd, expect="warning", flag="hidden_rows")
    rows = copy.deepcopy(base)
    rows["runs"][0][11] = "m_feed_kg"
    case(wb("grams_under_kg_header", rows), cmd, contains=["physical bounds", "m_feed_kg"], where=["row", "column"])
    case(wb("grazing_angle", _set(copy.deepcopy(base), "runs", "angle_deg", 1e-12, {1})), cmd,
         contains=["angle_deg"], where=["sheet", "row", "column"])
    case(wb("density_1e308", _set(copy.deepcopy(base), "materials", "density_kg_m3", 1e308)), cmd,
         contains=["physical range"], where=["sheet", "row", "column"])
    case(wb("velocity_1e308", _set(copy.deepcopy(base), "runs", "velocity_m_s", 1e308, {2})), cmd,
         contains=["physical range"], where=["sheet", "row", "column"])
    long = "M" * 5000
    rows = _set(_set(copy.deepcopy(base), "runs", "material", long), "materials", "material", long)
    case(wb("name_5000_chars", rows), cmd, contains=["5000 characters"], where=["sheet", "row", "column"])
    rows = _set(copy.deepcopy(base), "runs", "cutoff_um", None)
    rows["settings"] = [["setting", "value"], ["cutoff_steps", "0"]]
    case(wb("cutoff_steps_zero", rows), cmd, contains=["cutoff_steps"], where=["sheet", "row"])
    for name, text in (("mathtext_name", "$x^{2$"), ("formula_name", '=HYPERLINK("http://x","y")')):
        rows = _set(_set(copy.deepcopy(base), "runs", "material", text), "materials", "material", text)
        case(wb(name, rows), cmd + ["--no-report"], expect="ok", note="a name is text: plotted and written as such")

    jet = sheet_rows(RAW / "jet" / "EXP1_F-CLC.xlsx")
    d = OUT / "jet"
    p = _fixed(save_rows(_set(copy.deepcopy(jet), "weighings", "timestamp", lambda v: f"{v}+05:00", {3}),
                         d / "utc_offset_mixed.xlsx"))
    case(p, ["reduce", "jet", "{path}"], contains=["UTC offset"], where=["sheet", "row", "column"])
    p = _fixed(save_rows(_set(copy.deepcopy(jet), "weighings", "timestamp", lambda v: f"{v}+05:00"),
                         d / "utc_offset_all.xlsx"))
    case(p, ["reduce", "jet", "{path}"], expect="warning", flag="timestamps_utc")
    cyc = sheet_rows(RAW / "cyclone" / "velocity_loading_355-400.xlsx")
    p = _fixed(save_rows(_set(copy.deepcopy(cyc), "conditions", "gas_velocity_m_s", 1e308, {1}),
                         OUT / "cyclone" / "gas_velocity_1e308.xlsx"))
    case(p, ["reduce", "cyclone", "{path}"], contains=["physical range"], where=["sheet", "row", "column"])


def kernel_cases():
    d = OUT / "kernels"
    d.mkdir(parents=True, exist_ok=True)
    from labreduce.kernels.format import dump
    from labreduce.kernels.thesis import thesis_kernels

    dump(thesis_kernels(), d / "_valid.json")
    good = json.loads((d / "_valid.json").read_text())
    (d / "_valid.json").unlink()
    for name, text, words in (("nested_200000.json", "[" * 200_000, ["nested too deep"]),
                              ("int_400_digits.json", '{"format": ' + "9" * 400 + "}", ["400 digits"])):
        (d / name).write_text(text)
        case(d / name, ["kernels", "check", "{path}"], contains=words)
    doc = copy.deepcopy(good)
    doc["created"] = 5
    (d / "created_not_text.json").write_text(json.dumps(doc, indent=1))
    case(d / "created_not_text.json", ["kernels", "check", "{path}"], expect="any",
         note="only the JSON schema sees it: kernels check reports it (exit 0 with FAILED or 2)")
    doc = copy.deepcopy(good)
    first = doc["kernels"][0]["parameters"]
    first[next(iter(first))]["unit"] = "(9**9**9)"
    (d / "unit_bomb.json").write_text(json.dumps(doc, indent=1))
    case(d / "unit_bomb.json", ["kernels", "check", "{path}"], expect="any",
         note="arithmetic in a unit: refused by the unit grammar, never evaluated")


def dem_cases():
    ref = HERE / "dem" / "_reference"
    d = OUT / "dem" / "unit_bomb"
    shutil.copytree(ref, d)
    sim = (d / "simulation.toml").read_text().replace('"377.5 um"', '"377.5 (9**9**9)"')
    (d / "simulation.toml").write_text(sim)
    case(d, ["reduce", "dem", "{path}", "--regions", "{here}/dem/regions.toml"], contains=["unit"],
         note="pint would evaluate 9**9**9 for ever")
    d = OUT / "dem" / "name_5000_chars"
    shutil.copytree(ref, d)
    text = (ref / "simulation.toml").read_text()
    assert 'name = "u20_mu0.1_d377"' in text
    (d / "simulation.toml").write_text(text.replace('name = "u20_mu0.1_d377"', 'name = "' + "N" * 5000 + '"'))
    case(d, ["reduce", "dem", "{path}", "--regions", "{here}/dem/regions.toml"], contains=["5000 characters"],
         note="a 5000-character name broke the PDF layout")
    d = OUT / "dem" / "toml_nested_5000"
    shutil.copytree(ref, d)
    (d / "simulation.toml").write_text((ref / "simulation.toml").read_text() + "deep = " + "[" * 5000 + "\n")
    case(d, ["reduce", "dem", "{path}", "--regions", "{here}/dem/regions.toml"], contains=["nested too deep"])


def indentation_cases():
    ref = (HERE / "indentation" / "_reference.csv").read_text()
    d = OUT / "indentation"
    d.mkdir(parents=True, exist_ok=True)
    bomb = re.sub(r"\(nm\)", "((9**9**9))", ref, count=1)
    assert bomb != ref
    (d / "unit_bomb.csv").write_text(bomb)
    case(d / "unit_bomb.csv", ["reduce", "indentation", "{path}"], expect="any",
         note="the header unit is not a unit (never evaluated): read as an unknown header, no hang")


def main():
    shutil.rmtree(OUT, ignore_errors=True)
    workbook_cases()
    kernel_cases()
    dem_cases()
    indentation_cases()
    (HERE / "integrity_manifest.json").write_text(json.dumps({"cases": CASES}, indent=1) + "\n")
    print(f"{len(CASES)} cases written to {OUT}")


if __name__ == "__main__":
    main()
