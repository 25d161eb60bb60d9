"""Beckman Coulter Multisizer 4/4e: the text export (``.#m4.XLS``: tab-delimited text despite the name) and the
native ``.#m4`` run file (:func:`read_multisizer4_run`, at the end of this module).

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
from labreduce.readers.psd.beckman import parse_ini_sections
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


def _reported(kv: dict, axis: str, names: dict = _STATS) -> dict:
    """The printed statistics ``names`` (file key -> name), keyed with the x-axis unit; percentiles on a volume
    axis also as diameters."""
    unit = "um3" if axis == "volume" else "um"
    rep = {}
    for k, name in names.items():
        v = T.optional_number(kv.get(k))
        if v is None:
            continue
        rep[f"variance_{unit}^2" if name == "variance" else f"{name}_{unit}"] = v
        if axis == "volume" and name in _PERCENTILES:
            rep[f"{name}_um"] = float(diameter_from_volume(v))
    return rep


@register("multisizer4", family="psd", priority=45, percentiles="linear", sniff=_is_multisizer4,
          marks=("Multisizer\t", "Size bins:", "Total pulses:", "Bin Volume (Lower)", "Diff.", "Number"),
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


# ------------------------------------------------------------------------------- native .#m4 run file

#: ``XScale`` codes of the Multisizer/LS run files: 70 a diameter axis (µm), 72 a volume axis (µm³).
_XSCALE = {70: "diameter", 72: "volume"}
_RUN_STATS = {"Mean": "mean", "Median": "median", "Mode": "mode", "SD": "sd", "Variance": "variance",
              "D10": "d10", "D50": "d50", "D90": "d90"}
_RUN_PLAIN = {"CV": "cv_pct", "Skew": "skewness", "Kurtosis": "kurtosis", "SampleSize": "sample_size"}


def _is_m4_run(sample) -> bool:
    return sample.first == "[common]" and "Program=Beckman Coulter Multisizer" in sample.joined


def _ini_values(lines: list[str]) -> dict[str, str]:
    return {k.strip(): v.strip() for k, v in (s.split("=", 1) for s in lines if "=" in s)}


def _ini_numbers(sec: dict, name: str, file) -> np.ndarray:
    out = []
    for k, s in enumerate(x for x in sec[name] if x):
        v = T.parse_number(s) if T.is_number(s) else None
        if v is None:
            raise InputError(f"not a number in [{name}]", file=file, field=name,
                             expected="one number per line", got=f"line {k + 1}: {s[:30]}")
        out.append(v)
    return np.asarray(out, float)


def _run_axis(stats: dict, sp: dict, d0: float, file) -> str:
    """'volume' or 'diameter': the x-axis of the statistics, from ``XScale`` (70/72), else from ``MinSize``
    compared with the first bin diameter (equal: diameter; equal to its sphere volume: volume)."""
    for src in (stats, sp):
        code = src.get("XScale", "").split(",")[0].strip()
        if code.isdigit() and int(code) in _XSCALE:
            return _XSCALE[int(code)]
    lo = T.optional_number(stats.get("MinSize") or sp.get("MinSize"))
    if lo is not None and abs(lo / d0 - 1) < 1e-3:
        return "diameter"
    if lo is not None and abs(lo / (math.pi / 6 * d0 ** 3) - 1) < 1e-3:
        return "volume"
    raise InputError("unknown x-axis scale of the statistics", file=file, field="SizeStats",
                     expected="XScale=70 (diameter) or 72 (volume), or a MinSize matching the first bin",
                     got=stats.get("XScale") or sp.get("XScale"))


def _run_reported(stats: dict, pct_x: list, pct_y: list, axis: str) -> dict:
    unit = "um3" if axis == "volume" else "um"
    rep = _reported(stats, axis, _RUN_STATS)
    for k, name in _RUN_PLAIN.items():
        v = T.optional_number(stats.get(k))
        if v is not None:
            rep[name] = v
    for p, y in zip(pct_x, pct_y):
        if p > 0:  # -1 marks an unused slot
            rep[f"x{p:g}_{unit}"] = float(y)
    return rep


@register("multisizer4_run", family="psd", priority=35, percentiles="linear", sniff=_is_m4_run,
          marks=("[common]", "Program=Beckman Coulter Multisizer", "[#Bindiam]", "[#Binheight]", "[SizeStats]"),
          signature="'[common]' + 'Program=Beckman Coulter Multisizer' (Multisizer 4/4e native .#m4 run file)")
def read_multisizer4_run(path) -> PSDData:
    """Read a native Multisizer 4/4e ``.#m4`` run file (the INI-like layout of the LS ``.$ls``).

    ``[#Bindiam]`` holds the bin diameters in µm (lower edges, the last one the top of the range) and
    ``[#Binheight]`` the counts per bin (one fewer, or as many with 0 on the top edge): a number distribution
    (q0). ``[SizeStats]`` are on the volume axis (µm³) when ``XScale=72``, on the diameter axis when 70; they go
    to ``reported`` with that unit in the key, percentiles also as volume-equivalent diameters.
    """
    text, enc = T.read_text(path)
    sec = parse_ini_sections(T.split_lines(text))
    if "common" not in sec or "#Bindiam" not in sec or "#Binheight" not in sec:
        raise InputError("not a complete Multisizer run file", file=path,
                         expected="sections [common], [#Bindiam] and [#Binheight]", got=sorted(sec)[:8])
    diam, counts = _ini_numbers(sec, "#Bindiam", path), _ini_numbers(sec, "#Binheight", path)
    if counts.size == diam.size and diam.size and counts[-1] == 0:
        counts = counts[:-1]
    if diam.size < 3 or counts.size != diam.size - 1:
        raise InputError("[#Bindiam] and [#Binheight] do not pair up (truncated?)", file=path, field="#Binheight",
                         expected="one count per bin: as many heights as diameters less the top edge",
                         got=(int(diam.size), int(counts.size)))
    if np.any(np.diff(diam) <= 0):
        raise InputError("bin diameters are not increasing", file=path, field="#Bindiam", expected="ascending bins")
    T.check_nonnegative(counts, diam, file=path, where="[#Binheight]")
    if counts.sum() <= 0:
        raise InputError("empty distribution (no counts)", file=path, field="#Binheight", expected="positive counts")
    stats, sp = _ini_values(sec.get("SizeStats", [])), _ini_values(sec.get("SPsave0", []))
    axis = _run_axis(stats, sp, float(diam[0]), path) if stats else "diameter"
    pct_x = [v for v in (T.optional_number(s) for s in sec.get("SizePctX", [])) if v is not None]
    pct_y = [v for v in (T.optional_number(s) for s in sec.get("SizePctY", [])) if v is not None]
    common, sample, inst = (_ini_values(sec.get(k, [])) for k in ("common", "sample", "instrument"))
    name = " ".join(x for x in (sample.get("GroupID", ""),) if x) or Path(path).stem
    if sample.get("SampleID") and sample.get("SampleID") != sample.get("GroupID"):
        name = f"{name} {sample['SampleID']}".strip()
    rec = {"record": 1, "name": name, "basis": "q0", "x_axis": "volume_um3" if axis == "volume" else "diameter_um",
           "total_count": float(counts.sum()), "file_name": common.get("Filename"),
           "operator": common.get("Operator"), "date": inst.get("StartTime", "").split(None, 1)[-1] or None,
           "aperture_um": T.optional_number(inst.get("Aperture")), "kd": T.optional_number(inst.get("Kd")),
           "reported": _run_reported(stats, pct_x, pct_y, axis)}
    return PSDData(tidy_table(diam, counts, "q0", 1),
                   {"format": "multisizer4_run", "file": str(path), "encoding": enc,
                    "instrument": "Beckman Coulter Multisizer 4", "records": [rec]})
