"""Beckman Coulter Multisizer 4e text export (``.#m4.XLS``: tab-delimited text despite the name).

Layout (see docs/psd.md): ``Multisizer<TAB>date`` on the first line, ``key:<TAB>value`` lines (``Size bins``,
``Total pulses``, ``Coincidence corrected`` ...), a statistics block (``Mean:``, ``Median:``, ``S.D.:``, ``d10:``
...), a few ``% <`` / ``Size`` tables, then the bin table under a three-row header::

    Bin Volume (Lower) | Diff.  | Diff.  | Diff.
    um^3               | Number | Number | Number
                       |        | %      |  per ml

one row per bin (the **lower** edge and the counts), closed by a row holding the top edge alone. The x-axis is
the particle **volume** (µm³) or the diameter (``Bin Diameter (Lower)``, µm); a volume V is turned into the
volume-equivalent diameter d = (6 V / π)^(1/3). The counts give a **number** distribution (q0). The instrument's
statistics are printed in the x-axis unit; they go to ``reported`` with that unit in the key (``mean_um3`` on a
volume axis) and, for the percentiles, also as diameters (``d10_um``), which a monotone change of axis preserves.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSDData, tidy_table
from labreduce.readers import text as T
from labreduce.readers.registry import register

_STATS = {"mean": "mean", "median": "median", "mode": "mode", "s.d.": "sd", "variance": "variance",
          "d10": "d10", "d50": "d50", "d90": "d90"}
_PERCENTILES = ("median", "d10", "d50", "d90", "mode")
_HEADER_KEYS = {"size bins": "size_bins", "total pulses": "total_pulses", "coincidence corrected":
                "coincidence_corrected", "counts above threshold": "counts_above_threshold", "number": "number",
                "aperture diameter": "aperture_um", "kd": "kd", "c.v.": "cv_pct", "skewness": "skewness",
                "kurtosis": "kurtosis"}


def diameter_from_volume(volume_um3):
    """Volume-equivalent sphere diameter d = (6 V / π)^(1/3) in µm of a particle volume V in µm³."""
    return np.cbrt(6.0 * np.asarray(volume_um3, float) / math.pi)


def _is_multisizer4(sample) -> bool:
    return bool(sample.lines) and re.match(r'^"?Multisizer[^\t,]*"?\t', sample.lines[0]) is not None


def _bin_header(rows, file):
    """(row index, x-axis kind 'volume'|'diameter', column of the counts) of the three-row bin header."""
    for i, r in enumerate(rows):
        first = T.norm_header(r[0]) if r else ""
        if first.startswith("bin volume") or first.startswith("bin diameter"):
            cols = [" ".join(rows[k][j] if j < len(rows[k]) else "" for k in range(i, min(i + 3, len(rows))))
                    for j in range(len(r))]
            cols = [T.norm_header(c) for c in cols]
            j_n = next((j for j, c in enumerate(cols) if c == "diff. number"), None)
            if j_n is None:
                raise InputError("bin table without a 'Diff. Number' (counts) column", file=file, row=i + 1,
                                 expected="Diff. / Number columns under the bin header", got=cols)
            return i, ("volume" if first.startswith("bin volume") else "diameter"), j_n
    raise InputError("no bin table", file=file, expected="a 'Bin Volume (Lower)' or 'Bin Diameter (Lower)' header")


def _key_values(rows, upto: int) -> dict[str, str]:
    """``key:<TAB>value`` lines above the bin table (first occurrence wins)."""
    out: dict[str, str] = {}
    for r in rows[:upto]:
        if len(r) >= 2 and r[0].strip():
            out.setdefault(T.norm_header(r[0]).rstrip(":").strip(), r[1].strip())
    return out


def _bins(rows, start: int, j_n: int, file):
    """(lower edges + top edge, counts) of the rows from ``start`` until the row holding the top edge alone."""
    lo, n = [], []
    for i in range(start, len(rows)):
        r = rows[i]
        if not r or not r[0].strip():
            break
        x = T.number(r[0], file=file, row=i + 1, column="Bin (Lower)", what="a bin edge")
        c = r[j_n] if j_n < len(r) else ""
        if not c.strip():
            return np.append(lo, x), np.asarray(n)
        lo.append(x)
        n.append(T.number(c, file=file, row=i + 1, column="Diff. Number", what="a count"))
    raise InputError("no top-edge row after the bins (truncated?)", file=file, row=len(rows),
                     expected="a last row holding the upper bin edge alone")


def _reported(kv: dict, axis: str) -> dict:
    """The printed statistics, keyed with the x-axis unit; percentiles on a volume axis also as diameters."""
    unit = "um3" if axis == "volume" else "um"
    rep = {}
    for k, name in _STATS.items():
        v = T.optional_number(kv.get(k))
        if v is None:
            continue
        rep[f"variance_{unit}^2" if name == "variance" else f"{name}_{unit}"] = v
        if axis == "volume" and name in _PERCENTILES:
            rep[f"{name}_um"] = float(diameter_from_volume(v))
    return rep


@register("multisizer4", family="psd", priority=45, percentiles="linear", sniff=_is_multisizer4,
          signature="first line 'Multisizer<TAB>...' (Multisizer 4e .#m4 text export)")
def read_multisizer4(path) -> PSDData:
    """Read a Multisizer 4e text export: the counts per bin as a number distribution on diameter edges."""
    text, enc = T.read_text(path)
    rows = T.split_rows(T.split_lines(text), "\t")
    h, axis, j_n = _bin_header(rows, path)
    start = next((i for i in range(h + 1, len(rows)) if rows[i] and T.is_number(rows[i][0])), None)
    if start is None:
        raise InputError("empty distribution", file=path, row=h + 2, expected="bin rows under the header")
    x_edges, counts = _bins(rows, start, j_n, path)
    edges = diameter_from_volume(x_edges) if axis == "volume" else x_edges
    if np.any(np.diff(edges) <= 0):
        raise InputError("bin edges are not increasing", file=path, row=start + 1, expected="ascending bins")
    T.check_nonnegative(counts, edges, file=path, where="Diff. Number", row0=start + 1)
    if counts.sum() <= 0:
        raise InputError("empty distribution (no counts)", file=path, expected="positive counts")
    kv = _key_values(rows, h)
    rec = {"record": 1, "name": kv.get("sample id") or kv.get("file id") or Path(path).stem, "basis": "q0",
           "x_axis": "volume_um3" if axis == "volume" else "diameter_um", "total_count": float(counts.sum()),
           "date": rows[0][1].strip() if len(rows[0]) > 1 else None, "file_name": kv.get("file name"),
           "reported": _reported(kv, axis)}
    for k, name in _HEADER_KEYS.items():
        if k in kv:
            v = T.optional_number(kv[k])
            rec[name] = v if v is not None else kv[k]
    return PSDData(tidy_table(edges, counts, "q0", 1),
                   {"format": "multisizer4", "file": str(path), "encoding": enc, "delimiter": "\t",
                    "instrument": "Beckman Coulter Multisizer 4e", "records": [rec]})
