"""Reader for nano-indentation load-displacement exports (CSV / TXT, one file per indent; XLSX, one sheet per indent).

An export is an optional block of ``key: value`` (or ``key,value`` / ``key<TAB>value``) metadata lines, then a
header row naming the columns, then one row per sample. Columns are found by name (depth/displacement, load/force,
time) and their units are read from the header (``Depth (nm)``, ``Load [mN]``, ``time_s``, ``Load/mN``). The
metadata block may declare ``material``, ``indent``, ``max_load`` (e.g. ``25 mN``), ``load_unit`` and
``depth_unit``; a declared unit that contradicts the header is an error.

Plausibility checks catch the commonest unit slip, loads typed in mN into a column declared N (a 25 mN indent then
reads as 25 N, far above the instrument's maximum load): the peak load in SI must not exceed
``instrument_max_load_N`` (default 0.5 N, the low-load head of a Micro Materials NanoTest) and must agree with a
declared ``max_load`` within a factor of two.

Everything returned is in SI (m, N, s). Every error names the file, the sheet (XLSX) and the row a person sees.
"""
from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.core.units import check_unit_string, ureg
from labreduce.readers import text as T
from labreduce.readers.registry import register
from labreduce.readers.workbook import xlsx_sheets

#: Low-load head of the Micro Materials NanoTest (the thesis's instrument): 500 mN maximum load.
DEFAULT_INSTRUMENT_MAX_LOAD_N = 0.5
#: Largest depth a nano-indenter records (NanoTest depth range is tens of micrometres).
DEFAULT_INSTRUMENT_MAX_DEPTH_M = 50e-6

_ROLE_NAMES = {
    "depth": ("depth", "displacement", "penetration", "h", "disp"),
    "load": ("load", "force", "f", "p"),
    "time": ("time", "t"),
}
_ROLE_DIM = {"depth": "[length]", "load": "[force]", "time": "[time]"}
_DEFAULT_UNIT = {"depth": "nm", "load": "mN", "time": "s"}
_UNIT_ALIASES = {"µm": "um", "μm": "um", "micron": "um", "microns": "um", "µn": "uN", "μn": "uN",
                 "sec": "s", "secs": "s"}


@dataclass
class IndentCurve:
    """One load-displacement record in SI units.

    ``rows`` holds, for every sample, the row number a person sees in the file (1-based, header included).
    """

    name: str
    file: Path
    depth_m: np.ndarray
    load_N: np.ndarray
    time_s: np.ndarray | None
    rows: np.ndarray
    sheet: str | None = None
    material: str | None = None
    nominal_max_load_N: float | None = None
    metadata: dict[str, str] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)
    flags: list[Flag] = field(default_factory=list)

    def where(self) -> dict:
        return {"file": str(self.file), "sheet": self.sheet}

    @property
    def label(self) -> str:
        return f"{self.file.name}" + (f"[{self.sheet}]" if self.sheet else "")


# ------------------------------------------------------------------------------------------------ text level

def _decode(raw: bytes, path: Path) -> str:
    return T.decode_export(raw, path, binary="binary file, not a text export",
                           expected="a CSV/TXT load-displacement export", cp1252_errors="replace")


def _split_lines(text: str) -> list[tuple[int, list[str]]]:
    lines = text.splitlines()
    sample = "\n".join(lines[:200])
    counts = {d: sample.count(d) for d in ("\t", ";", ",")}
    delim = max(counts, key=counts.get) if max(counts.values()) > 0 else None
    out = []
    if delim is None:
        for i, ln in enumerate(lines, start=1):
            out.append((i, ln.split()))
        return out
    for i, rec in enumerate(csv.reader(io.StringIO(text), delimiter=delim), start=1):
        cells = [c.strip() for c in rec]
        if delim == ";":  # European exports: decimal comma with semicolon separators
            cells = [c.replace(",", ".") if re.fullmatch(r"[+-]?\d+,\d*([eE][+-]?\d+)?", c) else c for c in cells]
        out.append((i, cells))
    return out


def _is_number(s: Any) -> bool:
    if isinstance(s, (int, float, np.integer, np.floating)) and not isinstance(s, bool):
        return True
    if not isinstance(s, str):
        return False
    try:
        float(s.replace("\u2212", "-"))
        return True
    except ValueError:
        return False


# ---------------------------------------------------------------------------------------------- header level

_HDR_UNIT = re.compile(r"^\s*(?P<name>.*?)\s*(?:[\[(]\s*(?P<u1>[^\])]*?)\s*[\])]|/\s*(?P<u2>[^/]+?))\s*$")


