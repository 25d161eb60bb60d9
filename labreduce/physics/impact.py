"""Single-particle impact breakage of thesis Chapter 3 (Ghadiri and Zhang 2002 chipping): the impact group, the
chipping line and its transition velocity (Eqs 3-5, 3-13, 3-14; inclined impacts Eqs 4-45, 4-46).

Plain SI floats or numpy arrays in and out: kg m⁻³, m, m s⁻¹, rad, J m⁻². Every reduction (impact, DEM) and the
kernel evaluation call these functions, so each equation is written once.
"""
from __future__ import annotations

import numpy as np


def impact_group(rho_p, d_p, v_p, theta=np.pi / 2):
    """Impact group X = ρ_p d_p v_p² sin θ [J m⁻²], the abscissa of the chipping line (Eqs 3-5, 3-13).

    Parameters
    ----------
    rho_p : array_like
        Particle (envelope) density [kg m⁻³].
    d_p : array_like
        Representative particle size [m].
    v_p : array_like
        Impact velocity [m s⁻¹].
    theta : array_like
        Impact angle to the target plane [rad]; π/2 is a normal impact.

    Returns
    -------
    ndarray
        X [J m⁻²].
    """
    return np.asarray(rho_p, float) * np.asarray(d_p, float) * np.asarray(v_p, float) ** 2 * np.sin(theta)


def chipping_extent(breakability, b_sp, rho_p, d_p, v_p, theta=np.pi / 2, clip: bool = True):
    """Extent of breakage of one impact on the chipping line, R = (αH/K_c²) X − b_sp (Eqs 3-13/3-14, 4-45).

    Parameters
    ----------
    breakability : array_like
        Breakability index αH/K_c², the slope of the line [m² J⁻¹].
    b_sp : array_like
        Magnitude of the negative R-axis intercept [-] (0: Eq 4-45 as printed, the line through the origin).
    rho_p, d_p, v_p, theta
        As in :func:`impact_group` (SI).
    clip : bool
        Zero at or below the transition velocity v_p0 (the thesis's v_p > v_p0 condition) instead of the
        negative line.

    Returns
    -------
    ndarray
        R [-].

    References
    ----------
    Ghadiri and Zhang (2002), Chem. Eng. Sci. 57, 3659-3669; thesis Chapter 3.
    """
    r = np.asarray(breakability, float) * impact_group(rho_p, d_p, v_p, theta) - np.asarray(b_sp, float)
    return np.maximum(r, 0.0) if clip else r


def transition_velocity(breakability, b_sp, rho_p, d_p, theta=np.pi / 2):
    """Transition velocity from no breakage to chipping, where the line R = (αH/K_c²) X − b_sp crosses zero.

    v_p0 = √( b_sp / (αH/K_c² · ρ_p · d_p · sin θ) )   [m s⁻¹]   (Eq 3-14; Eq 4-46 for inclined impacts)

    Parameters
    ----------
    breakability : array_like
        αH/K_c² [m² J⁻¹].
    b_sp : array_like
        Magnitude of the negative intercept of the line [-].
    rho_p, d_p, theta
        As in :func:`impact_group` (SI, θ in rad).

    Returns
    -------
    ndarray
        v_p0 [m s⁻¹]: 0 for b_sp = 0 (the line through the origin chips at any velocity), NaN for b_sp < 0 (no
        real root), inf for θ = 0 (a grazing contact never chips). Callers that report "no transition velocity"
        for b_sp ≤ 0 mask it themselves.
    """
    denom = np.asarray(breakability, float) * np.asarray(rho_p, float) * np.asarray(d_p, float) * np.sin(theta)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.sqrt(np.asarray(b_sp, float) / denom)
