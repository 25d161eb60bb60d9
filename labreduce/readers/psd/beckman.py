"""Beckman Coulter exports.

* ``read_ls_run``: LS 230 / LS 13 320 native run file ``.$ls`` / ``.$av`` (INI-like sections). ``[#Bindiam]``
  holds the channel **lower** edges, its last value being the top of the range (Binheight 0 there);
  ``[#Binheight]`` the relative volume per channel (normalised here); ``[SizeStats]`` the instrument's statistics.
* ``read_ls_report``: the tab-separated text report the LS software prints for a run (statistics and the
  "% <" table at user sizes; that cumulative table becomes a coarse distribution from ``From`` to ``To``).
* ``read_ls_xlsx``: a ``.$av``/``.$ls`` export saved as a workbook (key/value rows, a 4-row column header
  ``Channel Diameter (Lower) um | Diff. Volume % | ...``, the channels, then the top edge alone).
* ``read_multisizer``: Multisizer 3 ``#M3.CSV`` (CR line ends; 3-row header ``Bin Number, Bin Diameter (Lower)
  um, Bin Diameter (Center) um, Diff. Number, Diff. Volume %``; a last row holding the top edge only).
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.readers import text as T
from labreduce.readers.psd.malvern import read_xlsx_rows
from labreduce.readers.registry import register
from labreduce.psd.distribution import PSDData, concat_tables, tidy_table


def _blank(c) -> bool:
    return c is None or (isinstance(c, str) and c.strip() == "")


# ------------------------------------------------------------------------------------------- .$ls run file

_LS_STATS = {"Mean": "mean_um", "Median": "median_um", "Mode": "mode_um", "SD": "sd_um", "CV": "cv_pct",
             "Variance": "variance_um2", "Skew": "skewness", "Kurtosis": "kurtosis", "D10": "d10_um",
             "D50": "d50_um", "D90": "d90_um", "SSA": "ssa", "MinSize": "size_min_um", "MaxSize": "size_max_um"}


def parse_ini_sections(lines: list[str]) -> dict[str, list[str]]:
    sections: dict[str, list[str]] = {}
    cur = None
    for ln in lines:
        s = ln.strip()
        m = re.match(r"^\[([^\]]+)\]$", s)
        if m:
            cur = m.group(1)
            sections.setdefault(cur, [])
        elif cur is not None:
            sections[cur].append(s)
    return sections


def _kv(lines: list[str]) -> dict[str, str]:
    out = {}
    for s in lines:
        if "=" in s:
            k, v = s.split("=", 1)
            out[k.strip()] = v.strip()
    return out


@register("ls_run", family="psd", priority=30, percentiles="linear",
          signature="'[common]' + 'Program=Beckman Coulter LS' (LS .$ls run file)",
          sniff=lambda s: s.first == "[common]" and "Program=Beckman Coulter LS" in s.joined)
def read_ls_run(path) -> PSDData:
    """Beckman Coulter LS run file (``.$ls``, ``.$av``).

    The distribution is volume (q3): channel i spans Bindiam[i]..Bindiam[i+1]; Binheight are relative volumes,
    normalised to unit sum. ``reported`` takes ``[SizeStats]`` (Mean, Median, Mode, SD, Variance, Skew, excess
    Kurtosis, D10/D50/D90 in µm).
    """
    text, enc = T.read_text(path)
    lines = T.split_lines(text)
    sec = parse_ini_sections(lines)
    if "common" not in sec or "#Bindiam" not in sec or "#Binheight" not in sec:
        raise InputError("not a complete Beckman Coulter LS run file", file=path,
                         expected="sections [common], [#Bindiam] and [#Binheight]",
                         got=sorted(sec)[:8])
    if "end" not in sec and "eof" not in sec:
        raise InputError("LS run file has no [end]/[eof] section (truncated)", file=path,
                         expected="the closing [end] and [eof] sections")
    common = _kv(sec["common"])

    def nums(name):
        vals = []
        for k, s in enumerate(x for x in sec[name] if x):
            vals.append(_num_or_error(s, path, name, k))
        return np.asarray(vals, float)

    diam = nums("#Bindiam")
    height = nums("#Binheight")
    if diam.size < 3 or diam.size != height.size:
        raise InputError("[#Bindiam] and [#Binheight] differ in length", file=path,
                         expected="one height per channel diameter", got=(diam.size, height.size))
    if height[-1] != 0:
        raise InputError("the last channel diameter carries a height", file=path, field="#Binheight",
                         expected="0 on the top edge of the range", got=float(height[-1]))
    edges, vol = diam, height[:-1]
    T.check_nonnegative(vol, edges, file=path, where="[#Binheight]")
    if vol.sum() <= 0:
        raise InputError("empty distribution", file=path, field="#Binheight", expected="positive heights")
    ss = _kv(sec.get("SizeStats", []))
    rep = {}
    for k, key in _LS_STATS.items():
        if k in ss:
            v = T.optional_number(ss[k])
            if v is not None:
                rep[key] = v
    sample = _kv(sec.get("sample", []))
    inst = _kv(sec.get("instrument", []))
    name = " ".join(x for x in (sample.get("GroupID", ""), sample.get("SampleID", "")) if x) or Path(path).stem
    meta = {"record": 1, "name": name, "operator": common.get("Operator"),
            "date": inst.get("StartTime", "").split(None, 1)[-1] if inst.get("StartTime") else None,
            "file_name": common.get("Filename"), "program": common.get("Program"),
            "instrument": f"LS {inst.get('LSType', '')}".strip(), "serial": inst.get("SerialNumber"),
            "run_number": inst.get("RunNumber"), "obscuration_pct": T.optional_number(inst.get("LObs")),
            "pids_obscuration_pct": T.optional_number(inst.get("LPObs")), "basis": "q3",
            "raw_sum": float(vol.sum()), "reported": rep,
            "size_stats": {k: v for k, v in ((k, T.optional_number(v)) for k, v in ss.items()) if v is not None}}
    return PSDData(tidy_table(edges, vol, "q3", 1),
                   {"format": "ls_run", "file": str(path), "encoding": enc,
                    "instrument": "Beckman Coulter LS", "records": [meta]})


def _num_or_error(s, path, section, k):
    try:
        v = T.parse_number(s)
    except ValueError:
        raise InputError(f"not a number in [{section}]", file=path, field=section, row=None,
                         expected="one number per line", got=s) from None
    return v


# ----------------------------------------------------------------------------------------- LS text report

_REPORT_STATS = {"mean": "mean_um", "median": "median_um", "mode": "mode_um", "s.d.": "sd_um",
                 "variance": "variance_um2", "c.v.": "cv_pct", "skewness": "skewness", "kurtosis": "kurtosis",
                 "d10": "d10_um", "d50": "d50_um", "d90": "d90_um", "mean/median ratio": "mean_median_ratio",
                 "specific surf. area": "ssa_cm2_ml", "d(0,0)": "d00_um"}


@register("ls_report", family="psd", priority=40, percentiles="linear",
          signature="first line 'LS<TAB>...' (LS text report)",
          sniff=lambda s: bool(s.lines) and s.lines[0].startswith("LS\t"))
def read_ls_report(path) -> PSDData:
    """Beckman Coulter LS tab-separated report (``LS<TAB>date`` first line, ``Mean:``/``Median:``...).

    ``reported`` holds the statistics; ``pct_finer`` the "Size / % <" pairs. The "Particle Diameter / Volume
    % <" table at the user sizes gives a coarse cumulative distribution (bounded by ``From``/``To``).
    """
    text, enc = T.read_text(path)
    lines = T.split_lines(text)
    rows = [[c.strip() for c in ln.split("\t")] for ln in lines]
    if not rows or not rows[0] or rows[0][0] != "LS":
        raise InputError("not a Beckman Coulter LS report", file=path, expected="a first line 'LS<TAB>date'")
    kv, rep = {}, {}
    for r in rows:
        if len(r) >= 2 and r[0].endswith(":"):
            k = r[0][:-1].strip()
            kv.setdefault(k, r[1])
            key = _REPORT_STATS.get(k.lower())
            if key and key not in rep:
                v = T.optional_number(r[1])
                if v is not None:
                    rep[key] = v
        elif len(r) >= 2 and r[0] in ("From", "To"):
            kv[r[0]] = r[1]
    if "mean_um" not in rep:
        raise InputError("LS report has no statistics block", file=path, expected="a 'Mean:' line")
    # 'Size <TAB> % <' table: size -> % finer
    pct_finer = {}
    cum_sizes, cum_pct = [], []
    ch_lower, ch_coarser = [], []  # the full channel table: lower channel diameter, cumulative % coarser
    i = 0
    while i < len(rows):
        r = rows[i]
        if r[:2] == ["Channel", "Cum. >"]:
            i += 1
            while i < len(rows) and not (rows[i] and T.is_number(rows[i][0])):
                i += 1  # the 'Diameter / (Lower) / um' header lines
            while i < len(rows) and len(rows[i]) >= 2 and T.is_number(rows[i][0]):
                ch_lower.append(T.number(rows[i][0], file=path, row=i + 1, what="a channel diameter in µm"))
                ch_coarser.append(T.number(rows[i][1], file=path, row=i + 1, what="a cumulative % coarser"))
                i += 1
            continue
        if r[:2] == ["Size", "% <"]:
            i += 1
            while i < len(rows) and len(rows[i]) >= 2 and T.is_number(rows[i][0]):
                pct_finer[T.number(rows[i][0], file=path, row=i + 1, what="a size in µm")] = T.number(
                    rows[i][1], file=path, row=i + 1, what="a % finer")
                i += 1
            continue
        if r and r[0] == "Particle" and i + 4 < len(rows) and rows[i + 4][-1:] == ["% <"]:
            i += 5
            while i < len(rows) and len(rows[i]) >= 2 and T.is_number(rows[i][0]):
                cum_sizes.append(T.number(rows[i][0], file=path, row=i + 1, what="a size in µm"))
                cum_pct.append(T.number(rows[i][1], file=path, row=i + 1, what="a cumulative %"))
                i += 1
            continue
        i += 1
    rep["pct_finer"] = pct_finer
    tables = []
    note = "distribution is the coarse '% <' table at user sizes"
    if len(ch_lower) >= 2:
        top = T.optional_number(kv.get("To"))
        lower = np.asarray(ch_lower)
        G = np.asarray(ch_coarser)
        if np.any(np.diff(lower) <= 0):
            raise InputError("channel diameters do not increase", file=path, expected="increasing lower diameters")
        if np.any(np.diff(G) > 1e-9):
            raise InputError("cumulative % > increases with size", file=path, expected="a non-increasing % >")
        # the top edge: the report's 'To' size, or one channel ratio above the last lower diameter
        hi = top if top is not None and top > lower[-1] else lower[-1] * lower[-1] / lower[-2]
        edges = np.append(lower, hi)
        frac = -np.diff(np.append(G, 0.0))
        tables.append(tidy_table(edges, np.maximum(frac, 0.0), "q3", 1))
        note = "distribution is the full channel table (Cum. > at the lower channel diameters)"
    elif cum_sizes:
        lo = T.optional_number(kv.get("From"))
        top = T.optional_number(kv.get("To"))
        sizes = np.asarray(cum_sizes)
        Q = np.asarray(cum_pct)
        if np.any(np.diff(Q) < -1e-9):
            raise InputError("cumulative % < decreases with size", file=path, expected="a non-decreasing % <")
        edges = np.concatenate([[lo if lo is not None else 0.0], sizes])
        frac = np.diff(np.concatenate([[0.0], Q]))
        if top is not None and top > edges[-1]:
            edges = np.append(edges, top)
            frac = np.append(frac, max(100.0 - Q[-1], 0.0))
        keep = np.concatenate([[True], np.diff(edges) > 0])
        tables.append(tidy_table(edges[keep], frac[keep[1:]], "q3", 1))
    name = " ".join(x for x in (kv.get("File ID", ""), kv.get("Sample ID", "")) if x) or Path(path).stem
    meta = {"record": 1, "name": name, "operator": kv.get("Operator"), "date": rows[0][1] if len(rows[0]) > 1
            else None, "file_name": kv.get("File name"), "instrument": kv.get("Instrument"),
            "optical_model": kv.get("Optical model"), "obscuration_pct": T.optional_number(kv.get("Obscuration")),
            "pids_obscuration_pct": T.optional_number(kv.get("PIDS Obscur")), "basis": "q3", "reported": rep,
            "header": kv}
    return PSDData(concat_tables(tables), {"format": "ls_report", "file": str(path), "encoding": enc,
                                           "instrument": "Beckman Coulter LS", "records": [meta],
                                           "note": note})


# ------------------------------------------------------------------------------------ LS .$av as XLSX

def _find_channel_header(rows, file, sheet):
    """Row index where a multi-row header starts with 'Channel'/'Bin' and contains 'Lower' and 'Volume'."""
    for i, r in enumerate(rows):
        if r and isinstance(r[0], str) and r[0].strip().lower() in ("channel", "bin number", "bin"):
            block = [" ".join(str(rows[k][j]) if j < len(rows[k]) and rows[k][j] is not None else ""
                              for k in range(i, min(i + 4, len(rows)))) for j in range(len(r))]
            return i, [T.norm_header(b) for b in block]
    raise InputError("no channel table header", file=file, sheet=sheet,
                     expected="a header 'Channel Diameter (Lower) um | Diff. Volume %'")


def parse_channel_table(rows, *, file, sheet=None, fmt="ls_xlsx", instrument="Beckman Coulter LS") -> PSDData:
    """Key/value metadata rows, a multi-row channel header, then lower-edge channels and the top edge alone."""
    h, cols = _find_channel_header(rows, file, sheet)
    j_lo = next((j for j, c in enumerate(cols) if "lower" in c and "diameter" in c), None)
    j_v = next((j for j, c in enumerate(cols) if "volume" in c and "diff" in c and "s.d." not in c), None)
    j_n = next((j for j, c in enumerate(cols) if "number" in c and "diff" in c and "s.d." not in c), None)
    j_c = next((j for j, c in enumerate(cols) if "center" in c or "centre" in c), None)
    if j_lo is None or (j_v is None and j_n is None):
        raise InputError("channel header lacks the lower diameter or a differential column", file=file,
                         sheet=sheet, row=h + 1, expected="'Diameter (Lower)' and 'Diff. Volume %' columns",
                         got=cols)
    meta: dict = {}
    for r in rows[:h]:
        if r and isinstance(r[0], str) and r[0].strip().endswith(":") and len(r) > 1:
            meta.setdefault(r[0].strip()[:-1], r[1])
    # data rows: start after the header rows (first row whose lower diameter is numeric)
    i = h + 1
    while i < len(rows) and not T.is_number(rows[i][j_lo] if j_lo < len(rows[i]) else None):
        i += 1
    lo, vol, num, ctr = [], [], [], []
    top = None
    first = i
    while i < len(rows):
        r = rows[i]
        x = r[j_lo] if j_lo < len(r) else None
        if _blank(x):
            break
        xv = T.number(x, file=file, row=i + 1, column="Diameter (Lower)", what="a diameter in µm")
        rest = [r[j] if j < len(r) else None for j in (j_v, j_n) if j is not None]
        if all(_blank(c) for c in rest):
            top = xv
            break
        lo.append(xv)
        if j_c is not None:
            ctr.append(T.number(r[j_c] if j_c < len(r) else None, file=file, row=i + 1, column="Diameter (Center)",
                                what="a diameter in µm"))
        if j_v is not None:
            vol.append(T.number(r[j_v], file=file, row=i + 1, column="Diff. Volume %", what="a volume %"))
        if j_n is not None:
            num.append(T.number(r[j_n], file=file, row=i + 1, column="Diff. Number", what="a count or %"))
        i += 1
    if not lo:
        raise InputError("empty distribution", file=file, sheet=sheet, row=first + 1,
                         expected="channel rows under the header")
    if top is None:
        raise InputError("no top-edge row after the channels (truncated?)", file=file, sheet=sheet, row=i + 1,
                         expected="a last row holding the upper diameter alone")
    edges = np.append(lo, top)
    if ctr:
        # the printed centre is the geometric mean of the channel edges; a mismatch means shifted columns
        geo = np.sqrt(np.abs(edges[:-1] * edges[1:]))
        with np.errstate(divide="ignore", invalid="ignore"):
            bad = ~(np.abs(np.asarray(ctr) / geo - 1) <= 1e-3)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise InputError("channel centre is not the geometric mean of its edges (shifted rows?)", file=file,
                             sheet=sheet, row=first + 1 + k, column="Diameter (Center)",
                             expected=f"{geo[k]:.6g} um", got=ctr[k])
    flags: list[Flag] = []
    tables, rec = [], {"record": 1, "reported": {}}
    if j_v is not None:
        T.check_nonnegative(vol, edges, file=file, where="Diff. Volume %", row0=first + 1)
        rec["raw_sum_pct"] = T.check_percent_sum(vol, file=file, where="Diff. Volume %", flags=flags)
        tables.append(tidy_table(edges, vol, "q3", 1))
    if j_n is not None:
        T.check_nonnegative(num, edges, file=file, where="Diff. Number", row0=first + 1)
        if sum(num) <= 0:
            raise InputError("empty distribution (no counts)", file=file, expected="positive counts")
        rec["total_count"] = float(sum(num))
        tables.append(tidy_table(edges, num, "q0", 1))
    name = meta.get("Sample ID") or meta.get("File ID") or meta.get("Group ID") or Path(file).stem
    rec.update({"name": str(name), "operator": meta.get("Operator"), "file_name": meta.get("File name"),
                "instrument": meta.get("Instrument"), "optical_model": meta.get("Optical model"),
                "obscuration_pct": T.optional_number(meta.get("Obscuration")),
                "date": str(rows[0][1]) if rows and len(rows[0]) > 1 and rows[0][1] is not None else None,
                "basis": "q3" if j_v is not None else "q0"})
    rec["header"] = {k: (v if isinstance(v, (int, float, str)) or v is None else str(v)) for k, v in meta.items()}
    return PSDData(concat_tables(tables), {"format": fmt, "file": str(file), "sheet": sheet,
                                           "instrument": instrument, "records": [rec]}, flags)


def _first_sheet_rows(sample) -> list[list]:
    return sample.memo("xlsx_rows", lambda: read_xlsx_rows(sample.path)[1])


def _is_ls_workbook(sample) -> bool:
    rows = _first_sheet_rows(sample)
    return bool(rows and rows[0]) and str(rows[0][0]).strip() == "LS"


@register("ls_xlsx", family="psd", priority=10, percentiles="linear", binary=True,
          signature="xlsx with 'LS' in A1 (Beckman LS .$av)", sniff=_is_ls_workbook)
def read_ls_xlsx(path) -> PSDData:
    """LS 13 320 ``.$av``/``.$ls`` export saved as XLSX."""
    sheet, rows = read_xlsx_rows(path)
    if not rows or str(rows[0][0]).strip() != "LS":
        raise InputError("not a Beckman Coulter LS workbook", file=path, sheet=sheet,
                         expected="'LS' in cell A1")
    return parse_channel_table(rows, file=path, sheet=sheet, fmt="ls_xlsx")


# ------------------------------------------------------------------------------------------ Multisizer 3

@register("multisizer", family="psd", priority=50, percentiles="linear",
          signature="first cell 'Multisizer ...' (Multisizer 3 #M3.CSV)",
          sniff=lambda s: s.first.lstrip('"').startswith("Multisizer"))
def read_multisizer(path) -> PSDData:
    """Beckman Coulter Multisizer 3 ``#M3.CSV``: number (q0, counts) and volume (q3, %) per bin.

    Header key/value pairs go to the record (aperture, Kd, counts ...); quoted fields may hold commas.
    """
    text, enc = T.read_text(path)
    lines = T.split_lines(text)
    rows = T.split_rows(lines, ",")
    if not rows or not rows[0] or not str(rows[0][0]).startswith("Multisizer"):
        raise InputError("not a Multisizer export", file=path, expected="'Multisizer' in the first cell")
    d = parse_channel_table(rows, file=path, fmt="multisizer", instrument=rows[0][0])
    rec = d.records[0]
    h = rec.pop("header")
    for k_in, k_out in [("Aperture diameter", "aperture_um"), ("Kd", "kd"), ("Total pulses", "total_pulses"),
                        ("Coincidence corrected", "coincidence_corrected"), ("Size bins", "size_bins"),
                        ("Run number", "run_number"), ("Electrolyte", "electrolyte"), ("Control mode",
                                                                                       "control_mode")]:
        if k_in in h:
            v = T.optional_number(h[k_in])
            rec[k_out] = v if v is not None else h[k_in]
    rec["name"] = str(h.get("Sample ID") or h.get("Group ID") or Path(path).stem)
    rec["date"] = rows[0][1] if len(rows[0]) > 1 else None
    rec["dispersant"] = h.get("Electrolyte")
    d.meta["encoding"] = enc
    return d
