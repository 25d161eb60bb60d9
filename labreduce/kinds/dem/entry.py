"""The entry of the ``dem`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/dem/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

from labreduce.core.errors import InputError
from labreduce.kinds.dem import reduction as D
from labreduce.kinds.dem.result import DEMResult
from labreduce.kinds.dem.schema import simulation_folders
from labreduce.readers import dem as P


def _regions_file(path: Path, regions: str | Path | None) -> Path | None:
    """``--regions``, else ``PATH/regions.toml``, else ``PATH/../regions.toml``; None: the region column."""
    if regions:
        return Path(regions)
    return next((c for c in (path / "regions.toml", path.parent / "regions.toml") if c.is_file()), None)


def reduce(path: Path, regions: str | Path | None = None, **settings) -> DEMResult:
    """Reduce one CFD-DEM simulation folder or a folder of them."""
    path = Path(path)
    st = D.DEMSettings.from_dict(settings)
    folders = simulation_folders(path)
    rfile = _regions_file(path, regions)
    rset = P.load_regions(rfile) if rfile else None
    sims = [D.reduce_simulation(f, rset, st) for f in folders]
    if len({tuple(s.region_names) for s in sims}) > 1:
        raise InputError("simulations use different regions", file=path, expected="the same region labels in "
                         "every simulation (or one regions file)")
    res = DEMResult(kind="dem", simulations=sims, regions_file=str(rfile) if rfile else None,
                    settings={k: v for k, v in settings.items()} | {"averaging": st.averaging,
                                                                    "intercept": st.intercept})
    res.files = ([rfile] if rfile else []) + [p for s in sims for p in s.files]
    res.flags = [fl for s in sims for fl in s.flags]
    if len(sims) > 2:
        for q in ("R", "R_chip", "R_wear"):
            res.fits[q], res.fit_notes[q] = D.fit_across(sims, q)
    return res


def add_arguments(p):
    p.add_argument("--regions", metavar="FILE", help="regions file (TOML); default PATH/regions.toml, else the "
                   "region column of the exports")
    p.add_argument("--window", nargs=2, type=float, metavar=("START", "END"),
                   help="observation window in s (default: simulation.toml [window], else detected steady state)")
    p.add_argument("--averaging", choices=("region", "collision"),
                   help="Eq 4-47 with region means (thesis, default) or summed per collision")
    p.add_argument("--wall-contact", choices=("contacts", "geometry"),
                   help="N_p,w from the particle-wall contacts (default) or, as the thesis, particles within one "
                        "size of the wall (needs wall_radius in the regions file)")
    p.add_argument("--chunk-rows", type=int, metavar="N", help="rows per streamed chunk (default 500000)")


def settings_from_args(args) -> dict:
    s = {}
    if getattr(args, "regions", None):
        s["regions"] = args.regions
    if getattr(args, "window", None):
        s["window"] = tuple(args.window)
    if getattr(args, "averaging", None):
        s["averaging"] = args.averaging
    if getattr(args, "wall_contact", None):
        s["wall_contact"] = args.wall_contact
    if getattr(args, "chunk_rows", None):
        s["chunksize"] = args.chunk_rows
    return s


def known_settings() -> set[str]:
    """The setting names ``reduce`` understands."""
    return set(D.DEMSettings.__dataclass_fields__) | {"window_start", "window_end"}
