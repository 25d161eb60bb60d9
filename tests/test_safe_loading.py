"""Safe loading: nothing in an input file is executed, expanded or followed.

* workbooks: macros (``xl/vbaProject.bin``) are never run and external links never followed: the cached value of an
  external-link formula is what is read, and an uncached one is refused;
* XML inside workbooks is parsed by expat with its entity-amplification limit: a "billion laughs" sheet and an
  external (``SYSTEM``) entity are refused with exit code 2, and the entity's target is never read into a value;
* TOML is read with :mod:`tomllib` only, and no module of the package calls ``eval``/``exec``/``pickle``/
  ``yaml.load``/``marshal`` or an XML parser of its own (a source scan);
* text such as ``=cmd|'/C calc'!A0`` or ``__import__('os')`` in a cell is data, refused as text in a numeric column.
"""
from __future__ import annotations

import ast
import re
import shutil
import zipfile
from pathlib import Path

import openpyxl
import pytest

from conftest import RAW, ROOT, run_cli
from labreduce.core.errors import InputError
from labreduce.kinds.impact.schema import SCHEMA as IMPACT_SCHEMA
from labreduce.readers.workbook import read_workbook

SRC = RAW / "impact" / "impact_F-CLC_washed.xlsx"


def _copy_rows(src: Path, dest: Path) -> None:
    """Re-save the example workbook's values with openpyxl (inline strings, plain numeric cells)."""
    wb_in = openpyxl.load_workbook(src, data_only=True)
    wb = openpyxl.Workbook()
    wb.remove(wb.active)
    for ws_in in wb_in.worksheets:
        ws = wb.create_sheet(ws_in.title)
        for r in ws_in.iter_rows(values_only=True):
            ws.append(list(r))
    wb.save(dest)


def _rewrite(src: Path, dest: Path, edit=None, extra: dict | None = None, sheet: str = "xl/worksheets/sheet1.xml"):
    """Copy a workbook zip member by member, editing one sheet's XML and adding parts."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for n in zin.namelist():
            data = zin.read(n)
            if n == sheet and edit is not None:
                data = edit(data.decode("utf-8")).encode("utf-8")
            zout.writestr(n, data)
        for k, v in (extra or {}).items():
            zout.writestr(k, v)


@pytest.fixture
def base(tmp_path) -> Path:
    p = tmp_path / "base.xlsx"
    _copy_rows(SRC, p)
    return p


def _m_feed_cell(path: Path) -> str:
    """The address of the first data row's m_feed_g cell in the runs sheet."""
    ws = openpyxl.load_workbook(path, read_only=True)["runs"]
    header = next(ws.iter_rows(min_row=1, max_row=1, values_only=True))
    return f"{openpyxl.utils.get_column_letter(list(header).index('m_feed_g') + 1)}2"


def test_macro_part_is_ignored(base, tmp_path):
    """A workbook carrying a VBA project reads exactly as the same workbook without it (nothing is run)."""
    marker = tmp_path / "macro_ran"
    vba = (b"Attribute VB_Name = \"Module1\"\nSub Auto_Open()\n  Open \"" + str(marker).encode()
           + b"\" For Output As #1\nEnd Sub\n")
    ct = zipfile.ZipFile(base).read("[Content_Types].xml").decode()
    ct = ct.replace("</Types>", '<Default Extension="bin" ContentType="application/vnd.ms-office.vbaProject"/></Types>')
    xlsm = tmp_path / "with_macro.xlsm"
    with zipfile.ZipFile(base) as zin, zipfile.ZipFile(xlsm, "w", zipfile.ZIP_DEFLATED) as zout:
        for n in zin.namelist():
            zout.writestr(n, ct if n == "[Content_Types].xml" else zin.read(n))
        zout.writestr("xl/vbaProject.bin", vba)
    plain = read_workbook(base, IMPACT_SCHEMA)["runs"].drop(columns="_row", errors="ignore")
    macro = read_workbook(xlsm, IMPACT_SCHEMA)["runs"].drop(columns="_row", errors="ignore")
    assert plain.equals(macro)
    assert not marker.exists()


