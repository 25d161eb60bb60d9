"""Bed-PSD CSV: ``size_um, volume_percent``, the PSD of a bed sample as the PBM and the jet validation read it.

Each row is a class: ``size_um`` its **upper** edge (µm), ``volume_percent`` the volume (= mass at constant particle
density, thesis §6.3.1) in the class; the first class starts at 0. Lines starting with ``#`` are comments (the
generator writes the provenance there). Percentages summing to about 100, or fractions summing to 1.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.psd.distribution import PSDData, tidy_table
from labreduce.readers import text as T
from labreduce.readers.psd.registry import read_psd
from labreduce.readers.registry import register

COLUMNS = ("size_um", "volume_percent")


def _data_lines(lines: list[str]) -> list[tuple[int, str]]:
    """(line number, text) of the non-empty, non-comment lines."""
    return [(i + 1, ln) for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith("#")]


def _is_bed_psd(sample) -> bool:
    first = next((ln for _, ln in _data_lines(sample.lines)), "")
    return tuple(T.norm_header(c.strip('"')) for c in first.split(",")) == COLUMNS


def _column(header: list[str], name: str, file, row: int) -> int:
    try:
        return header.index(name)
    except ValueError:
        raise InputError(f"bed PSD CSV needs columns {', '.join(COLUMNS)}", file=file, row=row,
                         expected=",".join(COLUMNS), got=header) from None


def _sizes_and_percents(lines: list[tuple[int, str]], file):
    (hrow, hline), body = lines[0], lines[1:]
    header = [T.norm_header(c.strip('"')) for c in hline.split(",")]
    js, jv = _column(header, "size_um", file, hrow), _column(header, "volume_percent", file, hrow)
    size, vol = [], []
    for row, ln in body:
        cells = ln.split(",")
        if len(cells) <= max(js, jv):
            raise InputError("short row (truncated file?)", file=file, row=row, expected=f"{len(header)} cells",
                             got=len(cells))
        size.append(T.number(cells[js], file=file, row=row, column="size_um", what="a size in µm"))
        vol.append(T.number(cells[jv], file=file, row=row, column="volume_percent", what="a volume %"))
    return np.asarray(size, float), np.asarray(vol, float)


@register("bed_psd_csv", family="psd", priority=105, percentiles="linear", sniff=_is_bed_psd,
          signature="'size_um, volume_percent' header, sizes the class upper edges (bed PSD CSV)")
def read_bed_psd(path) -> PSDData:
    """Read a bed-PSD CSV (see the module docstring): one q3 record on edges ``[0, size_um...]``."""
    text, enc = T.read_text(path)
    lines = _data_lines(T.split_lines(text))
    if not lines:
        raise InputError("empty file", file=path, expected="a header size_um,volume_percent and rows")
    size, vol = _sizes_and_percents(lines, path)
    if size.size == 0:
        raise InputError("empty distribution", file=path, expected="rows under the header")
    if size[0] <= 0 or np.any(np.diff(size) <= 0):
        raise InputError("sizes must be positive and strictly increasing", file=path, column="size_um",
                         expected="ascending upper class edges > 0")
    edges = np.concatenate([[0.0], size])
    T.check_nonnegative(vol, edges[1:], file=path, where="volume_percent", column="volume_percent")
    if vol.sum() <= 0:
        raise InputError("empty distribution (all volume percents are zero)", file=path, column="volume_percent",
                         expected="a positive total")
    flags: list[Flag] = []
    if vol.sum() > 1.5:  # percentages
        T.check_percent_sum(vol, file=path, where="volume_percent", flags=flags, column="volume_percent")
    elif abs(vol.sum() - 1.0) > T.PERCENT_SUM_ERROR / 100:
        raise InputError(f"fractions sum to {vol.sum():.4g}", file=path, column="volume_percent",
                         expected="a sum of 100 % (or 1)")
    rec = {"record": 1, "name": Path(path).stem, "basis": "q3", "reported": {}}
    return PSDData(tidy_table(edges, vol, "q3", 1), {"format": "bed_psd_csv", "file": str(path), "encoding": enc,
                                                     "records": [rec]}, flags)


def class_edges_and_fractions(data: PSDData, record: int = 1, basis: str = "q3") -> tuple[np.ndarray, np.ndarray]:
    """(edges µm, fractions) of one record of a reader's table, exactly as read (no renormalisation)."""
    t = data.table[(data.table["record"] == record) & (data.table["basis"] == basis)]
    if t.empty:
        raise InputError("no such distribution", file=data.meta.get("file"), expected=f"record {record} ({basis})")
    lo, hi = t["size_lo_um"].to_numpy(float), t["size_hi_um"].to_numpy(float)
    return np.append(lo, hi[-1]), t["fraction"].to_numpy(float)


def bed_psd_classes(path) -> tuple[np.ndarray, np.ndarray]:
    """(edges µm, fractions) of a bed-PSD CSV through the registry's reader: what the PBM starts from."""
    return class_edges_and_fractions(read_psd(path, format="bed_psd_csv"))
