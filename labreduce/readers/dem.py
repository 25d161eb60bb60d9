"""Readers for DEM collision, contact and particle exports (EDEM CSV, LIGGGHTS local/atom dumps), streamed.

Three event streams feed the CFD-DEM attrition post-processing of thesis Chapter 4 (Eqs 4-44 to 4-55):

``collisions``
    one row per complete impact (EDEM "collision" export, LIGGGHTS ``compute pair/local`` + ``wall/gran/local``):
    time, type (particle-wall / particle-particle) or the two ids, the normal and tangential relative velocity
    (or the impact speed and angle), optionally the normal force, the particle size, the contact position and a
    region.
``contacts``
    particle-wall contacts in progress at each write-out time (EDEM "contact" export): time, particle id,
    normal force, optionally the sliding (tangential) velocity, position or region.
``particles``
    particles at each write-out time: time, optionally id, position or region, speed or velocity components.

Columns are found by header (case, spaces and units ignored; ``Time [s]``, ``time_s`` and ``t`` are all the time);
a unit in brackets or as a header suffix (``_um``, ``_mm_s``, ``_deg``) is converted to SI. Files are read in chunks
(:func:`iter_chunks`), so memory stays bounded whatever the export size; rows of one write-out time are never
split between chunks, so per-time operations (distinct ids, mirrored pair rows) are exact.

Regions come from a ``region`` column or are assigned from positions by a regions file (TOML, read with
:mod:`tomllib`, which evaluates nothing): :class:`RegionSet`.

Bad input raises :class:`~labreduce.core.errors.InputError` with file, row (the line number a person sees) and column.
"""
from __future__ import annotations

import csv
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.core.units import HEADER_UNITS, Q_, ureg

DEFAULT_CHUNK_ROWS = 500_000

#: Canonical field -> accepted (normalised) header spellings.
ALIASES: dict[str, tuple[str, ...]] = {
    "time": ("time", "t", "timestamp", "collision_time", "start_time", "collision_start_time", "time_of_collision",
             "contact_time", "sample_time"),
    "type": ("type", "collision_type", "contact_type", "kind", "pair_type"),
    "id1": ("id1", "id_1", "particle_1_id", "particle1_id", "particle_1", "element_1_id", "element_1", "id_a", "i"),
    "id2": ("id2", "id_2", "particle_2_id", "particle2_id", "particle_2", "element_2_id", "element_2", "id_b", "j",
            "geometry"),
    "id": ("id", "particle_id", "particle", "element_id"),
    "vn": ("vn", "v_n", "normal_relative_velocity", "normal_velocity", "relative_normal_velocity",
           "normal_impact_velocity", "normal_relative_velocity_at_impact"),
    "vt": ("vt", "v_t", "tangential_relative_velocity", "tangential_velocity", "relative_tangential_velocity",
           "tangential_impact_velocity", "tangential_relative_velocity_at_impact", "sliding_velocity", "v_slide"),
    "v": ("v", "impact_velocity", "relative_velocity", "relative_impact_velocity", "impact_speed"),
    "angle": ("angle", "impact_angle", "theta", "collision_angle"),
    "fn": ("fn", "f_n", "normal_force", "normal_force_magnitude", "max_normal_force", "average_normal_force",
           "normal_load"),
    "x": ("x", "position_x", "pos_x", "contact_x", "contact_position_x", "px", "x_position"),
    "y": ("y", "position_y", "pos_y", "contact_y", "contact_position_y", "py", "y_position"),
    "z": ("z", "position_z", "pos_z", "contact_z", "contact_position_z", "pz", "z_position"),
    "vx": ("vx", "velocity_x", "v_x"),
    "vy": ("vy", "velocity_y", "v_y"),
    "vz": ("vz", "velocity_z", "v_z"),
    "speed": ("speed", "velocity", "velocity_magnitude", "particle_speed", "particle_velocity"),
    "diameter": ("d", "dp", "d_p", "diameter", "particle_diameter", "physical_diameter"),
    "region": ("region", "zone", "bin", "region_name", "bin_group"),
    "force": ("coupling_force", "total_coupling_force", "force", "f", "force_magnitude"),
    "n_particles": ("n_particles", "number_of_particles", "particle_number", "np", "n_p", "count"),
}

