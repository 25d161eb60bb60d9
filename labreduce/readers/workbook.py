"""Schema-driven reader for the data-entry workbooks (XLSX, or one CSV per sheet).

A :class:`WorkbookSchema` lists the sheets and their columns (name, unit, type, bounds). :func:`read_workbook`
reads an ``.xlsx`` file, or a folder holding ``<sheet>.csv`` files, validates every cell and returns one
DataFrame per sheet with canonical headers (``m_feed_g``), values in the template's units, and a ``_row`` column
holding the row number a person sees in the file. Anything it cannot trust raises
:class:`~labreduce.core.errors.InputError` naming file, sheet, row and column; anything it accepts but changed (a unit
converted from the header, a decimal comma) is recorded as a :class:`~labreduce.core.errors.Flag`.

Workbooks are opened with ``data_only=True`` and ``read_only=True``: cached values only, no formula, macro or
external link is evaluated.
"""
from __future__ import annotations

import csv
import io
import math
import re
import zipfile
from dataclasses import dataclass, field
from datetime import datetime, date
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.core.io import atomic_path, safe_table
from labreduce.core.names import closest, did_you_mean
from labreduce.core.units import HEADER_UNITS, Q_
from labreduce.readers import text as T
from labreduce.readers.sheets import SheetRows, csv_rows_streamed, hidden_rows, match_sheets

MAX_XLSX_UNCOMPRESSED = 200 * 1024 * 1024  # refuse zip bombs before openpyxl inflates them
MAX_ROWS = 2_000_000
MAX_MAGNITUDE = 1e30  # of any number in a data-entry sheet (template units: g, µm, m/s, Pa, ...)
STREAM_CSV_BYTES = 32 * 1024 * 1024  # larger sheet CSVs are streamed (readers.sheets), stopped at MAX_ROWS
MAX_TEXT = 200  # characters of a text cell (a name, an id, a note): a 5000-character name is not one


@dataclass(frozen=True)
class Column:
    """One column of a data-entry sheet.

    ``unit`` is the header suffix key of :data:`labreduce.core.units.HEADER_UNITS` (``"g"``, ``"um"``, ``"m_s"``) or
    ``None`` for a unitless column; the header is ``f"{name}_{unit}"``.
    """

    name: str
    unit: str | None = None
    kind: str = "float"  # float | int | str | bool | datetime
    required: bool = True  # the column must be present
    blank_ok: bool = False  # a blank cell is allowed (becomes ``default``)
    default: Any = None  # value for blank cells / absent optional column
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    max_exclusive: bool = False
    choices: tuple | None = None
    description: str = ""

    @property
    def header(self) -> str:
        return f"{self.name}_{self.unit}" if self.unit else self.name

    def bounds_text(self) -> str:
        lo = "" if self.min is None else (f"> {self.min:g}" if self.min_exclusive else f">= {self.min:g}")
        hi = "" if self.max is None else (f"< {self.max:g}" if self.max_exclusive else f"<= {self.max:g}")
        return " and ".join(x for x in (lo, hi) if x)


@dataclass(frozen=True)
class Sheet:
    name: str
    columns: tuple[Column, ...]
    required: bool = True
    description: str = ""
    example_rows: tuple = ()  # rows (dicts keyed by header) written into the template as a guide
    unique: tuple[str, ...] = ()  # headers whose combination must be unique

    def column(self, header: str) -> Column:
        for c in self.columns:
            if c.header == header or c.name == header:
                return c
        raise KeyError(header)


@dataclass(frozen=True)
class WorkbookSchema:
    kind: str
    sheets: tuple[Sheet, ...]
    instructions: str = ""

    def sheet(self, name: str) -> Sheet:
        for s in self.sheets:
            if s.name == name:
                return s
        raise KeyError(name)


@dataclass
class Workbook:
    """What :func:`read_workbook` returns: the validated sheets and where they came from."""

    path: Path
    sheets: dict[str, pd.DataFrame]
    files: list[Path]
    flags: list[Flag] = field(default_factory=list)

    def __getitem__(self, name: str) -> pd.DataFrame:
        return self.sheets[name]

    def get(self, name: str) -> pd.DataFrame | None:
        return self.sheets.get(name)

    def source(self, sheet: str) -> str:
        """The file a sheet came from (the workbook, or the sheet's CSV)."""
        df = self.sheets.get(sheet)
        if df is not None and "file" in df.attrs:
            return df.attrs["file"]
        return str(self.path)


