"""Streamed reading of DEM exports (CSV and LIGGGHTS dumps) in chunks that never split a write-out time."""
from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import Iterator

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.readers.dem.columns import (DEFAULT_CHUNK_ROWS, PP_WORDS, PW_WORDS, STREAMS, TEXT_FIELDS, ColumnMap,
                                           StreamSpec, _check_fields, map_columns)
from labreduce.readers.dem.simulation import SimulationMeta, quantity
from labreduce.readers import registry
from labreduce.readers.registry import register

# ------------------------------------------------------------------------------------------------ CSV chunks

def _sniff(path: Path) -> tuple[int, str, list[str]]:
    """Lines to skip (leading ``#`` comments / blank lines), delimiter, and the header cells."""
    skip = 0
    with open(path, "r", encoding="utf-8-sig", errors="replace", newline="") as fh:
        for line in fh:
            if line.strip() == "" or line.lstrip().startswith("#"):
                skip += 1
                continue
            counts = {d: line.count(d) for d in (",", ";", "\t")}
            delim = max(counts, key=counts.get)
            if counts[delim] == 0:
                delim = ","
            header = next(csv.reader([line], delimiter=delim))
            return skip, delim, [h.strip() for h in header]
    raise InputError("the file is empty (no header row)", file=path, expected="a header row")


def _clean_labels(col: pd.Series) -> pd.Series:
    """Strip labels (type, region) through their few unique values, not row by row; blanks become None."""
    codes, uniques = pd.factorize(col, use_na_sentinel=True)
    clean = np.array([str(u).strip() or None for u in uniques] + [None], dtype=object)
    return pd.Series(clean[codes], index=col.index, dtype=object)


def _validate_numeric(df: pd.DataFrame, fields: list[str], cmap: ColumnMap, file, first_row: int,
                      required: set[str]) -> pd.DataFrame:
    """Convert fields to SI floats; raise at the first non-numeric (or blank required) cell."""
    out = {}
    for f in fields:
        col = df[f]
        if f in TEXT_FIELDS:
            out[f] = _clean_labels(col) if f in ("type", "region") else col.astype(object)
            continue
        if not pd.api.types.is_numeric_dtype(col.dtype):
            num = pd.to_numeric(col.astype("string").str.strip(), errors="coerce")
            bad = num.isna() & col.notna() & (col.astype("string").str.strip() != "")
            if bad.any():
                i = int(np.flatnonzero(bad.to_numpy())[0])
                raise InputError("not a number", file=file, row=first_row + i, column=cmap.header_of(f),
                                 expected="a number", got=col.iloc[i])
            col = num
        arr = col.to_numpy(dtype=float)
        if f in required and np.isnan(arr).any():
            i = int(np.flatnonzero(np.isnan(arr))[0])
            raise InputError("blank cell in a required column", file=file, row=first_row + i,
                             column=cmap.header_of(f), expected="a number")
        if np.isinf(arr).any():
            i = int(np.flatnonzero(np.isinf(arr))[0])
            raise InputError("infinite value", file=file, row=first_row + i, column=cmap.header_of(f),
                             expected="a finite number", got=arr[i])
        fac = cmap.factors.get(f, 1.0)
        out[f] = arr * fac if fac != 1.0 else arr
    res = pd.DataFrame(out, index=df.index)
    res["_row"] = np.arange(first_row, first_row + len(df), dtype=np.int64)
    return res


def _time_grouped(chunks: Iterator[pd.DataFrame], file) -> Iterator[pd.DataFrame]:
    """Re-cut chunks so no write-out time is split; check time never decreases (streams must be in time order)."""
    held = None
    last_t = -math.inf
    for c in chunks:
        if len(c) == 0:
            continue
        t = c["time"].to_numpy()
        d = np.diff(t)
        if (d < 0).any() or t[0] < last_t:
            i = 0 if t[0] < last_t else int(np.flatnonzero(d < 0)[0]) + 1
            floor = max(last_t, t[max(i - 1, 0)]) if i else last_t
            raise InputError("time goes backwards (exports must be in time order to be streamed)", file=file,
                             row=int(c["_row"].iloc[i]), column="time", expected=f"time >= {floor:.9g} s",
                             got=float(t[i]))
        last_t = float(t[-1])
        if held is not None:
            if held["time"].iloc[-1] == t[0]:  # the held write-out time continues here
                c = pd.concat([held, c], ignore_index=True)
                t = c["time"].to_numpy()
            else:
                yield held
        cut = int(np.searchsorted(t, t[-1], side="left"))
        held = c.iloc[cut:]
        if cut:
            yield c.iloc[:cut]
    if held is not None and len(held):
        yield held


