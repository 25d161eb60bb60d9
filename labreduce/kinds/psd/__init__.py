"""Experiment kind ``psd``: every PSD export in a campaign's ``psd/`` folder, with statistics, model fits and, for
debris PSDs (all mass below ``d_max``), the two-beta deconvolution of thesis Eq 6-60 as a ``debris_psd`` kernel.

``schema`` reads the folder, ``reduction`` holds the pure functions of one record, ``result`` the result class.
"""
from __future__ import annotations

from labreduce.kinds.registry import ExperimentKind, forward_attributes, register

_ENTRY = "labreduce.kinds.psd.entry"

KIND = register(ExperimentKind(
    name="psd", title="Particle size distributions (laser diffraction, sieving, image analysis)",
    reduce=f"{_ENTRY}:reduce", order=40,
    help="Read every PSD export in a folder (format sniffed from the content): ISO 9276 statistics, "
         "GGS/RR/log-normal fits ranked by AIC, and the two-beta deconvolution of debris PSDs.",
    extra={"path_help": "a PSD export (any supported instrument) or a folder of them",
           "settings": f"{_ENTRY}:DEFAULTS"}))

__getattr__ = forward_attributes(_ENTRY, ("reduce", "psd_files", "read_campaign_folder", "reader_flags",
                                          "PSDCampaignResult"))
