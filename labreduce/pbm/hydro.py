"""Pre-processing correlations of the PBM (thesis §6.2.3 to §6.2.7): minimum mother sizes, residence times,
bed expansion, voidage, entrainment (Choi et al. 1999), cyclone separation (Muschelknautz) and the debris PSD.

Plain SI floats in and out. Gas properties, terminal velocity, u_mf and the jet height come from
:mod:`labreduce.physics.fluidisation`; the inlet-pipe velocity from :mod:`labreduce.physics.cyclone`.

References
----------
- Bentham, A. C., Kwan, C. C., Boerefijn, R., Ghadiri, M. (2004). Fluidised-bed jet milling of pharmaceutical
  powders. Powder Technol. 141, 233-238 (Eq 6-24).
- Choi, J.-H., Chang, I.-Y., Shun, D.-W., Yi, C.-K., Son, J.-E., Kim, S.-D. (1999). Correlation on the particle
  entrainment rate in gas fluidized beds. Ind. Eng. Chem. Res. 38, 2491-2496 (Eqs 6-32, 6-63 to 6-68).
- Ergun, S. (1952). Fluid flow through packed columns. Chem. Eng. Prog. 48, 89-94 (ε_mf).
- Muschelknautz, U. (2019). L3.4 Zyklone zum Abscheiden fester Partikel aus Gasen. VDI-Wärmeatlas, Springer
  (critical-load model; the form used here follows the VDI method as implemented in Dyssol, see decisions).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize, stats

from labreduce.physics import fluidisation as fl
from labreduce.physics import cyclone as cy
from labreduce.physics import jet as fj

G_PBM = 9.8  # m s^-2, Tables 6-2/6-4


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


def bed_height_ratio(u_mf: float, u_sup: float) -> float:
    """h_bed,mf / h_bed = 1 − (1 − u_mf/u_sup)^((1.06 u_mf + 1)/(1.06 u_mf)) (Eq 6-32, Choi et al. 1999; u in m/s).

    1 (no expansion) when u_sup ≤ u_mf."""
    if u_sup <= u_mf or u_mf <= 0:
        return 1.0
    return 1.0 - (1.0 - u_mf / u_sup) ** ((1.06 * u_mf + 1.0) / (1.06 * u_mf))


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


# ------------------------------------------------------------------------------------------------ entrainment

def choi_drag_coefficient(re: float) -> float:
    """Drag coefficient of the Choi et al. (1999) entrainment model (Eq 6-65)."""
    if re <= 5.8:
        return 24.0 / re
    if re <= 540.0:
        return 10.0 / re ** 0.5
    return 0.43


def choi_entrainment_constant(d_p: float, u_sup: float, rho_p: float, rho_g: float, mu_g: float,
                              h_freeboard: float, a_decay: float = 1.0, g: float = G_PBM) -> float:
    """Entrainment flux constant K*_i = K*_h,i + K*_∞,i [kg m⁻² s⁻¹] of Choi et al. (1999) (Eqs 6-63 to 6-68).

    K*_h = (η/d_p) C_D Re_p exp(−9.12 − 0.0153 a (h_tot − h_bed)),
    K*_∞ = (η/d_p) Ar^0.5 exp(6.92 − 2.11 F_g^0.303 − 13.1/F_d^0.902),
    F_g = g d_p (ρ_p − ρ_f) [Pa], F_d = C_D ρ_f u_sup²/2 [Pa], η = gas viscosity [Pa s], heights in m.
    ``a_decay`` is the undefined "a" of Eq 6-64 (decisions).
    """
    if d_p <= 0 or u_sup <= 0:
        return 0.0
    re = rho_g * d_p * u_sup / mu_g
    cd = choi_drag_coefficient(re)
    ar = fl.archimedes_number(d_p, rho_p, rho_g, mu_g, g=g)
    fg = g * d_p * (rho_p - rho_g)
    fd = cd * rho_g * u_sup ** 2 / 2.0
    k_h = mu_g / d_p * cd * re * math.exp(-9.12 - 0.0153 * a_decay * max(h_freeboard, 0.0))
    k_inf = mu_g / d_p * ar ** 0.5 * math.exp(6.92 - 2.11 * fg ** 0.303 - 13.1 / fd ** 0.902)
    return k_h + k_inf


# ------------------------------------------------------------------------------------------------ cyclone

def muschelknautz_constants(geom: dict, Q_gas: float, rho_g: float, mu_g: float, rho_p: float,
                            lambda_0: float = 0.005, K_main: float = 0.025) -> dict:
    """Velocity field and cut sizes of a tangential-slot cyclone by the Muschelknautz method (VDI-Wärmeatlas L3.4).

    Pure-gas wall friction λ0 and the loading constant K_main are the method's defaults. Returns the inner-vortex
    cut size ``d_star_v`` [m], the limit-loading cut size ``d_star_l`` [m] (both at the gas-only friction; the
    loading dependence of λ and the contraction coefficient is evaluated per step in :func:`cyclone_limit_loading`
    through ``d_star_l`` only), and the geometry constants.
    """
    r_o = geom["d_cyc"] / 2.0
    r_f = geom["d_vf"] / 2.0
    r_exit = geom["d_exit"] / 2.0
    b_e = geom["b_in"]
    h_e = geom["a_in"]
    h_tot = geom["h_tot"]
    h_cyl = geom["h_body"]
    h_f = geom["h_vf"]
    r_e = r_o - b_e / 2.0
    r_con = 0.5 * (r_o + r_exit)
    r_exit_eff = max(r_f, r_exit)
    beta = b_e / r_o
    h_con = h_tot - h_cyl
    h_con_eff = (r_o - r_exit_eff) / (r_o - r_exit) * h_con if r_o > r_exit else h_con
    h_sep = h_cyl + h_con_eff - h_f
    A_cyl = 2 * math.pi * r_o * h_cyl
    A_con = math.pi * (r_o + r_exit_eff) * math.sqrt((r_o - r_exit_eff) ** 2 + h_con_eff ** 2)
    A_top = math.pi * (r_o ** 2 - r_f ** 2)
    A_f = 2 * math.pi * r_f * h_f
    A_tot = A_cyl + A_con + A_f + A_top
    A_con2 = math.pi * (r_o + r_con) * math.sqrt((r_o - r_con) ** 2 + (h_con / 2) ** 2)
    A_sed = A_cyl + A_con2
    A_e1 = 2 * math.pi * r_o * h_e / 2.0
    lam = lambda_0  # gas-only wall friction for the fixed velocity field
    mu_in = 0.0
    alpha = (1 - math.sqrt(1 + 4 * ((beta / 2) ** 2 - beta / 2)
                           * math.sqrt(1 - (1 - beta ** 2) / (1 + mu_in) * (2 * beta - beta ** 2)))) / beta
    r_e_mean = r_o - 0.5 * alpha * b_e
    r_z = math.sqrt(r_e_mean * r_con)
    v_e = Q_gas / (h_e * b_e)
    w_50 = 0.5 * 0.9 * Q_gas / A_sed
    u_o = v_e * r_e / r_o / alpha
    u_f = u_o * (r_o / r_f) / (1 + lam / 2 * (A_tot / Q_gas) * u_o * math.sqrt(r_o / r_f))
    u_e = u_o * r_o / r_e_mean / (1 + lam / 2 * A_e1 / (0.9 * Q_gas) * u_o * math.sqrt(r_o / r_e_mean))
    u_con = u_o * (r_o / r_con) / (1 + lam / 2 * (A_sed / (0.9 * Q_gas)) * u_o * math.sqrt(r_o / r_con))
    z_e = u_e * u_con / r_z
    d_rho = rho_p - rho_g
    d_star_l = math.sqrt(w_50 * 18 * mu_g / (d_rho * z_e))
    d_star_v = math.sqrt(18 * mu_g * 0.9 * Q_gas / (d_rho * u_f ** 2 * 2 * math.pi * h_sep))
    return {"d_star_v": d_star_v, "d_star_l": d_star_l, "K_main": K_main, "u_f": u_f, "u_o": u_o,
            "h_sep": h_sep, "alpha": alpha}


def grade_efficiency(d_p, d_star: float, D: float = 3.0):
    """Inner-vortex grade efficiency of the Muschelknautz method: 0 below d*/D, 1 above D d*, and
    ½(1 + cos(π/2 (1 − ln(d/d*)/ln D))) between (VDI-Wärmeatlas L3.4; D = 3 for ordinary cyclones)."""
    d = np.asarray(d_p, float)
    with np.errstate(divide="ignore"):
        x = d / d_star
        mid = 0.5 * (1 + np.cos(0.5 * np.pi * (1 - np.log(np.maximum(x, 1e-300)) / np.log(D))))
    out = np.where(x < 1 / D, 0.0, np.where(x > D, 1.0, mid))
    return out


def loading_exponent(mu: float) -> float:
    """Exponent k of the limit loading μ_lim = K (d*/d_50)(10 μ)^k (VDI-Wärmeatlas L3.4)."""
    if mu < 2.2e-5:
        return 0.81
    if mu < 0.015:
        return 0.15 + 0.66 * math.exp(-((mu - 2.2e-5) / (0.015 - 2.2e-5)) ** 0.6)
    if mu <= 0.1:
        return 0.15 + 0.66 * math.exp(-((0.1 - 0.015) / (0.1 - mu)) ** 0.1 * (mu / 0.015) ** 0.6)
    return 0.15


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