def test_external_link_cached_value_is_read_not_followed(base, tmp_path):
    """``='[linked.xlsx]runs'!L2`` with a cached 7.25: the cached value is read; the linked file (holding 99) is not."""
    linked = tmp_path / "linked.xlsx"
    wb = openpyxl.Workbook()
    wb.active.title = "runs"
    wb.active["L2"] = 99.0
    wb.save(linked)
    addr = _m_feed_cell(base)
    pat = re.compile(rf'<c r="{addr}"([^>]*)>.*?</c>')

    def edit(xml):
        assert pat.search(xml), xml[:400]
        return pat.sub(f'<c r="{addr}"><f>[1]runs!L2</f><v>7.25</v></c>', xml, count=1)

    ext = ('<?xml version="1.0" encoding="UTF-8"?><externalLink xmlns="http://schemas.openxmlformats.org/'
           'spreadsheetml/2006/main"><externalBook xmlns:r="http://schemas.openxmlformats.org/officeDocument/2006/'
           'relationships" r:id="rId1"><sheetNames><sheetName val="runs"/></sheetNames></externalBook></externalLink>')
    rels = ('<?xml version="1.0" encoding="UTF-8"?><Relationships xmlns="http://schemas.openxmlformats.org/package/'
            '2006/relationships"><Relationship Id="rId1" Type="http://schemas.openxmlformats.org/officeDocument/2006/'
            f'relationships/externalLinkPath" Target="{linked.as_uri()}" TargetMode="External"/></Relationships>')
    dest = tmp_path / "external.xlsx"
    _rewrite(base, dest, edit, {"xl/externalLinks/externalLink1.xml": ext,
                                "xl/externalLinks/_rels/externalLink1.xml.rels": rels})
    df = read_workbook(dest, IMPACT_SCHEMA)["runs"]
    assert df["m_feed_g"].iloc[0] == pytest.approx(7.25)


def test_external_link_without_cache_is_refused(base, tmp_path):
    addr = _m_feed_cell(base)
    pat = re.compile(rf'<c r="{addr}"([^>]*)>.*?</c>')
    dest = tmp_path / "external_uncached.xlsx"
    _rewrite(base, dest, lambda xml: pat.sub(f'<c r="{addr}"><f>[1]runs!L2</f></c>', xml, count=1))
    with pytest.raises(InputError) as e:
        read_workbook(dest, IMPACT_SCHEMA)
    assert "formula without a cached value" in str(e.value)
    assert e.value.row == 2 and e.value.column == "m_feed_g"


def _laughs() -> str:
    ents = ['<!ENTITY lol0 "lollollollollollollollollollol">']
    ents += [f'<!ENTITY lol{i} "' + f"&lol{i - 1};" * 10 + '">' for i in range(1, 10)]
    return "<!DOCTYPE worksheet [" + "".join(ents) + "]>"


def _first_text_cell(xml: str, text: str) -> str:
    out, n = re.subn(r"<t>F-CLC</t>", f"<t>{text}</t>", xml, count=1)
    assert n == 1
    return out


def test_entity_expansion_bomb_is_refused(base, tmp_path, capsys):
    dest = tmp_path / "laughs.xlsx"
    _rewrite(base, dest, lambda xml: _laughs() + _first_text_cell(xml, "&lol9;"))
    code, _, err = run_cli("reduce", "impact", dest, capsys=capsys)
    assert code == 2, err
    assert "laughs.xlsx" in err and "Traceback" not in err


