"""Plain CSV distributions (any delimiter, decimal comma, UTF-8/UTF-16/cp1252).

* ``read_tidy_csv``: the tidy table itself, ``size_lo_um, size_hi_um, fraction[, basis, record]`` (what
  ``labreduce`` writes); fractions may be in % (then they must sum to about 100 per record).
* ``read_two_column_csv``: a size column and one value column. If the value header says ``passing``,
  ``undersize``, ``finer`` or ``cum`` it is the cumulative % finer at that size; otherwise the sizes are class
  edges and the value on a row is the % in the class from that size to the next (the last row's value must be
  0 or blank). Size unit from the header (``_um``/``µm`` default, ``_mm``/``(mm)``).
"""
from __future__ import annotations

import re

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.readers import text as T
from labreduce.readers.registry import register
from labreduce.psd.distribution import PSDData, basis_order, concat_tables, edges_from_classes, tidy_table


@register("tidy_csv", family="psd", priority=110, percentiles="linear",
          signature="'size_lo_um, size_hi_um, fraction' header (tidy CSV)",
          sniff=lambda s: "size_lo_um" in s.header and "size_hi_um" in s.header)
def read_tidy_csv(path) -> PSDData:
    rows, enc, delim, dec = T.read_table(path)
    hdr = [T.norm_header(c) for c in rows[0]] if rows else []
    need = ["size_lo_um", "size_hi_um", "fraction"]
    if not all(c in hdr for c in need):
        raise InputError("not a tidy PSD table", file=path, row=1, expected="columns " + ", ".join(need),
                         got=rows[0] if rows else None)
    jl, jh, jf = (hdr.index(c) for c in need)
    jb = hdr.index("basis") if "basis" in hdr else None
    jr = hdr.index("record") if "record" in hdr else None
    recs: dict[tuple, list] = {}
    for i, r in T.data_rows(rows[1:], len(hdr), file=path):
        lo = T.number(r[jl], file=path, row=i, column="size_lo_um", decimal=dec)
        hi = T.number(r[jh], file=path, row=i, column="size_hi_um", decimal=dec)
        f = T.number(r[jf], file=path, row=i, column="fraction", decimal=dec)
        b = f"q{basis_order(r[jb])}" if jb is not None else "q3"
        rec = int(T.number(r[jr], file=path, row=i, column="record")) if jr is not None else 1
        recs.setdefault((rec, b), []).append((lo, hi, f, i))
    if not recs:
        raise InputError("empty distribution", file=path, expected="rows under the header")
    tables, records, flags = [], [], []
    for (rec, b), items in sorted(recs.items()):
        items.sort()
        lo, hi, f, rr = (np.asarray(x) for x in zip(*items))
        edges = edges_from_classes(lo, hi, file=path)
        T.check_nonnegative(f, edges, file=path, where=f"record {rec}", row0=None, column="fraction")
        total = f.sum()
        if total > 1.5:  # percentages
            T.check_percent_sum(f, file=path, where=f"record {rec}", flags=flags, column="fraction")
        elif abs(total - 1.0) > T.PERCENT_SUM_ERROR / 100:
            raise InputError(f"record {rec}: fractions sum to {total:.4g}", file=path, column="fraction",
                             expected="a sum of 1 (or 100 %)")
        tables.append(tidy_table(edges, f, b, rec))
        if rec not in [x["record"] for x in records]:
            records.append({"record": rec, "name": f"record {rec}", "basis": b, "reported": {}})
    return PSDData(concat_tables(tables), {"format": "tidy_csv", "file": str(path), "encoding": enc,
                                           "delimiter": delim, "decimal": dec, "records": records}, flags)


_CUM = re.compile(r"passing|undersize|finer|cum|% ?<")


def _two_text_cells(sample) -> bool:
    line = next((ln for ln in sample.lines if ln.strip()), "")
    cells = [c for c in T.split_rows([line], T.sniff_delimiter(sample.lines))[0] if c.strip()]
    return len(cells) == 2 and not any(T.is_number(c, ",") or T.is_number(c) for c in cells)


@register("two_column_csv", family="psd", priority=130, percentiles="linear",
          signature="a two-column size/value header (plain CSV)", sniff=_two_text_cells)
