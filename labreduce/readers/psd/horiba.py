"""Horiba LA-950 / LA-960 laser-diffraction export (one row per measurement).

Layout (``all_quillow_samples.txt``, see docs/psd.md): one header row, then one row per record. The header names
the statistics columns (``Median Size``, ``Mean Size``, ``Variance``, ``Std.Dev.``, ``Mode Size``, ``D10``,
``D90``, ``Sample Name``, ``Distribution Base`` ...), then ``Diameter(µm) | q(%) | UnderSize(%)``: from there on
the row holds (diameter, % in class, cumulative % undersize) triples, one per class, under blank header cells.

Conventions (checked against the statistics the instrument printed): each listed diameter is the **upper** edge
of its class (class k spans d[k-1]..d[k]; q at the first diameter is the class below it), the mean and SD are
moments on geometric class centres, and the percentiles are log-interpolated (native convention ``log``).
Cells carry their unit (``207.05548(µm)``, ``44283(µm2)``, `` 85.9(%)``); tab or comma delimited, Latin-1,
UTF-8 or UTF-16, decimal point or decimal comma; a stray NUL byte at the end of the file is ignored.
"""
from __future__ import annotations

import re

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.psd.distribution import PSDData, tidy_many
from labreduce.readers import text as T
from labreduce.readers.registry import register

#: Header of the first column of the class triples (the unit inside the parentheses is the size unit).
_TABLE_START = re.compile(r"^diameter ?\((?P<unit>[^)]*)\)$")
#: Length units inside cells -> µm.
_LENGTH_UM = {"µm": 1.0, "um": 1.0, "μm": 1.0, "nm": 1e-3, "mm": 1e3}
#: Statistics columns (normalised header) -> key in ``reported``.
_REPORTED = {"median size": "median_um", "mean size": "mean_um", "variance": "variance_um2", "std.dev.": "sd_um",
             "mode size": "mode_um", "geo.mean size": "geo_mean_um", "geo.variance": "geo_variance",
             "d10": "d10_um", "d90": "d90_um", "d(v,0.1)": "dv10_um", "d(v,0.5)": "dv50_um", "d(v,0.9)": "dv90_um"}
_TEXT = {"sample name": "name", "id#": "id", "data name": "data_name", "result file name": "result_file",
         "material": "material", "lot number": "lot", "refractive index (r)": "refractive_index_red",
         "refractive index (b)": "refractive_index_blue", "distribution base": "distribution_base",
         "form of distribution": "form_of_distribution", "algorithm option": "algorithm"}
_BASIS = {"volume": "q3", "number": "q0", "area": "q2", "length": "q1"}


def _is_horiba(sample) -> bool:
    line = next((ln for ln in sample.lines if ln.strip()), "")
    cells = {T.norm_header(c.strip('"')) for c in re.split(r"[\t,;]", line)}
    return "q(%)" in cells and "undersize(%)" in cells and any(_TABLE_START.match(c) for c in cells)


def _quantity_um(cell, decimal: str) -> float | None:
    """A statistic cell in µm (µm² for a variance); None for a blank, ``OFF`` or text."""
    value, unit = T.value_and_unit(cell)
    v = T.optional_number(value, decimal)
    if v is None or unit is None:
        return v
    power = 2 if unit.endswith("2") else 1
    factor = _LENGTH_UM.get(unit.rstrip("2"))
    return v * factor ** power if factor is not None else v


def _classes_fast(cells: list[str], j0: int, n: int, scale: float, decimal: str):
    """The ``n`` class cells parsed at once by numpy (None when any is not a plain finite number: the slow path
    then names the cell); a 500-record export spent most of its read time in per-cell parsing."""
    block = cells[j0:j0 + n - n % 3]
    if decimal == ",":
        block = [c.replace(",", ".") for c in block]
    try:
        a = np.array(block, dtype=float).reshape(-1, 3)
    except ValueError:
        return None
    if not np.all(np.isfinite(a)) or "_" in "".join(block):  # float() takes 1_000; the slow path does not
        return None
    return scale * a[:, 0], a[:, 1], a[:, 2]


def _classes(cells: list[str], j0: int, scale: float, *, file, row: int, decimal: str, n: int | None = None):
    """(diameters µm, % in class, % undersize) of one record's triples from column ``j0`` (``n`` class cells)."""
    fast = _classes_fast(cells, j0, _class_cell_count(cells, j0) if n is None else n, scale, decimal)
    if fast is not None:
        return fast
    d, q, u = [], [], []
    j = j0
    while j < len(cells) and cells[j].strip():
        trio = [cells[j + k] if j + k < len(cells) else "" for k in range(3)]
        d.append(scale * T.number(trio[0], file=file, row=row, column=f"cell {j + 1} (diameter)", decimal=decimal,
                                  what="a diameter"))
        q.append(T.number(trio[1], file=file, row=row, column=f"cell {j + 2} (q %)", decimal=decimal,
                          what="a % in class"))
        u.append(T.number(trio[2], file=file, row=row, column=f"cell {j + 3} (undersize %)", decimal=decimal,
                          what="a cumulative %"))
        j += 3
    return np.asarray(d), np.asarray(q), np.asarray(u)


