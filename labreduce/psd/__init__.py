"""Particle size distributions: the discretised model (:mod:`.distribution`), ISO 9276 statistics
(:mod:`.stats`), replicates in the thesis's Table 2-3 format (:mod:`.replicates`) and the thesis's two-beta
debris PSD (:mod:`.debris`). Readers of instrument exports live in :mod:`labreduce.readers.psd`; model fits and
mixture deconvolution in :mod:`labreduce.fits.psd_models` and :mod:`labreduce.fits.mixture`."""
from labreduce.psd.distribution import PSD, PSDData, cumulative_at, rebin, truncate  # noqa: F401
