"""Thesis Tables 3-1 to 3-4 reproduced from the equations (independent oracle: the printed tables)."""
import numpy as np
import pytest

from labreduce.kernels.evaluate import single_particle_v0
from labreduce.kinds.dem.reduction import transition_velocity as dem_v0
from labreduce.physics.breakage import cutoff_sieve, fragmentation_threshold, representative_size, truncate
from labreduce.physics.impact import transition_velocity

TABLE_3_1 = [((355, 400), 300, 0.39), ((300, 355), 250, 0.42), ((250, 280), 212, 0.39), ((212, 250), 180, 0.38),
             ((180, 212), 150, 0.42)]
TABLE_3_2 = [((212, 250), 180, 0.38), ((160, 180), 140, 0.33), ((125, 140), 106, 0.39)]


@pytest.mark.parametrize("cut,cutoff,r_prime", TABLE_3_1 + TABLE_3_2)
def test_cutoff_and_fragmentation_threshold(cut, cutoff, r_prime):
    c = cutoff_sieve(cut[0])
    assert c == cutoff
    assert truncate(fragmentation_threshold(c, cut[0]), 2) == pytest.approx(r_prime, abs=1e-12)


@pytest.mark.parametrize("cut,v_printed", [((355, 400), 0.83), ((300, 355), 0.89), ((250, 280), 0.99),
                                           ((212, 250), 1.07), ((180, 212), 1.16)])
def test_table_3_3_transition_velocity_f_clc(cut, v_printed):
    d = representative_size(*cut) * 1e-6
    v = transition_velocity(2.69e-5, 2.32e-5, 3300.0, d)
    assert round(float(v), 2) == v_printed


@pytest.mark.parametrize("cut,v_printed", [((212, 250), 1.3), ((160, 180), 1.6), ((125, 140), 1.8)])
def test_table_3_4_transition_velocity_e_clc(cut, v_printed):
    d = representative_size(*cut) * 1e-6
    v = transition_velocity(1.05e-4, 1.30e-4, 3000.0, d)
    assert round(float(v), 1) == v_printed


def test_arithmetic_mean_does_not_reproduce_table_3_3():
    """The reason the geometric mean is the default: the arithmetic mean misses two printed values."""
    got = [round(float(transition_velocity(2.69e-5, 2.32e-5, 3300.0, representative_size(*c, "arithmetic") * 1e-6)), 2)
           for c in [(212, 250), (180, 212)]]
    assert got != [1.07, 1.16]


def test_inclined_transition_velocity_scales_with_sin_theta():
    d = representative_size(355, 400) * 1e-6
    v90 = transition_velocity(2.69e-5, 2.32e-5, 3300.0, d)
    v30 = transition_velocity(2.69e-5, 2.32e-5, 3300.0, d, np.deg2rad(30))
    assert v30 == pytest.approx(v90 / np.sqrt(0.5), rel=1e-12)


def test_no_transition_velocity_for_non_positive_b_sp():
    assert np.isnan(transition_velocity(2.69e-5, -1e-3, 3300.0, 377e-6))


def test_one_transition_velocity_for_the_impact_kind_dem_and_the_kernels():
    # Eq 3-14/4-46 is written once (physics.impact); the DEM reduction and the kernel evaluation give its bits
    d = np.array([196e-6, 265e-6, 377.5e-6])
    theta = np.deg2rad(np.array([90.0, 60.0, 30.0]))
    v = transition_velocity(2.69e-5, 2.32e-5, 3300.0, d, theta)
    np.testing.assert_array_equal(dem_v0(d, theta, 3300.0, 2.69e-5, 2.32e-5), v)
    np.testing.assert_array_equal(single_particle_v0({"alpha_H_Kc2": 2.69e-5, "b_sp": 2.32e-5}, d, 3300.0, theta), v)
