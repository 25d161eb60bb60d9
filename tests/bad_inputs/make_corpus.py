#!/usr/bin/env python
"""Write the bad-input corpus (tests/bad_inputs/<reader>/...) and its manifest.json.

Each case is a malformed file (or folder) and what labreduce must do with it: ``error`` (exit code 2, one line
naming the file and, where they exist, sheet, row and column) or ``warning`` (accepted, with a reported flag of a
named kind). The corpus is committed; rerun this script after changing it:

    python tests/bad_inputs/make_corpus.py
"""
from __future__ import annotations

import os

os.environ.setdefault("SOURCE_DATE_EPOCH", "1577836800")  # kernel files carry a fixed creation time: reruns repeat

import copy
import csv
import io
import json
import shutil
import zipfile
from pathlib import Path

import openpyxl

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
RAW = ROOT / "raw_data"
SHARED = ROOT.parent / "shared" / "data"
CASES: list[dict] = []


def case(path: Path, command: list[str], expect: str = "error", contains=(), where=(), flag: str | None = None,
         note: str = "", xfail: str | None = None):
    """Register one case. ``expect``: ``error`` (exit 2), ``warning`` (exit 0 with a flag of kind ``flag``), ``ok``
    (exit 0) or ``any`` (0 or 2). ``xfail``: why the reader does not do this yet (the test is a strict xfail)."""
    rel = path.relative_to(HERE).as_posix()
    c = {"path": rel, "command": command, "expect": expect, "contains": list(contains),
         "where": list(where), "flag": flag, "note": note}
    if xfail:
        c["xfail"] = xfail
    CASES.append(c)


def _wb_rows(src: Path) -> dict[str, list[list]]:
    wb = openpyxl.load_workbook(src, data_only=True)
    return {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}


FIXED_TIME = (2020, 1, 1, 0, 0, 0)


