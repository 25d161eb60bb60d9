"""Independent oracles for labreduce.physics.impact (issue 22, mutation survivors): the impact group, the chipping
line and its transition velocity, written here from the thesis (Eqs 3-13, 3-14, 4-45, 4-46) and checked on
scalars and arrays, at the clip, for inclined and grazing impacts, and without floating-point warnings."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from labreduce.physics import impact

A, B = 2.69e-5, 2.32e-5  # Table 3-3, washed F-CLC
RHO = 3300.0


def v0(a, b, rho, d, theta=math.pi / 2):
    """v_p0 = √(b_sp/(αH/K_c² ρ_p d_p sin θ)) (Eq 3-14, Eq 4-46)."""
    return math.sqrt(b / (a * rho * d * math.sin(theta)))


@pytest.mark.parametrize("theta_deg", [90.0, 60.0, 30.0])
def test_impact_group_and_chipping_line(theta_deg):
    th = math.radians(theta_deg)
    d, v = 377.5e-6, np.array([0.5, 2.0, 10.0, 30.0])
    X = RHO * d * v ** 2 * math.sin(th)
    np.testing.assert_allclose(impact.impact_group(RHO, d, v, th), X, rtol=1e-15)
    R = A * X - B
    np.testing.assert_allclose(impact.chipping_extent(A, B, RHO, d, v, th), np.maximum(R, 0.0), rtol=1e-14,
                               atol=0)
    np.testing.assert_allclose(impact.chipping_extent(A, B, RHO, d, v, th, clip=False), R, rtol=1e-14)
    assert impact.chipping_extent(A, B, RHO, d, v, th)[0] == 0.0 and R[0] < 0  # below v_p0: clipped to 0


def test_default_angle_is_a_normal_impact():
    assert float(impact.impact_group(RHO, 300e-6, 10.0)) == pytest.approx(RHO * 300e-6 * 100.0, rel=1e-15)
    assert float(impact.transition_velocity(A, B, RHO, 300e-6)) == pytest.approx(v0(A, B, RHO, 300e-6), rel=1e-14)


@pytest.mark.parametrize("d_um,theta_deg", [(377.5, 90.0), (195.3, 90.0), (300.0, 45.0), (250.0, 20.0)])
def test_transition_velocity_is_the_root_of_the_line(d_um, theta_deg):
    """v_p0 of Eq 3-14/4-46; the line is zero there (Table 3-3: 0.83 m/s at 377.5 µm)."""
    d, th = d_um * 1e-6, math.radians(theta_deg)
    v = float(impact.transition_velocity(A, B, RHO, d, th))
    assert v == pytest.approx(v0(A, B, RHO, d, th), rel=1e-14)
    assert float(impact.chipping_extent(A, B, RHO, d, v, th, clip=False)) == pytest.approx(0.0, abs=1e-18)
    if d_um == 377.5 and theta_deg == 90.0:
        assert v == pytest.approx(0.83, abs=0.005)


def test_transition_velocity_edge_cases_without_warnings():
    """b_sp = 0 gives 0, b_sp < 0 NaN (no real root), θ = 0 inf; none of them warns (callers mask them)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = impact.transition_velocity(A, np.array([0.0, -1e-5, B]), RHO, 300e-6)
        assert out[0] == 0.0 and np.isnan(out[1]) and out[2] == pytest.approx(v0(A, B, RHO, 300e-6), rel=1e-14)
        assert np.isinf(impact.transition_velocity(A, B, RHO, 300e-6, 0.0))
        # arrays broadcast over sizes
        d = np.array([180e-6, 300e-6])
        np.testing.assert_allclose(impact.transition_velocity(A, B, RHO, d), [v0(A, B, RHO, x) for x in d],
                                   rtol=1e-14)
