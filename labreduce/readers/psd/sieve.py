"""Sieve analyses: mass (or %) retained per sieve plus pan, or cumulative % passing per sieve.

Accepted layouts (columns found by header, any order of rows):

* ``sieve_um, retained_g`` (also ``mesh_um``, ``aperture_mm``, ``lower_phi``, ``sieve_designation``; values
  ``retained_g``/``retained_mass_percent``/...). A row labelled ``pan`` or with size 0 is the pan.
* wide: the size column followed by one column per sample (each sample a record; values are retained masses).
* ``sieve_size_mm, percent_passing`` (cumulative % finer at each sieve).

Class edges (decision, see docs/decisions.md): material retained on sieve k lies between its opening and the
next coarser opening; on the top sieve, up to the top opening times the ratio of the two top openings
(geometric extrapolation of the series); the pan spans 0 .. finest opening. Sizes in φ are x = 2^−φ mm;
ASTM E11 designations (``No.40``, ``3/8in``) are converted to their nominal openings.
"""
from __future__ import annotations

import re

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.readers import text as T
from labreduce.readers.registry import register
from labreduce.psd.distribution import PSDData, concat_tables, tidy_table

# ASTM E11 nominal openings in mm
ASTM_E11_MM = {
    "3.5": 5.6, "4": 4.75, "5": 4.00, "6": 3.35, "7": 2.80, "8": 2.36, "10": 2.00, "12": 1.70, "14": 1.40,
    "16": 1.18, "18": 1.00, "20": 0.850, "25": 0.710, "30": 0.600, "35": 0.500, "40": 0.425, "45": 0.355,
    "50": 0.300, "60": 0.250, "70": 0.212, "80": 0.180, "100": 0.150, "120": 0.125, "140": 0.106,
    "170": 0.090, "200": 0.075, "230": 0.063, "270": 0.053, "325": 0.045, "400": 0.038, "450": 0.032,
    "500": 0.025, "635": 0.020,
}
ASTM_E11_INCH_MM = {"4": 100.0, "3": 75.0, "2": 50.0, "1.5": 37.5, "1 1/2": 37.5, "1": 25.0, "3/4": 19.0,
                    "1/2": 12.5, "3/8": 9.5, "1/4": 6.3}

_SIZE_HEADER = re.compile(r"sieve|mesh|aperture|opening|size|phi|designation|diam")
_PASSING = re.compile(r"passing|finer|undersize|cum")
_PERCENT = re.compile(r"percent|%|pct")


def designation_to_um(label: str) -> float | None:
    """ASTM E11 sieve designation (``No.200``, ``#40``, ``3/8in``, ``3/8"``) -> opening in µm, else None."""
    s = label.strip().lower().replace(" ", "")
    m = re.match(r"^(?:no\.?|#|n)(\d+(?:\.\d+)?)$", s)
    if m and m.group(1) in ASTM_E11_MM:
        return ASTM_E11_MM[m.group(1)] * 1000.0
    m = re.match(r"^(\d+(?:/\d+)?(?:\.\d+)?)(?:in|inch|\"|'')$", s)
    if m and m.group(1) in ASTM_E11_INCH_MM:
        return ASTM_E11_INCH_MM[m.group(1)] * 1000.0
    return None


def _size_unit(header: str) -> str:
    h = header.lower()
    if "phi" in h or "φ" in h:
        return "phi"
    if "designation" in h:
        return "designation"
    if re.search(r"(_|\(|\[|\s)mm\b|mm$", h):
        return "mm"
    if re.search(r"(_|\(|\[|\s)(um|µm|micron)", h) or h.endswith("um"):
        return "um"
    return "um"


#: An open pan label: ``<0.063``, ``< 63``, ``<4 phi`` (the pan is everything finer than the finest sieve).
OPEN_PAN = re.compile(r"^<\s*\d+(?:[.,]\d+)?\s*(?:mm|um|µm|phi|φ)?$", re.IGNORECASE)


def _size_um(cell, unit, *, file, row, column) -> float | None:
    """Opening in µm, 0.0 for a pan, None when the label is not a size."""
    s = str(cell).strip()
    if s.lower() in ("pan", "bottom", "receiver", "<") or OPEN_PAN.match(s):
        return 0.0
    if unit == "designation" or not T.is_number(s):
        v = designation_to_um(s)
        if v is None:
            raise InputError("unrecognised sieve size", file=file, row=row, column=column,
                             expected="a number, 'pan', or an ASTM E11 designation (No.40, 3/8in)", got=s)
        return v
    x = T.number(s, file=file, row=row, column=column, what="a sieve opening")
    if unit == "phi":
        return 1000.0 * 2.0 ** (-x)
    if unit == "mm":
        return x * 1000.0
    return x


def retained_edges(openings_um: np.ndarray) -> np.ndarray:
    """Class edges for material retained on sieves with the given openings (descending, pan = 0 last).

    Returns edges ascending, n+1 for n sieves: pan 0..finest, sieve k: a_k..a_(k-1), top: a_top..a_top·r
    where r = a_top / a_second.
    """
    a = np.asarray(openings_um, float)
    sieves = a[a > 0]
    if sieves.size < 2:
        raise InputError("a sieve analysis needs at least two sieves", expected=">= 2 sieve openings",
                         got=sieves.tolist())
    top = sieves[0] * sieves[0] / sieves[1]
    edges = np.concatenate([[top], sieves])[::-1]
    if np.any(a == 0):
        edges = np.concatenate([[0.0], edges])
    return edges


