"""The jet and bubbling-bed laws of labreduce.physics.jet (Eqs 5-25, 6-43, 6-54), and that the reduction, kernel
evaluation and the PBM use them (one definition each)."""
import numpy as np
import pytest

from labreduce.kernels import jet_rate as kernel_jet_rate, jet_u0 as kernel_jet_u0
from labreduce.kinds.jet.fits import fit_unification
from labreduce.pbm import hydro
from labreduce.pbm.kernels import AttritionKernels
from labreduce.physics import jet as fj

# thesis constants (Tables 3-3, 2-4, 6-4, 5-5)
ALPHA, RHO_P, C_JET, B_JET, X, Y = 2.69e-5, 3300.0, 5.53e-7, 1.10e-9, 2.0, 1.7


def test_transition_velocity_is_13_5_m_s_at_5_mm():
    assert fj.jet_transition_velocity(ALPHA, C_JET, B_JET, RHO_P, 0.005, X, Y) == pytest.approx(13.5, abs=0.05)


def test_rate_line_is_zero_at_the_transition_velocity():
    for d in (0.003, 0.004, 0.005):
        u0 = fj.jet_transition_velocity(ALPHA, C_JET, B_JET, RHO_P, d, X, Y)
        assert fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, u0, d, X, Y, b_jet=B_JET) == pytest.approx(0.0, abs=1e-22)


def test_rate_is_c_jet_times_the_unification_group():
    u, d = np.array([30.0, 42.5, 55.0]), np.array([0.005, 0.004, 0.003])
    X_ = fj.unification_group(ALPHA, RHO_P, u, d, X, Y, n_or=2)
    np.testing.assert_allclose(fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, u, d, X, Y, n_or=2, b_jet=B_JET),
                               C_JET * X_ - B_JET, rtol=1e-14)


def test_scalar_in_float_out_array_in_array_out():
    r = fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, 55.0, 0.005, X, Y)
    assert type(r) is float
    ra = fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, [30.0, 55.0], 0.005, X, Y)
    assert isinstance(ra, np.ndarray) and ra[1] == r
    u0 = fj.jet_transition_velocity(ALPHA, C_JET, B_JET, RHO_P, [0.004, 0.005], X, Y)
    assert u0[1] == fj.jet_transition_velocity(ALPHA, C_JET, B_JET, RHO_P, 0.005, X, Y)


def test_bubbling_bed_rate_and_constant_are_inverse():
    c_bb = fj.bubbling_bed_constant(2.9e-9, ALPHA, 0.243, 0.05)
    assert fj.bubbling_bed_rate(ALPHA, c_bb, 0.243, 0.05) == pytest.approx(2.9e-9, rel=1e-14)
    assert fj.bubbling_bed_rate(ALPHA, c_bb, 0.03, 0.05) < 0  # the callers clip below u_mf


def test_kernel_evaluation_and_pbm_call_the_same_equations():
    p = {"alpha_H_Kc2": ALPHA, "c_jet": C_JET, "b_jet": B_JET, "x": X, "y": Y}
    assert kernel_jet_u0(p, 0.005, rho_p=RHO_P) == fj.jet_transition_velocity(ALPHA, C_JET, B_JET, RHO_P, 0.005, X, Y)
    assert kernel_jet_rate(p, 55.0, 0.005, rho_p=RHO_P) == fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, 55.0, 0.005, X, Y,
                                                                             b_jet=B_JET)
    k = AttritionKernels()
    assert hydro.jet_transition_velocity(k, RHO_P, 0.005) == fj.jet_transition_velocity(
        k.alpha_H_Kc2, k.c_jet, k.b_jet, RHO_P, 0.005, k.x_jet, k.y_jet)
    assert hydro.jet_rate(k, RHO_P, 55.0, 0.005) == fj.jet_attrition_rate(k.alpha_H_Kc2, k.c_jet, RHO_P, 55.0, 0.005,
                                                                         k.x_jet, k.y_jet)
    assert hydro.bubbling_bed_rate(k, 0.1, 0.2) == 0.0  # clipped below u_mf


def test_reduction_transition_velocity_is_the_physics_one():
    u = np.array([30.0, 42.5, 48.75, 55.0, 55.0, 55.0])
    d = np.array([0.005, 0.005, 0.005, 0.005, 0.004, 0.003])
    R = fj.jet_attrition_rate(ALPHA, C_JET, RHO_P, u, d, X, Y, b_jet=B_JET) * (1 + 0.01 * np.sin(np.arange(6)))
    fit = fit_unification(R, u, d, ALPHA, RHO_P, X, Y)
    u0, se = fit.u_jet0(0.005)
    assert u0 == fj.jet_transition_velocity(ALPHA, fit.c_jet, fit.b_jet, RHO_P, 0.005, X, Y) and se > 0
