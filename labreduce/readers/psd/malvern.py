"""Malvern Mastersizer 2000 / 3000 exports.

* ``read_mastersizer_csv``: the wide "one row per result" CSV (two header rows; row 1 names the metadata columns
  and ``Result Between User Sizes (Sizes in um)``; row 2 holds the size edges under it; the % in column j is the
  class between the edges of columns j−1 and j, so the first edge column has no data). Header names locate
  every column; several header blocks may follow each other (the XLSX of the same export).
* ``read_mastersizer_xlsx``: the same layout in a workbook (dates as Excel serial numbers or datetimes).
* ``read_mastersizer_result_table``: the Mastersizer 3000 result-table export (UTF-16 TSV, statistics only:
  ``Record Number, Sample Name, Laser Obscuration, Residual, Dx (10) ...``).
* ``read_mastersizer_size_classes``: the two-column ``Size Classes (µm) / Volume Density (%)`` export (n+1
  sizes; the density on row i is the class between sizes i and i+1; the last row's density must be 0 or blank).
"""
from __future__ import annotations

import datetime as _dt
import re
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.readers import text as T
from labreduce.readers.registry import register
from labreduce.psd.distribution import PSDData, concat_tables, tidy_table

RESULT_HEADER = "result between user sizes"

# normalised header -> (key, kind); kind: 'text', 'num', 'date', 'reported' (statistic the file printed)
_META = [
    (r"^sample name$", "name", "text"),
    (r"^sample source type$", "sample_source_type", "text"),
    (r"^sample bulk lot ref$", "sample_bulk_lot_ref", "text"),
    (r"^sop name$", "sop", "text"),
    (r"^operator name$", "operator", "text"),
    (r"^measurement date and time$", "date", "date"),
    (r"^analysis date and time$", "analysis_date", "date"),
    (r"^particle name$", "particle_name", "text"),
    (r"^particle refractive index$", "particle_ri", "num"),
    (r"^particle absorption index$", "particle_absorption", "num"),
    (r"^dispersant name$", "dispersant", "text"),
    (r"^dispersant refractive index$", "dispersant_ri", "num"),
    (r"^accessory name$", "accessory", "text"),
    (r"^analysis model$", "optical_model", "text"),
    (r"^start result channel size$", "result_range_min_um", "num"),
    (r"^last result channel size$", "result_range_max_um", "num"),
    (r"^result emulation$", "result_emulation", "text"),
    (r"^obscuration$", "obscuration_pct", "num"),
    (r"^residual$", "residual_pct", "num"),
    (r"^weighted residual$", "weighted_residual_pct", "num"),
    (r"^concentration$", "concentration_pct_vol", "num"),
    (r"^result transform type$", "result_transform", "text"),
    (r"^span$", "span", "reported"),
    (r"^uniformity$", "uniformity", "reported"),
    (r"^specific surface area$", "ssa_m2_g", "reported"),
    (r"^d ?\[ ?4 ?, ?3 ?\]", "d43_um", "reported"),
    (r"^d ?\[ ?3 ?, ?2 ?\]", "d32_um", "reported"),
    (r"^d ?\(0\.1\)$", "dv10_um", "reported"),
    (r"^d ?\(0\.5\)$", "dv50_um", "reported"),
    (r"^d ?\(0\.9\)$", "dv90_um", "reported"),
    (r"^operator notes$", "operator_notes", "text"),
]

_TRANSFORM_BASIS = {"volume": "q3", "number": "q0", "surface area": "q2", "area": "q2", "length": "q1",
                    "mass": "q3"}


def _norm(c) -> str:
    return T.norm_header(c)


def _blank(c) -> bool:
    return c is None or (isinstance(c, str) and c.strip() == "")


def excel_serial_to_iso(x: float) -> str:
    """Excel 1900-system serial day number -> ISO timestamp (to the second)."""
    d = _dt.datetime(1899, 12, 30) + _dt.timedelta(days=float(x))
    return d.replace(microsecond=0).isoformat()


_DATE_FORMATS = ["%d %B %Y %H:%M:%S", "%d %B %Y %H:%M", "%d/%m/%Y %H:%M:%S", "%d/%m/%Y %H:%M",
                 "%Y-%m-%d %H:%M:%S", "%Y-%m-%dT%H:%M:%S", "%d.%m.%Y %H:%M:%S", "%d.%m.%Y %H:%M", "%d/%m/%Y"]


