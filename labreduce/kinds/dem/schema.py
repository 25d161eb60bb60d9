"""Reading of the dem kind: simulation folders and their streamed exports, aggregated per (time, region).

The exports (EDEM CSV or LIGGGHTS dumps: collisions, contacts, particles, coupling) are read chunk by chunk by
:mod:`labreduce.readers.dem`; here they become per-(time, region) sums the reduction needs (particle counts and
speeds, wall contacts and normal forces, the coupling force series). Region −1 is outside every region.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.readers import dem as P


def simulation_folders(path: Path) -> list[Path]:
    """``path`` itself when it holds exports, else its sub-folders that do (sorted)."""
    path = Path(path)
    if not path.is_dir():
        raise InputError("not a folder", file=path, expected="a simulation folder or a folder of simulations")
    if any(P.stream_files(path).values()):
        return [path]
    subs = [p for p in sorted(path.iterdir()) if p.is_dir() and P.stream_files(p)["collisions"]]
    if not subs:
        raise InputError("no simulation found (no collisions export here or in a sub-folder)", file=path,
                         expected="simulation folders with collisions*.csv / *.dump")
    return subs


def regions_from_exports(files: dict, meta, chunksize: int) -> P.RegionSet:
    """Regions named by the ``region`` column of the exports (no regions file), ordered by label length, label."""
    labels = []
    for f in files["collisions"] + files["contacts"] + files["particles"]:
        stream = "collisions" if f in files["collisions"] else ("contacts" if f in files["contacts"] else "particles")
        for c in P.iter_stream(f, stream, meta, chunksize):
            if "region" not in c:
                raise InputError("no region column and no regions file", file=f, row=1, column="region",
                                 expected="a region column, or --regions FILE")
            labels.extend(u for u in pd.unique(c["region"].dropna()) if u not in labels)
    return P.regions_from_labels(sorted(labels, key=lambda s: (len(s), s)))


def region_index(c: pd.DataFrame, regions: P.RegionSet, file) -> np.ndarray:
    if "region" in c:
        return regions.index_of_names(c["region"], file, c["_row"].to_numpy())
    return regions.assign(c["x"].to_numpy(), c["y"].to_numpy(), c["z"].to_numpy())


def _particle_speed(c: pd.DataFrame):
    if "speed" in c:
        return np.abs(c["speed"].to_numpy())
    if all(k in c for k in ("vx", "vy", "vz")):
        return np.sqrt(c["vx"].to_numpy() ** 2 + c["vy"].to_numpy() ** 2 + c["vz"].to_numpy() ** 2)
    return None


def aggregate_particles(files, meta, regions, settings) -> pd.DataFrame:
    """Per (time, region): particle count, Σ speed and (``wall_contact = "geometry"``) the particles whose
    centre lies within one particle size of the wall (the thesis's N_p,w, §4.3.7). Region −1 = outside. Streamed."""
    parts = []
    geometric = settings.wall_contact == "geometry"
    if geometric and regions.wall_radius is None:
        raise InputError("wall_contact = geometry needs the wall profile", file=regions.file, field="wall_radius",
                         expected="wall_radius = [[z, r], ...] in the regions file")
    for f in files:
        for c in P.iter_stream(f, "particles", meta, settings.chunksize,
                               need_position=regions.file is not None or geometric):
            r = region_index(c, regions, f)
            w = c["n_particles"].to_numpy() if "n_particles" in c else np.ones(len(c))
            sp = _particle_speed(c)
            df = pd.DataFrame({"time": c["time"].to_numpy(), "region": r, "n": w,
                               "sum_speed": (sp * w) if sp is not None else np.nan,
                               "n_speed": w if sp is not None else 0.0})
            if geometric:
                if "n_particles" in c or not all(k in c for k in ("x", "y", "z")):
                    raise InputError("wall_contact = geometry needs one row per particle with its position", file=f,
                                     row=1, column="x", expected="x, y, z columns")
                d = c["diameter"].to_numpy() if "diameter" in c else np.full(len(c), meta.particle_diameter or np.nan)
                if np.isnan(d).any():
                    raise InputError("wall_contact = geometry needs the particle size", file=f, row=1,
                                     column="diameter", expected="a diameter column or particle_diameter")
                gap = regions.wall_gap(c["x"].to_numpy(), c["y"].to_numpy(), c["z"].to_numpy())
                df["n_wall_geom"] = (gap <= d) * w
            parts.append(df.groupby(["time", "region"], sort=False).sum(min_count=1).reset_index())
    if not parts:
        return pd.DataFrame(columns=["time", "region", "n", "sum_speed", "n_speed"])
    return pd.concat(parts).groupby(["time", "region"]).sum(min_count=1).reset_index()


def aggregate_contacts(files, meta, regions, settings) -> pd.DataFrame:
    """Per (time, region): wall contacts, distinct particles in wall contact, Σ F_n, Σ sliding speed."""
    parts = []
    for f in files:
        for c in P.iter_stream(f, "contacts", meta, settings.chunksize, need_position=regions.file is not None):
            if "type" in c or "id2" in c:
                c = c[P.collision_is_pw(c, f)]
                if not len(c):
                    continue
            r = region_index(c, regions, f)
            pid = c["id"] if "id" in c else (c["id1"] if "id1" in c else None)
            df = pd.DataFrame({"time": c["time"].to_numpy(), "region": r, "fn": np.abs(c["fn"].to_numpy()),
                               "vt": np.abs(c["vt"].to_numpy()) if "vt" in c else np.nan})
            if pid is not None:
                df["pid"] = pid.to_numpy(dtype=object)
            g = df.groupby(["time", "region"], sort=False)
            agg = pd.DataFrame({"n_contacts": g.size(), "sum_fn": g["fn"].sum(),
                                "sum_vt": g["vt"].sum(min_count=1), "n_vt": g["vt"].count()})
            agg["n_wall"] = g["pid"].nunique() if pid is not None else agg["n_contacts"]
            parts.append(agg.reset_index())
    if not parts:
        return pd.DataFrame(columns=["time", "region", "n_contacts", "sum_fn", "sum_vt", "n_vt", "n_wall"])
    return pd.concat(parts).groupby(["time", "region"]).sum(min_count=1).reset_index()


def read_coupling(files, meta, settings) -> pd.DataFrame | None:
    if not files:
        return None
    parts = []
    for f in files:
        for c in P.iter_stream(f, "coupling", meta, settings.chunksize):
            if "force" in c:
                F = np.abs(c["force"].to_numpy())
            else:
                F = np.sqrt(c["vx"].to_numpy() ** 2 + c["vy"].to_numpy() ** 2 + c["vz"].to_numpy() ** 2)
            parts.append(pd.DataFrame({"time": c["time"].to_numpy(), "force": F}))
    return pd.concat(parts, ignore_index=True).groupby("time", as_index=False)["force"].sum()
