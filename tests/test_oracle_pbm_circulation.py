"""Independent oracles for the PBM circulation units (issue 22): Choi entrainment and the freeboard unit, the
Muschelknautz separation and cyclone attrition of the cyclone unit, mass and number conservation per unit.

Truths are written here from the thesis (Eqs 6-63 to 6-76, spec ch6 §2.10 to §2.13), from Choi et al. (1999) as
printed in the thesis, and from the Muschelknautz method (VDI-Wärmeatlas L3.4: inner-vortex grade efficiency,
limit loading); labreduce provides only the functions under test.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from labreduce.pbm.units import cyclone, freeboard
from labreduce.pbm.units.classes import size_grid
from labreduce.physics import entrainment, separation

UM = 1e-6


# ----------------------------------------------------------------------------- Choi et al. (1999), Eqs 6-63 to 6-68

def choi(d, u, rho_p, rho_g, mu, h_free, a=1.0, g=9.8):
    """K* = K*_h + K*_∞ [kg m⁻² s⁻¹], η = gas viscosity (spec §2.10), written from the printed equations."""
    re = rho_g * d * u / mu
    cd = 24 / re if re <= 5.8 else (10 / math.sqrt(re) if re <= 540 else 0.43)
    ar = g * d ** 3 * rho_g * (rho_p - rho_g) / mu ** 2
    fg = g * d * (rho_p - rho_g)
    fd = cd * rho_g * u ** 2 / 2
    kh = mu / d * cd * re * math.exp(-9.12 - 0.0153 * a * h_free)
    kinf = mu / d * math.sqrt(ar) * math.exp(6.92 - 2.11 * fg ** 0.303 - 13.1 / fd ** 0.902)
    return kh + kinf


@pytest.mark.parametrize("d_um", [5.0, 20.0, 53.0, 120.0, 400.0])
@pytest.mark.parametrize("u", [0.139, 0.243, 1.0])
def test_choi_entrainment_constant_against_the_printed_correlation(d_um, u):
    """Every drag branch of Eq 6-65 (Re from 0.04 to 30) and both fluxes of Eqs 6-64/6-66."""
    args = (d_um * UM, u, 3300.0, 1.184, 1.849e-5, 0.743)
    assert entrainment.choi_entrainment_constant(*args, 1.0, 9.8) == pytest.approx(choi(*args), rel=1e-12)


def test_choi_flux_falls_with_size_and_freeboard_height():
    """Physical shape of the correlation: finer particles and shorter freeboards entrain more."""
    k = [entrainment.choi_entrainment_constant(d * UM, 0.243, 3300.0, 1.184, 1.849e-5, 0.743) for d in (10, 30, 53)]
    assert k[0] > k[1] > k[2] > 0
    lo, hi = (entrainment.choi_entrainment_constant(20 * UM, 0.243, 3300.0, 1.184, 1.849e-5, h) for h in (0.1, 2.0))
    assert lo > hi


@pytest.mark.parametrize("u_mf,u_sup", [(0.02, 0.243), (0.086, 0.139), (0.069, 0.3)])
def test_bed_height_ratio_is_eq_6_32(u_mf, u_sup):
    expect = 1 - (1 - u_mf / u_sup) ** ((1.06 * u_mf + 1) / (1.06 * u_mf))
    assert entrainment.bed_height_ratio(u_mf, u_sup) == pytest.approx(expect, rel=1e-14)


@pytest.mark.parametrize("exponential", [False, True])
def test_freeboard_entrainment_rate_and_conservation(exponential):
    """A class of mass m_i leaves at K*_i A m_i/M per second: the thesis scheme removes q = K*_i A Δt/M of it,
    the fast scheme q(1 − e^−q)/q = 1 − e^−q (no return); mass and number move from the bed to the stream."""
    ne = 4
    k = np.array([2e-4, 5e-5, 1e-5, 0.0])  # K*_i A [kg/s]
    p = freeboard.FreeboardParams(k, exponential)
    m = np.array([0.1, 0.5, 1.0, 1.6])
    n = m / (np.array([20.0, 40.0, 100.0, 300.0]) * UM) ** 3
    m0, n0 = m.copy(), n.copy()
    s_m, s_n = np.zeros(ne), np.zeros(ne)
    M, dt = m.sum(), 5.0
    e = freeboard.entrain(p, m, n, np.zeros(ne), M, dt, False, s_m, s_n, ne)[0]
    q = k * dt / M
    frac = (1 - np.exp(-q)) if exponential else q
    np.testing.assert_allclose(s_m, m0 * frac, rtol=1e-12, atol=0)
    np.testing.assert_allclose(m + s_m, m0, rtol=1e-15)
    np.testing.assert_allclose(n + s_n, n0, rtol=1e-15)
    assert e == pytest.approx(s_m.sum(), rel=1e-14)


# ----------------------------------------------------------------------------- Muschelknautz grade efficiency

def eta_v(d, d_star, D):
    """Inner-vortex grade efficiency of the Muschelknautz method: 0 below d*/D, 1 above D d*, cosine between."""
    x = d / d_star
    if x <= 1 / D:
        return 0.0
    if x >= D:
        return 1.0
    return 0.5 * (1 + math.cos(math.pi / 2 * (1 - math.log(x) / math.log(D))))


def test_grade_efficiency_anchor_points_and_symmetry():
    """The method's defining points: η(d*) = ½ (d* is the cut size), η(d*/D) = 0, η(D d*) = 1, and the curve is
    point-symmetric in ln d about d*: η(d* x) + η(d*/x) = 1. A squared efficiency gives η(d*) = ¼."""
    d_star, D = 3.2 * UM, 2.5
    assert float(separation.grade_efficiency(d_star, d_star, D)) == pytest.approx(0.5, abs=1e-12)
    assert float(separation.grade_efficiency(d_star / D * 0.999, d_star, D)) == 0.0
    assert float(separation.grade_efficiency(d_star * D * 1.001, d_star, D)) == 1.0
    x = np.geomspace(1.01, 2.9, 9)
    s = separation.grade_efficiency(d_star * x, d_star, D) + separation.grade_efficiency(d_star / x, d_star, D)
    np.testing.assert_allclose(s, 1.0, atol=1e-12)
    d = np.geomspace(0.2, 20, 40) * UM
    np.testing.assert_allclose(separation.grade_efficiency(d, d_star, D), [eta_v(v, d_star, D) for v in d],
                               atol=1e-12)
    # D = 3 is the method's value for ordinary cyclones (the default)
    np.testing.assert_allclose(separation.grade_efficiency(d, d_star), [eta_v(v, d_star, 3.0) for v in d],
                               atol=1e-12)
    np.testing.assert_allclose(separation.grade_efficiency(d, d_star, 5.0), [eta_v(v, d_star, 5.0) for v in d],
                               atol=1e-12)


def k_loading(mu):
    """Exponent of the limit loading (VDI-Wärmeatlas L3.4 fit, as in Dyssol's cyclone unit)."""
    if mu < 2.2e-5:
        return 0.81
    if mu < 0.015:
        return 0.15 + 0.66 * math.exp(-((mu - 2.2e-5) / (0.015 - 2.2e-5)) ** 0.6)
    if mu <= 0.1:
        return 0.15 + 0.66 * math.exp(-((0.1 - 0.015) / (0.1 - mu)) ** 0.1 * (mu / 0.015) ** 0.6)
    return 0.15


EDGES = np.array([0, 2, 4, 8, 16, 32, 64, 128, 256, 512]) * UM
MID = 0.5 * (EDGES[1:] + EDGES[:-1])


def _grid():
    z = np.clip(EDGES / (80 * UM), 0, 1)
    return size_grid(EDGES, stats.beta.cdf(z, 2.64, 50.83), stats.beta.cdf(z, 4.07, 5.78))


def _cyc(**kw):
    base = dict(slope=0.0, b=0.0, exp_d=-1.0, exp_mu=-0.2, d_min=1.0, gas_mass_flow=0.01, d_star_l=4 * UM,
                K_main=0.025, beta_debris=0.3, subtract_intercept=False,
                eta_inner=separation.grade_efficiency(MID, 3 * UM, 3.0))
    base.update(kw)
    return cyclone.CycloneParams(**base)


@pytest.mark.parametrize("feed_kg", [1e-5, 2e-3, 0.2])  # loadings below and above the limit
def test_separation_against_the_critical_load_model(feed_kg):
    """Underflow of class i = feed_i (η_e + (1 − η_e) η_v,i), η_e = 1 − μ_lim/μ above the limit load (Eq 6-70),
    μ_lim = K (d*_l/d_50)(10 μ)^k(μ) with d_50 the feed's mass median interpolated in its class; overflow is the
    rest (Eqs 6-73 to 6-76). Mass and number of every class are conserved."""
    p = _cyc()
    ne = len(MID)
    o_m = feed_kg * np.array([0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.2, 0.07, 0.03])
    o_n = o_m / MID ** 3
    dts = 1.0
    u_m, u_n, w_m, w_n = (np.zeros(ne) for _ in range(4))
    mu = feed_kg / dts / p.gas_mass_flow
    under = cyclone.separate(p, o_m.copy(), o_n.copy(), u_m, u_n, w_m, w_n, mu, o_m.sum(), ne, _grid())
    cum = np.concatenate([[0], np.cumsum(o_m)])
    i = int(np.searchsorted(cum, 0.5 * o_m.sum()) - 1)
    d50 = EDGES[i] + (0.5 * o_m.sum() - cum[i]) / o_m[i] * (EDGES[i + 1] - EDGES[i])
    mu_lim = 0.025 * (4 * UM / d50) * (10 * mu) ** k_loading(mu)
    eta_e = 1 - mu_lim / mu if mu > mu_lim else 0.0
    eta = eta_e + (1 - eta_e) * np.array([eta_v(d, 3 * UM, 3.0) for d in MID])
    np.testing.assert_allclose(u_m, o_m * eta, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(u_m + w_m, o_m, rtol=1e-14)
    np.testing.assert_allclose(u_n + w_n, o_n, rtol=1e-14)
    assert under == pytest.approx(u_m.sum(), rel=1e-14)
    if feed_kg == 0.2:
        assert eta_e > 0.3  # the limit load matters in this case


def test_cyclone_attrition_per_pass_and_conservation():
    """Eq 6-69: each class at or above d_min loses R = slope d^−1 μ^−0.2 of its mass per pass (gated at b_cyc),
    keeps its number; step() then re-adds the debris with β = 0.3 truncated at the largest size fed, so the feed
    mass is conserved and equals underflow + overflow."""
    ne = len(MID)
    o_m = np.array([0, 0, 0, 0, 0, 0.02, 0.05, 0.08, 0.04])
    o_n = o_m / np.where(MID > 0, MID, 1) ** 3
    slope, mu = 2e-6, 4.0
    p = _cyc(slope=slope, b=1e-3, d_min=60 * UM)
    m1, n1 = o_m.copy(), o_n.copy()
    de, _ = cyclone.attrition(p, m1, n1, mu, ne, EDGES ** 3)
    R = np.where((MID >= 60 * UM) & (o_m > 0), slope / MID * mu ** -0.2, 0.0)
    R = np.where(R > 1e-3, R, 0.0)
    assert R[5] == 0 and R[6] > 0  # the 32-64 µm class is below d_min; the gate b_cyc is exceeded above
    assert de == pytest.approx(np.sum(o_m * R), rel=1e-12)
    np.testing.assert_allclose(m1.sum() + de, o_m.sum(), rtol=1e-14)
    np.testing.assert_allclose(n1.sum(), o_n.sum(), rtol=1e-14)
    u_m, u_n, w_m, w_n = (np.zeros(ne) for _ in range(4))
    gas = o_m.sum() / mu
    feed, under, de2, _ = cyclone.step(_cyc(slope=slope, b=1e-3, d_min=60 * UM, gas_mass_flow=gas), o_m.copy(),
                                       o_n.copy(), u_m, u_n, w_m, w_n, 1.0, ne, _grid())
    assert feed == pytest.approx(o_m.sum(), rel=1e-15)
    assert de2 == pytest.approx(de, rel=1e-12)
    assert u_m.sum() + w_m.sum() == pytest.approx(feed, rel=1e-13)
