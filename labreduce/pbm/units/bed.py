"""Bed unit: hydrodynamics, erosion in the jet region and the bubbling bed, reclassification and debris
(thesis §6.2.4 to §6.2.6, Eqs 6-30 to 6-35, 6-43 to 6-62).

Erosion lowers a class's mass at constant number (d³ scales with mass, Eq 6-16): the thesis scheme is explicit
Euler, m' = m (1 − RΔt), sub-stepped as (1 − RΔt/k)^k where RΔt exceeds the sub-step limit; the fast scheme is
the exact m' = m e^(−RΔt). Debris goes to the small classes with the two-beta PSD, β = 1 − c X_jet (Eq 6-62).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from labreduce.pbm.ledger import M_FLOOR
from labreduce.pbm.units.classes import cbrt_pos, class_of
from labreduce.physics.entrainment import bed_height_ratio_compiled
from labreduce.physics.fluidisation import G_PBM, merry_jet_height_compiled, u_mf_from_coefficient


class BedParams(NamedTuple):
    """Constants of the bed for one schedule segment (SI units).

    rho_p, rho_g [kg m⁻³]; g [m s⁻²]; area: column cross-section [m²]; u_sup: superficial velocity [m s⁻¹];
    rho_bmf: bed density at minimum fluidisation [kg m⁻³] (Eq 6-35); d_or [m], u_jet [m s⁻¹]: orifice;
    R_jet: jet attrition rate [s⁻¹] (Eq 6-43); slope_bb: αH/K_c² c_bb [s m⁻¹] of Eq 6-54; u_mf_fixed [m s⁻¹]
    (0: from the correlation); x_jet_fixed: jet fraction when not updated per step; d_min_jet: minimum mother size
    [m] (Eq 6-23); c_beta: c of Eq 6-62; u_mf_coefficient: C of u_mf = C d32^1.8 (Eq 5-22); substep_limit: RΔt
    above which the thesis scheme sub-steps; hydro_per_step: update u_mf, h_bed, X_jet every step;
    exponential: exact exponential erosion (fast scheme).
    """

    rho_p: float
    rho_g: float
    g: float
    area: float
    u_sup: float
    rho_bmf: float
    d_or: float
    u_jet: float
    R_jet: float
    slope_bb: float
    u_mf_fixed: float
    x_jet_fixed: float
    d_min_jet: float
    c_beta: float
    u_mf_coefficient: float
    substep_limit: float
    hydro_per_step: bool
    exponential: bool


def parameters(model, st, scheme: str, u_mf_coefficient: float) -> BedParams:
    """:class:`BedParams` of a :class:`~labreduce.pbm.model.SegmentSetup` ``st``."""
    cfg, k = model.cfg, model.kernels
    sim = cfg.simulation
    rho_p = float(cfg.material["rho_p"])
    seg = st.seg
    return BedParams(
        rho_p=rho_p, rho_g=float(model.rho_g), g=G_PBM, area=float(model.area), u_sup=float(st.u_sup),
        rho_bmf=float(rho_p * (1 - st.eps_mf) + model.rho_g * st.eps_mf), d_or=float(seg.d_or),
        u_jet=float(seg.u_jet), R_jet=float(st.R_jet), slope_bb=float(k.alpha_H_Kc2 * k.c_bb),
        u_mf_fixed=float(sim["u_mf_m_s"] or (st.u_mf if sim["hydrodynamics"] == "segment" or
                                             cfg.model["u_mf"] == "fixed" else 0.0)),
        x_jet_fixed=float(st.X_jet), d_min_jet=float(st.d_min_jet), c_beta=float(k.c_beta),
        u_mf_coefficient=float(u_mf_coefficient), substep_limit=float(sim["substep_limit"]),
        hydro_per_step=sim["hydrodynamics"] == "step", exponential=scheme == "fast")


@njit(cache=True)
def statistics(bed_m, bed_n, mid, dsz):
    """Tracked sizes ``dsz`` [m] (class midpoint where empty), bed mass M [kg] and Sauter diameter d32 [m]."""
    M = 0.0
    s_inv = 0.0
    for i in range(bed_m.shape[0]):
        if bed_m[i] > 0.0 and bed_n[i] > 0.0:
            d = cbrt_pos(bed_m[i] / bed_n[i])
            dsz[i] = d
            M += bed_m[i]
            s_inv += bed_m[i] / d
        else:
            dsz[i] = mid[i]
    d32 = M / s_inv if s_inv > 0 else 0.0
    return M, d32


@njit(cache=True)
def hydrodynamics(p, M, d32):
    """u_mf [m s⁻¹] (Eq 5-22), X_jet = h_jet/h_bed (Eqs 6-30 to 6-35, Merry Eq 5-21) at the bed state.

    Returns (u_mf, x_jet, h_jet, h_bed, heights_updated, x_jet_clipped)."""
    h_jet = 0.0
    h_bed = 0.0
    updated = False
    clipped = False
    if p.hydro_per_step and d32 > 0:
        u_mf = u_mf_from_coefficient(p.u_mf_coefficient, d32)
        h_mf = M / (p.area * p.rho_bmf)
        h_bed = h_mf / bed_height_ratio_compiled(u_mf, p.u_sup)
        h_jet = merry_jet_height_compiled(p.d_or, p.u_jet, p.rho_g, p.rho_p, d32, p.g)
        if h_jet < 0.0:
            h_jet = 0.0
        x_jet = h_jet / h_bed if h_bed > 0 else 0.0
        if x_jet > 1.0:
            x_jet = 1.0
            clipped = True
        updated = True
    else:
        u_mf = p.u_mf_fixed
        x_jet = p.x_jet_fixed
    if p.u_mf_fixed > 0.0 and p.hydro_per_step:
        u_mf = p.u_mf_fixed
    return u_mf, x_jet, h_jet, h_bed, updated, clipped


@njit(cache=True)
def _survival(p, r):
    """Mass fraction g left after erosion at RΔt = r, and whether it was sub-stepped."""
    if p.exponential:
        return math.exp(-r), False
    if r > p.substep_limit:
        nsub = math.ceil(r / p.substep_limit)
        return (1.0 - r / nsub) ** nsub, True
    return 1.0 - r, False


@njit(cache=True)
def erode(p, bed_m, bed_n, dsz, edges3, u_mf, x_jet, dt):
    """Erode every mother class (d > d_min) in the jet region and the bubbling bed (Eqs 6-43 to 6-59) and
    reclassify the eroded mothers (Eq 6-18). Rates are per unit mass of the zone, fractions renormalised over the
    mother classes (Eqs 6-52, 6-59). Returns (debris_jet, debris_bb [kg], substeps)."""
    N = bed_m.shape[0]
    x_bb = 1.0 - x_jet
    R_jet = p.R_jet
    R_bb = p.slope_bb * (p.u_sup - u_mf)
    if R_bb < 0.0:
        R_bb = 0.0
    dmin = p.d_min_jet
    mm = 0.0
    smd = 0.0
    smi = 0.0
    for i in range(N):
        if bed_m[i] > M_FLOOR and dsz[i] > dmin:
            mm += bed_m[i]
            smd += bed_m[i] * dsz[i]
            smi += bed_m[i] / dsz[i]
    de_jet = 0.0
    de_bb = 0.0
    nsubsteps = 0
    if not (mm > 0.0 and smd > 0.0 and smi > 0.0 and (R_jet > 0.0 or R_bb > 0.0)):
        return de_jet, de_bb, nsubsteps, False
    d_av = smd / mm
    d_sa = mm / smi
    rpj = R_jet / x_jet if x_jet > 0.0 else 0.0
    rpb = R_bb / x_bb if x_bb > 0.0 else 0.0
    for i in range(N):
        mi = bed_m[i]
        if mi <= M_FLOOR or dsz[i] <= dmin:
            continue
        d = dsz[i]
        ni = bed_n[i]
        d3 = mi / ni
        keep_m = 0.0
        keep_n = 0.0
        for part in range(2):
            if part == 0:
                xs = x_jet
                r = rpj * d / d_av * dt
            else:
                xs = x_bb
                r = rpb * d_sa / d * dt
            if xs <= 0.0:
                continue
            pm = mi * xs
            pn = ni * xs
            if r <= 0.0:
                keep_m += pm
                keep_n += pn
                continue
            g, sub = _survival(p, r)
            if sub:
                nsubsteps += 1
            debris = pm * (1.0 - g)
            if part == 0:
                de_jet += debris
            else:
                de_bb += debris
            nm = pm - debris
            j = class_of(d3 * g, i, edges3)
            if j == i:
                keep_m += nm
                keep_n += pn
            else:
                bed_m[j] += nm
                bed_n[j] += pn
        bed_m[i] = keep_m
        bed_n[i] = keep_n
    return de_jet, de_bb, nsubsteps, True


@njit(cache=True)
def add_debris(p, bed_m, bed_n, grid, debris, x_jet):
    """Spread ``debris`` [kg] over the classes with the two-beta PSD, β = 1 − c X_jet (Eqs 6-60 to 6-62)."""
    beta = 1.0 - p.c_beta * x_jet
    if debris > 0.0:
        cdf1 = grid.cdf1
        cdf2 = grid.cdf2
        mid = grid.mid
        area = 1.0
        if grid.renormalise:  # Eq 6-60's printed areas: the mixture renormalised to the debris mass
            area = beta * cdf1[cdf1.shape[0] - 1] + (1.0 - beta) * cdf2[cdf2.shape[0] - 1]
        for j in range(grid.n_debris):
            fj = beta * (cdf1[j + 1] - cdf1[j]) + (1.0 - beta) * (cdf2[j + 1] - cdf2[j])
            if grid.renormalise:
                fj = fj / area
            if fj > 0.0:
                dm = debris * fj
                bed_m[j] += dm
                bed_n[j] += dm / (mid[j] * mid[j] * mid[j])
