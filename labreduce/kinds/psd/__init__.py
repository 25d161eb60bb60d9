"""Experiment kind ``psd``: every PSD export in a campaign's ``psd/`` folder, with statistics, model fits and, for
debris PSDs (all mass below ``d_max``), the two-beta deconvolution of thesis Eq 6-60 as a ``debris_psd`` kernel.

``schema`` reads the folder, ``reduction`` holds the pure functions of one record, ``result`` the result class.
"""
from __future__ import annotations

from pathlib import Path

from labreduce.kinds.psd.reduction import DEFAULTS, debris_deconvolution, is_debris, model_fit_rows
from labreduce.kinds.psd.result import PSDCampaignResult
from labreduce.kinds.psd.schema import psd_files, read_campaign_folder, reader_flags  # noqa: F401
from labreduce.kinds.registry import ExperimentKind, register
from labreduce.psd.figures import curve_label
from labreduce.psd.samples import record_stats, volume_basis


def reduce(path: Path, **settings) -> PSDCampaignResult:
    """Read every PSD export under ``path`` and reduce it (statistics, model fits, debris deconvolution)."""
    st = {**DEFAULTS, **settings}
    read = read_campaign_folder(path)
    samples, fits, mixtures, kernels, flags, curves = [], [], [], [], [], []
    for f, data in read:
        samples.extend(record_stats(data, str(f), st["interpolation"]))
        for p in data.distributions():
            v = volume_basis(p)
            curves.append((curve_label(f.name, v), v))
            fits.extend(model_fit_rows(v, str(f), flags, f"{f.name} #{v.record}"))
            if is_debris(v, st):
                row, kernel = debris_deconvolution(v, str(f), f.name, st)
                mixtures.append(row)
                if kernel is not None:
                    kernels.append(kernel)
    flags += [fl for f, data in read for fl in reader_flags(f, data)]
    return PSDCampaignResult(kind="psd", files=[f for f, _ in read], flags=flags, settings=st, samples=samples,
                             fits=fits, mixtures=mixtures, kernel_entries=kernels, curves=curves)


register(ExperimentKind(
    name="psd", title="Particle size distributions (laser diffraction, sieving, image analysis)", reduce=reduce,
    order=40, help="Read every PSD export in a folder (format sniffed from the content): ISO 9276 statistics, "
                   "GGS/RR/log-normal fits ranked by AIC, and the two-beta deconvolution of debris PSDs.",
    extra={"path_help": "a PSD export (any supported instrument) or a folder of them", "settings": lambda: set(DEFAULTS)}))