def split_header(header: str) -> tuple[str, str | None]:
    """Split ``'Depth (nm)'``, ``'Load [mN]'``, ``'Load/mN'`` or ``'depth_nm'`` into (name, unit or None)."""
    h = str(header).strip().replace("\ufeff", "")
    m = _HDR_UNIT.match(h)
    if m and (m.group("u1") or m.group("u2")):
        return m.group("name").strip(), (m.group("u1") or m.group("u2")).strip()
    if "_" in h:
        name, suffix = h.rsplit("_", 1)
        if _unit_or_none(suffix) is not None:
            return name.strip(), suffix.strip()
    if " " in h:
        name, suffix = h.rsplit(" ", 1)
        if _unit_or_none(suffix) is not None and name.strip():
            return name.strip(), suffix.strip()
    return h, None


def _unit_or_none(text: str):
    t = _UNIT_ALIASES.get(text.strip().lower(), text.strip())
    try:
        return ureg.Unit(check_unit_string(t))  # the grammar first: pint evaluates unit strings as arithmetic
    except Exception:
        return None


def _role_of(name: str) -> str | None:
    n = re.sub(r"[\s_\-.]+", " ", name.strip().lower())
    for role, names in _ROLE_NAMES.items():
        for key in names:
            if n == key or n.startswith(key + " ") or (len(key) > 2 and n.startswith(key)):
                return role
    return None


def _find_header(rows: list[tuple[int, list[Any]]], where: dict):
    """Return (index in rows, {role: (column index, unit text, header)}) of the first header row."""
    for k, (r, cells) in enumerate(rows):
        roles: dict[str, tuple[int, str | None, str]] = {}
        for j, c in enumerate(cells):
            if c is None or _is_number(c):
                continue
            name, unit = split_header(str(c))
            role = _role_of(name)
            if role and role not in roles:
                roles[role] = (j, unit, str(c).strip())
        if "depth" in roles and "load" in roles:
            return k, roles
    raise InputError("no header row with a depth and a load column", expected="headers such as 'Depth (nm)', "
                     "'Load (mN)', 'Time (s)'", **where)


def _metadata(rows: list[tuple[int, list[Any]]], upto: int) -> dict[str, tuple[str, int]]:
    meta = {}
    for r, cells in rows[:upto]:
        cells = [str(c).strip() for c in cells if c is not None and str(c).strip() != ""]
        if not cells:
            continue
        if len(cells) == 1 and ":" in cells[0]:
            k, v = cells[0].split(":", 1)
        elif len(cells) >= 2:
            k, v = cells[0], cells[1]
        else:
            continue
        k = re.sub(r"[\s\-]+", "_", k.strip().strip("#").strip().rstrip(":").lower())
        meta[k] = (str(v).strip(), r)
    return meta


def _unit_for(role: str, unit_text: str | None, header: str, where: dict, meta: dict, flags: list[Flag]) -> str:
    declared = meta.get(f"{role}_unit")
    if unit_text is None and declared is None:
        flags.append(Flag("unit_assumed", InputError("", **where).where(),
                          f"column '{header}' has no unit; read as {_DEFAULT_UNIT[role]}", level="warning"))
        unit_text = _DEFAULT_UNIT[role]
    elif unit_text is None:
        unit_text = declared[0]
    u = _unit_or_none(unit_text)
    if u is None or not (1 * u).check(_ROLE_DIM[role]):
        raise InputError(f"unknown or wrong unit for the {role} column", column=header,
                         expected=f"a unit of {_ROLE_DIM[role]}", got=unit_text, **where)
    if declared is not None:
        du = _unit_or_none(declared[0])
        if du is None or not np.isclose((1 * du).to(u).magnitude, 1.0):
            raise InputError(f"declared {role} unit contradicts the column header", field=f"{role}_unit",
                             expected=f"{unit_text} (as in header '{header}')", got=declared[0],
                             **{**where, "row": declared[1]})
    return str(u)


def _parse_quantity(text: str, dim: str):
    m = re.fullmatch(r"\s*([+-]?[\d.]+(?:[eE][+-]?\d+)?)\s*([A-Za-zµμ]+)?\s*", text)
    if not m:
        return None
    unit = m.group(2) or _DEFAULT_UNIT["load"]
    u = _unit_or_none(unit)
    if u is None or not (1 * u).check(dim):
        return None
    return float((float(m.group(1)) * u).to_base_units().magnitude)


# ------------------------------------------------------------------------------------------------ the reader

