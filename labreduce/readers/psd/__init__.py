"""Readers of particle-size instrument exports and sieve analyses.

Every reader is ``read_<format>(path) -> PSDData`` (:class:`labreduce.psd.distribution.PSDData`: a tidy table
``size_lo_um, size_hi_um, fraction, basis, record`` and a ``meta`` dict with per-record metadata and the
statistics the file itself reports), registered with its sniff test in its own module. :func:`read_psd` sniffs a
file's content and picks the reader.
"""
from labreduce.readers.psd.bed import bed_psd_classes, class_edges_and_fractions  # noqa: F401
from labreduce.readers.psd.registry import READERS, native_interpolation, read_psd, sniff  # noqa: F401
