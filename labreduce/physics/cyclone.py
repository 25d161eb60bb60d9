"""Cyclone correlations of thesis Chapter 4: particle velocity at the end of the inlet pipe, and the cyclone
attrition correlation with its transition velocity (Eqs 4-3, 4-4, 4-59 to 4-61).

Plain SI floats in and out except where a docstring says otherwise: the inlet-pipe correlation is fitted with the
particle size in micrometres (the only reading that gives physical values, see ``docs/decisions.md``).
"""
from __future__ import annotations

import numpy as np

#: Reference pipe length of Eq 4-59 [m] (thesis line 1845).
L_MAX_M = 1.0

#: Particle sizes (µm) and density (kg/m³) of the CFD-DEM data the correlation was fitted to (thesis §4.3.9.4).
INLET_PIPE_VALIDITY = {"d_p": {"min": 196.0, "max": 377.5, "unit": "um"},
                       "rho_p": {"min": 3300.0, "max": 3300.0, "unit": "kg/m^3"}}


def inlet_pipe_A(d_p_um):
    """Asymptotic velocity ratio A_p(d_p) = 1.134 d_p^−0.136 of the inlet-pipe correlation (Eq 4-60).

    Parameters
    ----------
    d_p_um : array_like
        Particle size in **micrometres** (the thesis does not state the unit; only µm gives v_p/u < 1).

    Returns
    -------
    ndarray or float
        A_p [-].
    """
    d = np.asarray(d_p_um, dtype=float)
    return 1.134 * d ** -0.136


def inlet_pipe_B(d_p_um):
    """Half-saturation length ratio B_p(d_p) = 1.186e-4 d_p^1.181 of the inlet-pipe correlation (Eq 4-61).

    ``d_p_um`` in micrometres; B_p is dimensionless (a length in units of L_max).
    """
    d = np.asarray(d_p_um, dtype=float)
    return 1.186e-4 * d ** 1.181


def inlet_pipe_particle_velocity(u_gas, d_p_um, L, L_max=L_MAX_M):
    """Particle velocity at distance L along the cyclone inlet pipe (Eq 4-59, Michaelis-Menten form).

    v_p = u · A_p(d_p) (L/L_max) / (B_p(d_p) + L/L_max)

    Parameters
    ----------
    u_gas : array_like
        Gas inlet velocity u_cyc,in [m/s].
    d_p_um : array_like
        Particle size [µm].
    L : array_like
        Distance from the feed point along the inlet pipe [m] (the rig's pipe is 0.33 m; Table 6-4 says 0.35 m).
    L_max : float
        Reference length, 1 m (thesis line 1845).

    Returns
    -------
    ndarray or float
        Particle velocity [m/s].

    Notes
    -----
    Fitted to CFD-DEM particle velocities for F-CLC (3300 kg/m³, 196-377.5 µm); it ignores solids loading and
    density, so it applies only to similar particles (thesis line 1845). At L = L_max it is Eq 6-25.
    """
    lam = np.asarray(L, dtype=float) / L_max
    v = np.asarray(u_gas, dtype=float) * inlet_pipe_A(d_p_um) * lam / (inlet_pipe_B(d_p_um) + lam)
    return float(v) if np.ndim(v) == 0 else v


#: Exponents of the lumped group of Fig 4-13 / Eq 4-3: u³, d_p⁻¹, μ^−0.2 (the rounded Table 4-2 indices).
LUMP_EXPONENTS = {"u": 3.0, "d": -1.0, "mu": -0.2}

#: Table 4-2 (this work, washed F-CLC): one-variable power indices of the mean extent per pass.
THESIS_EXPONENTS = {"u": 2.75, "mu": -0.21, "d": -0.87}


