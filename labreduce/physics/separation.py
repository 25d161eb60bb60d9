"""Cyclone separation by the Muschelknautz method (VDI-Wärmeatlas L3.4), thesis §6.2.7 (Eqs 6-70 to 6-76):
velocity field and cut sizes, inner-vortex grade efficiency, the loading exponent and the limit (critical) load.

Plain SI floats in and out. The per-pass relations (:func:`loading_exponent`, :func:`limit_loading`,
:func:`separation_above_limit`, :func:`total_efficiency`) are numba-compiled from their one definition, so the
PBM's cyclone unit and Python callers use the same code.

References
----------
- Muschelknautz, U. (2019). L3.4 Zyklone zum Abscheiden fester Partikel aus Gasen. VDI-Wärmeatlas, Springer
  (critical-load model; the form used here follows the VDI method as implemented in Dyssol, see decisions).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


def muschelknautz_constants(geom: dict, Q_gas: float, rho_g: float, mu_g: float, rho_p: float,
                            lambda_0: float = 0.005, K_main: float = 0.025) -> dict:
    """Velocity field and cut sizes of a tangential-slot cyclone by the Muschelknautz method (VDI-Wärmeatlas L3.4).

    Pure-gas wall friction λ0 and the loading constant K_main are the method's defaults. Returns the inner-vortex
    cut size ``d_star_v`` [m], the limit-loading cut size ``d_star_l`` [m] (both at the gas-only friction; the
    loading dependence enters per pass through :func:`limit_loading` only), and the geometry constants.
    Geometry keys (m): d_cyc, d_vf, d_exit, b_in, a_in, h_tot, h_body, h_vf; Q_gas [m³ s⁻¹].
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
    """Inner-vortex grade efficiency η_v(d) of the Muschelknautz method [-] (VDI-Wärmeatlas L3.4).

    0 below d*/D, 1 above D d*, and ½(1 + cos(π/2 (1 − ln(d/d*)/ln D))) between; d_p and d* in m, D = 3 for
    ordinary cyclones."""
    d = np.asarray(d_p, float)
    with np.errstate(divide="ignore"):
        x = d / d_star
        mid = 0.5 * (1 + np.cos(0.5 * np.pi * (1 - np.log(np.maximum(x, 1e-300)) / np.log(D))))
    out = np.where(x < 1 / D, 0.0, np.where(x > D, 1.0, mid))
    return out


@njit(cache=True)
def loading_exponent(mu: float) -> float:
    """Exponent k of the limit loading μ_lim = K (d*/d_50)(10 μ)^k at inlet solids loading μ [kg/kg]
    (VDI-Wärmeatlas L3.4): 0.81 below 2.2e-5, 0.15 above 0.1, two exponential blends between."""
    if mu < 2.2e-5:
        return 0.81
    if mu < 0.015:
        return 0.15 + 0.66 * math.exp(-((mu - 2.2e-5) / (0.015 - 2.2e-5)) ** 0.6)
    if mu <= 0.1:
        return 0.15 + 0.66 * math.exp(-((0.1 - 0.015) / (0.1 - mu)) ** 0.1 * (mu / 0.015) ** 0.6)
    return 0.15


@njit(cache=True)
def limit_loading(K_main: float, d_star_l: float, d50: float, mu: float) -> float:
    """Limit (critical) loading μ_lim = K_main (d*_l/d_50)(10 μ)^k(μ) [kg/kg] (part of Eqs 6-70 to 6-76; VDI L3.4).

    d*_l is the limit-loading cut size and d_50 the feed's mass median [m]; μ the inlet solids loading."""
    return K_main * (d_star_l / d50) * (10.0 * mu) ** loading_exponent(mu)


@njit(cache=True)
def separation_above_limit(mu: float, mu_lim: float) -> float:
    """Fraction of the feed separated at the inlet because the loading exceeds the limit load,
    η_e = 1 − μ_lim/μ (0 at or below the limit) [-] (part of Eqs 6-70 to 6-76; VDI-Wärmeatlas L3.4)."""
    return 1.0 - mu_lim / mu if mu > mu_lim else 0.0


@njit(cache=True)
def total_efficiency(eta_e: float, eta_inner: float) -> float:
    """Grade efficiency of a class, η = η_e + (1 − η_e) η_v(d): what the inlet does not separate meets the inner
    vortex (part of Eqs 6-70 to 6-76; VDI-Wärmeatlas L3.4) [-]."""
    return eta_e + (1.0 - eta_e) * eta_inner
