"""Jet and bubbling-bed attrition laws of the thesis (Chapters 5 and 6), each written once.

The jet-attrition reduction (:mod:`labreduce.kinds.jet`), kernel evaluation (:mod:`labreduce.kernels.evaluate`)
and the population balance model (:mod:`labreduce.pbm.hydro`) call these functions. Plain SI floats or numpy
arrays in and out; the callers decide how to treat a rate below the transition velocity (clip, gate or keep the
negative line).

References
----------
- Thesis Eq 5-25 (unification line of the jet-induced rate, §5.4.1) and Eq 6-43 (the jet kernel of the PBM).
- Thesis Eq 6-54 (bubbling-bed rate, linear in the excess gas velocity; Merrick & Highley 1974, Eq 5-3).
"""
from __future__ import annotations

import numpy as np


def _operand(v):
    """Sequences become float arrays; scalars stay as given, so scalar arithmetic (Python or numpy float) is the
    callers' own, bit for bit."""
    return v if np.isscalar(v) else np.asarray(v, dtype=float)


def _value(r):
    """A float for scalar input, an array otherwise."""
    if isinstance(r, np.ndarray):
        return r if r.ndim else float(r)
    return float(r)


def unification_group(alpha_H_Kc2, rho_p, u_jet, d_or, x, y, n_or=1):
    """Abscissa of the jet unification line, X = αH/K_c² · n_or · ρ_p · u_jet^x · d_or^y (Eq 5-25 without c_jet).

    Parameters
    ----------
    alpha_H_Kc2 : float
        Breakability index αH/K_c² [m² J⁻¹].
    rho_p : float
        Particle envelope density [kg m⁻³].
    u_jet, d_or : float or array
        Orifice gas velocity [m s⁻¹] and orifice diameter [m].
    x, y : float
        Velocity and orifice exponents [-] (thesis: 2 and 1.7).
    n_or : float
        Number of orifices (the rate scales linearly, Eq 6-43).

    Returns
    -------
    X : float or array
        [m² J⁻¹ · kg m⁻³ · (m s⁻¹)^x · m^y]; m^1.7 for x = 2, y = 1.7.
    """
    return _value(alpha_H_Kc2 * n_or * rho_p * _operand(u_jet) ** x * _operand(d_or) ** y)


def jet_attrition_rate(alpha_H_Kc2, c_jet, rho_p, u_jet, d_or, x, y, n_or=1, b_jet=0.0):
    """Normalised jet-induced attrition rate, Ṙ_jet = αH/K_c² c_jet n_or ρ_p u_jet^x d_or^y − b_jet [s⁻¹].

    Eq 5-25 (the fitted unification line, intercept −b_jet) and Eq 6-43 (as printed: ``b_jet = 0``). Below the
    transition velocity (:func:`jet_transition_velocity`) the line is negative; callers clip or gate it.

    Parameters
    ----------
    alpha_H_Kc2 : float
        Breakability index αH/K_c² [m² J⁻¹].
    c_jet : float
        Slope of the unification line [s^(x−3) m^(3−x−y)].
    rho_p : float
        Particle envelope density [kg m⁻³].
    u_jet, d_or : float or array
        Orifice gas velocity [m s⁻¹] and orifice diameter [m].
    x, y : float
        Velocity and orifice exponents [-].
    n_or : float
        Number of orifices.
    b_jet : float
        Intercept of the line [s⁻¹] (0: Eq 6-43 as printed).
    """
    return _value(alpha_H_Kc2 * c_jet * n_or * rho_p * _operand(u_jet) ** x * _operand(d_or) ** y - b_jet)


def jet_transition_velocity(alpha_H_Kc2, c_jet, b_jet, rho_p, d_or, x, y, n_or=1):
    """Jet transition velocity, where the line of Eq 5-25 crosses zero [m s⁻¹] (§5.4.1, Table 5-5).

    u_jet,0 = (b_jet / (c_jet X₁))^(1/x), X₁ = αH/K_c² n_or ρ_p d_or^y the group of :func:`unification_group` at
    u_jet = 1 m s⁻¹; 13.5 m s⁻¹ at d_or = 5 mm for the thesis constants. Defined for b_jet > 0 and c_jet > 0 only:
    callers say what they return otherwise (0, NaN or ∞).

    Parameters are those of :func:`jet_attrition_rate`; ``d_or`` may be an array.
    """
    return _value((b_jet / (c_jet * unification_group(alpha_H_Kc2, rho_p, 1.0, d_or, x, y, n_or))) ** (1.0 / x))


def bubbling_bed_rate(alpha_H_Kc2, c_bb, u_sup, u_mf):
    """Normalised bubbling-bed attrition rate, Ṙ_bb = αH/K_c² c_bb (u_sup − u_mf) [s⁻¹] (Eq 6-54).

    Linear in the excess gas velocity (Merrick & Highley 1974, Eq 5-3); negative below minimum fluidisation,
    where callers clip it to zero.

    Parameters
    ----------
    alpha_H_Kc2 : float
        Breakability index αH/K_c² [m² J⁻¹].
    c_bb : float
        Bubbling-bed constant [kg m⁻¹ s⁻²].
    u_sup, u_mf : float or array
        Superficial and minimum-fluidisation velocities [m s⁻¹].
    """
    return _value(alpha_H_Kc2 * c_bb * (_operand(u_sup) - _operand(u_mf)))


def bubbling_bed_constant(R_bb, alpha_H_Kc2, u_sup, u_mf):
    """c_bb of Eq 6-54 from a measured steady rate: c_bb = Ṙ_bb / (αH/K_c² (u_sup − u_mf)) [kg m⁻¹ s⁻²]."""
    return _value(R_bb / (alpha_H_Kc2 * (_operand(u_sup) - _operand(u_mf))))
