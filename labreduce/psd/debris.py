"""The thesis's debris PSD: two beta functions on [0, d_max^de] (Eqs 6-60 to 6-62, Table 6-1).

x^de(d) = β x_beta1(d) + (1 − β) x_beta2(d), x_beta(d) = (1/d_max) (e_a+e_b+1)!/(e_a! e_b!) (d/d_max)^e_a
(1 − d/d_max)^e_b. Table 6-1: beta 1 e_a = 1.64, e_b = 49.83 (mode 2.55 µm); beta 2 e_a = 3.07, e_b = 4.78
(mode 31.3 µm); d_max = 80 µm. Jet / bubbling bed: β = 1 − c X_jet, c = 0.3 (Eq 6-62; β = 0.92 at X_jet = 0.26);
cyclone: β = 0.3 (Sec. 6.2.7.3), truncated at the largest feed size when that is below d_max and rescaled.

Factorials: the thesis uses the integer parts of e_a, e_b in the factorials, so its components do not
integrate to 1. ``normalisation="gamma"`` (default) uses Γ of the real values, i.e. each component is the
Beta(e_a+1, e_b+1) distribution and β is the mass fraction of beta 1; ``"thesis"`` reproduces the printed
formula (component k integrates to C_int,k / C_Γ,k and the mixture is rescaled to unit sum on the grid).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.special import betainc, gammaln

from labreduce.core.errors import InputError
from labreduce.core.units import convert
from labreduce.psd.distribution import PSD

THESIS_BETAS = {"e_a1": 1.64, "e_b1": 49.83, "e_a2": 3.07, "e_b2": 4.78, "d_max_um": 80.0}
C_BETA = 0.3
BETA_BED_55 = 0.92
BETA_CYCLONE = 0.3
THESIS_DEBRIS_BED = {**THESIS_BETAS, "c_beta": C_BETA}
THESIS_DEBRIS_CYCLONE = {**THESIS_BETAS, "beta": BETA_CYCLONE}


def jet_beta(x_jet: float, c: float = C_BETA) -> float:
    """β = 1 − c X_jet (Eq 6-62)."""
    b = 1.0 - c * float(x_jet)
    if not 0.0 <= b <= 1.0:
        raise InputError("beta weight outside 0..1", field="X_jet", expected="0 <= 1 - c X_jet <= 1", got=b)
    return b


def _norm_ratio(e_a: float, e_b: float) -> float:
    """Integral over [0, d_max] of the thesis's density (integer-part factorials) = C_int / C_Γ."""
    a, b = math.floor(e_a), math.floor(e_b)
    log_int = gammaln(a + b + 2.0) - gammaln(a + 1.0) - gammaln(b + 1.0)
    log_gam = gammaln(e_a + e_b + 2.0) - gammaln(e_a + 1.0) - gammaln(e_b + 1.0)
    return float(np.exp(log_int - log_gam))


def beta_cdf(d_um, e_a: float, e_b: float, d_max_um: float) -> np.ndarray:
    """Cumulative of one normalised beta component, I_{d/d_max}(e_a+1, e_b+1)."""
    z = np.clip(np.asarray(d_um, float) / d_max_um, 0.0, 1.0)
    return betainc(e_a + 1.0, e_b + 1.0, z)


