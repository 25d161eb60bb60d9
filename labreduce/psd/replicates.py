"""Replicate measurements: mean and coefficient of variation per statistic, in the thesis's Table 2-3 format
(``271 (CV=6%)``).

CV = s / mean with s the sample standard deviation (n − 1 in the denominator); the thesis does not say which
(spec ch2_3 §2.3), see docs/decisions.md.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSD
from labreduce.psd.stats import summary

TABLE_2_3_STATS = {"d10_um": "d_10", "d50_um": "d_50", "d90_um": "d_90", "d32_um": "d_Saut", "d43_um": "d_av"}


def format_cv(value: float, cv_pct: float) -> str:
    """Table 2-3 style: sizes >= 100 as integers, smaller ones to 3 significant figures; CV below 1 % with one
    decimal, else an integer: ``170 (CV=5%)``, ``108 (CV=0.8%)``."""
    if not math.isfinite(value):
        return "n/a"
    v = f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"
    if not math.isfinite(cv_pct):
        return v
    c = f"{cv_pct:.1f}" if cv_pct < 1 else f"{cv_pct:.0f}"
    return f"{v} (CV={c}%)"


def replicate_table(psds: list[PSD], stats=tuple(TABLE_2_3_STATS), interpolation: str = "linear",
                    centre: str = "geometric") -> pd.DataFrame:
    """One row per statistic: ``statistic, label, n, mean, sd, cv_pct, table`` over the replicate PSDs.

    ``d_av`` of Table 2-3 is taken as the volume(mass)-weighted mean D[4,3] (the thesis does not define it).
    """
    if len(psds) < 2:
        raise InputError("replicate statistics need at least two measurements", expected=">= 2 records",
                         got=len(psds))
    rows = [summary(p, interpolation, centre) for p in psds]
    out = []
    for k in stats:
        vals = np.array([r[k] for r in rows], float)
        mean = float(vals.mean())
        sd = float(vals.std(ddof=1))
        cv = 100 * sd / mean if mean else float("nan")
        out.append({"statistic": k, "label": TABLE_2_3_STATS.get(k, k), "n": len(vals), "mean": mean, "sd": sd,
                    "cv_pct": cv, "table": format_cv(mean, cv)})
    return pd.DataFrame(out)