#: SI unit each numeric field is converted to (only for the conversion check).
FIELD_SI = {"time": "s", "vn": "m/s", "vt": "m/s", "v": "m/s", "angle": "rad", "fn": "N", "x": "m", "y": "m",
            "z": "m", "vx": "m/s", "vy": "m/s", "vz": "m/s", "speed": "m/s", "diameter": "m", "force": "N",
            "n_particles": "dimensionless"}
#: Fields read as text (ids may be geometry names, regions are labels).
TEXT_FIELDS = {"type", "id1", "id2", "id", "region"}
#: Unit assumed when a header carries none. Angles: degrees (what DEM GUIs print).
DEFAULT_UNIT = {"angle": "deg"}

PW_WORDS = {"pw", "p-w", "p_w", "wall", "w", "particle-wall", "particle_wall", "particle-geometry", "geometry",
            "particle_geometry", "pg", "p-g"}
PP_WORDS = {"pp", "p-p", "p_p", "particle", "p", "particle-particle", "particle_particle"}


def _normalise(text: str) -> str:
    return re.sub(r"_+", "_", re.sub(r"[^0-9a-zA-Z]+", "_", text.strip())).strip("_")


def split_header(header: str) -> tuple[str, str | None]:
    """Split a header into a normalised lower-case name and a unit string (or ``None``).

    ``"Normal Relative Velocity [m/s]"`` -> ``("normal_relative_velocity", "m/s")``; ``"diameter_um"`` ->
    ``("diameter", "um")``; ``"Time"`` -> ``("time", None)``.
    """
    h = header.strip().lstrip("\ufeff")
    m = re.match(r"^(.*?)\s*[\[(]\s*([^\])]*)\s*[\])]\s*$", h)
    if m:
        unit = m.group(2).strip() or None
        return _normalise(m.group(1)).lower(), unit
    norm = _normalise(h)
    if norm.lower() in _ALIAS_INDEX:
        return norm.lower(), None
    for suffix in sorted(HEADER_UNITS, key=len, reverse=True):
        if norm.endswith("_" + suffix) and len(norm) > len(suffix) + 1:
            return norm[: -len(suffix) - 1].lower(), HEADER_UNITS[suffix]
    return norm.lower(), None


_ALIAS_INDEX = {a: f for f, names in ALIASES.items() for a in names}


#: Header units accepted per SI unit. Pint knows furlongs and parsecs; a DEM export does not use them, so a unit
#: outside these lists is taken for a mistake (docs/decisions.md).
PLAUSIBLE_UNITS = {
    "m": {"m", "mm", "cm", "um", "µm", "micron", "micrometer", "micrometre", "nm", "in", "inch", "ft"},
    "m/s": {"m/s", "mm/s", "cm/s", "km/h", "m s^-1", "m*s^-1", "m s-1", "ft/s", "in/s", "um/s", "µm/s"},
    "s": {"s", "sec", "second", "seconds", "ms", "us", "µs", "min", "h"},
    "N": {"N", "mN", "uN", "µN", "kN", "nN"},
    "rad": {"deg", "degree", "degrees", "°", "rad", "radian", "radians"},
    "dimensionless": {"-", "", "1", "dimensionless"},
}