def beta_density_um(d_um, e_a: float, e_b: float, d_max_um: float, normalisation: str = "gamma") -> np.ndarray:
    """Eq 6-60 density per µm (zero outside [0, d_max])."""
    d = np.asarray(d_um, float)
    if normalisation == "thesis":
        a, b = math.floor(e_a), math.floor(e_b)
    elif normalisation == "gamma":
        a, b = e_a, e_b
    else:
        raise InputError("unknown normalisation", field="normalisation", expected="'gamma' or 'thesis'",
                         got=normalisation)
    logc = gammaln(a + b + 2.0) - gammaln(a + 1.0) - gammaln(b + 1.0)
    z = np.clip(d / d_max_um, 0.0, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.exp(logc) / d_max_um * z ** e_a * (1.0 - z) ** e_b
    return np.where((d >= 0) & (d <= d_max_um), x, 0.0)


def _params(params: Mapping | None, x_jet):
    p = dict(THESIS_DEBRIS_BED if params is None else params)
    if "parameters" in p:  # a kernel entry
        p = params_from_kernel(p)
    for k in ("e_a1", "e_b1", "e_a2", "e_b2"):
        if k not in p:
            raise InputError("debris PSD parameters incomplete", field=k, expected="e_a1, e_b1, e_a2, e_b2")
    d_max = float(p.get("d_max_um", 80.0))
    if "beta" in p:
        beta = float(p["beta"])
    elif x_jet is not None:
        beta = jet_beta(x_jet, float(p.get("c_beta", C_BETA)))
    else:
        raise InputError("give beta or X_jet for the debris PSD", field="beta",
                         expected="a 'beta' parameter or X_jet with c_beta (Eq 6-62)")
    if not 0.0 <= beta <= 1.0:
        raise InputError("beta weight outside 0..1", field="beta", expected="0..1", got=beta)
    return p, d_max, beta


def params_from_kernel(entry: Mapping) -> dict:
    """Plain parameters (d_max in µm) from a ``debris_psd`` kernel entry ``{"parameters": {name: {value, unit}}}``."""
    out = {}
    for k, v in entry["parameters"].items():
        val, unit = (v["value"], v.get("unit", "dimensionless")) if isinstance(v, Mapping) else (v, None)
        if k == "d_max":
            out["d_max_um"] = convert(val, unit or "m", "um")
        else:
            out[k] = float(val)
    return out


def debris_psd_fractions(edges_um, params: Mapping | None = None, *, x_jet: float | None = None,
                         d_trunc_um: float | None = None, normalisation: str = "gamma",
                         below_first: str = "first_class") -> np.ndarray:
    """Mass fractions of the two-beta debris PSD in the classes ``edges_um`` (µm), summing to 1.

    Parameters
    ----------
    edges_um : array (n+1,)
        Class edges in µm, increasing.
    params : mapping, optional
        ``e_a1, e_b1, e_a2, e_b2, d_max_um`` and ``beta`` (or ``c_beta`` with ``x_jet``); a ``debris_psd``
        kernel entry is accepted too. Default: Table 6-1 with Eq 6-62 (give ``x_jet``).
    x_jet : float, optional
        Jet mass fraction X_jet for β = 1 − c X_jet.
    d_trunc_um : float, optional
        Truncate at this size (largest feed size, Sec. 6.2.7.3) when below d_max, then rescale to unit sum.
    normalisation : {"gamma", "thesis"}
        Γ-normalised components (default) or the thesis's integer-part factorials (module docstring).
    below_first : {"first_class", "renormalise"}
        Debris finer than the first edge goes into the first class (mass conserved, the PBM's choice) or is
        dropped before rescaling.

    Returns
    -------
    ndarray (n,)
        Class mass fractions; classes above min(d_max, d_trunc) get 0.
    """
    e = np.asarray(edges_um, float)
    if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0) or e[0] < 0:
        raise InputError("debris PSD needs increasing class edges >= 0", field="edges_um",
                         expected="n+1 increasing sizes in µm")
    p, d_max, beta = _params(params, x_jet)
    top = d_max if d_trunc_um is None else min(d_max, float(d_trunc_um))
    if top <= e[0]:
        raise InputError("the size grid starts above the largest debris size", field="edges_um",
                         expected=f"a first edge below {top:g} µm", got=float(e[0]))
    w1, w2 = beta, 1.0 - beta
    if normalisation == "thesis":
        w1 *= _norm_ratio(p["e_a1"], p["e_b1"])
        w2 *= _norm_ratio(p["e_a2"], p["e_b2"])
    elif normalisation != "gamma":
        raise InputError("unknown normalisation", field="normalisation", expected="'gamma' or 'thesis'",
                         got=normalisation)
    ee = np.minimum(e, top)
    F = w1 * beta_cdf(ee, p["e_a1"], p["e_b1"], d_max) + w2 * beta_cdf(ee, p["e_a2"], p["e_b2"], d_max)
    if below_first == "first_class":
        F[0] = 0.0
    elif below_first != "renormalise":
        raise InputError("unknown below_first rule", field="below_first",
                         expected="'first_class' or 'renormalise'", got=below_first)
    f = np.maximum(np.diff(F), 0.0)
    s = f.sum()
    if s <= 0:
        raise InputError("no debris mass on the size grid", field="edges_um", expected="classes below d_max")
    return f / s


def debris_psd(edges_um=None, params=None, **kw):
    """The debris PSD as a :class:`~labreduce.psd.distribution.PSD` (default grid: 200 classes, 0-80 µm)."""
    if edges_um is None:
        edges_um = np.concatenate([[0.0], np.geomspace(0.05, 80.0, 200)])
    return PSD(np.asarray(edges_um, float), debris_psd_fractions(edges_um, params, **kw), "q3", "debris")


def debris_kernel_entry(fit, material: str = "unspecified", source: str = "fit", notes: str = "") -> dict:
    """A ``debris_psd`` kernel entry from a two-component beta :class:`~labreduce.fits.mixture.MixtureFit`."""
    if fit.kind != "beta" or fit.n_components != 2:
        raise InputError("a debris PSD kernel needs a two-component beta mixture", field="fit",
                         expected="kind 'beta', 2 components", got=(fit.kind, fit.n_components))
    c1, c2 = fit.components  # ordered by mode: beta 1 is the fine one
    par = {"e_a1": c1.params["e_a"], "e_b1": c1.params["e_b"], "e_a2": c2.params["e_a"],
           "e_b2": c2.params["e_b"], "beta": c1.weight}
    se = {"e_a1": c1.stderr["e_a"], "e_b1": c1.stderr["e_b"], "e_a2": c2.stderr["e_a"], "e_b2": c2.stderr["e_b"],
          "beta": c1.weight_se}
    parameters = {k: {"value": float(v), "unit": "dimensionless", "stderr": float(se[k])} for k, v in par.items()}
    parameters["d_max"] = {"value": float(fit.d_max_um) * 1e-6, "unit": "m"}
    return {"type": "debris_psd", "material": material, "equation": "Eq 6-60, 6-61",
            "parameters": parameters,
            "validity": {"d_p": {"min": 0.0, "max": float(fit.d_max_um), "unit": "um"}},
            "source": source,
            "notes": notes or "two-beta deconvolution of a measured debris PSD (labreduce.fits.mixture)"}
