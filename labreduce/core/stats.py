"""Replicate statistics shared by the reductions: mean, spread and coefficient of variation over repeats.

The thesis reports characterisation values as a mean with its coefficient of variation over indents, runs or
spectra (Table 2-5: "192.5 (CV=3%)"); the same statistics feed the materials registry.
"""
from __future__ import annotations

import math

import numpy as np


def mean_cv(values) -> dict:
    """Mean, sample standard deviation, CV, standard error and 95 % Student-t interval of the finite values.

    SD = √(Σ (x − x̄)² / (n − 1)) (ddof = 1); CV = SD / x̄; SE = SD / √n; interval x̄ ± t₀.₉₇₅,ₙ₋₁ SE. Units are
    those of ``values`` (CV dimensionless). With one value SD, CV, SE and the interval are NaN; with none the
    mean is NaN too and ``n`` is 0.

    Returns
    -------
    dict
        ``mean``, ``sd``, ``cv``, ``n``, ``se``, ``ci95`` ([low, high]).
    """
    v = np.asarray([x for x in values if np.isfinite(x)], float)
    n = len(v)
    if n == 0:
        return {"mean": float("nan"), "sd": float("nan"), "cv": float("nan"), "n": 0, "se": float("nan"),
                "ci95": [float("nan"), float("nan")]}
    mean = float(v.mean())
    sd = float(v.std(ddof=1)) if n > 1 else float("nan")
    se = sd / math.sqrt(n) if n > 1 else float("nan")
    from scipy import stats  # heavy (about 1 s): loaded on first use, not by every command that imports a kind

    t = float(stats.t.ppf(0.975, n - 1)) if n > 1 else float("nan")
    return {"mean": mean, "sd": sd, "cv": sd / mean if n > 1 and mean else float("nan"), "n": n, "se": se,
            "ci95": [mean - t * se, mean + t * se]}