# --------------------------------------------------------------------------------------------- raw cell access

def _normalise_header(h: Any) -> str:
    s = "" if h is None else str(h).strip()
    s = s.replace("\ufeff", "")
    s = re.sub(r"\s*[\[(]\s*([^\])]*)\s*[\])]\s*$", lambda m: "_" + m.group(1), s)  # "m_feed [g]" -> m_feed_g
    s = s.replace("µ", "u").replace("μ", "u").replace("/", "_").replace("³", "3").replace("°", "deg")
    s = re.sub(r"[\s\-]+", "_", s)
    return s.strip("_")


def _col_letter(i: int) -> str:
    s = ""
    i += 1
    while i:
        i, r = divmod(i - 1, 26)
        s = chr(65 + r) + s
    return s


def _check_zip(path: Path) -> None:
    try:
        with zipfile.ZipFile(path) as z:
            total = sum(i.file_size for i in z.infolist())
    except zipfile.BadZipFile:
        raise InputError("not a valid .xlsx workbook (not a zip archive: truncated, or a CSV/other file "
                         "renamed to .xlsx)", file=path, expected="an Excel 2007+ workbook") from None
    if total > MAX_XLSX_UNCOMPRESSED:
        raise InputError(f"workbook inflates to {total / 1e6:.0f} MB (possible zip bomb); refused",
                         file=path, expected=f"at most {MAX_XLSX_UNCOMPRESSED / 1e6:.0f} MB uncompressed")


def xlsx_sheets(path: Path) -> SheetRows:
    """Rows of every sheet as (row_number, values), using cached values only.

    Every sheet is read to its real last row: the ``<dimension>`` a sheet declares is ignored (instrument and
    export tools write stale ones, and openpyxl's read-only mode would stop at it).
    """
    import openpyxl  # heavy optional dependency, loaded only when a workbook is read

    _check_zip(path)
    try:
        wb = openpyxl.load_workbook(path, read_only=True, data_only=True, keep_links=False)
    except Exception as e:  # openpyxl raises many types on damaged files
        raise InputError(f"cannot open workbook ({type(e).__name__}: {e})", file=path,
                         expected="an Excel 2007+ workbook") from None
    out = SheetRows()
    try:
        for ws in wb.worksheets:
            rows = []
            out.states[ws.title] = getattr(ws, "sheet_state", "visible") or "visible"
            member = getattr(ws, "_worksheet_path", None)
            if member:
                with zipfile.ZipFile(path) as z:
                    out.hidden_rows[ws.title] = hidden_rows(z, member.lstrip("/"))
            ws.reset_dimensions()  # read to the real last row, whatever <dimension> says
            try:
                for r, values in enumerate(ws.iter_rows(values_only=True), start=1):
                    if r > MAX_ROWS:
                        raise InputError(f"sheet has more than {MAX_ROWS} rows", file=path, sheet=ws.title)
                    rows.append((r, list(values)))
            except InputError:
                raise
            except Exception as e:  # read-only sheets are parsed lazily: damaged XML (or a DTD) fails here
                raise InputError(f"cannot read sheet ({type(e).__name__}: {e})", file=path, sheet=ws.title,
                                 expected="a sheet of plain cells (no DTD or entities)") from None
            out[ws.title] = rows
    finally:
        wb.close()
    if any(v is None for rows in out.values() for _, vals in rows for v in vals):
        _mark_uncached_formulas(path, out)
    return out


class _UncachedFormula(str):
    """A formula cell whose workbook holds no cached value (saved by a tool that does not compute)."""


def _mark_uncached_formulas(path: Path, sheets: dict) -> None:
    """Blank cached values may be formulas never computed: read the formulas (as text, never evaluated)."""
    import openpyxl  # heavy: loaded only when a workbook is read

    wb = openpyxl.load_workbook(path, read_only=True, data_only=False, keep_links=False)
    try:
        for ws in wb.worksheets:
            rows = sheets.get(ws.title)
            if rows is None:
                continue
            ws.reset_dimensions()  # the same rows as xlsx_sheets read
            for (r, vals), raw in zip(rows, ws.iter_rows(values_only=True)):
                for j, v in enumerate(vals):
                    if v is None and j < len(raw) and isinstance(raw[j], str) and raw[j].startswith("="):
                        vals[j] = _UncachedFormula(raw[j])
    finally:
        wb.close()


