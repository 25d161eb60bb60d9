"""Column mapping of DEM exports: header aliases, units in headers, the four event streams' fields."""
from __future__ import annotations

import re
from dataclasses import dataclass

from labreduce.core.errors import InputError
from labreduce.core.units import HEADER_UNITS, Q_, check_unit_string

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
        q = Q_(1.0, check_unit_string(unit.replace("µ", "u")))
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

