"""Malvern Mastersizer 3000 CSV export with a key/value header block and a ``SizeClasses(μm)`` table.

Layout (the MS3000 software's "export to CSV" with a result template; see docs/psd.md)::

    Sample Name,QUIL-7
    Measurement Date Time,16/03/2021 10:12:44
    Laser Obscuration,8.52
    Dx (10),3.27
    Dx (50),12.0
    Dx (90),78.9
    D [4,3],21.4
    ...
    SizeClasses(μm),VolumeDensity(%),<scatter columns>...
    0.0100,0.00,...
    ...
    3500,0.00,...
    ,,<scatter values>                  <- the scatter-data columns run on (or stop) at their own length

The table header has no spaces (``SizeClasses(μm)``, ``VolumeDensity(%)``; ``NumberDensity(%)`` gives a number
basis). Each size is the **lower** edge of its class: the density on row i is the class from size i to size i+1,
so the last size closes the range (density 0 or blank; a non-zero last density closes its class one grid ratio
higher, flagged). The table ends at the first row without a size; further columns (scatter data of another
length) are ignored.

Native percentile convention: the software's Dx values are reproduced by **log-linear** interpolation of the
cumulative at the class edges (``log``), unlike the Mastersizer 2000 wide export (smooth, ``pchip``): the
convention belongs to the format variant, not to the vendor.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.psd.distribution import PSDData, tidy_table
from labreduce.readers import text as T
from labreduce.readers.registry import register

_SIZE_CELL = re.compile(r"^sizeclasses\((?P<unit>[^)]*)\)$")
_DENSITY_CELL = re.compile(r"^(?P<kind>volume|number|area|surface)density\(%\)$")
_UNIT_UM = {"μm": 1.0, "µm": 1.0, "um": 1.0, "mm": 1000.0, "nm": 1e-3}
_BASIS = {"volume": "q3", "number": "q0", "area": "q2", "surface": "q2"}
_DX = re.compile(r"^dx ?\((?P<p>\d+(?:\.\d+)?)\)$")
#: normalised key -> reported key (statistics) or metadata key.
_REPORTED = {"d [4,3]": "d43_um", "d[4,3]": "d43_um", "d [3,2]": "d32_um", "d[3,2]": "d32_um", "span": "span",
             "uniformity": "uniformity", "specific surface area": "ssa_m2_kg", "mode": "mode_um"}
_META = {"sample name": "name", "measurement date time": "date", "operator name": "operator",
         "sop name": "sop", "laser obscuration": "obscuration_pct", "residual": "residual_pct",
         "weighted residual": "weighted_residual_pct", "particle name": "particle_name",
         "dispersant name": "dispersant", "analysis model": "optical_model"}


def _squash(cell) -> str:
    return re.sub(r"\s+", "", str(cell)).lower()


def _table_header(rows) -> int | None:
    for i, r in enumerate(rows):
        if r and _SIZE_CELL.match(_squash(r[0])) and len(r) > 1 and _DENSITY_CELL.match(_squash(r[1])):
            return i
    return None


def _is_ms3000_csv(sample) -> bool:
    text = _squash(sample.joined)
    return "sizeclasses(" in text and "density(%)" in text and ("dx(" in text or "samplename" in text)


def _header_block(rows, upto: int, decimal: str) -> tuple[dict, dict]:
    meta, rep = {}, {}
    for r in rows[:upto]:
        if len(r) < 2 or not r[0].strip():
            continue
        key = T.norm_header(r[0]).rstrip(":").strip()
        val = r[1].strip()
        m = _DX.match(key)
        if m:
            v = T.optional_number(val, decimal)
            if v is not None:
                rep[f"dx{float(m.group('p')):g}_um"] = v
        elif key.replace(" ", "") in {k.replace(" ", "") for k in _REPORTED}:
            v = T.optional_number(val, decimal)
            if v is not None:
                rep[next(k2 for k, k2 in _REPORTED.items() if k.replace(" ", "") == key.replace(" ", ""))] = v
        elif key in _META:
            v = T.optional_number(val, decimal) if _META[key].endswith("_pct") else None
            meta[_META[key]] = v if v is not None else val
    return meta, rep


@register("mastersizer3000_csv", family="psd", priority=85, percentiles="log", sniff=_is_ms3000_csv,
          marks=("SizeClasses(", "VolumeDensity(", "Sample Name", "Measurement Date Time", "Dx (10)", "Dx (50)"),
          signature="key/value block + 'SizeClasses(μm),VolumeDensity(%)' table (Mastersizer 3000 CSV)")
def read_mastersizer3000_csv(path) -> PSDData:
    """Read a Mastersizer 3000 CSV export (see the module docstring): one record, sizes the lower class edges."""
    rows, enc, delim, dec = T.read_table(path)
    h = _table_header(rows)
    if h is None:
        raise InputError("no 'SizeClasses(μm),VolumeDensity(%)' table header", file=path,
                         expected="a table header 'SizeClasses(μm)' followed by 'VolumeDensity(%)'")
    unit = _SIZE_CELL.match(_squash(rows[h][0])).group("unit")
    if unit not in _UNIT_UM:
        raise InputError("unknown size unit", file=path, row=h + 1, column=rows[h][0], expected="μm, mm or nm")
    basis = _BASIS[_DENSITY_CELL.match(_squash(rows[h][1])).group("kind")]
    sizes, dens = [], []
    for i in range(h + 1, len(rows)):
        r = rows[i]
        if not r or not r[0].strip():
            break  # end of the size table (scatter columns may run on)
        sizes.append(_UNIT_UM[unit] * T.number(r[0], file=path, row=i + 1, column=rows[h][0], decimal=dec,
                                               what="a size class (lower edge)"))
        cell = r[1] if len(r) > 1 else ""
        dens.append(T.number(cell, file=path, row=i + 1, column=rows[h][1], decimal=dec, what="a density in %")
                    if cell.strip() else 0.0)
    if len(sizes) < 3:
        raise InputError("size table is empty or cut short", file=path, row=h + 2,
                         expected="size classes (lower edges) and their densities under the header", got=len(sizes))
    edges, v = np.asarray(sizes), np.asarray(dens)
    if np.any(np.diff(edges) <= 0) or edges[0] < 0:
        raise InputError("size classes are not increasing", file=path, row=h + 2, column=rows[h][0],
                         expected="increasing lower class edges")
    flags: list[Flag] = []
    if v[-1] != 0.0:
        edges = np.append(edges, edges[-1] ** 2 / edges[-2])
        flags.append(Flag("edge", f"row {h + 1 + len(sizes)}", "the last size class carries a density: its "
                          f"class is closed one grid ratio higher, at {edges[-1]:.6g} µm"))
    else:
        v = v[:-1]
    T.check_nonnegative(v, edges, file=path, where="VolumeDensity(%)", row0=h + 2)
    total = T.check_percent_sum(v, file=path, where="VolumeDensity(%)", flags=flags)
    meta, rep = _header_block(rows, h, dec)
    rec = {"record": 1, "name": str(meta.pop("name", Path(path).stem)), "basis": basis, "raw_sum_pct": total,
           "reported": rep, **meta}
    return PSDData(tidy_table(edges, v, basis, 1),
                   {"format": "mastersizer3000_csv", "file": str(path), "encoding": enc, "delimiter": delim,
                    "decimal": dec, "instrument": "Malvern Mastersizer 3000", "records": [rec]}, flags)
