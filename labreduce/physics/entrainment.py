"""Bed expansion and particle entrainment of Choi et al. (1999), thesis §6.2.5 (Eqs 6-32, 6-63 to 6-68).

Plain SI floats in and out. :func:`bed_height_ratio` is also compiled by numba (:data:`bed_height_ratio_compiled`)
for the PBM's bed unit, which evaluates it every step; the entrainment constants are computed once per schedule
segment in Python.

References
----------
- Choi, J.-H., Chang, I.-Y., Shun, D.-W., Yi, C.-K., Son, J.-E., Kim, S.-D. (1999). Correlation on the particle
  entrainment rate in gas fluidized beds. Ind. Eng. Chem. Res. 38, 2491-2496.
"""
from __future__ import annotations

import math

from numba import njit

from labreduce.physics.fluidisation import G_PBM, archimedes_number


def bed_height_ratio(u_mf: float, u_sup: float) -> float:
    """h_bed,mf / h_bed = 1 − (1 − u_mf/u_sup)^((1.06 u_mf + 1)/(1.06 u_mf)) (Eq 6-32, Choi et al. 1999).

    Parameters
    ----------
    u_mf, u_sup : float
        Minimum fluidisation and superficial gas velocity [m s⁻¹] (the correlation is dimensional, in m/s).

    Returns
    -------
    float
        The ratio [-]; 1 (no expansion) when u_sup ≤ u_mf.
    """
    if u_sup <= u_mf or u_mf <= 0:
        return 1.0
    return 1.0 - (1.0 - u_mf / u_sup) ** ((1.06 * u_mf + 1.0) / (1.06 * u_mf))


#: :func:`bed_height_ratio` compiled by numba for the PBM's bed unit (one definition, two callers)
bed_height_ratio_compiled = njit(cache=True)(bed_height_ratio)


def choi_drag_coefficient(re: float) -> float:
    """Drag coefficient C_D of the Choi et al. (1999) entrainment model (Eq 6-65) at particle Reynolds number Re.

    24/Re (Re ≤ 5.8), 10/Re^0.5 (Re ≤ 540), 0.43 above."""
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
    ``a_decay`` is the undefined "a" of Eq 6-64 (decisions). Zero for d_p ≤ 0 or u_sup ≤ 0.
    """
    if d_p <= 0 or u_sup <= 0:
        return 0.0
    re = rho_g * d_p * u_sup / mu_g
    cd = choi_drag_coefficient(re)
    ar = archimedes_number(d_p, rho_p, rho_g, mu_g, g=g)
    fg = g * d_p * (rho_p - rho_g)
    fd = cd * rho_g * u_sup ** 2 / 2.0
    k_h = mu_g / d_p * cd * re * math.exp(-9.12 - 0.0153 * a_decay * max(h_freeboard, 0.0))
    k_inf = mu_g / d_p * ar ** 0.5 * math.exp(6.92 - 2.11 * fg ** 0.303 - 13.1 / fd ** 0.902)
    return k_h + k_inf
