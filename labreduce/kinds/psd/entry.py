"""The entry of the ``psd`` kind: the reduce function and its command-line options, which the registration in
``labreduce/kinds/psd/__init__.py`` names by reference (imported on first use)."""
from __future__ import annotations

from pathlib import Path

from labreduce.kinds.psd.reduction import DEFAULTS, debris_deconvolution, is_debris, model_fit_rows
from labreduce.kinds.psd.result import PSDCampaignResult
from labreduce.kinds.psd.schema import psd_files, read_campaign_folder, reader_flags  # noqa: F401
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