def parse_date(cell) -> str | None:
    """A timestamp as ISO text from a datetime, an Excel serial number or the Malvern text forms
    (``22 August 2011 09:49:26``, ``22/08/2011 09:49``; day-first as Malvern's UK locale writes)."""
    if _blank(cell):
        return None
    if isinstance(cell, _dt.datetime):
        return cell.replace(microsecond=0).isoformat()
    if isinstance(cell, (int, float)):
        return excel_serial_to_iso(cell)
    s = str(cell).strip()
    if T.is_number(s):
        return excel_serial_to_iso(float(s))
    for f in _DATE_FORMATS:
        try:
            return _dt.datetime.strptime(s, f).isoformat()
        except ValueError:
            continue
    return s  # keep what the file says rather than guess


def _cell_value(cell, kind, decimal):
    if kind == "date":
        return parse_date(cell)
    if kind in ("num", "reported"):
        v = T.optional_number(cell, decimal)
        return v
    return None if _blank(cell) else str(cell).strip()


def parse_wide_rows(rows: list[list], *, file, sheet=None, decimal=".", fmt="mastersizer_csv") -> PSDData:
    """Parse the Mastersizer wide layout from rows of cells (strings, numbers or datetimes).

    Rows are 0-based here; InputErrors report 1-based row numbers as a person sees them.
    """
    # the cheap substring test first: normalising every cell of a 10 000-record export dominated the read
    headers = [i for i, r in enumerate(rows)
               if any(isinstance(c, str) and "result" in c.lower() and _norm(c).startswith(RESULT_HEADER) for c in r)]
    if not headers:
        raise InputError("not a Mastersizer wide export", file=file, sheet=sheet,
                         expected=f"a header cell '{RESULT_HEADER.title()} (Sizes in um)'")
    flags: list[Flag] = []
    tables, records = [], []
    rec_no = 0
    for hb, h in enumerate(headers):
        hdr = rows[h]
        col_res = next(j for j, c in enumerate(hdr) if _norm(c).startswith(RESULT_HEADER))
        # metadata columns by name (only those left of the size block, plus 'Operator Notes' anywhere)
        cols = {}
        extra_cols = {}
        for j, c in enumerate(hdr[:col_res]):
            n = _norm(c)
            for pat, key, kind in _META:
                if re.search(pat, n):
                    cols.setdefault(key, (j, kind))
                    break
            else:
                if n:
                    extra_cols[j] = str(c).strip()  # a column this reader has no name for: kept as printed
        for j, c in enumerate(hdr[col_res + 1:], start=col_res + 1):
            if _norm(c) == "operator notes":
                cols.setdefault("operator_notes", (j, "text"))
        if "name" not in cols:
            raise InputError("Mastersizer header has no 'Sample Name' column", file=file, sheet=sheet, row=h + 1,
                             expected="a 'Sample Name' header")
        if h + 1 >= len(rows):
            raise InputError("file ends after the header row (truncated)", file=file, sheet=sheet, row=h + 1,
                             expected="a second header row with the size edges")
        erow = rows[h + 1]
        end_col = cols.get("operator_notes", (len(erow), None))[0]
        edges = []
        for j in range(col_res, min(end_col, len(erow))):
            c = erow[j]
            if _blank(c):
                break
            edges.append(T.number(c, file=file, row=h + 2, column=f"size edge {j - col_res + 1}",
                                  decimal=decimal, what="a size edge in µm"))
        if len(edges) < 3:
            raise InputError("size-edge row under 'Result Between User Sizes' is missing or short", file=file,
                             sheet=sheet, row=h + 2, expected="the class edges in µm (e.g. 101 values)",
                             got=len(edges))
        edges = np.asarray(edges)
        if np.any(np.diff(edges) <= 0):
            raise InputError("size edges are not increasing", file=file, sheet=sheet, row=h + 2,
                             expected="increasing sizes in µm")
        n_cls = edges.size - 1
        stop = headers[hb + 1] if hb + 1 < len(headers) else len(rows)
        for i in range(h + 2, stop):
            r = rows[i]
            if all(_blank(c) for c in r):
                continue
            name_cell = r[cols["name"][0]] if cols["name"][0] < len(r) else None
            vals_cells = [r[j] if j < len(r) else None for j in range(col_res + 1, col_res + 1 + n_cls)]
            if all(_blank(c) for c in vals_cells):
                flags.append(Flag("skipped", f"row {i + 1}", f"'{name_cell}': no size distribution in the row"))
                continue
            lead = r[col_res] if col_res < len(r) else None
            if not _blank(lead):
                raise InputError("a value sits under the first size edge (shifted columns?)", file=file,
                                 sheet=sheet, row=i + 1, column=str(hdr[col_res]),
                                 expected="an empty cell: the % in column j is the class between edges j-1 and j",
                                 got=lead)
            vals = [T.number(c if not _blank(c) else None, file=file, row=i + 1,
                             column=f"{edges[k]:g}-{edges[k + 1]:g} um", decimal=decimal,
                             what="a volume % (number)") if not _blank(c) else 0.0
                    for k, c in enumerate(vals_cells)]
            where = f"row {i + 1} '{name_cell}'"
            T.check_nonnegative(vals, edges[:-1], file=file, where=where)
            raw_sum = T.check_percent_sum(vals, file=file, where=where, flags=flags, row=i + 1)
            rec_no += 1
            meta = {"record": rec_no, "row": i + 1}
            reported = {}
            for key, (j, kind) in cols.items():
                c = r[j] if j < len(r) else None
                v = _cell_value(c, kind, decimal)
                if kind == "reported":
                    if v is not None:
                        reported[key] = v
                elif v is not None:
                    meta[key] = v
            meta["name"] = str(meta.get("name", ""))
            meta["reported"] = reported
            extra = {}
            for j, h_ in extra_cols.items():
                c = r[j] if j < len(r) else None
                if not _blank(c):
                    v = T.optional_number(c, decimal)
                    extra[h_] = v if v is not None else (parse_date(c) if hasattr(c, "year") else str(c))
            if extra:
                meta["other_columns"] = extra
            meta["raw_sum_pct"] = raw_sum
            basis = _TRANSFORM_BASIS.get(str(meta.get("result_transform", "volume")).strip().lower(), "q3")
            meta["basis"] = basis
            records.append(meta)
            tables.append((edges, np.asarray(vals, float), basis, rec_no))
    if not records:
        raise InputError("no result row holds a size distribution", file=file, sheet=sheet,
                         expected="rows of volume % under 'Result Between User Sizes'")
    return PSDData(_tidy_many(tables), {"format": fmt, "file": str(file), "sheet": sheet,
                                        "instrument": "Malvern Mastersizer", "records": records}, flags)