def _decode(raw: bytes, path: Path) -> str:
    return T.decode_export(raw, path, binary="binary or UTF-16 text without a byte-order mark",
                           expected="a text CSV in UTF-8, UTF-16 (with BOM) or cp1252")


def _csv_rows(path: Path) -> list[tuple[int, list[Any]]]:
    if path.stat().st_size > STREAM_CSV_BYTES:
        return csv_rows_streamed(path, MAX_ROWS)
    raw = path.read_bytes()
    if not raw.strip():
        raise InputError("file is empty", file=path, expected="a header row and data rows")
    try:
        text = _decode(raw, path)
    except UnicodeDecodeError as e:
        raise InputError(f"cannot decode text ({e.reason} at byte {e.start})", file=path,
                         expected="UTF-8, UTF-16 with BOM, or cp1252 text") from None
    sample = text[:8192]
    try:
        dialect = csv.Sniffer().sniff(sample, delimiters=",;\t")
        delim = dialect.delimiter
    except csv.Error:
        delim = ","
    if "\x00" in text:
        raise InputError("NUL characters in text (binary data, or UTF-16 without a byte-order mark)", file=path,
                         expected="a text CSV")
    rows = []
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delim)
    try:
        for i, rec in enumerate(reader, start=1):
            if i > MAX_ROWS:
                raise InputError(f"more than {MAX_ROWS} rows", file=path)
            rows.append((reader.line_num, [c if c.strip() != "" else None for c in rec]))
    except csv.Error as e:
        raise InputError(f"malformed CSV ({e})", file=path, row=reader.line_num,
                         expected="delimited text with balanced quotes") from None
    return rows


# ------------------------------------------------------------------------------------------------ cell parsing

_NUM_RE = re.compile(r"^[+-]?(\d+([.,]\d*)?|[.,]\d+)([eE][+-]?\d+)?$")


def _parse_float(v: Any, col: Column, where: dict, flags: list[Flag]) -> float:
    if isinstance(v, bool):
        raise InputError("a true/false value in a numeric column", expected="a number", got=v, **where)
    if isinstance(v, (int, float, np.integer, np.floating)):
        f = float(v)
    elif isinstance(v, str):
        s = v.strip().replace("\u2212", "-")
        if s.lower().lstrip("+-") in ("inf", "infinity", "nan", "#num!", "#div/0!"):
            raise InputError("non-finite number", expected=f"a finite number{_unit_text(col)}", got=v, **where)
        if _NUM_RE.match(s):
            if "," in s:
                flags.append(Flag("decimal_comma", _where_text(where), f"read '{s}' as {s.replace(',', '.')}",
                                  level="warning"))
                s = s.replace(",", ".")
            f = float(s)
        else:
            raise InputError("text in a numeric cell", expected=f"a number{_unit_text(col)}", got=v, **where)
    elif isinstance(v, (datetime, date)):
        raise InputError("a date in a numeric cell", expected=f"a number{_unit_text(col)}", got=str(v), **where)
    else:
        raise InputError("unreadable cell", expected="a number", got=v, **where)
    if not math.isfinite(f):
        raise InputError("non-finite number", expected=f"a finite number{_unit_text(col)}", got=v, **where)
    if abs(f) > MAX_MAGNITUDE:  # 1e308 overflows every product downstream; no lab number comes near
        raise InputError("number beyond any physical range", expected=f"a magnitude below {MAX_MAGNITUDE:g}"
                         f"{_unit_text(col)}", got=v, **where)
    return f


def _unit_text(col: Column) -> str:
    return f" in {HEADER_UNITS.get(col.unit, col.unit)}" if col.unit else ""


def _where_text(where: dict) -> str:
    return InputError("", **where).where()