def iter_csv_chunks(path: Path, spec: StreamSpec, chunksize: int = DEFAULT_CHUNK_ROWS,
                    need_position: bool = False, constants: dict | None = None) -> Iterator[pd.DataFrame]:
    """Yield SI DataFrames (canonical column names plus ``_row``) of a CSV export, ``chunksize`` rows at a time."""
    path = Path(path)
    skip, delim, headers = _sniff(path)
    cmap = map_columns(headers, path)
    for k in (constants or {}):
        cmap.columns.setdefault(k, k)
    fields = _check_fields(cmap, spec, path, need_position)
    usecols = [cmap.columns[f] for f in fields if cmap.columns[f] in headers]
    dtype = {cmap.columns[f]: object for f in fields if f in TEXT_FIELDS and cmap.columns[f] in headers}
    required = set(spec.required)
    for g in spec.one_of:
        if all(f in cmap.columns for f in g):
            required |= set(g)
            break

    def raw():
        first = skip + 2  # 1-based line of the first data row
        try:
            reader = pd.read_csv(path, sep=delim, skiprows=skip, usecols=usecols, dtype=dtype, chunksize=chunksize,
                                 skipinitialspace=True, encoding="utf-8-sig", on_bad_lines="error",
                                 low_memory=False)
            for c in reader:
                c = c.rename(columns={v: k for k, v in cmap.columns.items()})
                for k, v in (constants or {}).items():
                    c[k] = v
                out = _validate_numeric(c, fields, cmap, path, first, required)
                first += len(c)
                yield out
        except UnicodeDecodeError as e:
            raise InputError(f"cannot decode the file as UTF-8 ({e.reason} at byte {e.start})", file=path,
                             expected="UTF-8 text (re-export, or save as CSV UTF-8)") from None
        except pd.errors.ParserError as e:
            m = re.search(r"line (\d+)", str(e))
            raise InputError(f"malformed CSV row ({e})", file=path,
                             row=int(m.group(1)) + skip if m else None) from None

    yield from _time_grouped(raw(), path)


# ------------------------------------------------------------------------------------------------ LIGGGHTS dumps

def iter_liggghts_chunks(path: Path, spec: StreamSpec, dt: float, columns: dict[str, str] | None = None,
                         chunksize: int = DEFAULT_CHUNK_ROWS, need_position: bool = False,
                         constants: dict | None = None, time_offset: float = 0.0) -> Iterator[pd.DataFrame]:
    """Yield SI DataFrames of a LIGGGHTS/LAMMPS ``dump local`` (``ITEM: ENTRIES``) or ``dump atom``
    (``ITEM: ATOMS``) file.

    The time of a block is ``TIMESTEP · dt + time_offset``. ``columns`` renames dump column names (``c_pc[3]``)
    to canonical fields (``vn``); names already canonical (``dump_modify colname``) need no entry.
    """
    path = Path(path)
    if not dt or dt <= 0:
        raise InputError("a LIGGGHTS dump needs the DEM time step to convert TIMESTEP to time", file=path,
                         field="liggghts.dt", expected="liggghts.dt > 0 s in simulation.toml")
    cmap = None
    fields: list[str] = []
    buf: list[list[str]] = []
    rows: list[int] = []
    times: list[float] = []
    required = set(spec.required)

    def flush():
        nonlocal buf, rows, times
        if not buf:
            return None
        df = pd.DataFrame(buf, columns=headers)
        df = df.rename(columns={v: k for k, v in cmap.columns.items()})
        df["time"] = times
        for k, v in (constants or {}).items():
            df[k] = v
        first = rows[0]
        out = _validate_numeric(df, fields, cmap, path, first, required)
        out["_row"] = np.asarray(rows, dtype=np.int64)
        buf, rows, times = [], [], []
        return out

    def raw():
        nonlocal cmap, fields, headers
        state, step, expect = None, None, 0
        with open(path, "r", encoding="utf-8", errors="replace") as fh:
            for lineno, line in enumerate(fh, start=1):
                s = line.strip()
                if s.startswith("ITEM:"):
                    item = s[5:].strip()
                    if item.startswith("TIMESTEP"):
                        state = "step"
                    elif item.startswith("NUMBER OF"):
                        state = "count"
                    elif item.startswith("BOX BOUNDS"):
                        state = "box"
                    elif item.startswith("ENTRIES") or item.startswith("ATOMS"):
                        if step is None:
                            raise InputError("data block before any ITEM: TIMESTEP", file=path, row=lineno)
                        hs = item.split()[1:]
                        if cmap is None:
                            headers = hs
                            cm = map_columns(hs, path, rename=columns)
                            cm.columns["time"] = "time"
                            cm.factors.setdefault("time", 1.0)
                            for k in (constants or {}):
                                cm.columns.setdefault(k, k)
                            cmap = cm
                            fields = _check_fields(cmap, spec, path, need_position)
                            for g in spec.one_of:
                                if all(f in cmap.columns for f in g):
                                    required.update(g)
                                    break
                        elif hs != headers:
                            raise InputError("dump columns change between blocks", file=path, row=lineno,
                                             expected=" ".join(headers), got=" ".join(hs))
                        state = "data"
                    else:
                        state = "skip"
                    continue
                if not s:
                    continue
                if state == "step":
                    try:
                        step = int(float(s))
                    except ValueError:
                        raise InputError("TIMESTEP is not a number", file=path, row=lineno, got=s) from None
                    state = None
                elif state == "count":
                    try:
                        expect = int(s)
                    except ValueError:
                        raise InputError("entry count is not a number", file=path, row=lineno, got=s) from None
                    state = None
                elif state == "data":
                    cells = s.split()
                    if len(cells) != len(headers):
                        raise InputError(f"{len(cells)} values for {len(headers)} columns", file=path, row=lineno,
                                         expected=f"{len(headers)} values")
                    buf.append(cells)
                    rows.append(lineno)
                    times.append(step * dt * cmap.factors.get("time", 1.0) + time_offset)
                    if len(buf) >= chunksize:
                        yield flush()
        del expect
        out = flush()
        if out is not None:
            yield out
        if cmap is None:
            raise InputError("no ITEM: ENTRIES / ITEM: ATOMS block found", file=path,
                             expected="a LIGGGHTS dump local or dump atom file")

    headers: list[str] = []
    yield from _time_grouped(raw(), path)


