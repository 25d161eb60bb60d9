"""Long ("tidy") sieve tables: one row per sample and sieve, ``sample, size, proportion`` (grainsizeR's layout).

Each row is the mass (proportion, % or g) **retained** on that size: the material between this size and the next
coarser one of the same sample. The finest listed size is the bottom of the finest class (no pan row; a size 0 or
``pan`` row is a pan, 0 .. finest opening); the coarsest class is closed at the top opening times the ratio of
the two top openings, as in :mod:`labreduce.readers.psd.sieve`. Sizes are in mm unless the header says
otherwise (``size_um``, ``size_phi``); grainsizeR writes mm. Rows of a sample may come in any order.
"""
from __future__ import annotations

import re

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.psd.distribution import PSDData, concat_tables, tidy_table
from labreduce.readers import text as T
from labreduce.readers.psd.sieve import OPEN_PAN, retained_edges
from labreduce.readers.registry import register

_SAMPLE = re.compile(r"^(sample|sample_id|sample_name|name|id)$")
_SIZE = re.compile(r"^(size|sieve|mesh|aperture|opening)(_?(mm|um|µm|phi))?$")
_AMOUNT = re.compile(r"proportion|fraction|percent|pct|retained|mass|weight")


def _header_cells(line: str) -> list[str]:
    return [T.norm_header(c.strip('"')) for c in re.split(r"[\t,;]", line)]


def _is_long_sieve(sample) -> bool:
    line = next((ln for ln in sample.lines if ln.strip()), "")
    cells = _header_cells(line)
    return (len(cells) == 3 and bool(_SAMPLE.match(cells[0])) and bool(_SIZE.match(cells[1]))
            and bool(_AMOUNT.search(cells[2])))


def _to_um(x: float, unit: str) -> float:
    if unit == "phi":
        return 1000.0 * 2.0 ** (-x)
    return x * 1000.0 if unit == "mm" else x


def _samples(rows, hdr, unit, *, file, decimal) -> dict[str, list[tuple[float, float]]]:
    """sample name -> [(size µm, amount)] in file order; a ``pan`` size is 0."""
    out: dict[str, list[tuple[float, float]]] = {}
    for i, r in T.data_rows(rows, 3, file=file):
        name = r[0].strip().strip('"')
        size = 0.0 if r[1].strip().lower() == "pan" or OPEN_PAN.match(r[1].strip()) else _to_um(
            T.number(r[1], file=file, row=i, column=hdr[1], decimal=decimal, what="a sieve size"), unit)
        amount = T.number(r[2], file=file, row=i, column=hdr[2], decimal=decimal, what="an amount retained")
        out.setdefault(name, []).append((size, amount))
    return out


def _one_sample(name, items, k, *, file, column, percent, flags):
    items = sorted(items, key=lambda t: -t[0])  # coarse to fine, pan (0) last
    sizes = np.array([s for s, _ in items])
    w = np.array([a for _, a in items])
    if np.sum(sizes == 0) > 1 or np.any(np.diff(sizes[sizes > 0]) >= 0):
        raise InputError(f"sample {name}: repeated sieve size or more than one pan", file=file, column=column,
                         expected="distinct sizes per sample")
    edges = retained_edges(sizes)  # without a pan, the finest size is the bottom of the finest class
    fractions = w[::-1]
    T.check_nonnegative(list(fractions), edges[:-1], file=file, where=f"sample {name}", column=column)
    if fractions.sum() <= 0:
        raise InputError(f"sample {name}: empty distribution (nothing retained)", file=file, column=column,
                         expected="a positive total")
    if percent:
        T.check_percent_sum(fractions, file=file, where=f"sample {name}", flags=flags, column=column)
    rec = {"record": k, "name": name, "basis": "q3", "basis_name": "mass", "kind": "retained",
           "total_retained": float(w.sum()),
           "sieves_um": sizes[sizes > 0].tolist(), "pan": bool(np.any(sizes == 0)), "reported": {}}
    return tidy_table(edges, fractions, "q3", k), rec


@register("sieve_long", family="psd", priority=115, percentiles="log", sniff=_is_long_sieve,
          signature="'sample, size, proportion' header (long sieve table, grainsizeR)")
def read_sieve_long(path) -> PSDData:
    """Read a long sieve table (one row per sample and size; see the module docstring)."""
    rows, enc, delim, dec = T.read_table(path)
    hdr = [T.norm_header(c.strip('"')) for c in rows[0]] if rows else []
    m = _SIZE.match(hdr[1]) if len(hdr) == 3 else None
    if m is None:
        raise InputError("not a long sieve table", file=path, row=1, expected="columns sample, size, proportion")
    unit = {"um": "um", "µm": "um", "phi": "phi"}.get(m.group(3) or "mm", "mm")
    flags: list[Flag] = []
    if m.group(3) is None:
        flags.append(Flag("assumed", "size column", "sizes read in mm (no unit in the header)", level="info"))
    percent = bool(re.search(r"percent|pct|%", hdr[2]))
    tables, records = [], []
    for k, (name, items) in enumerate(_samples(rows[1:], hdr, unit, file=path, decimal=dec).items(), start=1):
        if len(items) < 2:
            raise InputError(f"sample {name}: a sieve analysis needs at least two sizes", file=path,
                             expected=">= 2 rows per sample", got=len(items))
        t, rec = _one_sample(name, items, k, file=path, column=hdr[2], percent=percent, flags=flags)
        tables.append(t)
        records.append(rec)
    if not records:
        raise InputError("empty distribution", file=path, expected="rows under the header")
    flags.append(Flag("assumed", "top sieve", "each sample's coarsest class is closed at its top opening x the "
                      "ratio of its two top openings", level="info"))
    return PSDData(concat_tables(tables), {"format": "sieve_long", "file": str(path), "encoding": enc,
                                           "delimiter": delim, "decimal": dec, "size_unit": unit,
                                           "records": records}, flags)