def test_external_entity_is_not_resolved(base, tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    dest = tmp_path / "xxe.xlsx"
    _rewrite(base, dest, lambda xml: f'<!DOCTYPE worksheet [<!ENTITY xxe SYSTEM "{secret.as_uri()}">]>'
             + _first_text_cell(xml, "&xxe;"))
    code, out, err = run_cli("reduce", "impact", dest, "--json", capsys=capsys)
    assert code == 2, err
    assert "TOPSECRET" not in out + err


def test_xml_like_xle_is_not_parsed_as_xml(tmp_path, capsys):
    """The CAMSIZER .xle reader reads UTF-16 text tables; an XML document with entities is an unknown layout."""
    p = tmp_path / "bomb.xle"
    p.write_text('<?xml version="1.0"?>' + _laughs().replace("worksheet", "x") + "<x>&lol9;</x>")
    code, out, err = run_cli("psd", "stats", p, capsys=capsys)
    assert code == 2, err
    assert "lollol" not in out + err


@pytest.mark.parametrize("payload", ["=cmd|'/C calc'!A0", "__import__('pathlib').Path('{marker}').touch()"])
def test_formula_and_code_text_in_cells_are_data(payload, tmp_path, capsys):
    """Spreadsheet-injection and Python text in a CSV cell are refused as text in a numeric column."""
    folder = tmp_path / "book"
    shutil.copytree(ROOT / "tests" / "bad_inputs" / "impact" / "csv_mg_header", folder)
    runs = folder / "runs.csv"
    lines = runs.read_text(encoding="utf-8").splitlines()
    j = lines[0].split(",").index("m_feed_mg")
    marker = tmp_path / "pwned"
    cells = lines[3].split(",")
    cells[j] = payload.format(marker=marker)
    lines[3] = ",".join(cells)
    runs.write_text("\n".join(lines) + "\n", encoding="utf-8")
    code, _, err = run_cli("reduce", "impact", folder, capsys=capsys)
    assert code == 2, err
    assert "text in a numeric cell" in err and "row 4" in err and "m_feed" in err
    assert not marker.exists()


FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__"}
FORBIDDEN_ATTRS = {("pickle", "load"), ("pickle", "loads"), ("yaml", "load"), ("marshal", "loads"),
                   ("marshal", "load"), ("shelve", "open"), ("dill", "load"), ("joblib", "load")}
FORBIDDEN_MODULES = {"pickle", "yaml", "marshal", "shelve", "dill", "xml.etree.ElementTree", "xml.dom.minidom",
                     "xml.sax", "lxml", "toml", "tomli"}


def _package_sources():
    return sorted((ROOT / "labreduce").rglob("*.py"))


def test_nothing_is_evaluated_from_input_text():
    """No module calls eval/exec/compile or a dynamic import, and none loads pickle, YAML, marshal or its own XML
    parser (TOML is :mod:`tomllib`; XML in workbooks is openpyxl's, through expat)."""
    bad = []
    for path in _package_sources():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                f = node.func
                if isinstance(f, ast.Name) and f.id in FORBIDDEN_CALLS:
                    # one allowed use: a literal path import in kernels/__init__ (no input text)
                    if not (f.id == "__import__" and node.args and isinstance(node.args[0], ast.Constant)):
                        bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {f.id}()")
                if isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name) \
                        and (f.value.id, f.attr) in FORBIDDEN_ATTRS:
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} {f.value.id}.{f.attr}()")
            if isinstance(node, ast.Import):
                bad += [f"{path.relative_to(ROOT)}:{node.lineno} import {a.name}" for a in node.names
                        if a.name in FORBIDDEN_MODULES]
            if isinstance(node, ast.ImportFrom) and node.module in FORBIDDEN_MODULES:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} from {node.module}")
    assert not bad, bad


def test_toml_readers_use_tomllib():
    """Every module reading TOML imports tomllib (which evaluates nothing)."""
    users = [p for p in _package_sources() if re.search(r"\.toml\b", p.read_text(encoding="utf-8"))
             and re.search(r"\b(load|loads)\(", p.read_text(encoding="utf-8"))
             and "tomllib" in p.read_text(encoding="utf-8")]
    assert users, "no TOML reader found"
    for p in _package_sources():
        text = p.read_text(encoding="utf-8")
        assert not re.search(r"^\s*import (toml|tomli)\b", text, re.M), p
