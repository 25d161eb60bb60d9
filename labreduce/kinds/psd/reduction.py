"""Reduction of one PSD record, as pure functions: model fits ranked by AIC and, for a debris PSD (all mass
below d_max), the beta-mixture deconvolution of thesis Eq 6-60 (two components give a ``debris_psd`` kernel)."""
from __future__ import annotations

import numpy as np

from labreduce.core.errors import Flag, InputError
from labreduce.fits.mixture import deconvolve
from labreduce.fits.psd_models import MODELS, fit_psd_models
from labreduce.psd.debris import debris_kernel_entry
from labreduce.psd.distribution import PSD

# relative residuals: laser-diffraction class fractions scatter in proportion to their size (docs/decisions.md)
DEFAULTS = {"interpolation": "auto", "d_max_um": 80.0, "debris_mass_fraction": 0.99, "max_components": 3,
            "mixture_weighting": "relative"}


def model_fit_rows(v: PSD, file: str, flags: list[Flag], where: str) -> list[dict]:
    """GGS, Rosin-Rammler and log-normal fits of the cumulative volume curve, one row each in AIC order (rank 1
    best); a failed fit adds a flag and no rows."""
    skipped: list = []
    try:
        ranked = fit_psd_models(v, MODELS, (0.0, 1.0), "cumulative", skipped)
    except InputError as e:
        flags.append(Flag("fit_failed", where, e.message))
        ranked = []
    return [{"file": file, "record": v.record, "model": fit.model, "rank": rank, "aic": fit.aic, "r2": fit.r2,
             **{f"{k}": float(val) for k, val in fit.params.items()},
             **{f"{k}_se": float(val) for k, val in fit.stderr.items()}}
            for rank, fit in enumerate(ranked, start=1)]


def mass_below(v: PSD, d_max_um: float) -> float:
    """Mass fraction in the classes whose upper edge is at or below ``d_max_um`` (relative tolerance 1e-9)."""
    return float(np.sum(v.fractions[v.edges_um[1:] <= d_max_um * (1 + 1e-9)]))


def is_debris(v: PSD, st: dict) -> bool:
    """A debris PSD: at least ``debris_mass_fraction`` of the mass below ``d_max_um`` (thesis Sec. 6.2.5.3)."""
    return mass_below(v, st["d_max_um"]) >= st["debris_mass_fraction"]


def debris_deconvolution(v: PSD, file: str, file_name: str, st: dict) -> tuple[dict, dict | None]:
    """Beta mixture on [0, d_max] with 1..max_components components chosen by BIC (Eq 6-60, 6-61).

    Returns the mixture row and, for two components (the thesis's form), its ``debris_psd`` kernel entry.
    """
    sel = deconvolve(v, "beta", int(st["max_components"]), "bic", st["d_max_um"], weighting=st["mixture_weighting"])
    best = sel.best
    row = {"file": file, "record": v.record, "n_components": best.n_components, "d_max_um": st["d_max_um"],
           "bic": best.bic, "components": [{"weight": c.weight, "params": dict(c.params)} for c in best.components]}
    kernel = None
    if best.n_components == 2:
        kernel = debris_kernel_entry(best, material=st.get("material", "F-CLC"),
                                     notes=f"two-beta deconvolution of {file_name} record {v.record}")
    return row, kernel
