"""Retsch/Microtrac CAMSIZER X2 ``.xle`` export (UTF-16 TSV; English or Chinese-locale labels).

Layout: key<TAB>value lines (``x [µm] 当 Q3=10.0 %`` or in English ``x [µm] at Q3 = 10.0 %``,
``Q3 [%] at x = 1000.00 µm``, shape means ``Mean value SPHT3`` / ``平均值 SPHT3``, ``Mv3(x) [µm]``, ``SPAN3``, ``Sv [1/mm]``, ``RRSB: d' [µm]``,
``x(Q3=5.00 %) [µm] =`` ...), then a size table whose header row has two size cells (class lower / upper, e.g.
``径级 | [µm]`` or ``Size class | [µm]``) and ``p3 [%]``, ``Q3 [%]``, ``p0 [%]`` ... columns (p = % in class,
Q = cumulative % undersize at the upper edge), then a "Shape class" table (ignored).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.readers import text as T
from labreduce.readers.registry import register
from labreduce.psd.distribution import PSDData, concat_tables, edges_from_classes, tidy_table

#: "at" in the labels: English ``at``, Chinese-locale ``当``.
_AT = r"(?:at|当)"

_KEYS = [
    (r"^x ?\(q3 ?= ?([\d.]+) ?%\) ?\[µm\]", "x{}_um"),
    (r"^x \[µm\] .*q3 ?= ?([\d.]+) ?%", "x{}_um"),
    (r"^q3 \[%\] " + _AT + r" x ?= ?([\d.]+) ?µm", "q3_at_{}um_pct"),
    (r"^mv3\(x\) \[µm\]$", "mv3_um"),
    (r"^sigma3\(x\) \[µm\]$", "sigma3_um"),
    (r"^span3$", "span"),
    (r"^u3$", "u3"),
    (r"^sv \[1/mm\]$", "sv_1_mm"),
    (r"^rrsb: ?d' \[µm\]$", "rrsb_d_prime_um"),
    (r"^rrsb: ?n$", "rrsb_n"),
    (r"^ma \[µm\]$", "ma_um"),
    (r"^cv$", "cv"),
]
#: Shape means: English ``Mean value SPHT3``, Chinese-locale ``平均值 SPHT3`` -> ``shape_means['SPHT3']``.
_SHAPE_MEAN = re.compile(r"^(?:mean value|mean|平均值)\s+(?P<name>\S+)$", re.IGNORECASE)


def _fmt_pct(s: str) -> str:
    v = float(s)
    return f"{v:g}"


@register("camsizer_xle", family="psd", priority=80, percentiles="linear",
          marks=("p3 [%]", "Q3 [%]", "q3 [%/", "p0 [%]", "Q0 [%]", "SPAN3", "Mv3"),
          signature="'p3 [%]' + 'Q3 [%]' size table (CAMSIZER X2 .xle)",
          sniff=lambda s: "p3 [%]" in s.joined and "Q3 [%]" in s.joined)
def read_camsizer_xle(path) -> PSDData:
    """Read a CAMSIZER X2 ``.xle``: q3 (volume) and q0 (number) class fractions plus reported statistics."""
    text, enc = T.read_text(path)
    lines = T.split_lines(text)
    rows = [[c.strip() for c in ln.split("\t")] for ln in lines]
    head = None
    for i, r in enumerate(rows):
        n = [T.norm_header(c) for c in r]
        if "p3 [%]" in n and "q3 [%]" in n and len(n) > 2 and n[1] in ("[µm]", "[um]", "[mm]", "[μm]"):
            head = i
            break
    if head is None:
        raise InputError("not a CAMSIZER X2 export", file=path,
                         expected="a size table header with two size cells then 'p3 [%]' and 'Q3 [%]'")
    unit = 1000.0 if T.norm_header(rows[head][1]) == "[mm]" else 1.0
    hdr = [T.norm_header(c) for c in rows[head]]
    jp3 = hdr.index("p3 [%]")
    jq3 = hdr.index("q3 [%]")
    jp0 = hdr.index("p0 [%]") if "p0 [%]" in hdr else None
    reported, header = {}, {}
    for r in rows[:head]:
        if len(r) < 2 or not r[0]:
            continue
        v_all = T.optional_number(r[1])
        if v_all is not None:
            header[r[0]] = v_all  # every numeric line as printed (shape means, p3 ranges, ...)
        k = T.norm_header(r[0])
        shape = _SHAPE_MEAN.match(r[0].strip())
        if shape and v_all is not None:
            reported.setdefault("shape_means", {})[shape.group("name")] = v_all
            continue
        for pat, key in _KEYS:
            m = re.search(pat, k)
            if m:
                v = T.optional_number(r[1])
                if v is not None:
                    reported.setdefault(key.format(_fmt_pct(m.group(1))) if m.groups() else key, v)
                break
    lo, hi, p3, q3, p0 = [], [], [], [], []
    i = head + 1
    while i < len(rows):
        r = rows[i]
        if len(r) < 3 or not r[0]:
            break
        if not T.is_number(r[0]):
            break
        lo.append(T.number(r[0], file=path, row=i + 1, column="size lower", what="a size"))
        hi.append(T.number(r[1], file=path, row=i + 1, column="size upper", what="a size"))
        p3.append(T.number(r[jp3] if jp3 < len(r) else None, file=path, row=i + 1, column="p3 [%]",
                           what="a % in class"))
        q3.append(T.number(r[jq3] if jq3 < len(r) else None, file=path, row=i + 1, column="Q3 [%]",
                           what="a cumulative %"))
        if jp0 is not None:
            p0.append(T.number(r[jp0] if jp0 < len(r) else None, file=path, row=i + 1, column="p0 [%]",
                               what="a % in class"))
        i += 1
    if not lo:
        raise InputError("empty distribution", file=path, row=head + 2, expected="size classes under the header")
    lo, hi = np.asarray(lo) * unit, np.asarray(hi) * unit
    edges = edges_from_classes(lo, hi, file=path)
    flags: list[Flag] = []
    T.check_nonnegative(p3, edges, file=path, where="p3", row0=head + 2)
    s3 = T.check_percent_sum(p3, file=path, where="p3", flags=flags)
    q3 = np.asarray(q3)
    if abs(q3[-1] - 100.0) > T.PERCENT_SUM_ERROR or np.max(np.abs(np.cumsum(p3) - q3)) > 0.1:
        raise InputError("p3 and Q3 columns disagree", file=path, expected="Q3 = running sum of p3 (±0.1 %)")
    tables = [tidy_table(edges, p3, "q3", 1)]
    if p0:
        T.check_nonnegative(p0, edges, file=path, where="p0", row0=head + 2)
        T.check_percent_sum(p0, file=path, where="p0", flags=flags)
        tables.append(tidy_table(edges, p0, "q0", 1))
    first = rows[0] if rows else []
    name = first[0] if first and first[0] else Path(path).stem
    rec = {"record": 1, "name": name, "basis": "q3", "raw_sum_pct": s3, "reported": reported, "header": header,
           "date": " ".join(first[3:5]) if len(first) >= 5 else None,
           "task_file": first[1] if len(first) > 1 else None,
           "size_definition": first[2] if len(first) > 2 else None}
    return PSDData(concat_tables(tables), {"format": "camsizer_xle", "file": str(path), "encoding": enc,
                                           "instrument": "Retsch CAMSIZER X2", "records": [rec]}, flags)