@register("sieve", family="psd", priority=120, percentiles="log",  # GRADISTAT/G2Sd: φ-linear
          signature="a sieve/mesh/phi/designation column with retained or passing values (sieve analysis)",
          sniff=lambda s: re.search(r"sieve|mesh|phi|designation|aperture|retained", s.header) is not None)
def read_sieve_csv(path) -> PSDData:
    """Read a sieve analysis CSV (retained per sieve, wide multi-sample, or % passing)."""
    rows, enc, delim, dec = T.read_table(path)
    hi = T.header_row(rows, file=path, expected="a header row and sieve rows")
    hdr = rows[hi]
    nh = [T.norm_header(c) for c in hdr]
    js = next((j for j, c in enumerate(nh) if _SIZE_HEADER.search(c)), None)
    if js is None or len(hdr) < 2:
        raise InputError("no sieve-size column", file=path, row=hi + 1,
                         expected="a header like 'sieve_um', 'mesh_um', 'sieve_size_mm', 'lower_phi'", got=hdr)
    unit = _size_unit(nh[js])
    value_cols = [j for j in range(len(hdr)) if j != js and hdr[j].strip()]
    passing = len(value_cols) == 1 and bool(_PASSING.search(nh[value_cols[0]]))
    percent = all(bool(_PERCENT.search(nh[j])) for j in value_cols)
    sizes, data, data_rows = [], [], []
    for i in range(hi + 1, len(rows)):
        r = rows[i]
        if not any(c.strip() for c in r):
            continue
        if len(r) < len(hdr):
            raise InputError("short row (truncated file?)", file=path, row=i + 1,
                             expected=f"{len(hdr)} cells", got=len(r))
        sizes.append(_size_um(r[js], unit, file=path, row=i + 1, column=hdr[js]))
        data.append([T.number(r[j] if r[j].strip() else "0", file=path, row=i + 1, column=hdr[j], decimal=dec,
                              what="a mass or %") for j in value_cols])
        data_rows.append(i + 1)
    if len(sizes) < 2:
        raise InputError("empty distribution", file=path, expected="at least two sieve rows")
    sizes = np.asarray(sizes)
    data = np.asarray(data, float)
    flags: list[Flag] = []
    tables, records = [], []
    if passing:
        order = np.argsort(sizes)
        s, Q = sizes[order], data[order, 0]
        if np.any(np.diff(s) <= 0):
            raise InputError("repeated sieve size", file=path, expected="distinct sieve openings")
        if np.any(np.diff(Q) < -1e-9) or Q.max() > 100.0 + T.PERCENT_SUM_FLAG or Q.min() < 0:
            raise InputError("% passing must rise with sieve size within 0..100", file=path,
                             column=hdr[value_cols[0]], expected="non-decreasing % between 0 and 100",
                             got=Q.tolist())
        edges = np.concatenate([[0.0] if s[0] > 0 else [], s])
        frac = np.diff(np.concatenate([[0.0], Q])) if s[0] > 0 else np.diff(Q)
        if Q[-1] < 100.0 - 1e-9:
            edges = np.append(edges, s[-1] * s[-1] / s[-2])
            frac = np.append(frac, 100.0 - Q[-1])
        tables.append(tidy_table(edges, frac, "q3", 1))
        records.append({"record": 1, "name": hdr[value_cols[0]], "basis": "q3", "basis_name": "mass",
                        "kind": "percent_passing",
                        "sieves_um": s.tolist(), "reported": {}})
    else:
        order = np.argsort(-sizes, kind="stable")  # coarse to fine, pan (0) last
        s = sizes[order]
        if np.sum(s == 0) > 1 or np.any(np.diff(s[s > 0]) >= 0):
            raise InputError("repeated sieve size or more than one pan", file=path,
                             expected="distinct sieve openings and at most one pan")
        edges = retained_edges(s)
        for k, j in enumerate(value_cols):
            w = data[order, k]
            where = f"column '{hdr[j]}'"
            T.check_nonnegative(list(w[::-1]), edges[:-1], file=path, where=where, column=hdr[j])
            if w.sum() <= 0:
                raise InputError(f"{where}: empty distribution (nothing retained)", file=path, column=hdr[j],
                                 expected="a positive total")
            if percent:
                T.check_percent_sum(w, file=path, where=where, flags=flags, column=hdr[j])
            tables.append(tidy_table(edges, w[::-1], "q3", k + 1))
            records.append({"record": k + 1, "name": hdr[j] if len(value_cols) > 1 else
                            (str(path).rsplit("/", 1)[-1].rsplit(".", 1)[0]), "basis": "q3",
                            "basis_name": "mass", "kind": "retained_percent" if percent else "retained_mass",
                            "total_retained": float(w.sum()), "sieves_um": s[s > 0].tolist(),
                            "pan": bool(np.any(s == 0)), "reported": {}})
        flags.append(Flag("assumed", "top sieve", f"the coarsest class is closed at {edges[-1]:.4g} µm "
                          "(top opening x ratio of the two top openings)", level="info"))
    return PSDData(concat_tables(tables), {"format": "sieve", "file": str(path), "encoding": enc,
                                           "delimiter": delim, "decimal": dec, "size_unit": unit,
                                           "records": records}, flags)