def class_edges_from_upper(diameters_um: np.ndarray, q_pct: np.ndarray, *, file, row: int):
    """Class edges and % for listed **upper** edges: class k spans d[k-1]..d[k] and holds q[k].

    The first listed q belongs to the class below the first diameter; when it is empty it is dropped, otherwise
    that class is closed at d0²/d1 (the grid's ratio continued one step down).
    """
    if diameters_um.size < 2 or np.any(np.diff(diameters_um) <= 0) or diameters_um[0] <= 0:
        raise InputError("class diameters are not positive and increasing", file=file, row=row,
                         expected="at least two increasing diameters")
    if q_pct[0] == 0:
        return diameters_um, q_pct[1:]
    lowest = diameters_um[0] ** 2 / diameters_um[1]
    return np.concatenate([[lowest], diameters_um]), q_pct


def _record(cells, names, j0, scale, *, file, row, decimal, flags, n=None):
    d, q, u = _classes(cells, j0, scale, file=file, row=row, decimal=decimal, n=n)
    edges, frac = class_edges_from_upper(d, q, file=file, row=row)
    where = f"row {row}"
    T.check_nonnegative(frac, edges, file=file, where=where)
    total = T.check_percent_sum(frac, file=file, where=where, flags=flags, row=row)
    rec = {"row": row, "reported": {}, "raw_sum_pct": total, "undersize_end_pct": float(u[-1])}
    for j, h in enumerate(names[:j0]):
        c = cells[j] if j < len(cells) else ""
        if h in _REPORTED:
            rec["reported"][_REPORTED[h]] = _quantity_um(c, decimal)
        elif h in _TEXT:
            rec[_TEXT[h]] = c.strip().strip('"')
    if rec["reported"].get("median_um") is not None:
        rec["reported"]["d50_um"] = rec["reported"]["median_um"]
    basis = _BASIS.get(str(rec.get("distribution_base", "volume")).strip().lower(), "q3")
    rec["basis"] = basis
    return rec, edges, frac


def _class_cell_count(cells, j0: int) -> int:
    """How many non-blank cells follow from ``j0`` (the class triples of a row)."""
    end = len(cells)
    for j in range(j0, end):
        if not cells[j] or cells[j].isspace():
            return j - j0
    return end - j0


def _check_complete(cells, j0: int, n_first: int | None, *, file, row: int) -> tuple[int, int]:
    """(class cells of the first record, of this row) from ``j0``; a row cut inside a triple, or holding fewer
    classes than the first record (a truncated file), is an InputError naming the row."""
    n = _class_cell_count(cells, j0)
    if n % 3:
        raise InputError(f"row ends inside a class triple ({n} class cells, not a multiple of 3): truncated file?",
                         file=file, row=row, expected="(diameter, q %, undersize %) triples to the last class")
    if n_first is not None and n < n_first:
        raise InputError(f"row ends after {n // 3} of {n_first // 3} classes: truncated file?", file=file, row=row,
                         expected=f"{n_first // 3} (diameter, q %, undersize %) triples as in the first record")
    return (n if n_first is None else n_first), n


@register("horiba_la950", family="psd", priority=95, percentiles="log", sniff=_is_horiba,
          marks=("Diameter(", "q(%)", "UnderSize(%)", "Median Size", "Mean Size", "Std.Dev.", "Distribution Base"),
          signature="'Diameter(µm) | q(%) | UnderSize(%)' columns (Horiba LA-950/960 export)")
def read_horiba(path) -> PSDData:
    """Read a Horiba LA-950/960 export: one record per data row (see the module docstring for the layout)."""
    rows, enc, delim, dec = T.read_table(path, stray_nul=True)
    h = T.header_row(rows, file=path, expected="a header row and one row per measurement")
    names = [T.norm_header(c) for c in rows[h]]
    j0 = next((j for j, c in enumerate(names) if _TABLE_START.match(c)), None)
    if j0 is None:
        raise InputError("not a Horiba export", file=path, row=1, expected="a 'Diameter(µm)' column")
    scale = _LENGTH_UM.get(_TABLE_START.match(names[j0]).group("unit").strip())
    if scale is None:
        raise InputError("unknown size unit", file=path, row=h + 1, column=rows[h][j0], expected="µm, nm or mm")
    flags: list[Flag] = []
    tables, records = [], []
    n_first = None
    for i in range(h + 1, len(rows)):
        cells = rows[i]
        if not any(c.strip() for c in cells):
            continue
        n_first, n = _check_complete(cells, j0, n_first, file=path, row=i + 1)
        rec, edges, frac = _record(cells, names, j0, scale, file=path, row=i + 1, decimal=dec, flags=flags, n=n)
        rec["record"] = len(records) + 1
        rec.setdefault("name", f"row {i + 1}")
        tables.append((edges, frac, rec["basis"], rec["record"]))
        records.append(rec)
    if not records:
        raise InputError("empty distribution", file=path, expected="one data row per measurement under the header")
    return PSDData(tidy_many(tables), {"format": "horiba_la950", "file": str(path), "encoding": enc,
                                           "delimiter": delim, "decimal": dec, "instrument": "Horiba LA-950",
                                           "records": records}, flags)