def _unit_factor(unit: str | None, fieldname: str, file, column) -> float:
    unit = unit or DEFAULT_UNIT.get(fieldname)
    if unit is None or fieldname not in FIELD_SI:
        return 1.0
    if unit.strip() not in PLAUSIBLE_UNITS.get(FIELD_SI[fieldname], {unit.strip()}):
        raise InputError(f"unit '{unit}' of column '{column}' is not a {fieldname} unit DEM exports use", file=file,
                         row=1, column=column,
                         expected=", ".join(sorted(PLAUSIBLE_UNITS[FIELD_SI[fieldname]] - {"", "-"}))[:120])
    if unit.strip() in ("-", ""):
        return 1.0
    try:
        q = Q_(1.0, unit.replace("µ", "u"))
        return float(q.to(FIELD_SI[fieldname]).magnitude)
    except Exception:
        raise InputError(f"unit '{unit}' of column '{column}' cannot be read as a {fieldname} unit", file=file,
                         row=1, column=column, expected=f"a unit convertible to {FIELD_SI[fieldname]}") from None


@dataclass
class ColumnMap:
    """Which file column holds which canonical field, and its factor to SI."""

    columns: dict[str, str]  # field -> header in the file
    factors: dict[str, float]  # field -> multiply to get SI

    def header_of(self, fieldname: str) -> str:
        return self.columns.get(fieldname, fieldname)


def map_columns(headers: list[str], file, rename: dict[str, str] | None = None) -> ColumnMap:
    """Map file headers to canonical fields (first match wins; a second match of the same field is an error)."""
    cols, facs = {}, {}
    for h in headers:
        if rename and h in rename:
            fieldname, unit = rename[h], None
            if "[" in fieldname:
                fieldname, unit = split_header(fieldname)
        else:
            name, unit = split_header(h)
            fieldname = _ALIAS_INDEX.get(name)
        if fieldname is None:
            continue
        if fieldname in cols:
            raise InputError(f"two columns hold the {fieldname} ('{cols[fieldname]}' and '{h}')", file=file, row=1,
                             column=h, expected="one column per quantity")
        cols[fieldname] = h
        facs[fieldname] = _unit_factor(unit, fieldname, file, h)
    return ColumnMap(cols, facs)


# ------------------------------------------------------------------------------------------------ stream specs

@dataclass(frozen=True)
class StreamSpec:
    """What a stream needs: ``required`` fields, alternatives (any one group complete), optional fields."""

    name: str
    required: tuple[str, ...]
    one_of: tuple[tuple[str, ...], ...] = ()
    optional: tuple[str, ...] = ()


COLLISIONS = StreamSpec("collisions", ("time",), (("vn", "vt"), ("v", "angle")),
                        ("type", "id1", "id2", "fn", "diameter", "x", "y", "z", "region", "vn", "vt", "v", "angle"))
CONTACTS = StreamSpec("contacts", ("time", "fn"), (),
                      ("id", "id1", "id2", "type", "vt", "x", "y", "z", "region"))
PARTICLES = StreamSpec("particles", ("time",), (),
                       ("id", "x", "y", "z", "region", "speed", "vx", "vy", "vz", "diameter", "n_particles"))
COUPLING = StreamSpec("coupling", ("time",), (("force",), ("vx", "vy", "vz")), ("n_particles",))
STREAMS = {s.name: s for s in (COLLISIONS, CONTACTS, PARTICLES, COUPLING)}


def _check_fields(cmap: ColumnMap, spec: StreamSpec, file, need_position: bool) -> list[str]:
    have = set(cmap.columns)
    for f in spec.required:
        if f not in have:
            raise InputError(f"{spec.name} export has no {f} column", file=file, row=1, column=f,
                             expected=f"a header such as {', '.join(repr(a) for a in ALIASES[f][:3])}")
    if spec.one_of and not any(all(f in have for f in g) for g in spec.one_of):
        alts = " or ".join("+".join(g) for g in spec.one_of)
        missing = [f for f in spec.one_of[0] if f not in have]
        raise InputError(f"{spec.name} export lacks the velocity columns", file=file, row=1,
                         column=missing[0] if missing else None, expected=alts)
    if need_position and "region" not in have and spec.name != "coupling":
        missing = [c for c in ("x", "y", "z") if c not in have]
        if missing:
            raise InputError(f"{spec.name} export has neither a region column nor positions to assign one",
                             file=file, row=1, column=missing[0], expected="a region column, or x, y, z")
    wanted = set(spec.required) | set(spec.optional) | {f for g in spec.one_of for f in g}
    return [f for f in cmap.columns if f in wanted]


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


