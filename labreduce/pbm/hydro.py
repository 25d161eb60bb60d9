"""Pre-processing correlations of the PBM (thesis §6.2.3 to §6.2.7): minimum mother sizes, attrition rates,
residence times, voidage and the debris PSD.

Plain SI floats in and out. Gas properties, terminal velocity, u_mf and the jet height come from
:mod:`labreduce.physics.fluidisation`; bed expansion and entrainment (Choi et al. 1999) from
:mod:`labreduce.physics.entrainment`; cyclone separation (Muschelknautz) from :mod:`labreduce.physics.separation`;
the inlet-pipe velocity from :mod:`labreduce.physics.cyclone`.

References
----------
- Bentham, A. C., Kwan, C. C., Boerefijn, R., Ghadiri, M. (2004). Fluidised-bed jet milling of pharmaceutical
  powders. Powder Technol. 141, 233-238 (Eq 6-24).
- Ergun, S. (1952). Fluid flow through packed columns. Chem. Eng. Prog. 48, 89-94 (ε_mf).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

from labreduce.physics import fluidisation as fl
from labreduce.physics import cyclone as cy
from labreduce.physics import jet as fj
from labreduce.physics.fluidisation import G_PBM


# ------------------------------------------------------------------------------------------ minimum mother size

def jet_critical_velocity(u_jet: float, a: float = 0.0719, b: float = 0.84) -> float:
    """Critical particle impact velocity in the jet, v = 0.0719 u_jet^0.84 [m/s] (Eq 6-24, Bentham et al. 2004)."""
    return a * max(u_jet, 0.0) ** b


def min_mother_size(alpha_H_Kc2: float, b_sp: float, rho_p: float, v_crit: float) -> float:
    """Minimum mother particle size d_min = b_sp / (αH/K_c² ρ_p v_crit²) [m] (Eq 6-23).

    Infinite when v_crit = 0 (nothing erodes)."""
    if v_crit <= 0 or alpha_H_Kc2 <= 0:
        return math.inf
    return b_sp / (alpha_H_Kc2 * rho_p * v_crit ** 2)


def min_mother_size_jet(k, rho_p: float, u_jet: float) -> float:
    """Jet/bubbling-bed minimum mother size (Eqs 6-23 and 6-24) [m]; 60 µm at 55 m/s for F-CLC."""
    return min_mother_size(k.alpha_H_Kc2, k.b_sp, rho_p, jet_critical_velocity(u_jet, k.jet_vcrit_a,
                                                                               k.jet_vcrit_b))


def min_mother_size_cyclone(k, rho_p: float, u_cyc_in: float, L_over_Lmax: float = 1.0,
                            tol: float = 1e-12, max_iter: int = 500) -> float:
    """Cyclone minimum mother size: Eq 6-23 with v_crit from Eq 6-25 (Eq 4-59 at L = L_max), iterated [m].

    The iteration starts from v_crit = u_cyc,in (thesis §6.2.3); the inlet-pipe correlation takes d_p in µm.
    """
    if u_cyc_in <= 0:
        return math.inf
    v = u_cyc_in
    d = min_mother_size(k.alpha_H_Kc2, k.b_sp, rho_p, v)
    for _ in range(max_iter):
        v = cy.inlet_pipe_particle_velocity(u_cyc_in, d * 1e6, L_over_Lmax * cy.L_MAX_M)
        d_new = min_mother_size(k.alpha_H_Kc2, k.b_sp, rho_p, v)
        if abs(d_new - d) <= tol * d_new:
            return float(d_new)
        d = d_new
    return float(d)


def jet_transition_velocity(k, rho_p: float, d_or: float, n_or: int = 1) -> float:
    """u_jet,0 where the jet line crosses zero [m/s] (:func:`labreduce.physics.jet.jet_transition_velocity`);
    ∞ when the line has no positive slope. 13.5 m/s at d_or = 5 mm for the thesis constants (Table 5-5)."""
    if k.alpha_H_Kc2 * k.c_jet * n_or * rho_p <= 0 or d_or <= 0:
        return math.inf
    return fj.jet_transition_velocity(k.alpha_H_Kc2, k.c_jet, k.b_jet, rho_p, d_or, k.x_jet, k.y_jet, n_or)


def jet_rate(k, rho_p: float, u_jet: float, d_or: float, n_or: int = 1, subtract_intercept: bool = False) -> float:
    """Normalised jet attrition rate Ṙ_jet [s⁻¹] (Eq 6-43, :func:`labreduce.physics.jet.jet_attrition_rate`),
    zero at or below u_jet,0.

    With ``subtract_intercept`` the fitted line minus b_jet; otherwise Eq 6-43 as printed (gated)."""
    r = fj.jet_attrition_rate(k.alpha_H_Kc2, k.c_jet, rho_p, max(u_jet, 0.0), d_or, k.x_jet, k.y_jet, n_or)
    if r <= k.b_jet:
        return 0.0
    return r - k.b_jet if subtract_intercept else r


def bubbling_bed_rate(k, u_sup: float, u_mf: float) -> float:
    """Normalised bubbling-bed attrition rate Ṙ_bb [s⁻¹], ≥ 0 (Eq 6-54,
    :func:`labreduce.physics.jet.bubbling_bed_rate`)."""
    return fj.bubbling_bed_rate(k.alpha_H_Kc2, k.c_bb, max(u_sup, u_mf), u_mf)  # no attrition below u_mf


# ------------------------------------------------------------------------------------------------ bed hydrodynamics

def eps_mf_ergun(d_p: float, rho_p: float, rho_g: float, mu_g: float, u_mf: float, sphericity: float = 1.0,
                 g: float = G_PBM) -> float:
    """Voidage at minimum fluidisation solving Ergun's equation at u_mf for ε (Ergun 1952).

    Ar = 150 (1−ε)/(ε³ φ²) Re_mf + 1.75/(ε³ φ) Re_mf², with u_mf from Baeyens & Geldart (the thesis: "estimated
    from Ergun's equation"). Returns ε_mf in (0.2, 0.9)."""
    ar = fl.archimedes_number(d_p, rho_p, rho_g, mu_g, g=g)
    re = rho_g * d_p * u_mf / mu_g

    def f(e):
        return 150.0 * (1 - e) / (e ** 3 * sphericity ** 2) * re + 1.75 / (e ** 3 * sphericity) * re ** 2 - ar

    lo, hi = 0.2, 0.9
    if f(lo) * f(hi) > 0:
        return 0.4 if f(hi) > 0 else 0.9
    return float(optimize.brentq(f, lo, hi, xtol=1e-12))


# ------------------------------------------------------------------------------------------ residence times

def tau_freeboard(h_freeboard: float, u_sup: float) -> float:
    """τ_freeboard = h_freeboard / u_sup [s] (Eq 6-27)."""
    return h_freeboard / u_sup if u_sup > 0 else math.inf


def tau_cyclone(L_inlet: float, h_cyc: float, u_cyc_in: float) -> float:
    """τ_cyc = (2 L + 60 h_cyc) / u_cyc,in [s] (Eq 6-28)."""
    return (2.0 * L_inlet + 60.0 * h_cyc) / u_cyc_in if u_cyc_in > 0 else math.inf


def tau_recycle(h_rec: float, u_sup: float) -> float:
    """τ_rec = h_rec / u_sup [s] (Eq 6-29)."""
    return h_rec / u_sup if u_sup > 0 else math.inf


# ------------------------------------------------------------------------------------------------ debris PSD

def debris_fractions(edges_m: np.ndarray, ea1: float, eb1: float, ea2: float, eb2: float, d_max: float,
                     beta: float, d_trunc: float | None = None) -> np.ndarray:
    """Mass fractions of the two-beta debris PSD on the classes ``edges_m`` (Eqs 6-60, 6-61).

    x = β B1 + (1 − β) B2 with B_k the beta distribution Beta(e_a + 1, e_b + 1) on [0, d_max] (the density of
    Eq 6-60 with Γ-function normalisation). Fractions are CDF differences over the class edges, so they sum to 1
    exactly: debris below the first edge goes to the first class and ``d_trunc`` (the largest size fed, cyclone
    rule of §6.2.7.3) truncates and renormalises.
    """
    e = np.asarray(edges_m, float)
    top = d_max if d_trunc is None else min(d_max, d_trunc)
    z = np.clip(e / d_max, 0.0, 1.0)
    cdf = beta * stats.beta.cdf(z, ea1 + 1, eb1 + 1) + (1 - beta) * stats.beta.cdf(z, ea2 + 1, eb2 + 1)
    ztop = top / d_max
    ctop = beta * stats.beta.cdf(ztop, ea1 + 1, eb1 + 1) + (1 - beta) * stats.beta.cdf(ztop, ea2 + 1, eb2 + 1)
    cdf = np.minimum(cdf, ctop)
    cdf[0] = 0.0  # everything below the first edge belongs to the first class
    f = np.diff(cdf)
    f = np.maximum(f, 0.0)
    s = f.sum()
    if s <= 0:
        f = np.zeros_like(f)
        f[0] = 1.0
        return f
    return f / s
