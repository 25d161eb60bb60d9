"""Cyclone correlations (thesis Eqs 4-3, 4-4, 4-59 to 4-61)."""
import numpy as np
import pytest

from labreduce.kernels.evaluate import cyclone_extent as kernel_extent
from labreduce.kernels.evaluate import cyclone_u0
from labreduce.physics.cyclone import (cyclone_extent, inlet_pipe_A, inlet_pipe_B, inlet_pipe_particle_velocity,
                                       lumped_group, transition_velocity)

ALPHA = 2.69e-5  # Table 3-3
C_CYC, B_CYC = 1.67e-6, 4.95e-5  # Table 6-4


@pytest.mark.parametrize("d_um,ratio", [(377.5, 0.362), (327.5, 0.386), (265, 0.421), (231, 0.443), (196, 0.468)])
def test_inlet_pipe_ratio_at_rig_length(d_um, ratio):
    # spec §10: v_p/u at L = 0.33 m, d_p in µm
    assert inlet_pipe_particle_velocity(20.0, d_um, 0.33) / 20.0 == pytest.approx(ratio, abs=6e-4)


def test_inlet_pipe_subfunctions_at_reference_length():
    # spec §2.8: 377.5 µm A=0.506, B=0.131, v/u=0.447 at L=Lmax; 196 µm A=0.553, B=0.060, v/u=0.522
    assert inlet_pipe_A(377.5) == pytest.approx(0.506, abs=6e-4)
    assert inlet_pipe_B(377.5) == pytest.approx(0.131, abs=6e-4)
    assert inlet_pipe_particle_velocity(1.0, 377.5, 1.0) == pytest.approx(0.447, abs=6e-4)
    assert inlet_pipe_A(196) == pytest.approx(0.553, abs=6e-4)
    assert inlet_pipe_particle_velocity(1.0, 196, 1.0) == pytest.approx(0.522, abs=6e-4)


def test_inlet_pipe_limits():
    d = np.array([200.0, 300.0, 380.0])
    assert np.all(inlet_pipe_particle_velocity(10.0, d, 0.0) == 0)
    # Michaelis-Menten saturation: v -> u A_p for L >> B_p L_max; half of it at L = B_p L_max
    assert np.allclose(inlet_pipe_particle_velocity(10.0, d, 1e6), 10 * inlet_pipe_A(d), rtol=1e-5)
    assert np.allclose(inlet_pipe_particle_velocity(10.0, d, inlet_pipe_B(d)), 5 * inlet_pipe_A(d))
    # smaller particles accelerate faster (the entrance effect of thesis §4.2.4.4)
    v = inlet_pipe_particle_velocity(20.0, d, 0.33)
    assert np.all(np.diff(v) < 0)


def test_transition_velocity_is_zero_of_line():
    d = np.array([196e-6, 377.5e-6])
    mu = np.array([0.1, 1.0])
    u0 = transition_velocity(d, mu, ALPHA, C_CYC, B_CYC)
    assert np.allclose(C_CYC * lumped_group(u0, d, mu, ALPHA) - B_CYC, 0, atol=1e-15)
    # spec §8 A1: +1/3 gives 5.15 (196 µm, 0.1) .. 7.47 m/s (377.5 µm, 1)
    assert u0 == pytest.approx([5.15, 7.47], abs=0.01)
    assert transition_velocity(377.5e-6, 0.1, ALPHA, C_CYC, B_CYC) == pytest.approx(6.40, abs=0.01)


def test_cyclone_extent_table_and_threshold():
    # spec §10: Eq 4-3 without -b_cyc
    assert cyclone_extent(20, 377.5e-6, 0.1, ALPHA, C_CYC) == pytest.approx(1.51e-3, rel=3e-3)
    assert cyclone_extent(24, 377.5e-6, 1.0, ALPHA, C_CYC) == pytest.approx(1.65e-3, rel=3e-3)
    assert cyclone_extent(16, 196e-6, 0.1, ALPHA, C_CYC, 1.0) == 0.0
    assert cyclone_extent(20, 377.5e-6, 0.1, ALPHA, C_CYC, B_CYC) == pytest.approx(1.459e-3, rel=3e-3)


def test_kernel_evaluation_calls_the_one_cyclone_correlation():
    # Eqs 4-3/4-4 are written once (physics.cyclone); the kernel evaluation passes its indices through
    p = {"alpha_H_Kc2": ALPHA, "c_cyc": C_CYC, "b_cyc": B_CYC, "exp_u": 2.75, "exp_d": -0.87, "exp_mu": -0.21}
    e = {"u": 2.75, "d": -0.87, "mu": -0.21}
    u, d, mu = np.array([12.0, 20.0, 24.0]), np.array([377.5e-6, 265e-6, 196e-6]), np.array([0.1, 0.3, 1.0])
    np.testing.assert_array_equal(kernel_extent(p, u, d, mu), cyclone_extent(u, d, mu, ALPHA, C_CYC, B_CYC, e))
    np.testing.assert_array_equal(cyclone_u0(p, d, mu), transition_velocity(d, mu, ALPHA, C_CYC, B_CYC, e))
    assert lumped_group(20.0, 377.5e-6, 0.1, ALPHA, {"u": 3.0, "d": -1.0, "mu": -0.2}) == pytest.approx(
        lumped_group(20.0, 377.5e-6, 0.1, ALPHA), rel=1e-14)
