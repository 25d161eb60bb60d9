"""The numbers a study keeps from one PBM run (small enough to send back from a Dask worker).

``outcomes(result)`` reduces a :class:`labreduce.pbm.results.PBMResult` to plain floats and one array: the final
bed PSD as cumulative undersize Q3 [-] at the upper class edges, bed Sauter (d32) and De Brouckere (d43)
diameters, mass lost, make-up count and times, attrition by source and its shares, Sauter diameter of the loss
stream.
"""
from __future__ import annotations

import math

import numpy as np

#: scalar outcomes with their units and meaning (the order of tables and reports)
SCALARS = {
    "bed_d32_um": ("um", "bed Sauter diameter d32"),
    "bed_d43_um": ("um", "bed De Brouckere diameter d43"),
    "mass_lost_kg": ("kg", "mass lost"),
    "n_makeups": ("-", "make-up count"),
    "first_makeup_days": ("days", "time of the first make-up"),
    "attrition_total_kg": ("kg", "attrition, all sources"),
    "share_jet": ("-", "attrition share of the jet"),
    "share_bubbling_bed": ("-", "attrition share of the bubbling bed"),
    "share_cyclone": ("-", "attrition share of the cyclones"),
    "loss_d32_um": ("um", "Sauter diameter of the loss stream"),
}


def outcomes(res) -> dict:
    """Scalars of :data:`SCALARS`, ``makeup_days`` (list) and ``q3`` (final bed Q3 at the upper class edges)."""
    att = dict(res.attrition)
    tot = float(sum(att.values()))
    mk = [float(t) / 86400.0 for t, _ in res.makeups]
    m = np.asarray(res.bed_m, float)
    out = {"bed_d32_um": float(res.bed_d32_um), "bed_d43_um": float(res.bed_d43_um),
           "mass_lost_kg": float(res.mass_lost), "n_makeups": float(res.n_makeups),
           "first_makeup_days": mk[0] if mk else math.nan, "attrition_total_kg": tot,
           "share_jet": att.get("jet", 0.0) / tot if tot > 0 else math.nan,
           "share_bubbling_bed": att.get("bubbling_bed", 0.0) / tot if tot > 0 else math.nan,
           "share_cyclone": att.get("cyclone", 0.0) / tot if tot > 0 else math.nan,
           "loss_d32_um": float(res.loss_d32_um), "makeup_days": mk,
           "q3": (np.cumsum(m) / m.sum()).tolist() if m.sum() > 0 else [math.nan] * len(m),
           "mass_balance_rel_error": float(res.mass_balance_rel_error)}
    return out