def lumped_group(u_gas, d_p, mu, breakability, exponents=None):
    """Cyclone lumped attrition group X = (αH/K_c²) u³ / (d_p μ^0.2) of Fig 4-13 [m²/(kg s)] (Eq 4-3).

    Parameters
    ----------
    u_gas : array_like
        Gas inlet velocity [m/s].
    d_p : array_like
        Particle size [m].
    mu : array_like
        Solids loading [kg solids / kg gas] (Eq 4-2).
    breakability : float
        Single-particle breakability index αH/K_c² [m²/J] (Table 3-3: 2.69e-5 for washed F-CLC).
    exponents : dict, optional
        ``{"u": e_u, "d": e_d, "mu": e_μ}`` for X = αH/K_c² u^e_u d_p^e_d μ^e_μ (a kernel with other fitted
        indices); None: Eq 4-3's u³ / (d_p μ^0.2), written as the thesis writes it.
    """
    if exponents is None:
        return (breakability * np.asarray(u_gas, float) ** 3
                / (np.asarray(d_p, float) * np.asarray(mu, float) ** 0.2))
    return (breakability * np.asarray(u_gas, float) ** exponents["u"] * np.asarray(d_p, float) ** exponents["d"]
            * np.asarray(mu, float) ** exponents["mu"])


def cyclone_extent(u_gas, d_p, mu, breakability, c_cyc, b_cyc=0.0, exponents=None, clip: bool = True):
    """Extent of attrition per cyclone pass, R = c_cyc X − b_cyc, zero at or below u_cyc,0 (Eqs 4-3, 4-4, 6-69).

    Parameters
    ----------
    u_gas, d_p, mu, breakability, exponents
        As in :func:`lumped_group` (SI; d_p in m).
    c_cyc : float
        Cyclone attrition index, slope of the line [kg s/m²] (Table 6-4: 1.67e-6).
    b_cyc : float
        Constant term of the line, dimensionless (Table 6-4: 4.95e-5, printed "s⁻¹"). Eq 4-3 as printed omits
        it (b_cyc = 0); the fitted line of Fig 4-13 has it. See ``docs/decisions.md``.
    clip : bool
        Zero below the transition velocity instead of a negative extent.

    Returns
    -------
    ndarray or float
        R [-].
    """
    r = c_cyc * np.asarray(lumped_group(u_gas, d_p, mu, breakability, exponents)) - b_cyc
    if clip:
        r = np.maximum(r, 0.0)
    return float(r) if np.ndim(r) == 0 else r


def transition_velocity(d_p, mu, breakability, c_cyc, b_cyc, exponents=None):
    """Cyclone transition velocity u_cyc,0 where the line R = c_cyc X − b_cyc crosses zero (Eq 4-4).

    u_cyc,0 = (b_cyc d_p μ^0.2 / (αH/K_c² c_cyc))^(+1/3);  with other indices
    u_cyc,0 = (b_cyc / (c_cyc αH/K_c² d_p^e_d μ^e_μ))^(1/e_u)

    The thesis prints the exponent as −1/3; only +1/3 is the zero of the fitted line (and gives ≈ 6.4 m/s for
    355-400 µm at μ = 0.1, consistent with attrition vanishing near 12 m/s). See ``docs/decisions.md``.

    Parameters
    ----------
    d_p : array_like
        Particle size [m].
    mu : array_like
        Solids loading [-].
    breakability, c_cyc, b_cyc, exponents : float
        As in :func:`cyclone_extent`.

    Returns
    -------
    ndarray or float
        u_cyc,0 [m/s]; NaN where b_cyc/c_cyc ≤ 0 (a line through or above the origin has no threshold; the
        kernel evaluation reports 0 there, attrition at any velocity).
    """
    if exponents is None:
        arg = b_cyc * np.asarray(d_p, float) * np.asarray(mu, float) ** 0.2 / (breakability * c_cyc)
        with np.errstate(invalid="ignore"):
            u0 = np.where(arg > 0, np.cbrt(np.where(arg > 0, arg, 1.0)), np.nan)
    else:
        base = b_cyc / (c_cyc * breakability * np.asarray(d_p, float) ** exponents["d"]
                        * np.asarray(mu, float) ** exponents["mu"])
        with np.errstate(invalid="ignore"):
            u0 = np.where(base > 0, np.where(base > 0, base, 1.0) ** (1.0 / exponents["u"]), np.nan)
    return float(u0) if np.ndim(u0) == 0 else u0
