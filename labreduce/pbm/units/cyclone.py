"""Cyclone unit: attrition per pass (thesis Eq 6-69) then separation by the Muschelknautz critical-load model
(Eqs 6-70 to 6-76, :mod:`labreduce.physics.separation`). The cyclone's and its recycle leg's dead times
(Eqs 6-28, 6-29) are :mod:`~labreduce.pbm.units.deadtime` lines.

Attrition: the extent per pass R = slope d^exp_d μ^exp_mu (slope = αH/K_c² c_cyc u_in^exp_u), gated at the
intercept b_cyc (or minus it with subtract_intercepts), applied to classes at or above the cyclone d_min; the
debris gets the two-beta PSD with β = 0.3 truncated at the largest size fed (§6.2.7.3).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from labreduce.pbm.ledger import M_FLOOR
from labreduce.pbm.units.classes import cbrt_pos, class_of
from labreduce.physics.separation import (grade_efficiency, limit_loading, separation_above_limit,
                                          total_efficiency)


class CycloneParams(NamedTuple):
    """Constants of one cyclone for a schedule segment (SI units).

    slope: αH/K_c² c_cyc u_in^exp_u; b: intercept b_cyc [-]; exp_d, exp_mu: exponents of d_p and μ (Eq 6-69);
    d_min: minimum mother size [m] (Eq 6-23 with Eq 6-25; 1 m when attrition is off); gas_mass_flow: ρ_g Q
    [kg s⁻¹]; d_star_l: limit-loading cut size [m]; K_main: loading constant; beta_debris: weight of beta 1 in the
    debris PSD; subtract_intercept: R − b instead of the gated R; eta_inner: inner-vortex grade efficiency per
    class [-].
    """

    slope: float
    b: float
    exp_d: float
    exp_mu: float
    d_min: float
    gas_mass_flow: float
    d_star_l: float
    K_main: float
    beta_debris: float
    subtract_intercept: bool
    eta_inner: np.ndarray


def parameters(model, st, c: int, ne: int) -> CycloneParams:
    """:class:`CycloneParams` of cyclone ``c`` for a :class:`~labreduce.pbm.model.SegmentSetup` ``st``."""
    k = model.kernels
    cyc = model.cfg.cyclones[c]
    mid = model.mid
    return CycloneParams(
        slope=float(k.alpha_H_Kc2 * k.c_cyc * st.u_cyc_in[c] ** k.exp_u_cyc), b=float(k.b_cyc),
        exp_d=float(k.exp_d_cyc), exp_mu=float(k.exp_mu_cyc),
        d_min=float(st.d_min_cyc[c] if cyc["attrition"] else 1.0), gas_mass_flow=float(model.rho_g * st.Q),
        d_star_l=float(st.mus[c]["d_star_l"]), K_main=float(cyc["K_main"]), beta_debris=float(k.beta_cyc),
        subtract_intercept=bool(model.cfg.simulation["subtract_intercepts"]),
        eta_inner=grade_efficiency(mid[:ne], st.mus[c]["d_star_v"], cyc["D_grade"]))


def idle(ne: int) -> CycloneParams:
    """Parameters of an absent cyclone (the solver needs one record even for a bed without cyclones)."""
    return CycloneParams(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, False, np.zeros(ne))


@njit(cache=True)
def attrition(p, o_m, o_n, mu, ne, edges3):
    """Erode the feed (o_m, o_n) in place per pass (Eq 6-69). Returns (debris [kg], clipped class updates)."""
    de_c = 0.0
    nclip = 0
    mufac = mu ** p.exp_mu
    for i in range(ne):
        mi = o_m[i]
        if mi <= M_FLOOR:
            continue
        d3 = mi / o_n[i]
        d = cbrt_pos(d3)
        if d < p.d_min:
            continue
        R = p.slope * d ** p.exp_d * mufac
        if R <= p.b:
            continue
        if p.subtract_intercept:
            R -= p.b
        if R >= 1.0:
            R = 1.0
            nclip += 1
        debris = mi * R
        de_c += debris
        nm = mi - debris
        pn = o_n[i]
        if nm > 0.0:
            j = class_of(d3 * (1.0 - R), i, edges3)
            if j == i:
                o_m[i] = nm
            else:
                o_m[i] = 0.0
                o_n[i] = 0.0
                o_m[j] += nm
                o_n[j] += pn
        else:
            o_m[i] = 0.0
            o_n[i] = 0.0
    return de_c, nclip


@njit(cache=True)
def add_debris(p, o_m, o_n, grid, debris, jt):
    """Cyclone debris PSD, β = beta_debris, truncated at the largest size fed (upper edge of class jt)."""
    beta_c = p.beta_debris
    cdf1 = grid.cdf1
    cdf2 = grid.cdf2
    mid = grid.mid
    top = beta_c * cdf1[jt + 1] + (1.0 - beta_c) * cdf2[jt + 1]
    if top <= 0.0:
        o_m[0] += debris
        o_n[0] += debris / (mid[0] ** 3)
    else:
        for j in range(jt + 1):
            fj = (beta_c * (cdf1[j + 1] - cdf1[j]) + (1.0 - beta_c) * (cdf2[j + 1] - cdf2[j])) / top
            if fj > 0.0:
                o_m[j] += debris * fj
                o_n[j] += debris * fj / (mid[j] ** 3)


@njit(cache=True)
def feed_median(o_m, feed, ne, edges3, d_first):
    """Mass median d_50 [m] of the feed, interpolated within its class (``d_first`` if none is found)."""
    cum = 0.0
    d50 = d_first
    for i in range(ne):
        if cum + o_m[i] >= 0.5 * feed and o_m[i] > 0.0:
            hi = edges3[i + 1] ** (1.0 / 3.0)
            lo = edges3[i] ** (1.0 / 3.0)
            d50 = lo + (0.5 * feed - cum) / o_m[i] * (hi - lo)
            break
        cum += o_m[i]
    return d50


@njit(cache=True)
def separate(p, o_m, o_n, u_m, u_n, w_m, w_n, mu, feed, ne, grid):
    """Split the feed into underflow (u_m, u_n) and overflow (w_m, w_n) by the Muschelknautz critical-load model
    (Eqs 6-70 to 6-76). Returns the underflow mass [kg]."""
    d50 = feed_median(o_m, feed, ne, grid.edges3, grid.mid[0])
    mu_lim = limit_loading(p.K_main, p.d_star_l, d50, mu)
    eta_e = separation_above_limit(mu, mu_lim)
    under = 0.0
    for i in range(ne):
        eta = total_efficiency(eta_e, p.eta_inner[i])
        u_m[i] = o_m[i] * eta
        u_n[i] = o_n[i] * eta
        w_m[i] = o_m[i] - u_m[i]
        w_n[i] = o_n[i] - u_n[i]
        under += u_m[i]
    return under


@njit(cache=True)
def step(p, o_m, o_n, u_m, u_n, w_m, w_n, dts, ne, grid):
    """One pass of the feed (o_m, o_n) over ``dts`` [s]: attrition, then separation into underflow and overflow.

    Returns (feed [kg], underflow [kg], debris [kg], clipped class updates)."""
    feed = 0.0
    jt = -1
    for i in range(ne):
        feed += o_m[i]
        if o_m[i] > 0.0:
            jt = i
    if not feed > 0.0:
        for i in range(ne):
            u_m[i] = 0.0
            u_n[i] = 0.0
            w_m[i] = 0.0
            w_n[i] = 0.0
        return feed, 0.0, 0.0, 0
    mu = (feed / dts) / p.gas_mass_flow  # solids loading [kg/kg]
    de_c, nclip = attrition(p, o_m, o_n, mu, ne, grid.edges3)
    if de_c > 0.0:
        add_debris(p, o_m, o_n, grid, de_c, jt)
    under = separate(p, o_m, o_n, u_m, u_n, w_m, w_n, mu, feed, ne, grid)
    return feed, under, de_c, nclip
