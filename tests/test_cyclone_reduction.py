"""Pure cyclone reduction functions (thesis Chapter 4): extents per pass, chaining, flow conditions, fits."""
import numpy as np
import pytest

from labreduce.physics.cyclone import lumped_group, transition_velocity
from labreduce.fits.powerlaw import set_point_levels
from labreduce.kinds.cyclone.reduction import (chaining_differences, cumulative_extent, gas_density,
                                          inlet_velocity, joint_power_law, one_variable_index, pass_extents,
                                          pass_trend, solids_loading, unification_fit)

ALPHA = 2.69e-5


def test_filter_gain_counts_as_debris():
    e = pass_extents(15.0, 14.97, 0.015, 0.005, 1e-4)
    assert e["m_debris_total"] == pytest.approx(0.020)
    assert e["R_minus"] == pytest.approx(0.020 / 15.0)  # Eq 3-6 with m_de = undersize + filter gain
    assert e["R_plus"] == pytest.approx(0.03 / 15.0)  # Eq 3-7
    assert e["R"] == pytest.approx(0.5 * (0.020 + 0.03) / 15.0)
    assert e["loss"] == pytest.approx(0.010)
    assert not e["at_resolution"]


def test_debris_at_resolution_is_flagged():
    e = pass_extents([15.0, 15.0, 15.0], [14.999, 14.999, 14.999], [1e-4, 0.0, 2e-4], [0.0, 0.0, 0.0], 1e-4)
    assert list(e["at_resolution"]) == [True, True, False]


def test_chaining_differences():
    d = chaining_differences([15.0, 14.98, 14.9601], [14.98, 14.96, 14.94])
    assert np.isnan(d[0])
    assert d[1:] == pytest.approx([0.0, 1e-4], abs=1e-12)


def test_cumulative_extent_is_product_rule():
    R = np.full(20, 2e-3)
    assert cumulative_extent(R)[-1] == pytest.approx(1 - (1 - 2e-3) ** 20)
    assert cumulative_extent([0.1, 0.2])[-1] == pytest.approx(1 - 0.9 * 0.8)


def test_flow_conditions_against_spec_numbers():
    # ISA sea level: 288.15 K, 101325 Pa -> 1.225 kg/m³ (Table 4-3 uses 1.225)
    assert gas_density(288.15, 101325.0) == pytest.approx(1.225, abs=1e-3)
    # spec §10: 20 m/s through the 0.02 m x 0.01 m slot is 4.0e-3 m³/s; at μ = 0.1 a 15 g charge takes ~31 s
    assert inlet_velocity(4.0e-3, 0.02, 0.01) == pytest.approx(20.0)
    m_dot_gas = 1.225 * 4.0e-3
    assert m_dot_gas == pytest.approx(4.9e-3, rel=1e-3)
    t_charge = 15e-3 / (0.1 * m_dot_gas)
    assert 30 < t_charge < 32
    assert solids_loading(15e-3 / t_charge, 4.0e-3, 1.225) == pytest.approx(0.1)


def test_levels_group_set_points():
    lab = set_point_levels([20.0, 19.9, 24.0, 16.0, 20.2, 23.8])
    assert lab[0] == lab[1] == lab[4]
    assert lab[2] == lab[5]
    assert len(set(lab)) == 3


def _grid():
    u, mu, d = np.meshgrid([16.0, 20.0, 24.0], [0.1, 0.3, 0.6, 1.0], [377.5e-6])
    u, mu, d = u.ravel(), mu.ravel(), d.ravel()
    u = np.r_[u, [20.0] * 4]
    mu = np.r_[mu, [0.1] * 4]
    d = np.r_[d, [327.5e-6, 265e-6, 231e-6, 196e-6]]
    return u, mu, d