_TRUE = {"true", "yes", "y", "1", "washed", "t", "x"}
_FALSE = {"false", "no", "n", "0", "f", "non-washed", "unwashed", "not washed"}


def _parse_cell(v: Any, col: Column, where: dict, flags: list[Flag]) -> Any:
    if isinstance(v, _UncachedFormula):
        raise InputError("formula without a cached value (the workbook was saved by a program that does not "
                         "compute formulas; nothing is evaluated here)", expected="a value: open and save the "
                         "workbook in a spreadsheet program, or paste values", got=str(v), **where)
    if col.kind in ("float", "int"):
        f = _parse_float(v, col, where, flags)
        if col.kind == "int":
            if f != int(f):
                raise InputError("not a whole number", expected="an integer", got=v, **where)
            f = int(f)
        return f
    if col.kind == "bool":
        if isinstance(v, bool):
            return v
        s = str(v).strip().lower()
        if s in _TRUE:
            return True
        if s in _FALSE:
            return False
        raise InputError("not a true/false value", expected="true or false", got=v, **where)
    if col.kind == "datetime":
        if isinstance(v, datetime):
            return pd.Timestamp(v)
        if isinstance(v, date):
            return pd.Timestamp(v)
        try:
            ts = pd.Timestamp(str(v).strip())
        except (ValueError, TypeError):
            raise InputError("not a date and time", expected="an ISO date-time such as 2019-03-01 08:30",
                             got=v, **where) from None
        if pd.isna(ts):
            raise InputError("not a date and time", expected="an ISO date-time", got=v, **where)
        return ts
    # str
    s = str(v).strip()
    if isinstance(v, float) and math.isfinite(v) and v == int(v):
        s = str(int(v))
    if len(s) > MAX_TEXT:
        raise InputError(f"text of {len(s)} characters", expected=f"at most {MAX_TEXT} characters", got=s[:40] + "...",
                         **where)
    if col.choices:
        for c in col.choices:
            if s.lower() == str(c).lower():
                return c
        raise InputError("value not allowed", expected="one of " + ", ".join(map(str, col.choices)), got=v,
                         **where)
    return s


def _check_bounds(val: Any, col: Column, where: dict) -> None:
    if col.kind not in ("float", "int"):
        return
    bad = False
    if col.min is not None and (val < col.min or (col.min_exclusive and val == col.min)):
        bad = True
    if col.max is not None and (val > col.max or (col.max_exclusive and val == col.max)):
        bad = True
    if bad:
        what = "negative value" if col.min == 0 and val < 0 else "value out of range"
        raise InputError(what, expected=f"a number {col.bounds_text()}{_unit_text(col)}", got=val, **where)


# ------------------------------------------------------------------------------------------- header matching

def _header_unit_factor(header: str, col: Column) -> tuple[float, float, str] | None:
    """If ``header`` is ``col.name`` with another unit suffix of the same dimension, return (scale, offset, unit)."""
    if not col.unit:
        return None
    if not header.lower().startswith(col.name.lower() + "_"):
        return None
    suffix = header[len(col.name) + 1:]
    unit = HEADER_UNITS.get(suffix)
    if unit is None:
        for k, u in HEADER_UNITS.items():
            if k.lower() == suffix.lower():
                unit = u
                break
    if unit is None:
        return None
    target = HEADER_UNITS.get(col.unit, col.unit)
    try:
        a = Q_(0.0, unit).to(target).magnitude
        b = Q_(1.0, unit).to(target).magnitude
    except Exception:
        return None
    return (b - a, a, unit)