def _zip_member(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name, date_time=FIXED_TIME)
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def _normalise_xlsx(path: Path) -> None:
    """Fixed zip timestamps and document dates, so that regenerating the corpus reproduces the committed bytes."""
    import re

    with zipfile.ZipFile(path) as z:
        members = [(i.filename, z.read(i)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members:
            if name == "docProps/core.xml":
                data = re.sub(rb"(<dcterms:(created|modified)[^>]*>)[^<]*", rb"\g<1>2020-01-01T00:00:00Z", data)
            z.writestr(_zip_member(name), data)


def _save(rows: dict[str, list[list]], dest: Path, formula: tuple | None = None, merge: tuple | None = None):
    wb = openpyxl.Workbook()
    wb.remove(wb.active)
    for name, data in rows.items():
        ws = wb.create_sheet(name)
        for r in data:
            ws.append(r)
    if formula:
        sheet, cell, text = formula
        wb[sheet][cell] = text
    if merge:
        sheet, rng = merge
        wb[sheet].merge_cells(rng)
    dest.parent.mkdir(parents=True, exist_ok=True)
    wb.save(dest)
    _normalise_xlsx(dest)


def _col(rows, sheet, header):
    return rows[sheet][0].index(header)


def workbook_cases(kind: str, src: Path, sheet: str, num_col: str, cmd_extra=(), unit_swap=None, zip_bomb=True):
    """The generic corruptions of a data-entry workbook, applied to one kind's example workbook.

    ``unit_swap`` = (template suffix, other suffix, factor): the CSV copy states ``num_col`` in another unit
    (default for a ``_g`` column: ``_mg`` and 1000)."""
    if unit_swap is None and num_col.endswith("_g"):
        unit_swap = ("_g", "_mg", 1000)
    d = HERE / kind
    d.mkdir(parents=True, exist_ok=True)
    base = _wb_rows(src)
    cmd = lambda p: ["reduce", kind, "{path}", *cmd_extra]  # noqa: E731

    p = d / "zero_byte.xlsx"
    p.write_bytes(b"")
    case(p, cmd(p), contains=["not a valid .xlsx"], note="zero-byte file")
    p = d / "truncated.xlsx"
    p.write_bytes(src.read_bytes()[: len(src.read_bytes()) // 2])
    case(p, cmd(p), contains=["xlsx"], note="file cut in half")
    p = d / "csv_renamed.xlsx"
    p.write_text(",".join(str(x) for x in base[sheet][0]) + "\n")
    case(p, cmd(p), contains=["not a valid .xlsx"], note="a CSV with an .xlsx name")

    rows = copy.deepcopy(base)
    del rows[sheet]
    rows = rows or {"notes": [["this workbook lost its data sheet"]]}
    p = d / "missing_sheet.xlsx"
    _save(rows, p)
    case(p, cmd(p), contains=["missing sheet"], where=["sheet"])

    rows = copy.deepcopy(base)
    rows[sheet][0][_col(rows, sheet, num_col)] = num_col + "_renamed"
    p = d / "renamed_column.xlsx"
    _save(rows, p)
    case(p, cmd(p), contains=["missing column"], where=["sheet", "column"])

    rows = copy.deepcopy(base)
    j = _col(rows, sheet, num_col)
    rows[sheet] = [r + [r[j]] for r in rows[sheet]]
    p = d / "duplicated_column.xlsx"
    _save(rows, p)
    case(p, cmd(p), contains=["duplicated column"], where=["sheet", "column"])

    for name, value, words in (("text_in_numeric", "n/a", "text in a numeric cell"),
                               ("blank_numeric", None, "blank cell"),
                               ("infinite_number", "inf", "non-finite"),
                               ("date_in_numeric", "2019-03-01T00:00:00", "text in a numeric cell")):
        rows = copy.deepcopy(base)
        rows[sheet][1][_col(rows, sheet, num_col)] = value
        p = d / f"{name}.xlsx"
        _save(rows, p)
        case(p, cmd(p), contains=[words], where=["sheet", "row", "column"])

    rows = copy.deepcopy(base)
    rows[sheet][1][_col(rows, sheet, num_col)] = -abs(float(base[sheet][1][_col(base, sheet, num_col)] or 1)) - 1
    p = d / "negative_number.xlsx"
    _save(rows, p)
    case(p, cmd(p), contains=["row 2"], where=["sheet", "row", "column"], note="negative value in a column >= 0")

    rows = copy.deepcopy(base)
    v = rows[sheet][1][_col(rows, sheet, num_col)]
    rows[sheet][1][_col(rows, sheet, num_col)] = str(v).replace(".", ",") if "." in str(v) else f"{v},0"
    p = d / "decimal_comma.xlsx"
    _save(rows, p)
    case(p, cmd(p), expect="warning", flag="decimal_comma", note="a decimal comma is read and reported")

    rows = copy.deepcopy(base)
    letter = openpyxl.utils.get_column_letter(_col(rows, sheet, num_col) + 1)
    rows[sheet][1][_col(rows, sheet, num_col)] = None
    p = d / "formula_no_cache.xlsx"
    _save(rows, p, formula=(sheet, f"{letter}2", "=1+1"))
    case(p, cmd(p), contains=["formula without a cached value"], where=["sheet", "row", "column"])

    rows = copy.deepcopy(base)
    j = _col(rows, sheet, num_col)
    letter = openpyxl.utils.get_column_letter(j + 1)
    rows[sheet][2][j] = None
    p = d / "merged_cells.xlsx"
    _save(rows, p, merge=(sheet, f"{letter}2:{letter}3"))
    case(p, cmd(p), contains=["blank cell"], where=["sheet", "row", "column"],
         note="a merged cell leaves its lower cells blank")

    if zip_bomb:  # ~300 kB each; the kinds sharing read_workbook need one copy only
        p = d / "zip_bomb.xlsx"
        with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(_zip_member("[Content_Types].xml"), "<Types/>")
            z.writestr(_zip_member("xl/worksheets/sheet1.xml"), b"\0" * (300 * 1024 * 1024))
        case(p, cmd(p), contains=["zip bomb"], note="300 MB of zeros in a small zip")

    # the same sheet as CSV, with a unit in the header that differs from the template
    folder = d / "csv_mg_header"
    folder.mkdir(exist_ok=True)
    for name, data in base.items():
        hdr = list(data[0])
        body = [list(r) for r in data[1:]]
        if name == sheet and unit_swap:
            j = hdr.index(num_col)
            hdr[j] = num_col[: -len(unit_swap[0])] + unit_swap[1]
            for r in body:
                if isinstance(r[j], (int, float)):
                    r[j] = r[j] * unit_swap[2]
        with open(folder / f"{name}.csv", "w", encoding="utf-8", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows([["" if x is None else x for x in r] for r in [hdr] + body])
    if unit_swap:
        case(folder, cmd(folder), expect="warning", flag="unit_converted",
             note=f"{num_col} in {unit_swap[1][1:]}: converted, reported")

    folder = d / "csv_not_utf8"
    shutil.copytree(HERE / kind / "csv_mg_header", folder, dirs_exist_ok=True)
    (folder / f"{sheet}.csv").write_bytes(b"\x81\x8d\x8f\x90\x9d" * 40)
    case(folder, cmd(folder), contains=["decode"], note="bytes undefined in cp1252 and invalid UTF-8")

    folder = d / "csv_utf16_no_bom"
    shutil.copytree(HERE / kind / "csv_mg_header", folder, dirs_exist_ok=True)
    txt = (folder / f"{sheet}.csv").read_text(encoding="utf-8")
    (folder / f"{sheet}.csv").write_bytes(txt.encode("utf-16-le"))
    case(folder, cmd(folder), contains=["UTF-16"])


def impact_specific():
    d = HERE / "impact"
    base = _wb_rows(RAW / "impact" / "impact_F-CLC_washed.xlsx")
    runs = base["runs"]
    hdr = runs[0]

    def mutate(name, col, value, words, row=1):
        rows = copy.deepcopy(base)
        rows["runs"][row][hdr.index(col)] = value
        p = d / f"{name}.xlsx"
        _save(rows, p)
        case(p, ["reduce", "impact", "{path}"], contains=[words], where=["sheet", "row", "column"])

    mutate("mass_gain", "m_debris_g", 5.0, "exceeds the feed")
    mutate("unknown_material", "material", "Z-CLC", "unknown material")
    mutate("angle_zero", "angle_deg", 0, "out of range")
    mutate("duplicate_run_id", "run_id", runs[1][hdr.index("run_id")], "duplicated", row=2)
    sit = next(i for i, r in enumerate(runs) if r[hdr.index("tester")] == "SIT")
    mutate("sit_pressure_outside", "pressure_barg", 9.0, "outside the calibration", row=sit)
    mutate("unknown_tester", "tester", "drop-test", "not allowed")


def cyclone_specific():
    d = HERE / "cyclone"
    src = RAW / "cyclone" / "velocity_loading_355-400.xlsx"
    base = _wb_rows(src)
    hdr = base["passes"][0]
    rows = copy.deepcopy(base)
    rows["passes"][2][hdr.index("pass_no")] = rows["passes"][1][hdr.index("pass_no")]
    p = d / "repeated_pass.xlsx"
    _save(rows, p)
    case(p, ["reduce", "cyclone", "{path}"], contains=["pass"], where=["sheet", "row"])
    rows = copy.deepcopy(base)
    rows["passes"][3][hdr.index("m_feed_g")] = float(rows["passes"][3][hdr.index("m_feed_g")]) + 1.0
    p = d / "feed_above_previous_mother.xlsx"
    _save(rows, p)
    case(p, ["reduce", "cyclone", "{path}"], contains=["previous"], where=["sheet", "row", "column"])


def jet_specific():
    d = HERE / "jet"
    src = RAW / "jet" / "EXP1_F-CLC.xlsx"
    base = _wb_rows(src)
    hdr = base["weighings"][0]
    rows = copy.deepcopy(base)
    rows["weighings"][5][hdr.index("timestamp")], rows["weighings"][6][hdr.index("timestamp")] = (
        rows["weighings"][6][hdr.index("timestamp")], rows["weighings"][5][hdr.index("timestamp")])
    p = d / "timestamps_out_of_order.xlsx"
    _save(rows, p)
    case(p, ["reduce", "jet", "{path}"], contains=["order"], where=["sheet", "row", "column"])
    rows = copy.deepcopy(base)
    rows["weighings"][7][hdr.index("timestamp")] = rows["weighings"][6][hdr.index("timestamp")]
    p = d / "timestamp_duplicated.xlsx"
    _save(rows, p)
    case(p, ["reduce", "jet", "{path}"], contains=["timestamp"], where=["sheet", "row", "column"])
    rows = copy.deepcopy(base)
    rows["weighings"][8][hdr.index("phase")] = "bubbling"
    p = d / "unknown_phase.xlsx"
    _save(rows, p)
    case(p, ["reduce", "jet", "{path}"], contains=["phase"], where=["sheet", "row", "column"])
    jet_row = next(i for i, r in enumerate(base["weighings"]) if r[hdr.index("phase")] == "jet")
    rows = copy.deepcopy(base)
    rows["weighings"][jet_row][hdr.index("u_jet_m_s")] = None
    p = d / "jet_row_without_u_jet.xlsx"
    _save(rows, p)
    case(p, ["reduce", "jet", "{path}"], contains=["u_jet"], where=["sheet", "row", "column"])
    rows = copy.deepcopy(base)
    r = rows["weighings"]
    j = hdr.index("filter_mass_g")
    k = next(i for i in range(2, len(r)) if not r[i][hdr.index("filter_replaced")])
    r[k][j] = float(r[k - 1][j]) - 5.0
    p = d / "filter_mass_falls.xlsx"
    _save(rows, p)
    case(p, ["reduce", "jet", "{path}"], contains=["filter"], where=["sheet", "row", "column"])


def psd_cases():
    d = HERE / "psd"
    d.mkdir(parents=True, exist_ok=True)
    exp = SHARED / "psd_exports"
    ms = exp / "paddy-r__PSD-Analyser__example1.csv"
    raw = ms.read_bytes()
    p = d / "truncated_mastersizer.csv"
    p.write_bytes(raw[: len(raw) // 3])
    case(p, ["psd", "stats", "{path}"], note="Mastersizer CSV cut mid-record")
    p = d / "zero_byte.csv"
    p.write_bytes(b"")
    case(p, ["psd", "stats", "{path}"], contains=["empty"])
    p = d / "binary_noise.csv"
    p.write_bytes(bytes(range(256)) * 8)
    case(p, ["psd", "stats", "{path}"])
    p = d / "unknown_layout.csv"
    p.write_text("colour,taste\nred,sweet\nblue,sour\n")
    case(p, ["psd", "stats", "{path}"], contains=["layout"])
    p = d / "shifted_header.csv"
    p.write_text("\n\n\n,,size,,\nsize_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},{5.0}\n" for i in range(20)))
    case(p, ["psd", "stats", "{path}"], expect="any", note="header below blank rows: read or refused, never a crash")
    p = d / "empty_distribution.csv"
    p.write_text("size_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},0\n" for i in range(20)))
    case(p, ["psd", "stats", "{path}"], contains=["empty"])
    p = d / "sum_far_from_100.csv"
    p.write_text("size_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},1.0\n" for i in range(20)))
    case(p, ["psd", "stats", "{path}"], contains=["100"])
    p = d / "negative_fraction.csv"
    p.write_text("size_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},{-5.0 if i == 7 else 5.5}\n"
                                                         for i in range(19)))
    case(p, ["psd", "stats", "{path}"], contains=["negative"])
    p = d / "text_in_fraction.csv"
    p.write_text("size_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},{'abc' if i == 4 else 5}\n"
                                                         for i in range(20)))
    case(p, ["psd", "stats", "{path}"])
    p = d / "utf16_no_bom.csv"
    p.write_bytes(("size_um,volume_percent\n" + "".join(f"{10 * 1.2 ** i:.3f},5\n" for i in range(20)))
                  .encode("utf-16-le"))
    case(p, ["psd", "stats", "{path}"], expect="any", note="UTF-16 without BOM: decoded or refused, never a crash")
    p = d / "xlsx_that_is_csv.xlsx"
    p.write_text("size_um,volume_percent\n10,50\n20,50\n")
    case(p, ["psd", "stats", "{path}"], expect="ok",
         note="read by content whatever the extension: a bed-PSD CSV (upper class edges) named .xlsx")
    p = d / "sizes_not_increasing.csv"
    p.write_text("size_um,volume_percent\n10,20\n30,20\n20,20\n40,20\n50,20\n")
    case(p, ["psd", "stats", "{path}"], expect="any")
    p = d / "xle_truncated.xle"
    xle = (exp / "SKLEC-LAOLee__GS-Package__1_xc_min.xle").read_bytes()
    p.write_bytes(xle[: len(xle) // 4])
    case(p, ["psd", "stats", "{path}"])
    p = d / "xml_entity_bomb.xle"
    p.write_text('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;'
                 '&lol;&lol;&lol;&lol;&lol;&lol;"><!ENTITY lol3 "&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;'
                 '&lol2;&lol2;">]><lolz>&lol3;</lolz>')
    case(p, ["psd", "stats", "{path}"], note="XML with entity expansion: never expanded")


def kernel_cases():
    d = HERE / "kernels"
    d.mkdir(parents=True, exist_ok=True)
    from labreduce.kernels import thesis_kernels  # noqa: F401
    from labreduce.kernels.format import dump
    from labreduce.kernels.thesis import thesis_kernels as tk

    good = d / "_good.json"
    dump(tk(), good)
    doc = json.loads(good.read_text())
    good.unlink()

    def write(name, mutate, words):
        x = copy.deepcopy(doc)
        mutate(x)
        p = d / f"{name}.json"
        p.write_text(json.dumps(x, indent=1))
        case(p, ["kernels", "check", "{path}"], contains=words)

    k0 = 0

    def first_param(x):
        return next(iter(x["kernels"][k0]["parameters"]))

    write("future_schema", lambda x: x.update({"schema_version": 99}), ["version"])
    write("missing_parameter", lambda x: x["kernels"][k0]["parameters"].pop(first_param(x)), ["missing"])
    write("unknown_unit", lambda x: x["kernels"][k0]["parameters"][first_param(x)].update({"unit": "furlongs"}),
          ["unit"])
    write("length_in_kg", lambda x: [v.update({"unit": "kg"}) for v in x["kernels"][k0]["parameters"].values()
                                     if v.get("unit") in ("m", "um")] or
          x["kernels"][k0]["parameters"][first_param(x)].update({"unit": "kg"}), ["dimension"])
    write("value_is_text", lambda x: x["kernels"][k0]["parameters"][first_param(x)].update({"value": "big"}),
          ["value"])
    p = d / "not_json.json"
    p.write_text("{kernels: [")
    case(p, ["kernels", "check", "{path}"], contains=["JSON"])
    p = d / "zero_byte.json"
    p.write_text("")
    case(p, ["kernels", "check", "{path}"])


def pbm_cases():
    d = HERE / "pbm"
    d.mkdir(parents=True, exist_ok=True)
    good = (ROOT / "labreduce" / "pbm" / "data" / "cfb_two_cyclones.toml").read_text()
    p = d / "not_toml.toml"
    p.write_text("[bed\nheight = ")
    case(p, ["pbm", "run", "--config", "{path}", "--days", "0.001"], contains=["TOML"])
    p = d / "zero_byte.toml"
    p.write_text("")
    case(p, ["pbm", "run", "--config", "{path}", "--days", "0.001"])
    p = d / "negative_dimension.toml"
    lines = good.splitlines()
    import re

    for i, line in enumerate(lines):
        m = re.match(r"^(\s*\w*(d|h|diameter|height)\w*\s*=\s*)([0-9.eE+-]+)(.*)$", line)
        if m:
            lines[i] = f"{m.group(1)}-{m.group(3)}{m.group(4)}"
            break
    p.write_text("\n".join(lines) + "\n")
    case(p, ["pbm", "run", "--config", "{path}", "--days", "0.001"])
    p = d / "unknown_unit_type.toml"
    p.write_text(good + "\n[[units]]\ntype = \"teleporter\"\nname = \"t1\"\n")
    case(p, ["pbm", "run", "--config", "{path}", "--days", "0.001"])

# ------------------------------------------------------------------------------------------- DEM exports, regions

def _dem_base(dest: Path, n_rows: int = 100) -> Path:
    """A small copy of one synthetic CFD-DEM folder (first ``n_rows`` rows of each export, a fixed window), so the
    cases stay small and independent of the regenerated example campaign's steady-state detection."""
    src = RAW / "dem" / "u20_mu0.1_d377"
    dest.mkdir(parents=True, exist_ok=True)
    for f in sorted(src.glob("*.csv")):
        lines = f.read_text(encoding="utf-8").splitlines(keepends=True)
        (dest / f.name).write_text("".join(lines[: n_rows + 1]), encoding="utf-8")
    meta = (src / "simulation.toml").read_text(encoding="utf-8")
    meta = "\n".join(line for line in meta.splitlines() if not line.startswith("[window]"))
    (dest / "simulation.toml").write_text(meta.rstrip() + "\n\n[window]\nstart = 0.2\nend = 0.6\n", encoding="utf-8")
    return dest


def _edit_csv(path: Path, fn):
    rows = list(csv.reader(io.StringIO(path.read_text(encoding="utf-8"))))
    fn(rows)
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    path.write_text(buf.getvalue(), encoding="utf-8")


def dem_cases():
    d = HERE / "dem"
    d.mkdir(parents=True, exist_ok=True)
    regions = d / "regions.toml"
    shutil.copyfile(RAW / "dem" / "regions.toml", regions)
    good_regions = regions.read_text(encoding="utf-8")
    cmd = lambda p, r=regions: ["reduce", "dem", "{path}", "--regions", "{here}/" + r.relative_to(HERE).as_posix()]  # noqa: E731

    base = _dem_base(d / "_reference")
    case(base, cmd(base), expect="ok", note="the trimmed reference folder itself is accepted")
    coll = "collisions.csv"
    vel = "Normal Relative Velocity [m/s]"

    def variant(name, fn, **kw):
        folder = _dem_base(d / name)
        fn(folder)
        case(folder, cmd(folder), **kw)

    def cell(value, row=5, col=vel, file=coll):
        def fn(folder):
            def edit(rows):
                rows[row - 1][rows[0].index(col)] = value
            _edit_csv(folder / file, edit)
        return fn

    variant("text_in_velocity", cell("fast"), contains=["not a number", coll], where=["row", "column"])
    variant("blank_velocity", cell(""), contains=["blank", coll], where=["row", "column"])
    variant("infinite_velocity", cell("inf"), contains=["infinite", coll], where=["row", "column"])
    variant("unknown_collision_type", cell("zz", col="Type"), contains=["collision type"], where=["row", "column"])
    variant("time_backwards", cell("0.0001", row=40, col="Time [s]"), contains=["time"], where=["row", "column"])
    variant("negative_velocity", cell("-14.2", row=6), expect="any",
            note="a negative normal relative velocity (sign convention of the export): read or refused, no crash")

    def rename(old, new, file=coll):
        def fn(folder):
            def edit(rows):
                rows[0][rows[0].index(old)] = new
            _edit_csv(folder / file, edit)
        return fn

    variant("missing_velocity_column", rename(vel, "Speed"), contains=["velocity"], where=["column"])
    variant("unknown_length_unit", rename("Position X [m]", "Position X [furlong]"), contains=["unit"],
            where=["column"])
    def position_in_mm(folder):
        def edit(rows):
            j = rows[0].index("Position X [m]")
            rows[0][j] = "Position X [mm]"
            for r in rows[1:]:
                r[j] = f"{float(r[j]) * 1000:.9g}"
        _edit_csv(folder / coll, edit)
    variant("position_in_mm", position_in_mm, expect="ok", note="a position column in mm is converted (header unit)")

    def swap_columns(folder):
        def edit(rows):
            a, b = rows[0].index(vel), rows[0].index("Position Z [m]")
            for r in rows:
                r[a], r[b] = r[b], r[a]
        _edit_csv(folder / coll, edit)
    variant("swapped_columns", swap_columns, expect="ok", note="columns in another order (headers moved with them)")

    def dup_column(folder):
        _edit_csv(folder / coll, lambda rows: [r.append(r[rows[0].index(vel)]) for r in rows])
    variant("duplicated_column", dup_column, contains=["two columns"], where=["column"])
    variant("zero_byte_collisions", lambda f: (f / coll).write_bytes(b""), contains=["empty"])
    variant("truncated_row", lambda f: (f / coll).write_text(
        (f / coll).read_text(encoding="utf-8")[:-25], encoding="utf-8"), expect="any",
        note="the last row cut mid-number: read (shorter value) or refused, never a crash")
    variant("not_utf8", lambda f: (f / coll).write_bytes((f / coll).read_bytes()[:400] + b"\x81\x8d\x8f\x90\x9d" * 20),
            expect="any", note="undecodable bytes: refused (or decoded as cp1252), never a crash")
    variant("simulation_not_toml", lambda f: (f / "simulation.toml").write_text("name = \n[gas", encoding="utf-8"),
            contains=["TOML"])
    variant("negative_gas_velocity", lambda f: (f / "simulation.toml").write_text(
        (f / "simulation.toml").read_text(encoding="utf-8").replace('gas_velocity = "20 m/s"',
                                                                    'gas_velocity = "-20 m/s"'), encoding="utf-8"),
        contains=["positive"])
    variant("window_reversed", lambda f: (f / "simulation.toml").write_text(
        (f / "simulation.toml").read_text(encoding="utf-8").replace("start = 0.2", "start = 0.9"), encoding="utf-8"),
        contains=["window"])
    variant("wrong_dimension_diameter", lambda f: (f / "simulation.toml").write_text(
        (f / "simulation.toml").read_text(encoding="utf-8").replace('"377.5 um"', '"377.5 kg"'), encoding="utf-8"),
        contains=["particle_diameter"])

    # region files (against the reference folder)
    def region_case(name, text, words, **kw):
        p = d / f"regions_{name}.toml"
        p.write_text(text, encoding="utf-8")
        case(base, cmd(base, p), contains=words, **kw)
        CASES[-1]["named"] = p.name   # the error names the regions file, not the folder

    region_case("not_toml", "[[region]\nname = 1", ["TOML"])
    region_case("overlap", good_regions.replace("z = [0.10, 0.12]", "z = [0.09, 0.12]"), ["overlap"])
    region_case("unknown_mechanism", good_regions.replace('mechanisms = ["wear"]', 'mechanisms = ["melting"]', 1),
                ["mechanism"])
    region_case("negative_radius", good_regions.replace("r = [0, 0.02]", "r = [-0.01, 0.02]", 1), ["radius"])
    region_case("phi_out_of_range", good_regions.replace("phi = [90, 360]", "phi = [90, 400]"), ["phi"])
    region_case("lo_above_hi", good_regions.replace("z = [0.0, 0.03]", "z = [0.03, 0.0]"), ["lower bound"])
    region_case("unknown_key", "colour = \"red\"\n" + good_regions, ["unknown key"])
    region_case("no_regions", "coordinates = \"cylindrical\"\naxis = \"z\"\n", ["region"])
    region_case("duplicate_name", good_regions.replace('name = "7"', 'name = "6"'), ["duplicate"])
    region_case("bad_length_unit", good_regions.replace('length_unit = "m"', 'length_unit = "kg"'), ["length"])
    p = d / "regions_cp1252.toml"
    p.write_bytes(good_regions.replace("entrance", "entr\xe9e").encode("cp1252"))
    case(base, cmd(base, p), expect="any", note="a cp1252 byte in a regions file: read or refused, never a crash")
    CASES[-1]["named"] = p.name


# ----------------------------------------------------------------------------------- characterisation: indentation

def indentation_cases():
    d = HERE / "indentation"
    d.mkdir(parents=True, exist_ok=True)
    src = RAW / "characterisation" / "indentation" / "F-CLC" / "F-CLC-25mN-01.csv"
    lines = src.read_text(encoding="utf-8").splitlines()
    hdr_i = next(i for i, line in enumerate(lines) if line.startswith("Depth"))
    cmd = lambda p: ["reduce", "indentation", "{path}"]  # noqa: E731

    def write(name, new_lines, suffix=".csv", **kw):
        p = d / f"{name}{suffix}"
        p.write_text("\n".join(new_lines) + "\n", encoding="utf-8")
        case(p, cmd(p), **kw)

    def data_cell(row_offset, col, value):
        out = list(lines)
        cells = out[hdr_i + row_offset].split(",")
        cells[col] = value
        out[hdr_i + row_offset] = ",".join(cells)
        return out

    write("_reference", lines, expect="ok", note="the unmodified curve is accepted")
    write("text_in_load", data_cell(10, 1, "n/a"), contains=["text"], where=["row", "column"])
    write("blank_depth", data_cell(10, 0, ""), contains=["blank"], where=["row", "column"])
    write("nan_load", data_cell(12, 1, "nan"), contains=["non-finite"], where=["row", "column"])
    write("time_backwards", data_cell(20, 2, "0.05"), contains=["time"], where=["row", "column"])
    write("header_only", lines[: hdr_i + 1], contains=["no data rows"])
    write("two_rows", lines[: hdr_i + 3], contains=["too few"])
    write("no_header", [line for i, line in enumerate(lines) if i != hdr_i], contains=["header"])
    write("unknown_unit", [lines[hdr_i].replace("Load (mN)", "Load (furlong)") if i == hdr_i else line
                           for i, line in enumerate(lines)], contains=["unit"], where=["column"])
    write("load_in_N_header", [lines[hdr_i].replace("Load (mN)", "Load (N)") if i == hdr_i else line
                               for i, line in enumerate(lines)], contains=["load"],
          note="load column says N while the values are mN: peak 25 N contradicts max_load 25 mN")
    write("depth_in_m", [lines[hdr_i].replace("Depth (nm)", "Depth (m)") if i == hdr_i else line
                         for i, line in enumerate(lines)], contains=["depth"],
          note="depth column says m while values are nm: beyond a nano-indenter's range")
    write("max_load_disagrees", [("max_load: 150 mN" if line.startswith("max_load") else line) for line in lines],
          contains=["maximum load"])
    write("swapped_columns", [",".join([c.split(",")[1], c.split(",")[0], c.split(",")[2]])
                              if i >= hdr_i else c for i, c in enumerate(lines)], expect="ok",
          note="load before depth: columns found by header")
    write("decimal_comma_tab", [c.replace(",", "\t").replace(".", ",") if i >= hdr_i else c
                                for i, c in enumerate(lines)], suffix=".txt", expect="any",
          note="tab-separated with decimal commas: read or refused, never a crash")
    p = d / "zero_byte.csv"
    p.write_bytes(b"")
    case(p, cmd(p), contains=["empty"])
    p = d / "binary.csv"
    p.write_bytes(bytes(range(256)) * 4)
    case(p, cmd(p), contains=["binary"])
    p = d / "utf16.txt"
    p.write_bytes(("\n".join(lines) + "\n").encode("utf-16"))
    case(p, cmd(p), expect="any", note="UTF-16 with BOM: read or refused, never a crash")
    p = d / "cp1252_header.csv"
    p.write_bytes(("\n".join(lines).replace("Depth (nm)", "Depth (nm)").replace("indenter: Berkovich",
                                                                                 "indenter: Berkovich \xb5")
                   + "\n").encode("cp1252"))
    case(p, cmd(p), expect="any", note="a cp1252 byte in the header block: read or refused, never a crash")
    p = d / "truncated.csv"
    raw = src.read_bytes()
    p.write_bytes(raw[: len(raw) // 2])
    case(p, cmd(p), expect="any", note="a curve cut in half (loading only): refused or flagged, never a crash")
    p = d / "csv_renamed.xlsx"
    p.write_bytes(raw)
    case(p, cmd(p), contains=["xlsx"], note="a CSV export with an .xlsx name")
    p = d / "empty_folder"
    p.mkdir(exist_ok=True)
    (p / "README.md").write_text("no curves here\n", encoding="utf-8")
    case(p, cmd(p), contains=["no load-displacement exports"])


# ------------------------------------------------------------------------- characterisation: porosimetry and EDX

def _csv_folder_to_xlsx(folder: Path, dest: Path) -> Path:
    rows = {}
    for f in sorted(folder.glob("*.csv")):
        data = list(csv.reader(io.StringIO(f.read_text(encoding="utf-8"))))
        conv = lambda x: (None if x == "" else (float(x) if x.replace(".", "", 1).replace("-", "", 1)  # noqa: E731
                                                 .replace("e", "", 1).isdigit() else x))
        rows[f.stem] = [data[0]] + [[conv(x) for x in r] for r in data[1:]]
    _save(rows, dest)
    return dest


def characterisation_cases():
    tmp = HERE / "_tmp"
    tmp.mkdir(exist_ok=True)
    por = _csv_folder_to_xlsx(RAW / "characterisation" / "porosimetry", tmp / "porosimetry.xlsx")
    workbook_cases("porosimetry", por, "porosimetry", "skeletal_density_g_ml",
                   unit_swap=("_g_ml", "_kg_m3", 1000), zip_bomb=False)
    edx = _csv_folder_to_xlsx(RAW / "characterisation" / "edx", tmp / "edx.xlsx")
    workbook_cases("edx", edx, "edx", "Mn", zip_bomb=False)
    shutil.rmtree(tmp)

    d = HERE / "porosimetry"
    src = RAW / "characterisation" / "porosimetry" / "porosimetry.csv"
    text = src.read_text(encoding="utf-8").splitlines()
    hdr = text[0].split(",")

    def pcase(name, fn, words, where=("row", "column"), **kw):
        folder = d / name
        folder.mkdir(parents=True, exist_ok=True)
        rows = [line.split(",") for line in text]
        fn(rows)
        (folder / "porosimetry.csv").write_text("\n".join(",".join(r) for r in rows) + "\n", encoding="utf-8")
        case(folder, ["reduce", "porosimetry", "{path}"], contains=words, where=list(where), **kw)

    j_s, j_b = hdr.index("skeletal_density_g_ml"), hdr.index("bulk_density_g_ml")
    pcase("skeletal_below_envelope", lambda r: r[1].__setitem__(j_s, "1.5"), ["skeletal density"])
    pcase("swapped_density_columns", lambda r: [x.__setitem__(slice(None), [x[j_s] if k == j_b else x[j_b]
                                                                             if k == j_s else v
                                                                             for k, v in enumerate(x)])
                                                 for x in r[1:]], ["density"],
          note="bulk and skeletal values typed in each other's column")
    pcase("density_in_kg_m3_values", lambda r: r[1].__setitem__(j_s, "3607.56"), ["skeletal_density"],
          note="kg/m^3 value under a g/ml header: above the 25 g/ml bound")
    pcase("intrusion_too_large", lambda r: r[1].__setitem__(hdr.index("interparticle_intrusion_ml_g"), "0.9"),
          ["interparticle intrusion"])
    pcase("duplicate_sample", lambda r: r[2].__setitem__(0, r[1][0]), ["duplicated"])

    d = HERE / "edx"
    src = RAW / "characterisation" / "edx" / "edx.csv"
    text = src.read_text(encoding="utf-8").splitlines()
    hdr = text[0].split(",")

    def ecase(name, fn, words, where=("row", "column"), **kw):
        folder = d / name
        folder.mkdir(parents=True, exist_ok=True)
        rows = [line.split(",") for line in text]
        fn(rows)
        (folder / "edx.csv").write_text("\n".join(",".join(r) for r in rows) + "\n", encoding="utf-8")
        case(folder, ["reduce", "edx", "{path}"], contains=words, where=list(where), **kw)

    ecase("fraction_above_100", lambda r: r[1].__setitem__(hdr.index("Mn"), "158.9"), ["Mn"])
    ecase("total_mismatch", lambda r: r[1].__setitem__(hdr.index("Total"), "80.0"), [], where=(),
          expect="warning", flag="total_mismatch")
    ecase("not_normalised", lambda r: [x.__setitem__(hdr.index("Mn"), f"{float(x[hdr.index('Mn')]) * 0.5:.4f}")
                                       or x.__setitem__(hdr.index("Total"), "") for x in r[1:]], [], where=(),
          expect="warning", flag="not_normalised", note="fractions sum far from 100 wt% with no Total column value")
    ecase("missing_O", lambda r: [x.pop(hdr.index("O")) for x in r], ["O"], where=("column",))
    ecase("duplicate_spectrum", lambda r: r[2].__setitem__(1, r[1][1]), ["duplicated"])


# --------------------------------------------------------------------------------------------- more PSD families

def psd_family_cases():
    d = HERE / "psd"
    exp = SHARED / "psd_exports"
    cmd = lambda p: ["psd", "stats", "{path}"]  # noqa: E731

    def derive(name, src_name, fn, **kw):
        raw = (exp / src_name).read_bytes()
        p = d / name
        p.write_bytes(fn(raw))
        case(p, cmd(p), **kw)

    ls = "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls"
    derive("ls_truncated.$ls", ls, lambda b: b[: len(b) // 3], note="LS run file cut mid-record")
    derive("ls_header_only.$ls", ls, lambda b: b[: b.index(b"\n", 200)], note="only the [common] block")
    derive("ls_utf16.$ls", ls, lambda b: b.decode("cp1252").encode("utf-16"), expect="any",
           note="LS run file re-saved as UTF-16: read or refused, never a crash")
    derive("ls_text_in_bins.$ls", ls, lambda b: _replace_numbers(b, b"abc", start=b.index(b"[#Binheight]"), count=3),
           contains=["#Binheight"])
    derive("ls_not_utf8.$ls", ls, lambda b: b[:600] + b"\x81\x8d\x8f\x90\x9d" * 50 + b[600:], expect="any",
           note="bytes undefined in cp1252 in the header: refused or read, never a crash")
    ms3 = "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV"
    derive("multisizer_truncated.#M3.CSV", ms3, lambda b: b[: len(b) // 2], expect="any",
           note="Multisizer export cut in half: refused or read with fewer bins, never a crash")
    derive("multisizer_header_only.#M3.CSV", ms3, lambda b: b[:300])
    derive("multisizer_text_in_bins.#M3.CSV", ms3, lambda b: _replace_numbers(b, b"x", start=len(b) // 2, count=5))
    derive("multisizer_lf_endings.#M3.CSV", ms3, lambda b: b.replace(b"\r", b"\n"), expect="ok",
           note="the classic-Mac CR line ends converted to LF: same reading")
    xle = "SKLEC-LAOLee__GS-Package__1_xc_min.xle"
    derive("xle_utf8_reencoded.xle", xle, lambda b: b.decode("utf-16").encode("utf-8"), expect="any",
           note="CAMSIZER .xle re-saved as UTF-8 (wrong encoding): read or refused, never a crash")
    derive("xle_cp1252_reencoded.xle", xle, lambda b: b.decode("utf-16").encode("cp1252", "replace"), expect="any",
           note="CAMSIZER .xle re-saved as cp1252: read or refused, never a crash")
    derive("xle_header_only.xle", xle, lambda b: b[:1200])
    derive("xle_text_in_table.xle", xle, lambda b: _replace_numbers(b.decode("utf-16").encode("utf-8"), b"q",
                                                                   start=len(b) // 4, count=8).decode("utf-8")
           .encode("utf-16"), expect="any", note="letters in the p3/Q3 table: refused or rows skipped with a flag")
    mx = "paddy-r__PSD-Analyser__example2.xlsx"
    derive("mastersizer_xlsx_truncated.xlsx", mx, lambda b: b[: len(b) // 2], contains=["xlsx"])
    wb = openpyxl.load_workbook(exp / mx, data_only=True)
    rows = {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in wb.worksheets}
    first = next(iter(rows))
    shifted = {k: ([[None] * 3] * 3 + v if k == first else v) for k, v in rows.items()}
    p = d / "mastersizer_xlsx_shifted_header.xlsx"
    _save(shifted, p)
    case(p, cmd(p), expect="any", note="three blank rows above the Mastersizer header: read or refused")
    blank = {k: ([v[0]] if k == first else v) for k, v in rows.items()}
    p = d / "mastersizer_xlsx_no_records.xlsx"
    _save(blank, p)
    case(p, cmd(p), note="header row only")
    ms = "paddy-r__PSD-Analyser__example1.csv"
    derive("mastersizer_csv_cp1252.csv", ms, lambda b: b.replace(b"Sample Name", b"Sample Name \xb5", 1), expect="any",
           note="a cp1252 byte (micro sign) in the Mastersizer header: read or refused, never a crash")
    derive("mastersizer_csv_utf16.csv", ms, lambda b: b.decode("utf-8", "replace").encode("utf-16"), expect="any",
           note="Mastersizer CSV re-saved as UTF-16 with BOM")
    derive("mastersizer_csv_semicolons.csv", ms, lambda b: b.replace(b",", b";"), expect="any",
           note="semicolon-separated (European Excel): read or refused, never a crash")
    derive("mastersizer_csv_text_cell.csv", ms, lambda b: _replace_numbers(b, b"n/a", start=len(b) // 2, count=1))
    derive("mastersizer_csv_is_xlsx.csv", mx, lambda b: b, expect="any",
           note="an xlsx with a .csv name: read by content, or refused")


def _replace_numbers(raw: bytes, what: bytes, start: int, count: int) -> bytes:
    """Replace the first ``count`` decimal numbers after byte ``start`` with ``what``."""
    import re

    head, tail = raw[:start], raw[start:]
    return head + re.sub(rb"(?<![\w.])\d+\.\d+(?![\w.])", what, tail, count=count)


# -------------------------------------------------------------------------------- more kernel and PBM refusals

def kernel_more_cases():
    d = HERE / "kernels"
    from labreduce.kernels.format import dump
    from labreduce.kernels.thesis import thesis_kernels as tk

    good = d / "_good.json"
    dump(tk(), good)
    doc = json.loads(good.read_text())
    good.unlink()
    idx = {k["type"]: i for i, k in reversed(list(enumerate(doc["kernels"])))}

    def write(name, mutate, words, **kw):
        x = copy.deepcopy(doc)
        mutate(x)
        p = d / f"{name}.json"
        p.write_text(json.dumps(x, indent=1))
        case(p, ["kernels", "check", "{path}"], contains=words, **kw)

    def param(x, typ, name):
        return x["kernels"][idx[typ]]["parameters"][name]

    write("velocity_exponent_with_unit", lambda x: param(x, "cyclone", "exp_u").update({"unit": "m/s"}),
          ["exp_u"], note="an exponent must be dimensionless")
    write("negative_orifice_diameter", lambda x: param(x, "jet", "d_or_ref").update({"value": -5.0}),
          ["d_or_ref"], note="a negative length")
    write("negative_density", lambda x: param(x, "single_particle", "rho_p").update({"value": -3300.0}),
          ["rho_p"])
    write("nan_value", lambda x: param(x, "jet", "c_jet").update({"value": float("nan")}), ["c_jet"])
    write("unknown_type", lambda x: x["kernels"][0].update({"type": "grinder"}), ["type"])
    write("covariance_wrong_shape", lambda x: x["kernels"][0].update(
        {"covariance": {"names": list(x["kernels"][0]["parameters"])[:2], "matrix": [[1.0]]}}), ["covariance"])
    write("validity_min_above_max", lambda x: x["kernels"][idx["jet"]].update(
        {"validity": {"u_jet": {"min": 100.0, "max": 10.0, "unit": "m/s"}}}), ["validity"])
    write("kernels_not_a_list", lambda x: x.update({"kernels": {"a": 1}}), ["kernels"])
    p = d / "utf16.json"
    p.write_bytes(json.dumps(doc).encode("utf-16"))
    case(p, ["kernels", "check", "{path}"], expect="any", note="UTF-16 JSON: read or refused, never a crash")
    p = d / "truncated.json"
    t = json.dumps(doc, indent=1)
    p.write_text(t[: len(t) // 2])
    case(p, ["kernels", "check", "{path}"], contains=["JSON"])


def pbm_more_cases():
    d = HERE / "pbm"
    good = (ROOT / "labreduce" / "pbm" / "data" / "cfb_two_cyclones.toml").read_text()
    cmd = ["pbm", "run", "--config", "{path}", "--days", "0.001"]

    def write(name, text, words, **kw):
        p = d / f"{name}.toml"
        p.write_text(text)
        case(p, list(cmd), contains=words, **kw)

    write("schedule_gap", good.replace("t_start_days = 1.0", "t_start_days = 1.2"), ["gap"])
    write("schedule_overlap", good.replace("t_start_days = 1.0", "t_start_days = 0.8"), ["overlap"])
    write("dt_above_dt_max_thesis", good.replace("dt_s = 0.5", "dt_s = 100.0"), ["dt_max"],
          note="the explicit thesis scheme with a step far above its stability limit")
    write("negative_bed_diameter", good.replace("d_bed = 0.1", "d_bed = -0.1"), ["d_bed"])
    write("zero_cyclone_diameter", good.replace("d_cyc = 0.04", "d_cyc = 0.0", 1), ["d_cyc"])
    write("length_as_text", good.replace("d_bed = 0.1", 'd_bed = "ten cm"'), ["d_bed"])
    write("unknown_section", good + "\n[teleport]\nspeed = 1\n", ["teleport"])
    write("recycle_from_nowhere", good.replace('from = "secondary"', 'from = "tertiary"'), ["tertiary"])
    write("unknown_scheme", good.replace('scheme = "thesis"', 'scheme = "magic"'), ["scheme"])
    write("negative_mass", good.replace("mass_kg = 3.2", "mass_kg = -3.2"), ["mass"])
    assert "u_jet = 55.0\nq_pb = 0.0\n\n[[units]]" in good  # the bed unit's jet velocity
    write("nan_velocity", good.replace("u_jet = 55.0\nq_pb = 0.0\n\n[[units]]", "u_jet = nan\nq_pb = 0.0\n\n[[units]]", 1),
          ["u_jet"])
    write("d_max_below_initial_psd", good.replace("d_max_um = 735.0", "d_max_um = 1.0"), ["d_max"],
          note="a size grid ending at 1 um under a 339 um initial PSD")
    p = d / "cp1252.toml"
    p.write_bytes(good.replace("# Example", "# Exampl\xe9", 1).encode("cp1252"))
    case(p, list(cmd), contains=["UTF-8"], note="a cp1252 byte in a comment: TOML must be UTF-8")



def main():
    for sub in ("impact", "cyclone", "jet", "psd", "kernels", "pbm", "porosimetry", "edx", "dem", "indentation",
                "_tmp"):
        shutil.rmtree(HERE / sub, ignore_errors=True)
    workbook_cases("impact", RAW / "impact" / "impact_F-CLC_washed.xlsx", "runs", "m_feed_g")
    impact_specific()
    workbook_cases("cyclone", RAW / "cyclone" / "velocity_loading_355-400.xlsx", "passes", "m_feed_g")
    cyclone_specific()
    workbook_cases("jet", RAW / "jet" / "EXP1_F-CLC.xlsx", "weighings", "filter_mass_g")
    jet_specific()
    psd_cases()
    kernel_cases()
    pbm_cases()
    dem_cases()
    indentation_cases()
    characterisation_cases()
    psd_family_cases()
    kernel_more_cases()
    pbm_more_cases()
    (HERE / "manifest.json").write_text(json.dumps({"cases": CASES}, indent=1) + "\n")
    print(f"{len(CASES)} cases written to {HERE}")


if __name__ == "__main__":
    main()
