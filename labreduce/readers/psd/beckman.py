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
          marks=("[common]", "Program=Beckman Coulter LS", "[#Bindiam]", "[#Binheight]", "[SizeStats]", "[end]"),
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
          marks=("LS\t", "File name:", "Optical model:", "Obscuration:", "Mean:", "Median:", "d10:", "% <"),
          signature="first line 'LS<TAB>...' (LS text report)",
          sniff=lambda s: bool(s.lines) and s.lines[0].startswith("LS\t"))
def read_ls_report(path) -> PSDData:
    """Beckman Coulter LS tab-separated report (``LS<TAB>date`` first line, ``Mean:``/``Median:``...).

    ``reported`` holds the statistics; ``pct_finer`` the "Size / % <" pairs. The distribution is the
    ``Channel`` table (``Diff.`` volume % per channel, or ``Cum. <`` / ``Cum. >`` at the lower channel
    diameters) when there is one, else the "Particle Diameter / Volume % <" table at the user sizes (a coarse
    cumulative, bounded by ``From``/``To``). A report that prints no statistics but a volume table is read (the
    statistics are then computed from the table, flagged ``coarse`` for the user-size table); one with neither
    is an InputError saying so.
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
    pct_finer, cum_sizes, cum_pct, channel = _report_tables(rows, path)
    has_stats = bool(rep)
    rep["pct_finer"] = pct_finer
    flags: list[Flag] = []
    if channel is not None:
        edges, frac, note = _channel_distribution(channel, kv, path, flags)
        tables = [tidy_table(edges, frac, "q3", 1)]
    elif cum_sizes:
        tables = [_user_size_distribution(cum_sizes, cum_pct, kv, path)]
        note = "distribution is the coarse '% <' table at user sizes"
        if not has_stats:
            flags.append(Flag("coarse", "distribution", f"no statistics in the report: they are computed from the "
                              f"{len(cum_sizes)} user sizes of the '% <' table only (coarse)"))
    elif not has_stats:
        raise InputError("LS report carries neither statistics nor a volume table, so none can be given",
                         file=path, expected="a 'Mean:' block, a 'Channel' table (Diff. / Cum. < / Cum. > volume %) "
                                             "or a 'Particle Diameter / Volume % <' table")
    else:
        tables, note = [], "statistics only (no volume table in the report)"
    if channel is not None and not has_stats:
        note += "; the report prints no statistics: they are computed from this table"
    name = " ".join(x for x in (kv.get("File ID", ""), kv.get("Sample ID", "")) if x) or Path(path).stem
    meta = {"record": 1, "name": name, "operator": kv.get("Operator"), "date": rows[0][1] if len(rows[0]) > 1
            else None, "file_name": kv.get("File name"), "instrument": kv.get("Instrument"),
            "optical_model": kv.get("Optical model"), "obscuration_pct": T.optional_number(kv.get("Obscuration")),
            "pids_obscuration_pct": T.optional_number(kv.get("PIDS Obscur")), "basis": "q3", "reported": rep,
            "header": kv}
    return PSDData(concat_tables(tables), {"format": "ls_report", "file": str(path), "encoding": enc,
                                           "instrument": "Beckman Coulter LS", "records": [meta],
                                           "note": note}, flags)


#: Second cell of a ``Channel`` table header -> how its values give the class volume %.
_CHANNEL_KINDS = {"Cum. >": "coarser", "Cum. <": "finer", "Diff.": "differential"}


def _report_tables(rows, path):
    """The tables of an LS report: ``Size / % <`` pairs, the ``Particle Diameter / Volume % <`` table at user
    sizes and the ``Channel`` table ((kind, lower diameters, values) or None)."""
    pct_finer, cum_sizes, cum_pct = {}, [], []
    channel = None
    i = 0
    while i < len(rows):
        r = rows[i]
        if len(r) >= 2 and r[0] == "Channel" and r[1] in _CHANNEL_KINDS:
            kind, lower, vals = _CHANNEL_KINDS[r[1]], [], []
            i += 1
            while i < len(rows) and not (rows[i] and T.is_number(rows[i][0])):
                i += 1  # the 'Diameter / (Lower) / um' header lines
            while i < len(rows) and len(rows[i]) >= 2 and T.is_number(rows[i][0]):
                lower.append(T.number(rows[i][0], file=path, row=i + 1, what="a channel diameter in µm"))
                vals.append(T.number(rows[i][1], file=path, row=i + 1, column=r[1], what="a volume %"))
                i += 1
            channel = (kind, lower, vals) if len(lower) >= 2 else channel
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
    return pct_finer, cum_sizes, cum_pct, channel


def _channel_distribution(channel, kv, path, flags: list):
    """(edges, volume %, note) of a ``Channel`` table: lower channel diameters, the top edge from ``To`` (or one
    channel ratio above the last), values cumulative coarser/finer at the lower diameters or per channel."""
    kind, lower, vals = channel
    lower, v = np.asarray(lower), np.asarray(vals)
    if np.any(np.diff(lower) <= 0):
        raise InputError("channel diameters do not increase", file=path, expected="increasing lower diameters")
    top = T.optional_number(kv.get("To"))
    hi = top if top is not None and top > lower[-1] else lower[-1] * lower[-1] / lower[-2]
    edges = np.append(lower, hi)
    ratios = lower[1:] / lower[:-1]
    if hi / lower[-1] > 1.5 * ratios.max():
        raise InputError(f"channel table ends at {lower[-1]:g} µm, far below 'To' {hi:g} µm: truncated?", file=path,
                         expected="channels up to the top of the range", got=f"{len(lower)} channels")
    if kind == "coarser":
        if np.any(np.diff(v) > 1e-9):
            raise InputError("cumulative % > increases with size", file=path, expected="a non-increasing % >")
        frac = -np.diff(np.append(v, 0.0))
    elif kind == "finer":
        if np.any(np.diff(v) < -1e-9):
            raise InputError("cumulative % < decreases with size", file=path, expected="a non-decreasing % <")
        frac = np.diff(np.append(v, 100.0))
    else:
        T.check_nonnegative(v, edges, file=path, where="Channel Diff. Volume %")
        T.check_percent_sum(v, file=path, where="Channel Diff. Volume %", flags=flags)
        frac = v
    if frac.sum() <= 0:
        raise InputError("empty distribution", file=path, expected="a volume table with positive %")
    return edges, np.maximum(frac, 0.0), f"distribution is the full channel table ({kind} volume % per channel)"


def _user_size_distribution(cum_sizes, cum_pct, kv, path):
    """The coarse distribution of the ``% <`` table at user sizes, from ``From`` to ``To``."""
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
    return tidy_table(edges[keep], frac[keep[1:]], "q3", 1)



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
          marks=("Multisizer", "Bin Number", "Bin Diameter", "Diff.", "Aperture diameter:", "Kd:", "Size bins:"),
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
