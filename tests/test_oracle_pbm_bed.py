"""Independent oracles for the PBM bed unit (issue 22): erosion weightings, the Merry jet height and hydrodynamics,
the debris PSD and mass/number conservation.

Every truth here is written in this file from the thesis (Ch. 6 equations as extracted in
``../shared/spec/ch6_pbm.md``), never imported from labreduce; labreduce provides only the functions under test
(the bed unit's step functions and their parameter record). The bed is a few wide classes so the size weightings
d/d_av (Eq 6-52) and d_Saut/d (Eq 6-59) change the answer.

Analytic solution used for the time integration (derived here, jet erosion only, no reclassification):
    dm_i/dt = −R d_i m_i / d_av,   d_i = d_i0 (m_i/m_i0)^(1/3),   d_av = Σ m d / Σ m   (Eqs 6-8, 6-16, 6-52)
With the time change dτ = R dt / d_av: dm_i/dτ = −d_i0 m_i0^(−1/3) m_i^(4/3), so
    m_i(τ) = m_i0 (1 + d_i0 τ/3)^(−3),   t(τ) = (1/R) ∫_0^τ d_av(s) ds,
    d_av(s) = Σ m_i0 d_i0 (1 + d_i0 s/3)^(−4) / Σ m_i0 (1 + d_i0 s/3)^(−3).
Bubbling-bed erosion only (Eq 6-59): dm_i/dt = −R_bb d_Saut m_i / d_i; with dτ = R_bb d_Saut dt:
    d_i(τ) = d_i0 − τ/3 (every mother shrinks by the same length),  m_i = m_i0 (d_i/d_i0)^3,
    t(τ) = ∫_0^τ ds / (R_bb d_Saut(s)),  d_Saut(s) = Σ m_i(s) / Σ (m_i(s)/d_i(s)).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize, stats

from labreduce.pbm.units import bed
from labreduce.pbm.units.classes import size_grid

UM = 1e-6
# four wide mother classes (100-500 µm) above d_min, eight debris classes below it
EDGES = np.array([0, 10, 20, 30, 40, 50, 60, 70, 80, 100, 200, 300, 400, 500]) * UM
D0 = np.array([190.0, 290.0, 390.0, 490.0]) * UM  # tracked mother sizes (near the upper edges: no reclassification)
M0 = np.array([0.4, 1.0, 0.9, 0.3])  # kg
MOTHERS = slice(9, 13)


def params(**kw) -> bed.BedParams:
    """A BedParams with plain values; the test sets what it exercises."""
    base = dict(rho_p=3300.0, rho_g=1.2, g=9.8, area=math.pi * 0.05 ** 2, u_sup=0.2, rho_bmf=3300.0 * 0.55,
                d_or=0.005, u_jet=55.0, R_jet=0.0, slope_bb=0.0, u_mf_fixed=0.05, x_jet_fixed=0.3,
                d_min_jet=90 * UM, c_beta=0.3, u_mf_coefficient=0.0, substep_limit=0.1, hydro_per_step=False,
                exponential=True)
    base.update(kw)
    return bed.BedParams(**base)


def state():
    m = np.zeros(len(EDGES) - 1)
    n = np.zeros_like(m)
    m[MOTHERS] = M0
    n[MOTHERS] = M0 / D0 ** 3  # the PBM's number proxy: m/n = d³
    return m, n


def erode(p, m, n, u_mf, x_jet, dt):
    dsz = np.zeros_like(m)
    mid = 0.5 * (EDGES[1:] + EDGES[:-1])
    bed.statistics(m, n, mid, dsz)
    return bed.erode(p, m, n, dsz, EDGES ** 3, u_mf, x_jet, dt)


# ----------------------------------------------------------------------------- one step: Eqs 6-47, 6-52, 6-56, 6-59

@pytest.mark.parametrize("exponential", [True, False])
def test_one_step_split_between_jet_and_bubbling_bed_weightings(exponential):
    """One step of a four-class bed: every class keeps X_jet m g(R'_jet d/d_av Δt) + X_bb m g(R'_bb d_Saut/d Δt)
    (g = e^−r for the fast scheme, 1 − r for the thesis scheme); the debris of each zone is what it lost."""
    R_jet, R_bb, x_jet, dt = 2e-3, 1.5e-3, 0.3, 1.0
    u_sup, u_mf = 0.2, 0.05
    slope_bb = R_bb / (u_sup - u_mf)  # Eq 6-54: Ṙ_bb = αH/K_c² c_bb (u_sup − u_mf)
    p = params(R_jet=R_jet, slope_bb=slope_bb, u_sup=u_sup, exponential=exponential, substep_limit=1.0)
    m, n = state()
    de_jet, de_bb = erode(p, m, n, u_mf, x_jet, dt)[:2]
    d_av = np.sum(M0 * D0) / M0.sum()
    d_sa = M0.sum() / np.sum(M0 / D0)
    r_jet = R_jet / x_jet * D0 / d_av * dt  # Eqs 6-47, 6-52
    r_bb = R_bb / (1 - x_jet) * d_sa / D0 * dt  # Eqs 6-56, 6-59
    def g(r):  # mass fraction left: e^−r (fast scheme), 1 − r (thesis scheme, Eq 6-8)
        return np.exp(-r) if exponential else 1.0 - r

    g_jet, g_bb = g(r_jet), g(r_bb)
    expect = M0 * (x_jet * g_jet + (1 - x_jet) * g_bb)
    np.testing.assert_allclose(m[MOTHERS], expect, rtol=1e-13)
    assert de_jet == pytest.approx(np.sum(M0 * x_jet * (1 - g_jet)), rel=1e-12)
    assert de_bb == pytest.approx(np.sum(M0 * (1 - x_jet) * (1 - g_bb)), rel=1e-12)
    # the weightings matter in this bed: class rates differ by a factor d_max/d_min = 3 between the end classes
    loss = 1 - m[MOTHERS] / M0
    assert not np.allclose(loss, loss[0], rtol=0.05)


def test_jet_rate_grows_and_bubbling_rate_falls_with_size():
    """Fractional loss per class ∝ d (jet, Eq 6-52) and ∝ 1/d (bubbling bed, Eq 6-59), each normalised so that
    the zone loses Ṙ m_bed Δt in total (Eqs 6-48, 6-53)."""
    dt = 1.0
    for R_jet, slope_bb, expo in ((1e-4, 0.0, 1.0), (0.0, 1e-4 / 0.15, -1.0)):
        p = params(R_jet=R_jet, slope_bb=slope_bb, exponential=False, substep_limit=1.0)
        m, n = state()
        de_jet, de_bb = erode(p, m, n, 0.05, 0.3, dt)[:2]
        frac = 1 - m[MOTHERS] / M0
        np.testing.assert_allclose(frac / frac[0], (D0 / D0[0]) ** expo, rtol=1e-9)
        assert de_jet + de_bb == pytest.approx(1e-4 * M0.sum() * dt, rel=1e-12)


def test_mother_number_conserved_and_mass_goes_to_debris():
    """Erosion keeps the number of mothers (Eq 6-16: mass at constant number) and its debris is exactly the
    mass the mothers lost; add_debris then puts back exactly that mass (mass conservation of the bed unit)."""
    p = params(R_jet=3e-3, slope_bb=2e-2, exponential=False, substep_limit=1.0)
    m, n = state()
    n_before = n.sum()
    de_jet, de_bb = erode(p, m, n, 0.05, 0.3, 1.0)[:2]
    assert n.sum() == pytest.approx(n_before, rel=1e-14)
    assert m.sum() + de_jet + de_bb == pytest.approx(M0.sum(), rel=1e-14)
    grid = size_grid(EDGES, *_beta_cdfs(EDGES))
    bed.add_debris(p, m, n, grid, de_jet + de_bb, 0.3)
    assert m.sum() == pytest.approx(M0.sum(), rel=1e-13)


# ----------------------------------------------------------------------------- time integration against the analytic

def _jet_analytic(R, t_end):
    s = lambda tau: 1 + D0 * tau / 3
    d_av = lambda tau: np.sum(M0 * D0 * s(tau) ** -4) / np.sum(M0 * s(tau) ** -3)
    t_of = lambda tau: integrate.quad(d_av, 0, tau, epsabs=0, epsrel=1e-13)[0] / R
    tau = optimize.brentq(lambda x: t_of(x) - t_end, 0, 10 * R * t_end / D0.min(), xtol=1e-18, rtol=1e-15)
    return M0 * s(tau) ** -3


def _bb_analytic(R, t_end):
    d = lambda tau: D0 - tau / 3
    m = lambda tau: M0 * (d(tau) / D0) ** 3
    d_sa = lambda tau: np.sum(m(tau)) / np.sum(m(tau) / d(tau))
    t_of = lambda tau: integrate.quad(lambda s: 1 / (R * d_sa(s)), 0, tau, epsabs=0, epsrel=1e-13)[0]
    tau = optimize.brentq(lambda x: t_of(x) - t_end, 0, 3 * D0.min() * 0.99, xtol=1e-18, rtol=1e-15)
    return m(tau)


def _integrate(p, u_mf, x_jet, t_end, dt):
    m, n = state()
    for _ in range(int(round(t_end / dt))):
        erode(p, m, n, u_mf, x_jet, dt)
    return m[MOTHERS]


@pytest.mark.parametrize("zone", ["jet", "bubbling"])
@pytest.mark.parametrize("exponential", [True, False])
def test_erosion_converges_to_the_analytic_solution_at_first_order_in_dt(zone, exponential):
    """Repeated steps over 4 s (about 25 % of the mass eroded) converge to the closed form of the module
    docstring; the observed order in Δt (printed) is 1 for both schemes (the zone means are frozen over a step)."""
    R, t_end, u_sup, u_mf = 0.07, 4.0, 0.2, 0.05
    if zone == "jet":
        p = params(R_jet=R, exponential=exponential, substep_limit=1.0)
        exact = _jet_analytic(R, t_end)
    else:
        p = params(slope_bb=R / (u_sup - u_mf), u_sup=u_sup, exponential=exponential, substep_limit=1.0)
        exact = _bb_analytic(R, t_end)
    assert 0.15 < 1 - exact.sum() / M0.sum() < 0.4
    dts = [0.4, 0.2, 0.1, 0.05]
    errs = [np.max(np.abs(_integrate(p, u_mf, 0.3, t_end, dt) - exact) / M0) for dt in dts]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    print(f"{zone} {'fast' if exponential else 'thesis'}: errors {errs}, observed orders {orders}")
    assert errs[-1] < 2e-3
    assert np.all((orders > 0.85) & (orders < 1.15)), orders


# ----------------------------------------------------------------------------- Merry jet height and X_jet (Eqs 5-21,
# 5-22, 6-30 to 6-35)

def merry(d_or, u_jet, rho_g, rho_p, d_p, g):
    """Merry (1975), standard form of thesis Eq 5-21 (spec §2.6: the printed form lacks the 0.2 exponent)."""
    return d_or * 5.2 * (rho_g * d_or / (rho_p * d_p)) ** 0.3 * (1.3 * (u_jet ** 2 / (g * d_or)) ** 0.2 - 1)


def test_merry_height_reproduces_table_5_3_ratios():
    """Table 5-3: h_jet(55 m/s)/h_jet(30 m/s) at 5 mm = 0.063/0.0482, h_jet(3 mm)/h_jet(5 mm) at 55 m/s =
    0.0362/0.063 (ratios: independent of the unstated d_p and ρ_f); the oracle of the test below."""
    h = lambda d_or, u: merry(d_or, u, 1.2, 3300.0, 262e-6, 9.81)
    assert h(0.005, 55) / h(0.005, 30) == pytest.approx(0.063 / 0.0482, rel=5e-3)
    assert h(0.003, 55) / h(0.005, 55) == pytest.approx(0.0362 / 0.063, rel=5e-3)


@pytest.mark.parametrize("d_or,u_jet,d32", [(0.005, 55.0, 294.7e-6), (0.003, 30.0, 126.1e-6), (0.004, 95.0, 200e-6)])
def test_bed_hydrodynamics_against_merry_choi_and_baeyens_geldart(d_or, u_jet, d32):
    """The bed unit's per-step hydrodynamics: u_mf = C d32^1.8 (Eq 5-22), h_mf = M/(A ρ_bmf) (Eq 6-34),
    h_bed from Eq 6-32, h_jet by Merry (Eq 5-21) and X_jet = h_jet/h_bed (Eq 6-30), all recomputed here."""
    rho_p, rho_g, mu_g, g = 3300.0, 1.184, 1.849e-5, 9.8
    C = 0.0009 * (rho_p - rho_g) ** 0.934 * g ** 0.934 / (mu_g ** 0.87 * rho_g ** 0.006)
    area, rho_bmf, u_sup, M = math.pi * 0.05 ** 2, 1600.0, 0.25, 3.2
    p = params(rho_p=rho_p, rho_g=rho_g, g=g, area=area, rho_bmf=rho_bmf, u_sup=u_sup, d_or=d_or, u_jet=u_jet,
               u_mf_fixed=0.0, u_mf_coefficient=C, hydro_per_step=True)
    u_mf, x_jet, h_jet, h_bed = bed.hydrodynamics(p, M, d32)[:4]
    u_mf_o = C * d32 ** 1.8
    ratio = 1 - (1 - u_mf_o / u_sup) ** ((1.06 * u_mf_o + 1) / (1.06 * u_mf_o))
    h_bed_o = M / (area * rho_bmf) / ratio
    h_jet_o = merry(d_or, u_jet, rho_g, rho_p, d32, g)
    assert u_mf == pytest.approx(u_mf_o, rel=1e-12)
    assert h_bed == pytest.approx(h_bed_o, rel=1e-12)
    assert h_jet == pytest.approx(h_jet_o, rel=1e-12)
    assert x_jet == pytest.approx(min(h_jet_o / h_bed_o, 1.0), rel=1e-12)


# ----------------------------------------------------------------------------- debris PSD (Eqs 6-60 to 6-62)

EA1, EB1, EA2, EB2, DMAX = 1.64, 49.83, 3.07, 4.78, 80 * UM  # Table 6-1


def _beta_cdfs(edges):
    """CDFs of the two thesis betas at ``edges``: Eq 6-60 is the Beta(e_a + 1, e_b + 1) density of d/d_max."""
    z = np.clip(edges / DMAX, 0, 1)
    return stats.beta.cdf(z, EA1 + 1, EB1 + 1), stats.beta.cdf(z, EA2 + 1, EB2 + 1)


def _beta_moment(k, ea, eb):
    """E[(d/d_max)^k] of Beta(ea+1, eb+1) in closed form: Π_{j<k} (ea+1+j)/(ea+eb+2+j)."""
    return math.prod((ea + 1 + j) / (ea + eb + 2 + j) for j in range(k))


@pytest.mark.parametrize("x_jet", [0.0, 0.26, 0.6, 1.0])
def test_bed_debris_psd_moments(x_jet):
    """Mass fractions spread by add_debris over a fine grid have the closed-form mean and second moment of the
    mixture β Beta₁ + (1 − β) Beta₂ with β = 1 − c X_jet (c = 0.3); the midpoint rule on a 0.25 µm grid errs by
    less than h/2 in the mean (bound used as the tolerance)."""
    h = 0.25 * UM
    edges = np.concatenate([np.arange(0, 80 * UM + h / 2, h), [200 * UM]])
    grid = size_grid(edges, *_beta_cdfs(edges))
    p = params(c_beta=0.3)
    m = np.zeros(len(edges) - 1)
    n = np.zeros_like(m)
    bed.add_debris(p, m, n, grid, 2.0, x_jet)
    assert m.sum() == pytest.approx(2.0, rel=1e-12)
    f = m / 2.0
    beta = 1 - 0.3 * x_jet
    mean = DMAX * (beta * _beta_moment(1, EA1, EB1) + (1 - beta) * _beta_moment(1, EA2, EB2))
    second = DMAX ** 2 * (beta * _beta_moment(2, EA1, EB1) + (1 - beta) * _beta_moment(2, EA2, EB2))
    assert np.sum(f * grid.mid) == pytest.approx(mean, abs=h / 2)
    assert np.sum(f * grid.mid ** 2) == pytest.approx(second, abs=h * 80 * UM)
    np.testing.assert_allclose(n[m > 0], m[m > 0] / grid.mid[m > 0] ** 3, rtol=1e-14)  # number proxy m/d³
    # thesis check (§2.9): at X_jet = 0.26 the jet/bb debris mixes the two betas with β = 0.92
    if x_jet == 0.26:
        assert beta == pytest.approx(0.92, abs=0.005)