def read_two_column_csv(path) -> PSDData:
    rows, enc, delim, dec = T.read_table(path)
    hi = T.header_row(rows, file=path, expected="a header row and data rows")
    hdr = rows[hi]
    if len([c for c in hdr if c.strip()]) != 2 or any(T.is_number(c, dec) for c in hdr if c.strip()):
        raise InputError("not a two-column distribution", file=path, row=hi + 1,
                         expected="a header with a size column and a value column", got=hdr)
    nh = [T.norm_header(c) for c in hdr]
    jx = next((j for j, c in enumerate(nh) if re.search(r"size|diam|x|class|um|µm|mm", c)), 0)
    jy = 1 - jx if len(hdr) == 2 else next(j for j, c in enumerate(hdr) if c.strip() and j != jx)
    scale = 1000.0 if re.search(r"(_|\(|\[|\s)mm\b|mm$", nh[jx]) else 1.0
    sizes, vals = [], []
    for i in range(hi + 1, len(rows)):
        r = rows[i]
        if not any(c.strip() for c in r):
            continue
        if len(r) <= max(jx, jy) and not (len(r) == jx + 1):
            raise InputError("short row (truncated file?)", file=path, row=i + 1, expected="2 cells", got=len(r))
        sizes.append(scale * T.number(r[jx], file=path, row=i + 1, column=hdr[jx], decimal=dec, what="a size"))
        c = r[jy] if jy < len(r) else ""
        vals.append(T.number(c if c.strip() else "0", file=path, row=i + 1, column=hdr[jy], decimal=dec,
                             what="a %"))
    if len(sizes) < 2:
        raise InputError("empty distribution", file=path, expected="at least two rows of sizes")
    x, v = np.asarray(sizes), np.asarray(vals)
    flags: list[Flag] = []
    if np.any(np.diff(x) <= 0):
        raise InputError("sizes are not increasing", file=path, column=hdr[jx], expected="ascending sizes")
    if _CUM.search(nh[jy]):
        if np.any(np.diff(v) < -1e-9) or v.min() < 0 or v.max() > 100 + T.PERCENT_SUM_FLAG:
            raise InputError("cumulative % must rise within 0..100", file=path, column=hdr[jy],
                             expected="non-decreasing % finer")
        edges = np.concatenate([[0.0], x]) if x[0] > 0 and v[0] > 0 else x
        frac = np.diff(np.concatenate([[0.0], v])) if edges.size > x.size else np.diff(v)
        if v[-1] < 100 - 1e-9:
            raise InputError("cumulative % does not reach 100", file=path, column=hdr[jy],
                             expected="100 % finer at the largest size", got=float(v[-1]))
        kind = "cumulative"
    else:
        if v[-1] != 0:
            raise InputError("last size row carries a value", file=path, column=hdr[jy],
                             expected="0 or blank on the top edge (the value on row i is the class i..i+1)",
                             got=float(v[-1]))
        edges, frac = x, v[:-1]
        T.check_nonnegative(frac, edges, file=path, where="distribution", column=hdr[jy])
        if frac.sum() > 1.5:
            T.check_percent_sum(frac, file=path, where="distribution", flags=flags, column=hdr[jy])
        kind = "differential"
    basis = "q0" if "number" in nh[jy] else "q3"
    if np.sum(frac) <= 0:
        raise InputError("empty distribution", file=path, column=hdr[jy], expected="a positive total")
    return PSDData(tidy_table(edges, frac, basis, 1),
                   {"format": "two_column_csv", "file": str(path), "encoding": enc, "delimiter": delim,
                    "decimal": dec, "records": [{"record": 1, "name": hdr[jy], "basis": basis, "kind": kind,
                                                 "reported": {}}]}, flags)


@register("gs_package_results", family="psd", priority=100, percentiles="linear",
          signature="'d50, dm_Folk_um, sigma_Folk' header (GS-Package results)",
          sniff=lambda s: "dm_folk_um" in s.header and "sigma_folk" in s.header)
def read_gs_package_results(path) -> PSDData:
    """GS-Package (SKLEC-LAOLee/GS-Package) 'AllData' statistics CSV: one row per sample, statistics only
    (``d05..d95`` in µm, ``Dm_um``, Folk & Ward ``dm_Folk_um, sigma_Folk, sk_Folk, kg_Folk``, McManus moments).
    Kept as third-party reference values in ``reported``; the table is empty."""
    rows, enc, delim, dec = T.read_table(path)
    hdr = [c.strip() for c in rows[0]] if rows else []
    if not {"d50", "dm_Folk_um", "sigma_Folk"} <= set(hdr):
        raise InputError("not a GS-Package results table", file=path, row=1,
                         expected="columns d50, dm_Folk_um, sigma_Folk")
    records = []
    for i, r in T.data_rows(rows[1:], len(hdr), file=path):
        rep, meta = {}, {"record": len(records) + 1, "row": i}
        for h, c in zip(hdr, r):
            v = T.optional_number(c, dec)
            m = re.match(r"^d(\d\d)$", h)
            if m:
                rep[f"x{int(m.group(1))}_um"] = v
            elif h in ("Dm_um", "dm_Folk_um", "sigma_Folk", "sk_Folk", "kg_Folk", "dm_Mcmanus", "sigma_Mcmanus",
                       "sk_Mcmanus", "kg_Mcmanus", "clay", "silt", "sand", "gravel"):
                rep[h] = v
            elif h in ("name", "group", "id", "classificationCode"):
                meta[h] = c.strip("'")
        meta["name"] = meta.get("name", f"row {i}")
        meta["reported"] = rep
        records.append(meta)
    return PSDData(concat_tables([]), {"format": "gs_package_results", "file": str(path), "encoding": enc,
                                       "records": records})