# ------------------------------------------------------------------------------------------------ collision type

def collision_is_pw(chunk: pd.DataFrame, file) -> np.ndarray:
    """Boolean array: particle-wall (True) or particle-particle (False).

    From a ``type`` column (pw/wall/particle-geometry vs pp/particle-particle); else from the second id: blank,
    negative or not an integer (a geometry name) means a wall.
    """
    if "type" in chunk:
        codes, uniques = pd.factorize(chunk["type"], use_na_sentinel=True)
        words = [str(u).lower().replace(" ", "") for u in uniques]
        kind = np.array([1 if w in PW_WORDS else (0 if w in PP_WORDS else -1) for w in words] + [-1], np.int8)
        k = kind[codes]
        pw = k == 1
        bad = k < 0
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InputError("unknown collision type", file=file, row=int(chunk["_row"].iloc[i]), column="type",
                             expected="pw/wall/particle-geometry or pp/particle-particle", got=chunk["type"].iloc[i])
        return pw
    if "id2" in chunk:
        num = pd.to_numeric(chunk["id2"], errors="coerce").to_numpy(dtype=float)
        return np.isnan(num) | (num < 0)
    raise InputError("collisions export says neither the collision type nor the second partner", file=file, row=1,
                     column="type", expected="a type column (pw/pp) or particle 1/2 id columns")



def _is_dump(sample) -> bool:
    first = next((ln.strip() for ln in sample.lines if ln.strip()), "")
    return first.startswith("ITEM:")


#: How much of a (possibly huge) export the sniff tests read.
SNIFF_BYTES = 64 * 1024


@register("liggghts_dump", family="dem", priority=10, sniff=_is_dump,
          signature="first line 'ITEM: ...' (LIGGGHTS/LAMMPS local or atom dump)")
def read_liggghts(path: Path, stream: str, meta: SimulationMeta, chunksize: int = DEFAULT_CHUNK_ROWS,
                  need_position: bool = False) -> Iterator[pd.DataFrame]:
    """Chunks of a LIGGGHTS dump; time step, column names and time offset from ``meta.liggghts``."""
    lg = meta.liggghts or {}
    dt = lg.get("dt")
    dt = quantity(dt, "s", meta.file, "liggghts.dt") if dt is not None else None
    yield from iter_liggghts_chunks(path, STREAMS[stream], dt, columns=lg.get("columns"), chunksize=chunksize,
                                    need_position=need_position, constants=meta.constants.get(Path(path).name),
                                    time_offset=float(lg.get("time_offset", 0.0)))


@register("dem_csv", family="dem", priority=100, sniff=lambda sample: True,
          signature="a delimited table with a header row (EDEM CSV export; the fallback)")
def read_dem_csv(path: Path, stream: str, meta: SimulationMeta, chunksize: int = DEFAULT_CHUNK_ROWS,
                 need_position: bool = False) -> Iterator[pd.DataFrame]:
    """Chunks of a delimited DEM export (EDEM CSV)."""
    yield from iter_csv_chunks(path, STREAMS[stream], chunksize=chunksize, need_position=need_position,
                               constants=meta.constants.get(Path(path).name))


def is_dump(path: Path) -> bool:
    """A LIGGGHTS/LAMMPS dump (first non-blank line ``ITEM: TIMESTEP``)?"""
    return _is_dump(registry.sample_of(path, head_bytes=SNIFF_BYTES))


def iter_stream(path: Path, stream: str, meta: SimulationMeta, chunksize: int = DEFAULT_CHUNK_ROWS,
                need_position: bool = False) -> Iterator[pd.DataFrame]:
    """Chunks of one export file, SI units, canonical names, read by the DEM reader its content selects."""
    reader = registry.match(registry.sample_of(path, head_bytes=SNIFF_BYTES), "dem")
    yield from reader.read(path, stream, meta, chunksize=chunksize, need_position=need_position)


def read_whole(path: Path, stream: str, meta: SimulationMeta, need_position: bool = False) -> pd.DataFrame:
    """The whole export at once (for small files and for tests comparing with the streamed answer)."""
    parts = list(iter_stream(path, stream, meta, chunksize=10 ** 12, need_position=need_position))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()