def _map_headers(header_row: list[Any], sheet: Sheet, where: dict, flags: list[Flag]):
    """Return {canonical header: (index, scale, offset)} and check for duplicates and missing columns."""
    norm = [_normalise_header(h) for h in header_row]
    seen: dict[str, int] = {}
    for i, h in enumerate(norm):
        if not h:
            continue
        key = h.lower()
        if key in seen:
            raise InputError("duplicated column header", column=h, expected="each column once",
                             got=f"columns {_col_letter(seen[key])} and {_col_letter(i)}", **where)
        seen[key] = i
    mapping = {}
    used = set()
    converted: dict[str, str] = {}  # canonical header -> the header it was read from, in another unit
    for col in sheet.columns:
        idx = seen.get(col.header.lower())
        conv = (1.0, 0.0, None)
        if idx is None:
            for i, h in enumerate(norm):
                if i in used or not h:
                    continue
                f = _header_unit_factor(h, col)
                if f is not None:
                    idx, conv = i, f
                    converted[col.header] = h
                    flags.append(Flag("unit_converted", _where_text({**where, "column": h}),
                                      f"column '{h}' read in {f[2]} and converted to "
                                      f"{HEADER_UNITS.get(col.unit, col.unit)} ('{col.header}')", level="info"))
                    break
        if idx is None:
            if col.required:
                raise _missing_column(col, sheet, [h for i, h in enumerate(norm) if h and i not in used], where)
            continue
        used.add(idx)
        mapping[col.header] = (idx, conv[0], conv[1])
    extra = [h for i, h in enumerate(norm) if h and i not in used]
    if extra:
        absent = [c.header for c in sheet.columns if c.header not in mapping]
        hints = [f"'{h}': {did_you_mean(h, absent)}" for h in extra if did_you_mean(h, absent)]
        flags.append(Flag("ignored_columns", _where_text(where), "columns not in the template ignored: "
                          + ", ".join(extra) + ("; " + "; ".join(hints) if hints else ""),
                          level="warning" if hints else "info"))
    return mapping, converted


def _one_time_zone(records: list[dict], header: str, where: dict, flags: list[Flag]) -> None:
    """Timestamps with a UTC offset (``+05:00``) are converted to UTC (offset dropped) when every timestamp of the
    column has one; a column mixing them with plain local times is refused (the intervals would be wrong)."""
    stamps = [(rec["_row"], rec[header]) for rec in records if isinstance(rec[header], pd.Timestamp)]
    aware = [r for r, t in stamps if t.tzinfo is not None]
    if not aware:
        return
    naive = [r for r, t in stamps if t.tzinfo is None]
    if naive:
        raise InputError("timestamps with and without a UTC offset in one column", row=aware[0], column=header,
                         expected="every timestamp in one local time without offset, or every one with its offset",
                         got=f"an offset in row {aware[0]}, none in row {naive[0]}", **where)
    for rec in records:
        if isinstance(rec[header], pd.Timestamp):
            rec[header] = rec[header].tz_convert("UTC").tz_localize(None)
    flags.append(Flag("timestamps_utc", _where_text({**where, "column": header}), "timestamps with UTC offsets "
                      "converted to UTC", level="info"))


def _missing_column(col: Column, sheet: Sheet, unrecognised: list[str], where: dict) -> InputError:
    """The error for a required column not found: the header that was probably meant for it, with "did you
    mean", when one of the unrecognised headers is close (issue 19)."""
    expected = [c.header for c in sheet.columns]
    for h in unrecognised:
        if col.header in closest(h, expected):
            return InputError(f"header '{h}' not recognised", column=h, got=h,
                              expected=did_you_mean(h, expected) + f" (missing column '{col.header}')", **where)
    tail = f"; headers not recognised: {', '.join(unrecognised)}" if unrecognised else ""
    return InputError("missing column", column=col.header, expected="headers " + ", ".join(
        c.header for c in sheet.columns if c.required) + tail, **where)


