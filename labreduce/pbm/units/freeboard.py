"""Freeboard unit: entrainment of the bed classes into the freeboard (Choi et al. 1999, thesis Eqs 6-63 to 6-68);
the freeboard dead time (Eq 6-27) is a :mod:`~labreduce.pbm.units.deadtime` line.

A class of mass m_i is entrained at K*_i A m_i / M_bed per second. The thesis scheme removes the explicit
fraction q = K*_i A Δt/M (clipped to the class); the fast scheme the exact integral, and for a quasi-steady
circulation loop with return fraction r_i the exact E = m q (1 − e^(−q(1−r)))/(q(1−r)). In a single quasi-steady
pass (:mod:`labreduce.pbm.flowsheet`) E is the step's whole throughput and may exceed m (q ≫ 1: the class meets
the freeboard many times per step); the bed is debited E and credited the loop's return in the same step.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from labreduce.pbm.units.classes import cbrt_pos
from labreduce.physics.entrainment import choi_entrainment_constant


class FreeboardParams(NamedTuple):
    """k_entr: K*_i A per class [kg s⁻¹] (zero for classes that are not elutriated); exponential: fast scheme;
    single_pass: a quasi-steady loop is run as one pass per step carrying the step's whole throughput
    (``simulation.loop = "single_pass"``) instead of sub-cycles of at most one pass (``"subcycled"``)."""

    k_entr: np.ndarray
    exponential: bool
    single_pass: bool = False


def entrainment_coefficients(model, st, ne: int) -> np.ndarray:
    """K*_i A [kg/s per unit mass fraction] at class midpoints (Eqs 6-63 to 6-68); zero where v_t(d) ≥ u_sup."""
    bed = model.cfg.bed
    out = np.zeros(ne)
    if bed["entrainment"] == "none":
        return out
    rho_p = model.cfg.material["rho_p"]
    h_free = max(bed["h_tot"] - st.h_bed, 0.0)
    for i, d in enumerate(model.mid[:ne]):
        if d < st.d_max_elut and d > 0:
            out[i] = choi_entrainment_constant(d, st.u_sup, rho_p, model.rho_g, model.mu_g, h_free,
                                               bed["choi_a"]) * model.area
    return out


def parameters(model, st, scheme: str, ne: int) -> FreeboardParams:
    """:class:`FreeboardParams` of a :class:`~labreduce.pbm.model.SegmentSetup` ``st``."""
    return FreeboardParams(entrainment_coefficients(model, st, ne), scheme == "fast",
                           scheme == "fast" and model.cfg.simulation.get("loop", "subcycled") == "single_pass")


@njit(cache=True)
def max_rate(p, ne):
    """Largest K*_i A [kg s⁻¹] (sets the loop sub-cycling of the fast scheme)."""
    qmax = 0.0
    for i in range(ne):
        if p.k_entr[i] > qmax:
            qmax = p.k_entr[i]
    return qmax


@njit(cache=True)
def entrain(p, bed_m, bed_n, rfrac, Mb, dts, loop_qs, s_m, s_n, ne):
    """Move the entrained part of each class from the bed into (s_m, s_n) over ``dts`` [s].

    Returns (mass [kg], Σ m/d [kg m⁻¹], Σ m d [kg m], clipped class updates) of the entrained stream."""
    e_tot = 0.0
    e_s = 0.0
    e_d = 0.0
    nclip = 0
    k_entr = p.k_entr
    for i in range(ne):
        phi = 0.0
        if Mb > 0.0 and k_entr[i] > 0.0 and bed_m[i] > 0.0:
            q = k_entr[i] * dts / Mb
            if p.exponential:
                # exact for a constant return fraction r of the (quasi-steady) loop: the class meets
                # the freeboard q/dts per second and loses (1 - r) of what is entrained
                lam = q * (1.0 - rfrac[i]) if loop_qs else q
                if lam > 1e-12:
                    phi = q * (1.0 - math.exp(-lam)) / lam
                else:
                    phi = q
                if phi > 1.0 and not (loop_qs and p.single_pass):
                    phi = 1.0  # (a single quasi-steady pass carries the step's throughput, which may exceed m)
            else:
                phi = q
                if phi > 1.0:
                    phi = 1.0
                    nclip += 1
        s_m[i] = bed_m[i] * phi
        s_n[i] = bed_n[i] * phi
        bed_m[i] -= s_m[i]
        bed_n[i] -= s_n[i]
        if s_m[i] > 0.0:
            d = cbrt_pos(s_m[i] / s_n[i])
            e_tot += s_m[i]
            e_s += s_m[i] / d
            e_d += s_m[i] * d
    return e_tot, e_s, e_d, nclip
