"""Attrition kernel files: a versioned JSON format with units, uncertainty, validity and provenance.

>>> from labreduce import kernels
>>> ks = kernels.thesis_kernels()                  # Tables 6-2 / 6-4 with their sources
>>> ks["jet"].params_si["c_jet"]                   # plain SI floats
5.53e-07
>>> kernels.evaluate(ks["jet"], u_jet=55.0, d_or=0.005)   # doctest: +ELLIPSIS
1.7095...e-08

Modules, bottom to top: ``units`` (unit strings to SI), ``spec`` (the record of a kernel type), ``evaluate`` (one
pure function per equation, and the evaluation of a kernel), ``types`` (the kernel types, each declared once),
``check`` (the checks of a document), ``model`` (Kernel, KernelSet), ``format`` (reading and writing files),
``thesis`` (the thesis's published kernels). See ``docs/kernels.md`` for the format.
"""
from labreduce.kernels.check import SCHEMA_FILE, Problem, check, check_kernel  # noqa: F401
from labreduce.kernels.evaluate import (KernelValidityWarning, bubbling_bed_rate, check_validity,  # noqa: F401
                                        cyclone_extent, cyclone_u0, debris_psd_density, evaluate, jet_rate,
                                        jet_u0, single_particle_extent, single_particle_v0, threshold,
                                        uncertainty)
from labreduce.kernels.format import dump, from_dict, from_entries, load, read_document  # noqa: F401
from labreduce.kernels.model import Kernel, KernelSet, Parameter  # noqa: F401
from labreduce.kernels.spec import FORMAT, SCHEMA_VERSION  # noqa: F401
from labreduce.kernels.thesis import thesis_kernels  # noqa: F401
from labreduce.kernels.types import TYPES  # noqa: F401

__all__ = ["Kernel", "KernelSet", "Parameter", "Problem", "load", "dump", "check", "from_dict", "from_entries",
           "thesis_kernels", "evaluate", "threshold", "uncertainty", "TYPES", "SCHEMA_VERSION", "SCHEMA_FILE",
           "KernelValidityWarning"]