def _table_from_rows(rows: list[tuple[int, list[Any]]], sheet: Sheet, where: dict,
                     flags: list[Flag]) -> pd.DataFrame:
    rows = [(r, vals) for r, vals in rows if any(v is not None and str(v).strip() != "" for v in vals)]
    if not rows:
        raise InputError("sheet is empty", expected="a header row " + ", ".join(c.header for c in sheet.columns),
                         **where)
    (hdr_row, header), data = rows[0], rows[1:]
    mapping, converted = _map_headers(header, sheet, {**where, "row": hdr_row}, flags)
    records = []
    for r, vals in data:
        rec = {"_row": r}
        for col in sheet.columns:
            if col.header not in mapping:
                rec[col.header] = col.default
                continue
            idx, scale, offset = mapping[col.header]
            v = vals[idx] if idx < len(vals) else None
            cw = {**where, "row": r, "column": col.header}
            if v is None or (isinstance(v, str) and v.strip() == ""):
                if col.blank_ok or col.default is not None:
                    rec[col.header] = col.default
                    continue
                raise InputError("blank cell", expected=f"a value{_unit_text(col)}", **cw)
            val = _parse_cell(v, col, cw, flags)
            if col.kind == "float":
                val = val * scale + offset
            _check_bounds(val, col, cw)
            rec[col.header] = val
        records.append(rec)
    for col in sheet.columns:
        if col.kind == "datetime" and col.header in mapping:
            _one_time_zone(records, col.header, where, flags)
    df = pd.DataFrame.from_records(records, columns=["_row"] + [c.header for c in sheet.columns])
    df.attrs["converted_from"] = converted
    if sheet.unique and len(df):
        key = list(sheet.unique)
        dup = df[df.duplicated(key, keep="first")]
        if len(dup):
            r = dup.iloc[0]
            first = df[(df[key] == r[key]).all(axis=1)].iloc[0]
            raise InputError("duplicated " + "/".join(key), row=int(r["_row"]), column=key[0],
                             expected="each value once",
                             got=f"{'/'.join(str(r[k]) for k in key)} (also in row {int(first['_row'])})", **where)
    return df


# -------------------------------------------------------------------------------------------------- the API

def workbook_files(path: str | Path, schema: WorkbookSchema | None = None) -> list[Path]:
    """The workbooks in a folder: ``*.xlsx`` files, and sub-folders (or the folder itself) holding sheet CSVs.

    With ``schema``, a CSV folder counts only when it holds a CSV named after one of the schema's required sheets
    (so other CSV files in a campaign folder, such as PSD exports, are not taken for workbooks).
    """
    path = Path(path)
    if path.is_file():
        return [path]
    out = sorted(p for p in path.glob("*.xlsx") if not p.name.startswith(("~$", ".")))
    csv_dirs = sorted({p.parent for p in path.rglob("*.csv")})
    csv_dirs = [d for d in csv_dirs if not any(part.startswith(".") for part in d.relative_to(path).parts)]
    if schema is not None:
        names = {s.name for s in schema.sheets if s.required}
        csv_dirs = [d for d in csv_dirs if any((d / f"{n}.csv").exists() for n in names)]
    return out + csv_dirs


def find_workbooks(path: str | Path, schema: WorkbookSchema, label: str | None = None) -> list[Path]:
    """:func:`workbook_files` of ``path``, refusing a path that holds none (InputError naming the sheets looked for)."""
    files = workbook_files(path, schema)
    if not files:
        sheets = ", ".join(f"{s.name}.csv" for s in schema.sheets if s.required)
        raise InputError(f"no {label or schema.kind} workbook found", file=path,
                         expected=f"*.xlsx files or folders of sheet CSVs ({sheets})")
    return files


def read_workbook(path: str | Path, schema: WorkbookSchema) -> Workbook:
    """Read and validate one data-entry workbook.

    Parameters
    ----------
    path : path
        An ``.xlsx`` file, a folder of ``<sheet>.csv`` files, or a single ``<sheet>.csv`` (its folder is read).
    schema : WorkbookSchema
        The sheets and columns expected.

    Returns
    -------
    Workbook
        ``.sheets`` maps sheet name to a DataFrame (canonical headers, template units, ``_row``); optional
        sheets that are absent are missing from the mapping.
    """
    path = Path(path)
    flags: list[Flag] = []
    if not path.exists():
        raise InputError("no such file or folder", file=path)
    raw: dict[str, tuple[Path, list]] = {}
    if path.is_file() and path.suffix.lower() == ".csv":
        path = path.parent
    if path.is_dir():
        for s in schema.sheets:
            f = path / f"{s.name}.csv"
            if f.exists():
                raw[s.name] = (f, _csv_rows(f))
        if not raw:
            raise InputError("no sheet CSV files found", file=path,
                             expected="files " + ", ".join(f"{s.name}.csv" for s in schema.sheets))
        files = sorted(f for f, _ in raw.values())
    elif path.suffix.lower() in (".xlsx", ".xlsm"):
        sheets = xlsx_sheets(path)
        raw = {name: (path, sheets[k]) for name, k in match_sheets(path, sheets, schema, flags).items()}
        files = [path]
    else:
        raise InputError("unsupported file type", file=path, expected="an .xlsx workbook or a folder of sheet CSVs")
    out = {}
    for s in schema.sheets:
        if s.name not in raw:
            if s.required:
                raise InputError("missing sheet", file=path, sheet=s.name,
                                 expected="sheets " + ", ".join(x.name for x in schema.sheets if x.required))
            continue
        f, rows = raw[s.name]
        where = {"file": str(f), "sheet": s.name if f.suffix.lower() != ".csv" else s.name}
        df = _table_from_rows(rows, s, where, flags)
        if s.required and df.empty:  # a blank template: "no runs", never a crash further down (issue 19)
            raise InputError("no data rows under the header", expected=f"one row per record in sheet '{s.name}' "
                             "(a blank template's example rows are on its 'example' sheet, which is never read)",
                             **where)
        df.attrs["file"] = str(f)
        df.attrs["sheet"] = s.name
        out[s.name] = df
    return Workbook(path=path, sheets=out, files=files, flags=flags)


