"""What ``simulation.toml`` says about one CFD-DEM run, and the export files of a run by stream."""
from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from labreduce.core.errors import InputError
from labreduce.core.io import loads_toml_input
from labreduce.core.units import Q_, check_quantity_string
from labreduce.readers.dem.columns import FIELD_SI, TEXT_FIELDS
from labreduce.readers.dem.regions import MAX_NAME, read_toml_text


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


def quantity(v, unit: str, file, where: str) -> float:
    try:
        if isinstance(v, bool):
            raise TypeError
        if isinstance(v, str):
            return float(Q_(*check_quantity_string(v.replace("µ", "u"))).to(unit).magnitude)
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
        doc = loads_toml_input(read_toml_text(path), file=path, what="simulation.toml")
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        raise InputError(f"not valid TOML ({e})", file=path, row=int(m.group(1)) if m else None) from None
    for k, v in doc.items():
        if k == "name":
            if len(str(v)) > MAX_NAME:  # a name is a label in tables and reports, not a document
                raise InputError(f"name of {len(str(v))} characters", file=path, field="name",
                                 expected=f"at most {MAX_NAME} characters", got=str(v)[:40] + "...")
            meta.name = str(v)
        elif k in _META_UNITS:
            val = quantity(v, _META_UNITS[k], path, k)
            if not val > 0 and k != "solids_loading" or val < 0:
                raise InputError("must be positive", file=path, field=k, got=v)
            setattr(meta, k, val)
        elif k == "window":
            if not isinstance(v, dict) or set(v) - {"start", "end"} or not {"start", "end"} <= set(v):
                raise InputError("window needs start and end", file=path, field="window",
                                 expected="[window] start = 1.0, end = 1.5 (s)")
            a, b = quantity(v["start"], "s", path, "window.start"), quantity(v["end"], "s", path, "window.end")
            if not a < b:
                raise InputError("window start not before end", file=path, field="window", got=v)
            meta.window = (a, b)
        elif k == "material":
            for mk, mv in v.items():
                if mk not in _MATERIAL_UNITS:
                    raise InputError("unknown material property", file=path, field=f"material.{mk}",
                                     expected=", ".join(_MATERIAL_UNITS))
                meta.material[mk] = quantity(mv, _MATERIAL_UNITS[mk], path, f"material.{mk}")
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