def is_dump(path: Path) -> bool:
    """A LIGGGHTS/LAMMPS dump (first non-blank line ``ITEM: TIMESTEP``)?"""
    with open(path, "r", encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.strip():
                return line.strip().startswith("ITEM:")
    return False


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


# ------------------------------------------------------------------------------------------------ regions

COORDS = {"cartesian": ("x", "y", "z"), "cylindrical": ("r", "phi", "z")}


@dataclass
class Region:
    name: str
    bounds: dict[str, tuple[float, float]]  # coordinate -> [lo, hi) in SI (phi in degrees, may wrap lo > hi)
    mechanisms: tuple[str, ...] = ("chipping", "wear")

    def _phi_intervals(self):
        lo, hi = self.bounds["phi"]
        return [(lo, hi)] if lo < hi else [(lo, 360.0), (0.0, hi)]


@dataclass
class RegionSet:
    """Named, non-overlapping regions bounded in Cartesian (x, y, z) or cylindrical (r, φ, z about ``axis``)
    coordinates. A missing coordinate is unbounded; intervals are half-open [lo, hi)."""

    regions: list[Region]
    coordinates: str = "cartesian"
    axis: str = "z"
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    file: str | None = None
    extra: dict = field(default_factory=dict)
    wall_radius: tuple[np.ndarray, np.ndarray] | None = None  # (z, r_wall) profile [m], cylindrical only

    @property
    def names(self) -> list[str]:
        return [r.name for r in self.regions]

    def index_of_names(self, labels: pd.Series, file, rows: np.ndarray) -> np.ndarray:
        """Region index of each given label; an unknown label is an error (file, row, column 'region')."""
        lut = {n: i for i, n in enumerate(self.names)}
        codes, uniques = pd.factorize(labels, use_na_sentinel=True)
        idx = np.empty(len(uniques) + 1, dtype=np.int64)
        idx[-1] = -1  # blank label: outside every region
        for j, u in enumerate(uniques):
            u = str(u).strip()
            if u == "":
                idx[j] = -1
            elif u not in lut:
                i = int(np.flatnonzero(codes == j)[0])
                raise InputError("unknown region", file=file, row=int(rows[i]), column="region",
                                 expected=f"one of {', '.join(self.names)} (from {self.file})", got=u)
            else:
                idx[j] = lut[u]
        return idx[codes]

    def _coords(self, x, y, z) -> dict[str, np.ndarray]:
        p = {"x": np.asarray(x, float) - self.origin[0], "y": np.asarray(y, float) - self.origin[1],
             "z": np.asarray(z, float) - self.origin[2]}
        if self.coordinates == "cartesian":
            return {"x": p["x"] + self.origin[0], "y": p["y"] + self.origin[1], "z": p["z"] + self.origin[2]}
        a = self.axis
        u, w = [c for c in ("x", "y", "z") if c != a]
        r = np.hypot(p[u], p[w])
        phi = np.degrees(np.arctan2(p[w], p[u])) % 360.0
        return {"r": r, "phi": phi, "z": p[a]}  # axial coordinate measured from the origin

    def wall_gap(self, x, y, z) -> np.ndarray:
        """Distance from each point to the cyclone wall, r_wall(z) − r [m] (needs ``wall_radius``)."""
        if self.wall_radius is None:
            raise InputError("the regions file gives no wall_radius profile", file=self.file, field="wall_radius",
                             expected="wall_radius = [[z, r], ...] (cylindrical coordinates)")
        c = self._coords(x, y, z)
        zw, rw = self.wall_radius
        return np.interp(c["z"], zw, rw) - c["r"]

    def assign(self, x, y, z) -> np.ndarray:
        """Index (0-based) of the region holding each point, −1 outside every region."""
        c = self._coords(x, y, z)
        out = np.full(len(c["z"]), -1, dtype=np.int64)
        for i, reg in enumerate(self.regions):
            m = np.ones(len(out), dtype=bool)
            for k, (lo, hi) in reg.bounds.items():
                v = c[k]
                if k == "phi" and lo > hi:
                    m &= (v >= lo) | (v < hi)
                else:
                    m &= (v >= lo) & (v < hi)
            out[m & (out < 0)] = i
        return out


def _overlap_1d(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> bool:
    return any(max(alo, blo) < min(ahi, bhi) for alo, ahi in a for blo, bhi in b)


def check_overlaps(regions: list[Region], file) -> None:
    """Raise if two regions share volume (every coordinate interval overlaps)."""
    for i in range(len(regions)):
        for j in range(i + 1, len(regions)):
            a, b = regions[i], regions[j]
            overlap = True
            for k in set(a.bounds) | set(b.bounds):
                ia = a._phi_intervals() if k == "phi" and k in a.bounds else [a.bounds.get(k, (-math.inf, math.inf))]
                ib = b._phi_intervals() if k == "phi" and k in b.bounds else [b.bounds.get(k, (-math.inf, math.inf))]
                if k == "phi":
                    ia = ia if k in a.bounds else [(0.0, 360.0)]
                    ib = ib if k in b.bounds else [(0.0, 360.0)]
                if not _overlap_1d(ia, ib):
                    overlap = False
                    break
            if overlap:
                raise InputError(f"regions '{a.name}' and '{b.name}' overlap", file=file,
                                 field=f"region '{b.name}'", expected="non-overlapping regions "
                                 "(intervals are half-open [lo, hi))")


def _read_utf8(path: Path) -> str:
    """A TOML file's text; TOML is UTF-8 by definition, anything else is refused with the byte offset."""
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise InputError(f"not UTF-8 text ({e.reason} at byte {e.start}); TOML files must be UTF-8", file=path,
                         row=line) from None


def _length(v, unit: str, file, where: str) -> float:
    if isinstance(v, str):
        try:
            return float(Q_(v.replace("µ", "u")).to("m").magnitude)
        except Exception:
            raise InputError("not a length", file=file, field=where, expected="a number or '12 mm'", got=v) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError("not a number", file=file, field=where, expected="a number", got=v)
    return float(Q_(float(v), unit).to("m").magnitude)


def load_regions(path: str | Path) -> RegionSet:
    """Read a regions file (TOML).

    ::

        coordinates = "cylindrical"   # or "cartesian" (x, y, z)
        axis = "z"                    # cylinder axis through `origin`
        origin = [0, 0, 0]
        length_unit = "m"             # unit of plain numbers (strings like "12 mm" carry their own)

        # optional: the wall, r_wall(z) piecewise linear, for the thesis's geometric wall-contact count
        wall_radius = [[0.0, 0.005], [0.08, 0.02], [0.16, 0.02]]

        [[region]]
        name = "1"
        mechanisms = ["chipping"]     # which terms count in R_k (default both: chipping, wear)
        z = [0.12, 0.16]
        phi = [0, 90]                 # degrees; lo > hi wraps through 0
        r = [0, 0.02]

    Raises :class:`InputError` for TOML syntax, unknown keys, bad intervals, duplicate names and overlaps.
    """
    path = Path(path)
    try:
        doc = tomllib.loads(_read_utf8(path))
    except FileNotFoundError:
        raise InputError("regions file not found", file=path) from None
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise InputError(f"regions file is not valid TOML ({e})", file=path,
                         row=int(m.group(1)) if m else None) from None
    known = {"coordinates", "axis", "origin", "length_unit", "region", "description", "wall_radius"}
    for k in doc:
        if k not in known:
            raise InputError("unknown key in regions file", file=path, field=k, expected=", ".join(sorted(known)))
    system = doc.get("coordinates", "cartesian")
    if system not in COORDS:
        raise InputError("unknown coordinate system", file=path, field="coordinates",
                         expected="'cartesian' or 'cylindrical'", got=system)
    axis = doc.get("axis", "z")
    if axis not in ("x", "y", "z"):
        raise InputError("unknown axis", file=path, field="axis", expected="x, y or z", got=axis)
    lu = doc.get("length_unit", "m")
    try:
        Q_(1.0, lu).to("m")
    except Exception:
        raise InputError("length_unit is not a length", file=path, field="length_unit", got=lu) from None
    origin = doc.get("origin", [0.0, 0.0, 0.0])
    if not isinstance(origin, list) or len(origin) != 3:
        raise InputError("origin must be three coordinates", file=path, field="origin", got=origin)
    origin = tuple(_length(v, lu, path, "origin") for v in origin)
    raw = doc.get("region")
    if not isinstance(raw, list) or not raw:
        raise InputError("no [[region]] tables", file=path, field="region", expected="one [[region]] per region")
    regions, seen = [], set()
    coords = COORDS[system]
    for n, r in enumerate(raw, start=1):
        where = f"region[{n}]"
        name = r.get("name")
        if name is None or str(name).strip() == "":
            raise InputError("region without a name", file=path, field=where, expected="name = \"1\"")
        name = str(name).strip()
        if name in seen:
            raise InputError("duplicate region name", file=path, field=f"{where}.name", got=name)
        seen.add(name)
        bounds = {}
        for k, v in r.items():
            if k in ("name", "mechanisms", "description"):
                continue
            if k not in coords:
                raise InputError(f"unknown key for {system} coordinates", file=path, field=f"{where}.{k}",
                                 expected=", ".join(coords + ("name", "mechanisms")))
            if not isinstance(v, list) or len(v) != 2:
                raise InputError("an interval needs [lo, hi]", file=path, field=f"{where}.{k}", got=v)
            if k == "phi":
                lo, hi = (float(Q_(float(x), "deg").magnitude) if not isinstance(x, str)
                          else float(Q_(x).to("deg").magnitude) for x in v)
                if not (0 <= lo <= 360 and 0 <= hi <= 360) or lo == hi:
                    raise InputError("phi interval must lie in [0, 360] degrees and not be empty", file=path,
                                     field=f"{where}.phi", got=v)
                if hi == 360.0 and lo > 0:
                    hi = 360.0
            else:
                lo, hi = (_length(x, lu, path, f"{where}.{k}") for x in v)
                if not lo < hi:
                    raise InputError("interval lower bound not below upper bound", file=path, field=f"{where}.{k}",
                                     got=v)
                if k == "r" and lo < 0:
                    raise InputError("negative radius", file=path, field=f"{where}.r", got=v)
            bounds[k] = (lo, hi)
        mech = r.get("mechanisms", ["chipping", "wear"])
        if isinstance(mech, str):
            mech = [mech]
        for m_ in mech:
            if m_ not in ("chipping", "wear"):
                raise InputError("unknown mechanism", file=path, field=f"{where}.mechanisms",
                                 expected="'chipping' and/or 'wear'", got=m_)
        regions.append(Region(name, bounds, tuple(mech)))
    check_overlaps(regions, path)
    wall = None
    if "wall_radius" in doc:
        wr = doc["wall_radius"]
        if system != "cylindrical":
            raise InputError("wall_radius needs cylindrical coordinates", file=path, field="wall_radius")
        if not isinstance(wr, list) or len(wr) < 2 or not all(isinstance(p, list) and len(p) == 2 for p in wr):
            raise InputError("wall_radius must be a list of [z, r] points", file=path, field="wall_radius",
                             expected="wall_radius = [[0, 0.005], [0.08, 0.02], [0.16, 0.02]]", got=wr)
        zw = np.array([_length(p[0], lu, path, "wall_radius") for p in wr])
        rw = np.array([_length(p[1], lu, path, "wall_radius") for p in wr])
        if (np.diff(zw) <= 0).any() or (rw <= 0).any():
            raise InputError("wall_radius points must rise in z and have positive radii", file=path,
                             field="wall_radius", got=wr)
        wall = (zw, rw)
    return RegionSet(regions, system, axis, origin, str(path), wall_radius=wall)


def regions_from_labels(labels: list[str]) -> RegionSet:
    """A region set made of the labels found in the exports (no geometry, both mechanisms everywhere)."""
    return RegionSet([Region(str(n), {}) for n in labels], file=None)


# ------------------------------------------------------------------------------------------------ simulation meta

@dataclass
class SimulationMeta:
    """What ``simulation.toml`` says about one CFD-DEM run (SI floats)."""

    name: str
    folder: Path
    gas_velocity: float | None = None  # u_cyc,in [m/s]
    solids_loading: float | None = None  # μ [-]
    particle_diameter: float | None = None  # d_p [m]
    particle_density: float = 3300.0  # ρ_p [kg/m³] (Table 4-3)
    feed_rate: float | None = None  # Ṅ_p,in [1/s]
    gas_density: float = 1.225  # [kg/m³] (Table 4-3)
    inlet_area: float = 0.02 * 0.01  # a_cyc · b_cyc [m²] (Table 6-4)
    window: tuple[float, float] | None = None
    material: dict = field(default_factory=dict)
    liggghts: dict = field(default_factory=dict)
    constants: dict = field(default_factory=dict)  # file name -> {field: value} added as constant columns
    file: str | None = None


_META_UNITS = {"gas_velocity": "m/s", "solids_loading": "dimensionless", "particle_diameter": "m",
               "particle_density": "kg/m^3", "feed_rate": "1/s", "gas_density": "kg/m^3", "inlet_area": "m^2"}
_MATERIAL_UNITS = {"breakability": "m^2/J", "b_sp": "dimensionless", "hardness": "Pa", "alpha_wear": "1/m^3"}


def _quantity(v, unit: str, file, where: str) -> float:
    try:
        if isinstance(v, bool):
            raise TypeError
        if isinstance(v, str):
            return float(Q_(v.replace("µ", "u")).to(unit).magnitude)
        if isinstance(v, (int, float)):
            return float(v)
        raise TypeError
    except Exception:
        raise InputError("not a quantity", file=file, field=where, expected=f"a number in {unit} or a string "
                         "with a unit", got=v) from None


def load_simulation_meta(folder: Path) -> SimulationMeta:
    """Read ``folder/simulation.toml`` (numbers are SI; strings carry a unit: ``"377.5 um"``)."""
    folder = Path(folder)
    path = folder / "simulation.toml"
    meta = SimulationMeta(name=folder.name, folder=folder)
    if not path.is_file():
        return meta
    meta.file = str(path)
    try:
        doc = tomllib.loads(_read_utf8(path))
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise InputError(f"not valid TOML ({e})", file=path, row=int(m.group(1)) if m else None) from None
    for k, v in doc.items():
        if k == "name":
            meta.name = str(v)
        elif k in _META_UNITS:
            val = _quantity(v, _META_UNITS[k], path, k)
            if not val > 0 and k != "solids_loading" or val < 0:
                raise InputError("must be positive", file=path, field=k, got=v)
            setattr(meta, k, val)
        elif k == "window":
            if not isinstance(v, dict) or set(v) - {"start", "end"} or not {"start", "end"} <= set(v):
                raise InputError("window needs start and end", file=path, field="window",
                                 expected="[window] start = 1.0, end = 1.5 (s)")
            a, b = _quantity(v["start"], "s", path, "window.start"), _quantity(v["end"], "s", path, "window.end")
            if not a < b:
                raise InputError("window start not before end", file=path, field="window", got=v)
            meta.window = (a, b)
        elif k == "material":
            for mk, mv in v.items():
                if mk not in _MATERIAL_UNITS:
                    raise InputError("unknown material property", file=path, field=f"material.{mk}",
                                     expected=", ".join(_MATERIAL_UNITS))
                meta.material[mk] = _quantity(mv, _MATERIAL_UNITS[mk], path, f"material.{mk}")
        elif k == "liggghts":
            meta.liggghts = dict(v)
        elif k == "constants":
            if not isinstance(v, dict) or not all(isinstance(c, dict) for c in v.values()):
                raise InputError("constants must map a file name to a table of columns", file=path,
                                 field="constants", expected='[constants."collisions_pw.csv"] type = "pw"')
            for fname, cols in v.items():
                for col in cols:
                    if col not in TEXT_FIELDS | set(FIELD_SI):
                        raise InputError("unknown constant column", file=path, field=f"constants.{fname}.{col}",
                                         expected=", ".join(sorted(TEXT_FIELDS | set(FIELD_SI))))
            meta.constants = {fname: dict(cols) for fname, cols in v.items()}
        elif k in ("description", "software", "notes"):
            continue
        else:
            raise InputError("unknown key", file=path, field=k,
                             expected=", ".join(["name", *_META_UNITS, "window", "material", "liggghts",
                                                 "constants"]))
    return meta


# ------------------------------------------------------------------------------------------------ files of a run

STREAM_PREFIXES = {"collisions": ("collision",), "contacts": ("contact",), "particles": ("particle",),
                   "coupling": ("coupling",)}
DATA_SUFFIXES = (".csv", ".txt", ".dump", ".liggghts", ".local")


def stream_files(folder: Path) -> dict[str, list[Path]]:
    """The export files of one simulation folder, by stream (file name starts with the stream name)."""
    out = {k: [] for k in STREAM_PREFIXES}
    for p in sorted(Path(folder).iterdir()):
        if not p.is_file() or p.suffix.lower() not in DATA_SUFFIXES:
            continue
        n = p.name.lower()
        for k, pre in STREAM_PREFIXES.items():
            if any(n.startswith(x) for x in pre):
                out[k].append(p)
                break
    return out


def iter_stream(path: Path, stream: str, meta: SimulationMeta, chunksize: int = DEFAULT_CHUNK_ROWS,
                need_position: bool = False) -> Iterator[pd.DataFrame]:
    """Chunks of one export file (CSV or LIGGGHTS dump), SI units, canonical names."""
    spec = STREAMS[stream]
    lg = meta.liggghts or {}
    consts = meta.constants.get(Path(path).name)
    if is_dump(path):
        dt = lg.get("dt")
        dt = _quantity(dt, "s", meta.file, "liggghts.dt") if dt is not None else None
        yield from iter_liggghts_chunks(path, spec, dt, columns=lg.get("columns"), chunksize=chunksize,
                                        need_position=need_position, constants=consts,
                                        time_offset=float(lg.get("time_offset", 0.0)))
    else:
        yield from iter_csv_chunks(path, spec, chunksize=chunksize, need_position=need_position, constants=consts)


def read_whole(path: Path, stream: str, meta: SimulationMeta, need_position: bool = False) -> pd.DataFrame:
    """The whole export at once (for small files and for tests comparing with the streamed answer)."""
    parts = list(iter_stream(path, stream, meta, chunksize=10 ** 12, need_position=need_position))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


__all__ = ["ALIASES", "COLLISIONS", "CONTACTS", "PARTICLES", "COUPLING", "ColumnMap", "Region", "RegionSet",
           "SimulationMeta", "collision_is_pw", "iter_csv_chunks", "iter_liggghts_chunks", "iter_stream",
           "load_regions", "load_simulation_meta", "map_columns", "read_whole", "regions_from_labels",
           "split_header", "stream_files", "ureg"]