def row_error(df: pd.DataFrame, i: int, column: str | None, message: str, **kw) -> InputError:
    """An :class:`InputError` for row position ``i`` of a sheet DataFrame read by :func:`read_workbook`."""
    row = int(df["_row"].iloc[i]) if "_row" in df.columns else None
    return InputError(message, file=df.attrs.get("file"), sheet=df.attrs.get("sheet"), row=row, column=column, **kw)


def check_recovery(df: pd.DataFrame, feed: str, parts: tuple[str, ...], max_loss: float = 0.5) -> None:
    """Refuse a mass balance outside physical bounds: more than ``max_loss`` of ``feed`` not recovered in ``parts``.

    A header unit that disagrees with the values by orders of magnitude (``m_feed_kg`` over a column of grams)
    turns every row into a 99.9 % "loss"; the error names the column read in another unit when there is one (the
    likely culprit), else ``feed``.
    """
    if not len(df):
        return
    f = df[feed].astype(float).to_numpy()
    rec = sum(df[c].astype(float).to_numpy() for c in parts)
    with np.errstate(divide="ignore", invalid="ignore"):
        loss = 1.0 - rec / f
    bad = np.flatnonzero(np.isfinite(loss) & (loss > max_loss))
    if not len(bad):
        return
    i = int(bad[0])
    conv = df.attrs.get("converted_from") or {}
    col = next((c for c in (feed, *parts) if c in conv), feed)
    hint = (f" (column '{conv[col]}' was read in its header's unit: does the unit match the values?)"
            if col in conv else "")
    raise row_error(df, i, col, f"mass balance outside physical bounds: {loss[i]:.1%} of the feed not recovered "
                    f"in {' + '.join(parts)}{hint}", expected=f"a loss of at most {max_loss:.0%} of {feed}",
                    got=f"{feed} = {f[i]:.6g}, recovered {rec[i]:.6g}")


def write_workbook(dest: str | Path, sheets: dict[str, pd.DataFrame]) -> Path:
    """Write DataFrames as sheets of an ``.xlsx`` (used by the example-data generators); reruns give identical
    bytes."""
    with atomic_path(dest, suffix=".xlsx") as tmp:
        with pd.ExcelWriter(tmp, engine="openpyxl") as xw:
            for name, df in sheets.items():  # string cells neutralised: openpyxl writes "=..." as a formula
                safe_table(df).to_excel(xw, sheet_name=name, index=False)
            xw.book.properties.created = datetime(2020, 1, 1)
            xw.book.properties.modified = datetime(2020, 1, 1)
            xw.book.properties.creator = "labreduce"
        _fix_zip_times(tmp)
    return Path(dest)


def _fix_zip_times(path: Path) -> None:
    """Rewrite an .xlsx in place with fixed zip member times and modification date: openpyxl stamps both with the
    current time, which would change the file's SHA-256 (shown on report title pages) on every rerun."""
    with zipfile.ZipFile(path) as z:
        items = [(i.filename, z.read(i.filename)) for i in z.infolist()]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in items:
            if name == "docProps/core.xml":
                data = re.sub(rb"(<dcterms:modified[^>]*>)[^<]*", rb"\g<1>2020-01-01T00:00:00Z", data)
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)