def curve_from_rows(rows: list[tuple[int, list[Any]]], *, file: Path, sheet: str | None = None,
                    name: str | None = None, instrument_max_load_N: float = DEFAULT_INSTRUMENT_MAX_LOAD_N,
                    instrument_max_depth_m: float = DEFAULT_INSTRUMENT_MAX_DEPTH_M) -> IndentCurve:
    """Build one :class:`IndentCurve` from the (row number, cells) of a file or sheet, validating it."""
    where = {"file": str(file), "sheet": sheet}
    rows = [(r, c) for r, c in rows if any(x is not None and str(x).strip() != "" for x in c)]
    if not rows:
        raise InputError("empty file or sheet", expected="a header row and load-displacement rows", **where)
    flags: list[Flag] = []
    k, roles = _find_header(rows, where)
    meta_rows = _metadata(rows, k)
    meta = {key: v for key, (v, _) in meta_rows.items()}
    hdr_row = rows[k][0]
    first = k + 1
    # a units row under the header (Agilent/KLA exports: 'Displacement Into Surface' / 'nm')
    if first < len(rows):
        r_u, cells_u = rows[first]
        cand = {role: (cells_u[j] if j < len(cells_u) else None) for role, (j, _, _) in roles.items()}
        if all(c is not None and not _is_number(c) and _unit_or_none(str(c)) is not None for c in cand.values()):
            roles = {role: (j, u if u is not None else str(cand[role]).strip(), h)
                     for role, (j, u, h) in roles.items()}
            hdr_row, first = r_u, first + 1
    units = {role: _unit_for(role, u, h, {**where, "row": hdr_row}, meta_rows, flags)
             for role, (_, u, h) in roles.items()}
    data = rows[first:]
    if not data:
        raise InputError("no data rows under the header", expected="load-displacement rows",
                         **{**where, "row": hdr_row})
    vals = {role: [] for role in roles}
    rownums = []
    for r, cells in data:
        for role, (j, _, h) in roles.items():
            v = cells[j] if j < len(cells) else None
            if v is None or str(v).strip() == "":
                raise InputError(f"blank {role} cell", column=h, expected="a number", **{**where, "row": r})
            if not _is_number(v):
                raise InputError(f"text in the {role} column", column=h, expected="a number", got=v,
                                 **{**where, "row": r})
            f = float(str(v).replace("\u2212", "-")) if isinstance(v, str) else float(v)
            if not np.isfinite(f):
                raise InputError(f"non-finite {role}", column=h, expected="a finite number", got=v,
                                 **{**where, "row": r})
            vals[role].append(f)
        rownums.append(r)
    rownums = np.asarray(rownums, dtype=int)
    si = {role: np.asarray(v, float) * float((1 * ureg.Unit(units[role])).to_base_units().magnitude)
          for role, v in vals.items()}
    depth, load = si["depth"], si["load"]
    time = si.get("time")
    if len(depth) < 3:
        raise InputError("too few data rows for a load-displacement curve", expected="at least 3 rows",
                         got=len(depth), **{**where, "row": int(rownums[-1])})
    # time must increase strictly: a reordered or concatenated export cannot be segmented safely
    if time is not None:
        bad = np.nonzero(np.diff(time) <= 0)[0]
        if len(bad):
            i = int(bad[0]) + 1
            raise InputError("time is not increasing", column=roles["time"][2],
                             expected=f"a time greater than {vals['time'][i - 1]:g} (previous row)",
                             got=vals["time"][i], **{**where, "row": int(rownums[i])})
    # plausibility of loads against the instrument and the declared maximum load
    i_max = int(np.argmax(load))
    lh = roles["load"][2]
    if load[i_max] > instrument_max_load_N:
        hint = ("loads recorded in mN under a column declared N?" if units["load"] == "newton"
                else f"wrong load unit ({units['load']})?")
        raise InputError(f"peak load {load[i_max]:.4g} N exceeds the instrument maximum "
                         f"{instrument_max_load_N:g} N ({hint})", column=lh,
                         expected=f"loads below {instrument_max_load_N:g} N", got=vals["load"][i_max],
                         **{**where, "row": int(rownums[i_max])})
    nominal = None
    if "max_load" in meta:
        nominal = _parse_quantity(meta["max_load"], "[force]")
        if nominal is None:
            raise InputError("cannot read the declared maximum load", field="max_load",
                             expected="a load such as '25 mN'", got=meta["max_load"],
                             **{**where, "row": meta_rows["max_load"][1]})
        ratio = load[i_max] / nominal if nominal > 0 else np.inf
        if not 0.5 <= ratio <= 2.0:
            raise InputError(f"peak load {load[i_max] * 1e3:.4g} mN disagrees with the declared maximum load "
                             f"{meta['max_load']} (wrong load unit?)", column=lh,
                             expected=f"a peak near {nominal * 1e3:g} mN", got=vals["load"][i_max],
                             **{**where, "row": int(rownums[i_max])})
    dmax = int(np.argmax(np.abs(depth)))
    if abs(depth[dmax]) > instrument_max_depth_m:
        raise InputError(f"depth {depth[dmax]:.3g} m exceeds a nano-indenter's range (wrong depth unit?)",
                         column=roles["depth"][2], expected=f"depths below {instrument_max_depth_m * 1e6:g} um",
                         got=vals["depth"][dmax], **{**where, "row": int(rownums[dmax])})
    label = name or meta.get("indent") or (sheet if sheet else file.stem)
    return IndentCurve(name=str(label), file=file, sheet=sheet, depth_m=depth, load_N=load, time_s=time,
                       rows=rownums, material=meta.get("material") or meta.get("sample"),
                       nominal_max_load_N=nominal, metadata=meta, units=units, flags=flags)


