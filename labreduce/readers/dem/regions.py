"""DEM regions: named boxes/cylinders from a regions file (TOML) or the labels found in the exports."""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.core.io import loads_toml_input
from labreduce.core.units import Q_, check_quantity_string, check_unit_string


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


MAX_NAME = 200  # characters of a simulation or region name


def read_toml_text(path: Path) -> str:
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
            return float(Q_(*check_quantity_string(v.replace("µ", "u"))).to("m").magnitude)
        except Exception:
            raise InputError("not a length", file=file, field=where, expected="a number or '12 mm'", got=v) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError("not a number", file=file, field=where, expected="a number", got=v)
    return float(Q_(float(v), check_unit_string(unit)).to("m").magnitude)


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
        doc = loads_toml_input(read_toml_text(path), file=path, what="regions file")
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
        Q_(1.0, check_unit_string(lu, what="length_unit")).to("m")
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
        if len(name) > MAX_NAME:  # a name is a label in tables and reports, not a document
            raise InputError(f"region name of {len(name)} characters", file=path, field=f"{where}.name",
                             expected=f"at most {MAX_NAME} characters", got=name[:40] + "...")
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
                          else float(Q_(*check_quantity_string(x)).to("deg").magnitude) for x in v)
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

