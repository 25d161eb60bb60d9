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
from labreduce.readers.dem.columns import (ALIASES, COLLISIONS, CONTACTS, COUPLING, DEFAULT_CHUNK_ROWS,  # noqa: F401
                                           FIELD_SI, PARTICLES, STREAMS, TEXT_FIELDS, ColumnMap, StreamSpec,
                                           map_columns, split_header)
from labreduce.readers.dem.regions import (COORDS, Region, RegionSet, check_overlaps, load_regions,  # noqa: F401
                                           regions_from_labels)
from labreduce.readers.dem.simulation import (DATA_SUFFIXES, STREAM_PREFIXES, SimulationMeta,  # noqa: F401
                                              load_simulation_meta, stream_files)
from labreduce.readers.dem.streams import (collision_is_pw, is_dump, iter_csv_chunks,  # noqa: F401
                                           iter_liggghts_chunks, iter_stream, read_whole)
from labreduce.core.units import ureg  # noqa: F401

__all__ = ["ALIASES", "COLLISIONS", "CONTACTS", "PARTICLES", "COUPLING", "ColumnMap", "Region", "RegionSet",
           "SimulationMeta", "collision_is_pw", "iter_csv_chunks", "iter_liggghts_chunks", "iter_stream",
           "load_regions", "load_simulation_meta", "map_columns", "read_whole", "regions_from_labels",
           "split_header", "stream_files", "ureg"]