def _tidy_many(records: list[tuple]) -> pd.DataFrame:
    """One tidy table for many (edges, values, basis, record) tuples, built once (a DataFrame per record and a
    concat cost more than the parsing for 10 000 records). Same rows and dtypes as concat_tables of tidy_table."""
    lo = np.concatenate([e[:-1] for e, *_ in records])
    hi = np.concatenate([e[1:] for e, *_ in records])
    frac = np.concatenate([v / v.sum() if v.sum() > 0 else v for _, v, *_ in records])
    n = [v.size for _, v, *_ in records]
    basis = np.repeat(np.array([b for _, _, b, _ in records], dtype=object), n)
    rec = np.repeat(np.array([r for *_, r in records], dtype=np.int64), n)
    return pd.DataFrame({"size_lo_um": lo, "size_hi_um": hi, "fraction": frac, "basis": basis, "record": rec})


@register("mastersizer_csv", family="psd", priority=60, percentiles="pchip",
          marks=("Result Between User Sizes", "Sample Name", "SOP Name", "Measurement date and time",
                 "Particle refractive index", "d (0.1)", "d (0.5)", "d (0.9)"),
          signature="xlsx/csv with a 'Result Between User Sizes' header (Malvern Mastersizer)",
          sniff=lambda s: any(RESULT_HEADER in ln.lower() for ln in s.lines[:3]))
def read_mastersizer_csv(path) -> PSDData:
    """Read a Mastersizer 2000/3000 wide CSV export (any quoting, comma/semicolon/tab, decimal comma)."""
    rows, enc, delim, dec = T.read_table(path)
    d = parse_wide_rows(rows, file=path, decimal=dec, fmt="mastersizer_csv")
    d.meta.update(encoding=enc, delimiter=delim, decimal=dec)
    return d


