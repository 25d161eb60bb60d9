"""Built-in thesis kernels and the evaluation functions: thesis tables and analytic properties as oracles."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from labreduce import kernels as K
from labreduce.core.errors import InputError
from labreduce.kernels.evaluate import beta_density, debris_beta_weight
from labreduce.core.units import Q_


@pytest.fixture(scope="module")
def ks():
    return K.thesis_kernels()


def test_table_6_4_values_in_si(ks):
    assert ks["single_particle"].params_si == {"alpha_H_Kc2": 2.69e-5, "b_sp": 2.32e-5, "rho_p": 3300.0}
    j = ks["jet"].params_si
    assert (j["c_jet"], j["b_jet"], j["x"], j["y"]) == (5.53e-7, 1.10e-9, 2.0, 1.7)
    assert j["d_or_ref"] == pytest.approx(0.005, rel=1e-12)
    assert ks["bubbling_bed"].params_si["c_bb"] == 1.25e-3
    c = ks["cyclone"].params_si
    assert (c["c_cyc"], c["b_cyc"], c["exp_u"], c["exp_d"], c["exp_mu"]) == (1.67e-6, 4.95e-5, 3.0, -1.0, -0.2)
    d = ks["debris_psd_bed"].params_si
    assert (d["e_a1"], d["e_b1"], d["e_a2"], d["e_b2"]) == (1.64, 49.83, 3.07, 4.78)
    assert d["d_max"] == pytest.approx(80e-6, rel=1e-12)
    assert ks["debris_psd_cyclone"].params_si["beta"] == 0.3
    v = K.thesis_kernels("validation")
    assert v["bubbling_bed"].params_si["c_bb"] == 4.85e-4 and v["bubbling_bed"].params_si["u_mf"] == 0.020
    assert {k.material for k in ks} == {"F-CLC"}  # the PBM's material only, unless asked
    # every thesis parameter names its source
    assert all(p.source for k in ks for p in k.parameters.values())
    assert all(k.source == "thesis" for k in ks)


def test_single_particle_v0_reproduces_table_3_3(ks):
    """Eq 3-14 with the geometric mean of each cut gives Table 3-3 (0.83 ... 1.16 m/s)."""
    cuts = [(355, 400), (300, 355), (250, 280), (212, 250), (180, 212)]
    d = np.array([math.sqrt(a * b) for a, b in cuts]) * 1e-6
    v0 = K.threshold(ks["single_particle"], d_p=d)
    np.testing.assert_array_equal(np.round(v0, 2), [0.83, 0.89, 0.99, 1.07, 1.16])
    e = K.thesis_kernels(materials=("F-CLC", "E-CLC"))["single_particle:E-CLC"]
    v0e = K.threshold(e, d_p=np.array([math.sqrt(125 * 140), math.sqrt(212 * 250)]) * 1e-6)
    assert round(float(v0e[1]), 1) == 1.3  # Table 3-4, 212-250 µm


def test_inclined_impact_v0_scales_with_sin_theta(ks):
    """Eq 4-46: v_p0(θ) = v_p0(90°)/sqrt(sin θ), and R depends on v² sin θ only."""
    k = ks["single_particle"]
    v90 = K.threshold(k, d_p=300e-6)
    v30 = K.threshold(k, d_p=300e-6, theta=math.radians(30))
    assert v30 == pytest.approx(v90 / math.sqrt(0.5), rel=1e-12)
    r = K.evaluate(k, d_p=300e-6, v=20.0, theta=Q_(30, "deg"))
    assert r == pytest.approx(K.evaluate(k, d_p=300e-6, v=20.0 * math.sqrt(0.5)), rel=1e-12)


def test_minimum_mother_size_60_um_at_55_m_s(ks):
    """Eq 6-23 with the Bentham velocity (6-24) at 55 m/s gives d_min = 60.0 µm (Table 6-2)."""
    p = ks["single_particle"].params_si
    v_crit = 0.0719 * 55.0 ** 0.84
    d_min = p["b_sp"] / (p["alpha_H_Kc2"] * p["rho_p"] * v_crit ** 2)
    # 60.2 µm; the thesis reports 60.0 (the PBM's 1.5 µm class edge nearest to it)
    assert d_min == pytest.approx(60.0e-6, abs=0.5e-6)
    # and it is the zero of the single-particle kernel
    with pytest.warns(K.KernelValidityWarning, match="d_p"):  # 60 µm is far below the 180 µm tested
        assert K.evaluate(ks["single_particle"], d_p=d_min, v_p=v_crit, clip=False) == pytest.approx(0, abs=1e-18)


def test_jet_u0_13_5_m_s_at_5_mm(ks):
    k = ks["jet"]
    assert K.threshold(k, d_or=0.005) == pytest.approx(13.5, abs=0.05)
    with pytest.warns(K.KernelValidityWarning, match="u_jet"):
        assert K.evaluate(k, u_jet=K.threshold(k, d_or=0.004), d_or=0.004, clip=False) == pytest.approx(0, abs=1e-22)
    # below the transition velocity the rate is zero (clipped), not negative
    with pytest.warns(K.KernelValidityWarning):
        assert K.evaluate(k, u_jet=10.0, d_or=0.005) == 0.0


def test_jet_rate_power_law_and_gated_form(ks):
    """Ṙ_jet + b_jet scales as u^2 d^1.7 (Eq 6-43); 'gated' is Eq 6-43 as printed (no intercept above u_jet0)."""
    k = ks["jet"]
    b = k.params_si["b_jet"]
    r1 = K.evaluate(k, u_jet=30.0, d_or=0.005) + b
    r2 = K.evaluate(k, u_jet=55.0, d_or=0.003) + b
    assert r2 / r1 == pytest.approx((55 / 30) ** 2 * (3 / 5) ** 1.7, rel=1e-12)
    g = K.evaluate(k, u_jet=55.0, d_or=0.005, form="gated")
    assert g == pytest.approx(K.evaluate(k, u_jet=55.0, d_or=0.005) + b, rel=1e-12)
    with pytest.warns(K.KernelValidityWarning):
        assert K.evaluate(k, u_jet=13.0, d_or=0.005, form="gated") == 0.0
    # two orifices double the group (Eq 6-43 n_or), outside the tested single jet -> warns
    with pytest.warns(K.KernelValidityWarning, match="n_or"):
        r = K.evaluate(k, u_jet=55.0, d_or=0.005, n_or=2)
    assert r + b == pytest.approx(2 * (K.evaluate(k, u_jet=55.0, d_or=0.005) + b), rel=1e-12)


def test_bubbling_bed_reproduces_table_5_5():
    """Eq 6-54 with Table 6-2: 2.69e-5 x 4.85e-4 x (0.243 - 0.020) = 2.9e-9 1/s (Table 5-5)."""
    k = K.thesis_kernels("validation")["bubbling_bed"]
    r = K.evaluate(k, u_sup=0.243)  # u_mf taken from the kernel (0.020)
    assert r == pytest.approx(2.69e-5 * 4.85e-4 * 0.223, rel=1e-12)
    assert round(r * 1e9, 1) == 2.9
    assert K.evaluate(k, u_sup=0.243, u_mf=0.3, clip=True) == 0.0


def test_cyclone_extent_and_transition_velocity(ks):
    """R_cyc ∝ u³/(d μ^0.2) (Eq 6-69); u_cyc0 is the zero of the line (Eq 4-4 with +1/3)."""
    k = ks["cyclone"]
    b = k.params_si["b_cyc"]
    r1 = K.evaluate(k, u_cyc_in=12.0, d_p=377.5e-6, mu=0.1) + b
    r2 = K.evaluate(k, u_cyc_in=24.0, d_p=195.3e-6, mu=1.0) + b
    assert r2 / r1 == pytest.approx(8.0 * (377.5 / 195.3) * 10 ** -0.2, rel=1e-12)
    u0 = K.threshold(k, d_p=300e-6, mu=1.0)
    with pytest.warns(K.KernelValidityWarning):
        assert K.evaluate(k, u_cyc_in=u0, d_p=300e-6, mu=1.0, clip=False) == pytest.approx(0, abs=1e-15)
    assert 5 < u0 < 9  # the printed -1/3 exponent would give ~0.15 m/s (ch4 spec A1)


def test_debris_psd_modes_weights_and_normalisation(ks):
    k = ks["debris_psd_bed"]
    p = k.params_si
    d = np.linspace(0.0, 80e-6, 160001)
    # analytic mode of each beta: d_max e_a / (e_a + e_b) (2.55 and 31.3 µm: "about 2.5 and 30 µm")
    for a, b, mode in ((p["e_a1"], p["e_b1"], 2.55e-6), (p["e_a2"], p["e_b2"], 31.3e-6)):
        x = np.asarray(beta_density(d, a, b, p["d_max"]))
        assert d[np.argmax(x)] == pytest.approx(p["d_max"] * a / (a + b), abs=1e-9)
        assert d[np.argmax(x)] == pytest.approx(mode, abs=0.05e-6)
    # Γ-normalised mixture integrates to 1; beta = 1 - 0.3 X_jet (Eq 6-62) = 0.922 at X_jet = 0.26
    x = K.evaluate(k, d_p=d, X_jet=0.26, factorials="gamma")
    assert np.trapezoid(x, d) == pytest.approx(1.0, abs=1e-6)
    assert debris_beta_weight(p, X_jet=0.26) == pytest.approx(0.922, rel=1e-12)
    x1 = K.evaluate(k, d_p=d, X_jet=0.0, factorials="gamma")  # all beta 1
    assert np.trapezoid(x1 * d, d) == pytest.approx(80e-6 * (p["e_a1"] + 1) / (p["e_a1"] + p["e_b1"] + 2),
                                                    rel=1e-5)
    # outside [0, d_max] the density is zero
    with pytest.warns(K.KernelValidityWarning):
        assert K.evaluate(k, d_p=np.array([-1e-6, 81e-6]), X_jet=0.26).tolist() == [0.0, 0.0]
    with pytest.raises(InputError, match="X_jet"):
        K.evaluate(k, d_p=10e-6)
    # the cyclone debris mixture is fixed (beta = 0.3)
    xc = K.evaluate(ks["debris_psd_cyclone"], d_p=d, factorials="gamma")
    assert np.trapezoid(xc, d) == pytest.approx(1.0, abs=1e-6)


def test_validity_warns_or_raises_with_strict(ks):
    k = ks["jet"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        K.evaluate(k, u_jet=np.array([30.0, 55.0]), d_or=np.array([0.003, 0.005]))  # inside: no warning
    with pytest.warns(K.KernelValidityWarning, match="u_jet"):
        K.evaluate(k, u_jet=115.0, d_or=0.005)
    with pytest.raises(InputError) as e:
        K.evaluate(k, u_jet=115.0, d_or=0.005, strict=True)
    assert e.value.field == "jet.validity.u_jet"
    # units at the boundary: a pint quantity is converted (and checked) at the edge
    assert K.evaluate(k, u_jet=Q_(55, "m/s"), d_or=Q_(5, "mm")) == K.evaluate(k, u_jet=55.0, d_or=0.005)
    with pytest.raises(InputError) as e:
        K.evaluate(k, u_jet=Q_(55, "kg"), d_or=0.005)
    assert e.value.field == "u_jet"
    with pytest.raises(InputError) as e:
        K.evaluate(k, u_cyc_in=20.0, d_or=0.005)
    assert e.value.field == "u_cyc_in"
    sp = ks["single_particle"]
    with pytest.raises(InputError, match="needs the input 'v_p'"):
        K.evaluate(sp, d_p=300e-6)
