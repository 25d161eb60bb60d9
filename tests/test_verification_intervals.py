"""Interval tests with power (issue 22): over many simulated campaigns the 95 % intervals of b_sp, b_cyc, c_jet,
b_jet and u_jet,0 cover the generating value in 90-99 % of campaigns, and the estimates are unbiased to within a
few standard errors of their mean. One campaign's "truth inside its interval" cannot fail when the interval is
wide; a coverage rate over 200 campaigns can.

The campaigns are generated here from the thesis lines (Eq 3-14, Eq 4-3, Eq 5-25) with numpy only; labreduce
provides only the estimators under test. Seeds are fixed, so the rates are deterministic; the band 90-99 % is
about −3.3σ/+2.7σ of a binomial rate over 200 campaigns at 95 %.

The u_jet,0 standard error is also checked against a delta method written here (the covariance term has the sign
of cov(b_jet, c_jet) = −cov(intercept, slope)).
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from labreduce.fits.linear import fit_line
from labreduce.kinds.cyclone.reduction import unification_fit
from labreduce.kinds.impact.reduction import breakability_line
from labreduce.kinds.jet.fits import JetUnificationFit, fit_unification

N_CAMPAIGNS = 200
N_FGLS = 150  # the FGLS estimator costs ~10x an OLS fit; 150 campaigns keep the band at about ±3σ
ALPHA_F_CLC = 2.69e-5  # αH/K_c² of F-CLC [m² J⁻¹] (Table 3-3)
RHO_P = 3300.0


def _coverage(lo, hi, truth):
    return float(np.mean((np.asarray(lo) <= truth) & (truth <= np.asarray(hi))))


def _assert_calibrated(name, est, lo, hi, truth):
    est = np.asarray(est)
    cov = _coverage(lo, hi, truth)
    se_mean = est.std(ddof=1) / np.sqrt(len(est))
    bias = est.mean() - truth
    print(f"{name}: coverage {cov:.3f}, bias {bias:.3g} ({bias / se_mean:+.2f} SE of the mean), truth {truth:.4g}")
    assert 0.90 <= cov <= 0.99, f"{name}: 95 % interval covers the truth in {cov:.1%} of campaigns"
    assert abs(bias) < 4 * se_mean, f"{name}: mean estimate {est.mean():.4g} vs truth {truth:.4g}"


# ----------------------------------------------------------------------------- impact: R = αH/K_c² X − b_sp (Eq 3-14)

def test_b_sp_interval_coverage_and_bias():
    """Impact campaigns of 5 velocities × 3 repeats, X = ρ_p d v² over 300 µm particles; the measured extent has a
    10 % relative scatter on top of a weighing noise of 1e-4 (the variance model the FGLS estimator assumes).
    b_sp is set where it is identified (X_0 = b/a inside the data range's lower third)."""
    rng = np.random.default_rng(2201)
    a, b = ALPHA_F_CLC, 3e-4
    v = np.repeat([6.0, 9.0, 13.0, 18.0, 25.0], 3)
    X = RHO_P * 300e-6 * v ** 2
    est, lo, hi = [], [], []
    for _ in range(N_FGLS):
        R_true = a * X - b
        R = R_true * (1 + 0.10 * rng.standard_normal(X.size)) + 1e-4 * rng.standard_normal(X.size)
        line = breakability_line(X, R, 1e-4)
        est.append(line.threshold)
        lo.append(-line.intercept_ci[1])
        hi.append(-line.intercept_ci[0])
    _assert_calibrated("b_sp (FGLS, HC3)", est, lo, hi, b)


# ----------------------------------------------------------------------------- cyclone: R = c_cyc X − b_cyc (Eq 4-3)

def test_b_cyc_interval_coverage_and_bias():
    """Cyclone campaigns over 12-24 m/s, loadings 0.1-1 and two sizes, X = αH/K_c² u³/(d μ^0.2); constant
    absolute scatter (the OLS estimator's model). Truth: c_cyc = 1.67e-6, b_cyc = 4.95e-5 (Table 6-4)."""
    rng = np.random.default_rng(2202)
    c, b = 1.67e-6, 4.95e-5
    u, mu, d = (g.ravel() for g in np.meshgrid([12.0, 16.0, 20.0, 24.0], [0.1, 1.0], [200e-6, 355e-6]))
    X = ALPHA_F_CLC * u ** 3 / (d * mu ** 0.2)
    sd = 0.04 * np.ptp(c * X)
    est, lo, hi, c_est, c_lo, c_hi = [], [], [], [], [], []
    for _ in range(N_CAMPAIGNS):
        R = c * X - b + sd * rng.standard_normal(X.size)
        fit = unification_fit(R, u, d, mu, ALPHA_F_CLC)
        line = fit.line
        est.append(line.threshold)
        lo.append(-line.intercept_ci[1])
        hi.append(-line.intercept_ci[0])
        c_est.append(line.slope)
        c_lo.append(line.slope_ci[0])
        c_hi.append(line.slope_ci[1])
    _assert_calibrated("b_cyc (OLS)", est, lo, hi, b)
    _assert_calibrated("c_cyc (OLS)", c_est, c_lo, c_hi, c)


# ----------------------------------------------------------------------------- jet: Ṙ = c_jet X − b_jet (Eq 5-25)

def _jet_design():
    u = np.array([30.0, 42.5, 48.75, 55.0, 30.0, 42.5, 55.0, 42.5, 55.0])
    d = np.array([5, 5, 5, 5, 3, 3, 3, 4, 4]) * 1e-3
    return u, d, ALPHA_F_CLC * RHO_P * u ** 2 * d ** 1.7


def u0_truth(c, b, d_or):
    """u_jet,0 = (b/(c αH/K_c² ρ_p d_or^1.7))^(1/2) (§5.4.1): 13.5 m/s at 5 mm for Table 6-4."""
    return np.sqrt(b / (c * ALPHA_F_CLC * RHO_P * d_or ** 1.7))


def test_u_jet0_and_jet_line_interval_coverage_and_bias():
    """Jet campaigns over Table 5-3's conditions with c_jet = 5.53e-7, b_jet = 1.10e-9 (Table 6-4: u_jet,0 =
    13.5 m/s at 5 mm); the u_jet,0 interval is the delta-method ±t SE of :meth:`JetUnificationFit.u_jet0`."""
    rng = np.random.default_rng(2203)
    c, b = 5.53e-7, 1.10e-9
    u, d, X = _jet_design()
    truth = u0_truth(c, b, 5e-3)
    assert truth == pytest.approx(13.5, abs=0.05)
    sd = 0.3e-9
    est, lo, hi, b_est, b_lo, b_hi = [], [], [], [], [], []
    for _ in range(N_CAMPAIGNS):
        R = c * X - b + sd * rng.standard_normal(X.size)
        fit = fit_unification(R, u, d, ALPHA_F_CLC, RHO_P, 2.0, 1.7)
        u0, se = fit.u_jet0(5e-3)
        t = stats.t.ppf(0.975, fit.line.dof)
        est.append(u0)
        lo.append(u0 - t * se)
        hi.append(u0 + t * se)
        b_est.append(fit.b_jet)
        b_lo.append(-fit.line.intercept_ci[1])
        b_hi.append(-fit.line.intercept_ci[0])
    assert np.all(np.isfinite(est))
    _assert_calibrated("b_jet (OLS)", b_est, b_lo, b_hi, b)
    # u_jet,0 is a ratio estimator: its bias is O(SE²); checked against the spread of the campaigns
    est = np.asarray(est)
    cov = _coverage(lo, hi, truth)
    print(f"u_jet,0: coverage {cov:.3f}, mean {est.mean():.4g} vs {truth:.4g}, sd {est.std(ddof=1):.3g}")
    assert 0.90 <= cov <= 0.99
    assert abs(np.median(est) - truth) < 4 * est.std(ddof=1) / np.sqrt(len(est))


def test_u_jet0_standard_error_is_the_delta_method_with_the_covariance_term():
    """A jet line whose intercept and slope are strongly correlated (as any line whose abscissae sit away from
    0) near the threshold: the SE of u_jet,0 equals √(∇u₀ᵀ Σ ∇u₀) with ∇u₀ by central differences and Σ the covariance of
    (b_jet, c_jet) = (−intercept, slope); the covariance term changes the answer by more than a factor 1.5 here."""
    rng = np.random.default_rng(7)
    u = np.repeat([16.0, 20.0, 24.0, 28.0], 2)  # near the threshold: b_jet is a large part of c_jet X
    d = np.full(u.size, 5e-3)
    X = ALPHA_F_CLC * RHO_P * u ** 2 * d ** 1.7
    R = 5.53e-7 * X - 1.10e-9 + 0.1e-9 * rng.standard_normal(X.size)
    line = fit_line(X, R)
    fit = JetUnificationFit(line, 2.0, 1.7, ALPHA_F_CLC, RHO_P)
    u0, se = fit.u_jet0(5e-3)
    b, c = -line.intercept, line.slope
    S = np.array([[line.covariance[0, 0], -line.covariance[0, 1]], [-line.covariance[0, 1], line.covariance[1, 1]]])
    hb, hc = 1e-6 * b, 1e-6 * c
    g = np.array([(u0_truth(c, b + hb, 5e-3) - u0_truth(c, b - hb, 5e-3)) / (2 * hb),
                  (u0_truth(c + hc, b, 5e-3) - u0_truth(c - hc, b, 5e-3)) / (2 * hc)])
    assert u0 == pytest.approx(u0_truth(c, b, 5e-3), rel=1e-12)
    assert se == pytest.approx(np.sqrt(g @ S @ g), rel=1e-6)
    without = np.sqrt(g[0] ** 2 * S[0, 0] + g[1] ** 2 * S[1, 1])
    assert abs(np.log(without / se)) > np.log(1.5)