def read_xlsx_rows(path, sheet=None) -> tuple[str, list[list]]:
    """(sheet name, rows) of ``sheet`` or of the first sheet with content, cached values only."""
    import openpyxl  # heavy optional dependency, loaded only when a workbook is read

    try:
        wb = openpyxl.load_workbook(path, read_only=True, data_only=True)
    except Exception as e:  # zip damaged, not a workbook
        raise InputError(f"cannot open workbook ({type(e).__name__})", file=path,
                         expected="a readable .xlsx file") from None
    try:
        names = wb.sheetnames
        if sheet is None:
            # first sheet with content
            for nm in names:
                ws = wb[nm]
                rows = [list(r) for r in ws.iter_rows(values_only=True)]
                if any(any(not _blank(c) for c in r) for r in rows):
                    return nm, rows
            raise InputError("workbook is empty", file=path, expected="a sheet with an export")
        ws = wb[sheet]
        return sheet, [list(r) for r in ws.iter_rows(values_only=True)]
    except InputError:
        raise
    except Exception as e:  # sheets are parsed lazily: a damaged sheet XML or zip member fails here
        raise InputError(f"damaged workbook ({type(e).__name__}: {str(e)[:60]})", file=path,
                         expected="a readable .xlsx file") from None
    finally:
        wb.close()


def _has_result_header(sample) -> bool:
    rows = sample.memo("xlsx_rows", lambda: read_xlsx_rows(sample.path)[1])
    return any(T.norm_header(c).startswith(RESULT_HEADER) for r in rows[:5] for c in r if c is not None)


@register("mastersizer_xlsx", family="psd", priority=20, percentiles="pchip", binary=True,
          signature="xlsx with a 'Result Between User Sizes' header (Malvern Mastersizer)",
          sniff=_has_result_header)
def read_mastersizer_xlsx(path) -> PSDData:
    """Read the Mastersizer wide export saved as XLSX (first non-empty sheet)."""
    sheet, rows = read_xlsx_rows(path)
    return parse_wide_rows(rows, file=path, sheet=sheet, fmt="mastersizer_xlsx")


# ----------------------------------------------------------------------------------- MS3000 result table

_RT_COLS = {
    "record number": "record", "sample name": "name", "laser obscuration": "obscuration_pct",
    "residual": "residual_pct", "weighted residual": "weighted_residual_pct", "file name": "file_name",
    "mode count": "mode_count",
}


@register("mastersizer_result_table", family="psd", priority=70, percentiles="pchip",
          marks=("Record Number", "Sample Name", "Laser Obscuration", "Dx (10)", "Dx (50)", "Dx (90)"),
          signature="'Record Number' + 'Dx (50)' header (Mastersizer 3000 result table)",
          sniff=lambda s: "record number" in s.joined.lower()
          and re.search(r"dx ?\(\s*50\s*\)", s.joined.lower()) is not None)
def read_mastersizer_result_table(path) -> PSDData:
    """Mastersizer 3000 result-table export: one row per record, statistics only (no distribution).

    ``Dx (n)`` columns become ``reported['dxN_um']``; ``Mode [k]`` -> ``reported['modes_um']`` (non-zero ones);
    ``Average of '<name>'`` rows are kept as records with ``average=True``. ``D [4,3]``/``D [3,2]`` columns, if
    present, become ``d43_um``/``d32_um``.
    """
    rows, enc, delim, dec = T.read_table(path)
    hi = next((i for i, r in enumerate(rows) if any(_norm(c) == "record number" for c in r)), None)
    if hi is None or not any(re.match(r"^dx ?\(\d+(\.\d+)?\)$", _norm(c)) for c in rows[hi]):
        raise InputError("not a Mastersizer result table", file=path,
                         expected="a header row with 'Record Number' and 'Dx (50)' columns")
    hdr = [_norm(c) for c in rows[hi]]
    records, flags = [], []
    for i in range(hi + 1, len(rows)):
        r = rows[i]
        if all(_blank(c) for c in r):
            continue
        if len(r) < len(hdr) - 1:
            raise InputError("short row (truncated file?)", file=path, row=i + 1,
                             expected=f"{len(hdr)} cells", got=len(r))
        meta, rep, mode_vals = {}, {}, []
        for j, h in enumerate(hdr):
            c = r[j] if j < len(r) else ""
            m = re.match(r"^dx ?\((\d+(?:\.\d+)?)\)$", h)
            if m:
                rep[f"dx{float(m.group(1)):g}_um"] = T.number(
                    c, file=path, row=i + 1, column=rows[hi][j], decimal=dec, what="a size in µm")
            elif re.match(r"^mode ?\[\d+\]$", h):
                v = T.optional_number(c, dec)
                if v:
                    mode_vals.append(v)
            elif re.match(r"^d ?\[ ?4 ?, ?3 ?\]", h):
                rep["d43_um"] = T.optional_number(c, dec)
            elif re.match(r"^d ?\[ ?3 ?, ?2 ?\]", h):
                rep["d32_um"] = T.optional_number(c, dec)
            elif h in _RT_COLS:
                key = _RT_COLS[h]
                if key in ("name", "file_name"):
                    meta[key] = c
                else:
                    meta[key] = T.number(c, file=path, row=i + 1, column=rows[hi][j], decimal=dec)
            elif h:
                meta[h] = c
        if mode_vals:
            rep["modes_um"] = mode_vals
        meta["record"] = int(meta.get("record", len(records) + 1))
        if "mode_count" in meta:
            meta["mode_count"] = int(meta["mode_count"])
        meta["average"] = str(meta.get("name", "")).lower().startswith("average of")
        meta["reported"] = rep
        records.append(meta)
    if not records:
        raise InputError("result table has no records", file=path, expected="rows under the header")
    return PSDData(concat_tables([]), {"format": "mastersizer_result_table", "file": str(path), "encoding": enc,
                                       "instrument": "Malvern Mastersizer 3000", "records": records}, flags)