def _xlsx_rows(path: Path) -> dict[str, list[tuple[int, list[Any]]]]:
    return xlsx_sheets(path)  # the workbook reader's zip-bomb guard and cached-values reader


def _has_curve_header(sample) -> bool:
    """A text export whose leading lines hold a header naming a depth and a load column."""
    try:
        _find_header(_split_lines("\n".join(sample.lines)), {"file": sample.path})
    except InputError:
        return False
    return True


def _has_curve_sheet(sample) -> bool:
    """A workbook with at least one sheet holding a depth/load header."""
    for rows in sample.memo("xlsx_sheets", lambda: xlsx_sheets(sample.path)).values():
        try:
            _find_header(rows, {"file": sample.path})
        except InputError:
            continue
        return True
    return False


@register("indentation_xlsx", family="indentation", priority=20, sniff=_has_curve_sheet, binary=True,
          signature="a workbook with one sheet per indent, each with depth and load columns")
@register("indentation_text", family="indentation", priority=10, sniff=_has_curve_header,
          signature="a header row naming a depth and a load column ('Depth (nm)', 'Load (mN)')")
def read_indentation_file(path: str | Path, **limits) -> list[IndentCurve]:
    """Read one export: a CSV/TXT (one indent) or an XLSX (one indent per sheet; sheets without a depth/load
    header, such as an ``instructions`` or ``summary`` sheet, are skipped)."""
    path = Path(path)
    if not path.is_file():
        raise InputError("no such file", file=path)
    if path.suffix.lower() in (".xlsx", ".xlsm"):
        out = []
        for sheet, rows in _xlsx_rows(path).items():
            try:
                out.append(curve_from_rows(rows, file=path, sheet=sheet, **limits))
            except InputError as e:
                if e.message.startswith(("no header row", "empty file")):
                    continue
                raise
        if not out:
            raise InputError("no sheet holds a load-displacement curve", file=path,
                             expected="sheets with 'Depth (nm)' and 'Load (mN)' columns")
        return out
    raw = T.read_bytes(path)  # size-bounded
    if not raw.strip():
        raise InputError("file is empty", file=path, expected="a load-displacement export")
    return [curve_from_rows(_split_lines(_decode(raw, path)), file=path, **limits)]


INDENT_SUFFIXES = (".csv", ".txt", ".xlsx", ".xlsm", ".dat")


def indentation_files(path: str | Path) -> list[Path]:
    """The export files under ``path`` (a file, or a folder searched recursively), sorted."""
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise InputError("no such file or folder", file=path)
    return sorted(p for p in path.rglob("*") if p.is_file() and p.suffix.lower() in INDENT_SUFFIXES
                  and not p.name.startswith((".", "~$"))
                  and not any(part.startswith(".") for part in p.relative_to(path).parts))


def read_indentation(path: str | Path, **limits) -> list[IndentCurve]:
    """Read every curve under ``path``. A curve without a declared material takes its folder's name when it
    lies in a sub-folder of ``path`` (``indentation/F-CLC/indent_01.csv``)."""
    path = Path(path)
    files = indentation_files(path)
    if not files:
        raise InputError("no load-displacement exports found", file=path, expected="*.csv, *.txt or *.xlsx files")
    curves = []
    for f in files:
        for c in read_indentation_file(f, **limits):
            if c.material is None and path.is_dir() and f.parent != path:
                c.material = f.parent.name
            if c.material is None:
                c.flags.append(Flag("material_unknown", c.label, "no 'material:' line and no material sub-folder; "
                                    "grouped as '?'"))
            curves.append(c)
    return curves