def test_power_laws_recover_exact_exponents():
    u, mu, d = _grid()
    R = 3.0 * u ** 2.75 * mu ** -0.21 * d ** -0.87
    j = joint_power_law(R, u, mu, d)
    assert j.exponents["u"] == pytest.approx(2.75, abs=1e-9)
    assert j.exponents["mu"] == pytest.approx(-0.21, abs=1e-9)
    assert j.exponents["d"] == pytest.approx(-0.87, abs=1e-9)
    v = {"u": u, "mu": mu, "d": d}
    for k, e in (("u", 2.75), ("mu", -0.21), ("d", -0.87)):
        o = one_variable_index(R, v, k)
        assert o.pooled == pytest.approx(e, abs=1e-9)
        assert all(lv["exponent"] == pytest.approx(e, abs=1e-9) for lv in o.per_level)
    # levels as in Table 4-2: u at 4 loadings, μ at 3 velocities, d at one (u, μ) only (CV "n.a.")
    assert len(one_variable_index(R, v, "u").per_level) == 4
    assert len(one_variable_index(R, v, "mu").per_level) == 3
    o = one_variable_index(R, v, "d")
    assert len(o.per_level) == 1 and np.isnan(o.cv) and o.n == 5


def test_unification_line_recovers_exact_constants():
    u, mu, d = _grid()
    c, b = 1.67e-6, 4.95e-5
    R = c * lumped_group(u, d, mu, ALPHA) - b
    f = unification_fit(R, u, d, mu, ALPHA)
    assert f.c_cyc == pytest.approx(c, rel=1e-9)
    assert f.b_cyc == pytest.approx(b, rel=1e-6)
    assert f.u0(377.5e-6, 0.1) == pytest.approx(transition_velocity(377.5e-6, 0.1, ALPHA, c, b), rel=1e-6)
    # covariance in (c, b) order: var(c) is the slope variance
    assert f.covariance[0, 0] == pytest.approx(f.c_cyc_se ** 2, rel=1e-9, abs=1e-40)


def test_unification_fit_covariance_sign():
    rng = np.random.default_rng(0)
    u, mu, d = _grid()
    X = lumped_group(u, d, mu, ALPHA)
    R = 1.67e-6 * X - 4.95e-5 + rng.normal(0, 3e-5, len(X))
    f = unification_fit(R, u, d, mu, ALPHA)
    # slope and intercept of a line with x > 0 are negatively correlated, so c and b = -intercept positively
    assert f.covariance[0, 1] > 0
    assert f.b_cyc_ci[0] < f.b_cyc < f.b_cyc_ci[1]
    assert f.b_cyc_se == pytest.approx(np.sqrt(f.covariance[1, 1]))


def test_pass_trend_recovers_linear_decline():
    n = np.arange(1, 21)
    R = 2e-3 - 4e-5 * n
    t = pass_trend(n, R)
    assert t.slope == pytest.approx(-4e-5)
    assert pass_trend([1, 2], [1e-3, 1e-3]) is None


def test_u0_interval_collapses_on_an_exact_line_and_covers_the_truth():
    u, mu, d = _grid()
    c, b = 1.67e-6, 4.95e-5
    X = lumped_group(u, d, mu, ALPHA)
    exact = unification_fit(c * X - b, u, d, mu, ALPHA)
    lo, hi = exact.u0_interval(377.5e-6, 0.1)
    u0 = transition_velocity(377.5e-6, 0.1, ALPHA, c, b)
    assert lo == pytest.approx(u0, rel=1e-4) and hi == pytest.approx(u0, rel=1e-4)
    # Fieller's interval is exact for normal errors: 95 % coverage of the true u0 over repeated samples
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(200):
        f = unification_fit(c * X - b + rng.normal(0, 1e-5, len(X)), u, d, mu, ALPHA)
        lo, hi = f.u0_interval(377.5e-6, 0.1)
        hits += lo <= u0 <= hi
    assert 180 <= hits <= 199  # binomial(200, 0.95): 95 % of outcomes in 184..196