# ---------------------------------------------------------------------------------- two-column export

@register("mastersizer_size_classes", family="psd", priority=90, percentiles="pchip",
          marks=("Size Classes", "Volume Density"),
          signature="'Size Classes' + 'Volume Density' header (Mastersizer two-column export)",
          sniff=lambda s: "size classes" in s.joined.lower() and "density" in s.joined.lower())
def read_mastersizer_size_classes(path) -> PSDData:
    """Two-column ``Size Classes (µm)`` / ``Volume Density (%)`` export (Mastersizer 3000 "copy data").

    Sizes are class edges; the density on a row is the % in the class from that size to the next one, so the
    last row (top edge) carries 0 or nothing. A number density column (``Number Density (%)``) gives basis q0.
    """
    rows, enc, delim, dec = T.read_table(path)
    hi = None
    for i, r in enumerate(rows[:40]):
        n = [_norm(c) for c in r]
        if any(c.startswith("size classes") for c in n) and any("density" in c for c in n):
            hi = i
            break
    if hi is None:
        raise InputError("not a Mastersizer size-classes export", file=path,
                         expected="a header 'Size Classes (µm)' with a 'Volume Density (%)' column")
    n = [_norm(c) for c in rows[hi]]
    jx = next(j for j, c in enumerate(n) if c.startswith("size classes"))
    jy = next(j for j, c in enumerate(n) if "density" in c)
    basis = "q0" if "number" in n[jy] else "q2" if "area" in n[jy] else "q3"
    unit = "um"
    if "mm" in n[jx] and "µm" not in n[jx] and "um" not in n[jx]:
        unit = "mm"
    sizes, vals = [], []
    for i in range(hi + 1, len(rows)):
        r = rows[i]
        if all(_blank(c) for c in r):
            continue
        x = T.number(r[jx] if jx < len(r) else None, file=path, row=i + 1, column=rows[hi][jx], decimal=dec,
                     what="a size")
        y = T.optional_number(r[jy], dec) if jy < len(r) else None
        if jy < len(r) and y is None and not _blank(r[jy]):
            raise InputError("not a number", file=path, row=i + 1, column=rows[hi][jy], expected="a density in %",
                             got=r[jy])
        sizes.append(x * (1000.0 if unit == "mm" else 1.0))
        vals.append(0.0 if y is None else y)
    if len(sizes) < 2:
        raise InputError("empty distribution", file=path, expected="at least two size rows")
    if vals[-1] != 0.0:
        raise InputError("last size row carries a density", file=path, row=hi + 1 + len(sizes),
                         expected="0 or blank on the top edge (the density on row i is the class i..i+1)",
                         got=vals[-1])
    edges = np.asarray(sizes)
    v = vals[:-1]
    flags = []
    T.check_nonnegative(v, edges, file=path, where="distribution", row0=hi + 2)
    s = T.check_percent_sum(v, file=path, where="distribution", flags=flags)
    name = Path(path).stem
    meta = {"format": "mastersizer_size_classes", "file": str(path), "encoding": enc, "delimiter": delim,
            "decimal": dec, "instrument": "Malvern Mastersizer",
            "records": [{"record": 1, "name": name, "basis": basis, "raw_sum_pct": s, "reported": {}}]}
    return PSDData(tidy_table(edges, v, basis, 1), meta, flags)
