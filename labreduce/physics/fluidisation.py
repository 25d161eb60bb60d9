"""Fluidised-bed design relations of thesis Chapter 5 (§5.3.1) and Chapter 6: gas properties, terminal velocity,
minimum fluidisation, transport disengaging height and the jet penetration length.

All functions take and return plain SI floats (m, kg m⁻³, Pa s, m s⁻¹, K, Pa).

References
----------
- Baeyens, J. & Geldart, D. (1986). "Solids mixing", in *Gas Fluidization Technology*, Wiley (u_mf correlation,
  Eq 5-22 of the thesis).
- Merry, J. M. D. (1975). Penetration of vertical jets into fluidized beds. *AIChE J.* 21(3), 507-510 (Eq 5-21).
- Sciazko, M. et al. (1991), TDH correlation as cited and printed in the thesis §5.3.1 (Eq 5-19); the thesis text
  gives no bibliographic details.
- Tilton, J. N. (2008). Fluid and particle dynamics, in *Perry's Chemical Engineers' Handbook*, 8th ed., §6
  (terminal velocity, Eqs 5-16..5-18).
- White, F. M. (2006). *Viscous Fluid Flow*, 3rd ed., Table 1-2 (Sutherland constants for air and N₂).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

G = 9.81  # m s^-2; the thesis uses 9.81 in Ch. 5 and 9.8 in Ch. 6 tables
G_PBM = 9.8  # m s^-2, the g of Ch. 6 (Tables 6-2/6-4), used by the PBM
R_GAS = 8.314462618  # J mol^-1 K^-1
ROOM_T = 298.15  # K; Ch. 6 Table 6-2 states "room" as 25 °C
ATM = 101325.0  # Pa

# molar mass [kg/mol], Sutherland mu0 [Pa s] at T0 = 273.15 K, Sutherland constant S [K] (White 2006, Table 1-2)
_GASES = {
    "air": (0.0289647, 1.716e-5, 110.4),
    "n2": (0.0280134, 1.663e-5, 107.0),
    "nitrogen": (0.0280134, 1.663e-5, 107.0),
}


def gas_properties(gas: str = "air", T: float = ROOM_T, P: float = ATM) -> tuple[float, float]:
    """Density and dynamic viscosity of the fluidising gas.

    Ideal-gas density ρ = P M / (R T); Sutherland's law μ = μ₀ (T/T₀)^{3/2} (T₀ + S)/(T + S). The thesis gives no
    gas properties in Ch. 5 (spec §11 item 13); these forms are standard (White 2006, Table 1-2).

    Parameters
    ----------
    gas : {"air", "N2"}
        Gas name (case-insensitive; "nitrogen" is accepted).
    T : float
        Temperature [K] (default 298.15 K, the "room" of Ch. 6 Table 6-2).
    P : float
        Absolute pressure [Pa].

    Returns
    -------
    rho : float
        Density [kg m⁻³] (air at 25 °C, 1 atm: 1.184).
    mu : float
        Dynamic viscosity [Pa s] (air at 25 °C: 1.837e-5).
    """
    key = str(gas).strip().lower()
    if key not in _GASES:
        raise ValueError(f"unknown gas '{gas}'; known: air, N2")
    if not (T > 0 and P > 0):
        raise ValueError("temperature and pressure must be positive (K, Pa)")
    M, mu0, S = _GASES[key]
    rho = P * M / (R_GAS * T)
    mu = mu0 * (T / 273.15) ** 1.5 * (273.15 + S) / (T + S)
    return float(rho), float(mu)


def drag_coefficient(Re: float) -> float:
    """Sphere drag coefficient, thesis Eq 5-17 (Tilton 2008).

    C_D = 24/Re (Re < 0.1); (24/Re)(1 + 0.14 Re^0.7) (0.1 ≤ Re < 1000); 0.445 (Re ≥ 1000). The thesis leaves the
    boundaries and Re > 3.5e5 unspecified: the boundaries are taken by the upper branch and the Newton value is kept
    above 3.5e5 (the caller is told through :class:`TerminalVelocity`).
    """
    if Re <= 0:
        raise ValueError("Reynolds number must be positive")
    if Re < 0.1:
        return 24.0 / Re
    if Re < 1000.0:
        return 24.0 / Re * (1.0 + 0.14 * Re ** 0.7)
    return 0.445


@dataclass
class TerminalVelocity:
    """Result of :func:`terminal_velocity_result`: v_p,∞, its Reynolds number, C_D and the iteration count."""

    velocity: float
    reynolds: float
    drag_coefficient: float
    iterations: int
    regime: str


def terminal_velocity_result(d_p: float, rho_p: float, rho_g: float, mu_g: float, g: float = G,
                             tol: float = 1e-12, max_iter: int = 500) -> TerminalVelocity:
    """Terminal settling velocity by fixed-point iteration of Eqs 5-16 to 5-18 (see :func:`terminal_velocity`)."""
    if not (d_p > 0 and rho_p > rho_g > 0 and mu_g > 0):
        raise ValueError("need d_p > 0, rho_p > rho_g > 0 and mu_g > 0 (SI units)")
    u = g * d_p ** 2 * (rho_p - rho_g) / (18.0 * mu_g)  # Stokes start
    for it in range(1, max_iter + 1):
        Re = rho_g * d_p * u / mu_g  # Eq 5-18 with d_p = d_p,inf and u_sup = v_p,inf
        cd = drag_coefficient(Re)
        u_new = np.sqrt(4.0 * g * d_p * (rho_p - rho_g) / (3.0 * rho_g * cd))  # Eq 5-16
        if abs(u_new - u) <= tol * u_new:
            u = float(u_new)
            break
        # damping keeps the iteration from cycling across the discontinuous C_D branch boundaries
        u = 0.5 * (u + u_new) if it > 50 else float(u_new)
    else:
        raise ArithmeticError("terminal velocity iteration did not converge (Re at a C_D branch boundary?)")
    Re = rho_g * d_p * u / mu_g
    regime = "Stokes" if Re < 0.1 else "intermediate" if Re < 1000 else "Newton" if Re < 3.5e5 else \
        "beyond Eq 5-17 (Re > 3.5e5)"
    return TerminalVelocity(u, float(Re), drag_coefficient(Re), it, regime)


def terminal_velocity(d_p: float, rho_p: float, rho_g: float, mu_g: float, g: float = G) -> float:
    """Terminal velocity v_p,∞ of a sphere, iterating thesis Eqs 5-16 to 5-18.

    .. math:: v_{p,\\infty} = \\sqrt{4 g d_{p,\\infty} (\\rho_p - \\rho_f) / (3 \\rho_f C_D)}  \\quad (5\\text{-}16)

    with C_D(Re) from Eq 5-17 and Re = ρ_f d_p v/μ_f (Eq 5-18). The equations are implicit in v; they are
    iterated from the Stokes velocity to a relative change of 1e-12.

    Parameters
    ----------
    d_p : float
        Particle diameter [m] (d_p,∞ = 53e-6 in EXP 1/2).
    rho_p, rho_g : float
        Particle (envelope) and gas density [kg m⁻³].
    mu_g : float
        Gas viscosity [Pa s].

    Returns
    -------
    float
        v_p,∞ [m s⁻¹]; 0.243 for 53 µm F-CLC (3300 kg m⁻³) in air at 25 °C (Table 5-3 u_sup).
    """
    return terminal_velocity_result(d_p, rho_p, rho_g, mu_g, g=g).velocity


def archimedes_number(d_p: float, rho_p: float, rho_g: float, mu_g: float, g: float = G) -> float:
    """Archimedes number Ar = g d_p³ ρ_f (ρ_p − ρ_f)/μ_f², thesis Eq 5-20 (dimensionless)."""
    return g * d_p ** 3 * rho_g * (rho_p - rho_g) / mu_g ** 2


#: exponent of d_p in the Baeyens & Geldart correlation (Eq 5-22)
BG_SIZE_EXPONENT = 1.8


def _baeyens_geldart_terms(rho_p, rho_g, mu_g, g):
    """Numerator (ρ_p − ρ_f)^0.934 g^0.934 and denominator 1110 μ_f^0.87 ρ_f^0.066 of Eq 5-22 (corrected)."""
    return (rho_p - rho_g) ** 0.934 * g ** 0.934, 1110.0 * mu_g ** 0.87 * rho_g ** 0.066


def u_mf_baeyens_geldart(d_p: float, rho_p: float, rho_g: float, mu_g: float, g: float = G) -> float:
    """Minimum fluidisation velocity by Baeyens & Geldart (1986), thesis Eq 5-22 with its typo corrected.

    .. math:: u_{mf} = \\frac{(\\rho_p-\\rho_f)^{0.934} g^{0.934} d_p^{1.8}}{1110\\, \\mu_f^{0.87} \\rho_f^{0.066}}

    The thesis prints the ρ_f exponent as 0.006 and the constant as 0.0009; the original correlation has 0.066 and
    1/1110 (= 0.000901). Recorded in docs/decisions.md.

    Parameters
    ----------
    d_p : float
        Bed Sauter mean diameter [m] (262e-6 F-CLC, 160e-6 E-CLC in Ch. 5; 294.7e-6 in Ch. 6 Table 6-4).
    rho_p, rho_g, mu_g : float
        Particle and gas density [kg m⁻³], gas viscosity [Pa s].

    Returns
    -------
    float
        u_mf [m s⁻¹] (0.069 F-CLC, Table 5-2; 0.086 for 294.7 µm, Table 6-4).
    """
    num, den = _baeyens_geldart_terms(rho_p, rho_g, mu_g, g)
    return num * d_p ** BG_SIZE_EXPONENT / den


def u_mf_coefficient(rho_p: float, rho_g: float, mu_g: float, g: float = G) -> float:
    """Size-independent factor C of Eq 5-22, u_mf = C d_p^1.8 [m^-0.8 s^-1] (Baeyens & Geldart 1986).

    The PBM evaluates u_mf every step as :func:`u_mf_from_coefficient` ``(C, d32)``; C depends only on the
    material and the gas, so it is computed once per run."""
    num, den = _baeyens_geldart_terms(rho_p, rho_g, mu_g, g)
    return num / den


@njit(cache=True)
def u_mf_from_coefficient(coefficient: float, d_p: float) -> float:
    """u_mf = C d_p^1.8 [m s⁻¹] (Eq 5-22) with C from :func:`u_mf_coefficient` and d_p [m]; numba-compiled."""
    return coefficient * d_p ** BG_SIZE_EXPONENT


@dataclass
class FluidisationCurve:
    """Result of :func:`u_mf_from_curve`: the fixed-bed line, the fluidised-bed line and their intersection."""

    u_mf: float  # m/s
    fixed_slope: float  # Pa / (m/s)
    fixed_intercept: float  # Pa
    fluidised_slope: float
    fluidised_intercept: float
    n_fixed: int
    n_fluidised: int
    sse: float

    def fixed_line(self, u):
        return self.fixed_slope * np.asarray(u, float) + self.fixed_intercept

    def fluidised_line(self, u):
        return self.fluidised_slope * np.asarray(u, float) + self.fluidised_intercept

    def to_dict(self) -> dict:
        return {"u_mf_m_s": self.u_mf, "fixed_slope_Pa_per_m_s": self.fixed_slope,
                "fixed_intercept_Pa": self.fixed_intercept, "fluidised_slope_Pa_per_m_s": self.fluidised_slope,
                "fluidised_intercept_Pa": self.fluidised_intercept, "n_fixed": self.n_fixed,
                "n_fluidised": self.n_fluidised}


def u_mf_from_curve(u, dp, min_points: int = 2) -> FluidisationCurve:
    """u_mf from a fluidisation curve: intersection of the fixed-bed and fluidised-bed lines (thesis §5.3.1).

    The points (sorted by u) are split at every admissible break; a straight line is fitted by least squares to
    each side and the split with the smallest total squared residual is kept, among splits where the fixed-bed line
    rises and the fluidised-bed line is less than half as steep (a plateau). u_mf is where the two lines cross.
    This is the usual reading of "the intercept of the curve of the fixed bed pressure drop with that of the
    fluidised bed" (Kunii & Levenspiel 1991, Fig. 3.4).

    Parameters
    ----------
    u : array_like
        Superficial velocity [m s⁻¹].
    dp : array_like
        Bed pressure drop ΔP₂ [Pa].
    min_points : int
        Minimum points on each line (≥ 2).

    Returns
    -------
    FluidisationCurve
    """
    u = np.asarray(u, float)
    dp = np.asarray(dp, float)
    if u.shape != dp.shape or u.ndim != 1:
        raise ValueError("u and dp must be 1-D arrays of equal length")
    order = np.argsort(u)
    u, dp = u[order], dp[order]
    k = max(2, int(min_points))
    if len(u) < 2 * k:
        raise ValueError(f"a fluidisation curve needs at least {2 * k} points")
    best = None
    for i in range(k, len(u) - k + 1):
        a = np.polyfit(u[:i], dp[:i], 1)
        b = np.polyfit(u[i:], dp[i:], 1)
        sse = float(np.sum((np.polyval(a, u[:i]) - dp[:i]) ** 2) + np.sum((np.polyval(b, u[i:]) - dp[i:]) ** 2))
        if a[0] <= 0 or b[0] >= 0.5 * a[0]:
            continue  # the fixed-bed line must rise, and the fluidised line be a plateau (far flatter)
        if best is None or sse < best[0]:
            best = (sse, i, a, b)
    if best is None:
        raise ValueError("no break found: the pressure drop does not level off")
    sse, i, a, b = best
    umf = float((b[1] - a[1]) / (a[0] - b[0]))
    return FluidisationCurve(umf, float(a[0]), float(a[1]), float(b[0]), float(b[1]), i, len(u) - i, sse)


def transport_disengaging_height(h_bed: float, d_p: float, u: float, rho_p: float, rho_g: float,
                                 mu_g: float, g: float = G) -> float:
    """Transport disengaging height by Sciazko et al. (1991), thesis Eq 5-19.

    .. math:: TDH = 1500\\, h_{bed}\\, Re_p / Ar

    with Re_p = ρ_f d_p u/μ_f (Eq 5-18) and Ar from Eq 5-20. Following the thesis, d_p is the bed Sauter mean and u
    the superficial velocity *at the expansion section* of the column (u_sup·(A_col/A_exp)); the thesis's TDH
    values (0.260, 0.600 m) cannot be reproduced without that geometry (spec §5).

    Parameters
    ----------
    h_bed : float
        Bed height [m].
    d_p : float
        Bed Sauter mean diameter [m].
    u : float
        Gas velocity at the expansion section [m s⁻¹].
    rho_p, rho_g, mu_g : float
        Densities [kg m⁻³] and gas viscosity [Pa s].

    Returns
    -------
    float
        TDH [m].
    """
    re = rho_g * d_p * u / mu_g
    return 1500.0 * h_bed * re / archimedes_number(d_p, rho_p, rho_g, mu_g, g=g)


def merry_jet_height(d_or: float, u_jet: float, rho_g: float, rho_p: float, d_p: float, g: float = G) -> float:
    """Vertical jet penetration length by Merry (1975), standard form (thesis Eq 5-21 as corrected).

    .. math:: \\frac{h_{jet}}{d_{or}} = 5.2 \\left(\\frac{\\rho_f d_{or}}{\\rho_p d_p}\\right)^{0.3}
              \\left[1.3 \\left(\\frac{u_{jet}^2}{g d_{or}}\\right)^{0.2} - 1\\right]

    The printed Eq 5-21 lacks the 0.2 exponent and has d_p in the Froude group, which gives jets thousands of
    metres long; this standard form reproduces Table 5-3 within 0.5 % (ρ_f 1.2, d_p 262 µm, ρ_p 3300).

    Parameters
    ----------
    d_or : float
        Orifice diameter [m].
    u_jet : float
        Orifice gas velocity [m s⁻¹].
    rho_g, rho_p : float
        Gas and particle density [kg m⁻³].
    d_p : float
        Bed particle (Sauter mean) diameter [m].

    Returns
    -------
    float
        h_jet [m] (0 for u_jet = 0; negative below the velocity where the bracket vanishes, which the PBM
        clips to 0).

    The PBM calls the numba-compiled :data:`merry_jet_height_compiled` of this same definition.
    """
    if u_jet <= 0:
        return 0.0
    froude = u_jet ** 2 / (g * d_or)
    return float(d_or * 5.2 * (rho_g * d_or / (rho_p * d_p)) ** 0.3 * (1.3 * froude ** 0.2 - 1.0))


#: :func:`merry_jet_height` compiled by numba for the PBM's bed unit (one definition, two callers)
merry_jet_height_compiled = njit(cache=True)(merry_jet_height)


def orifice_flow(u_jet: float, d_or: float, n_or: int = 1) -> float:
    """Jet volumetric flow Q_jet = n_or u_jet π d_or²/4 [m³ s⁻¹] (Tables 5-3/5-4)."""
    return float(n_or * u_jet * np.pi * d_or ** 2 / 4.0)


def column_area(d_bed: float) -> float:
    """Column cross-section π d_bed²/4 [m²]."""
    return float(np.pi * d_bed ** 2 / 4.0)
