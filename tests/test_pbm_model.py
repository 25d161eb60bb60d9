"""PBM (thesis Ch. 6): conservation, analytic solutions, thesis quantities, convergence, scheme agreement."""
from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from labreduce import pbm
from labreduce.core.errors import InputError
from labreduce.pbm import hydro
from labreduce.pbm.kernels import AttritionKernels
from labreduce.pbm.model import build, run
from labreduce.physics import fluidisation as fl


def case(name, **sim):
    raw = pbm.get_case(name)
    raw["simulation"].update(sim)
    return raw


def run_raw(raw, **kw):
    return run(build(pbm.parse(raw)), **kw)


def small(name, n=98, t_days=0.02, **sim):
    """A named case on a coarse grid (n classes of 7.5 µm) for a short time."""
    return case(name, n_classes=n, t_days=t_days, psd_times_days=[], **sim)


# ------------------------------------------------------------------ thesis quantities

def test_minimum_mother_size_jet_55_m_s_is_60_um():
    # Eq 6-23 with Eq 6-24 at u_jet = 55 m/s (Table 6-2: 60.0 um)
    d = hydro.min_mother_size_jet(AttritionKernels(), 3300.0, 55.0)
    assert d * 1e6 == pytest.approx(60.0, abs=0.5)


def test_breakability_multiplier_leaves_d_min_and_u_jet0_unchanged():
    k = AttritionKernels()
    for chi in (0.01, 100):
        ks = k.scaled(chi)
        assert hydro.min_mother_size_jet(ks, 3300, 55) == pytest.approx(hydro.min_mother_size_jet(k, 3300, 55))
        assert hydro.jet_transition_velocity(ks, 3300, 0.005) == pytest.approx(
            hydro.jet_transition_velocity(k, 3300, 0.005))


def test_jet_transition_velocity_from_b_jet_is_13_5_m_s():
    # Table 5-5 / 6-2: u_jet,0 = 13.5 m/s at d_or = 5 mm from b_jet = 1.10e-9 1/s (Table 6-4)
    assert hydro.jet_transition_velocity(AttritionKernels(), 3300.0, 0.005) == pytest.approx(13.5, abs=0.05)


def test_u_mf_for_294_7_um_is_0_086():
    # Table 6-4: u_mf = 0.086 m/s for d32 = 294.7 um (Eq 5-22). The thesis gives no gas properties; with air at
    # 25 C from Sutherland's law the correlation gives 0.0845, within the 0.002 that separates the plausible air
    # viscosities 1.81e-5 .. 1.85e-5 Pa s (decisions).
    rho, mu = fl.gas_properties("air", 298.15, 101325.0)
    assert fl.u_mf_baeyens_geldart(294.7e-6, 3300.0, rho, mu, g=9.8) == pytest.approx(0.086, abs=0.002)


def test_cyclone_minimum_mother_size_about_15_um():
    # Eq 6-23 with Eq 6-25 iterated at u_cyc,in = Q/(a b) for u_jet 55 m/s (thesis: 15 um, one 1.5 um class)
    k = AttritionKernels()
    u_in = 55.0 * math.pi * 0.005 ** 2 / 4 / (0.02 * 0.01)
    assert hydro.min_mother_size_cyclone(k, 3300.0, u_in) * 1e6 == pytest.approx(15.0, abs=1.5)


def test_debris_fractions_conserve_mass_and_truncate():
    k = AttritionKernels()
    e = np.linspace(0, 735e-6, 491)
    f = hydro.debris_fractions(e, k.ea1, k.eb1, k.ea2, k.eb2, k.d_max_debris, 0.92)
    assert f.sum() == pytest.approx(1.0, abs=1e-14)
    lo = e[:-1]
    assert f[lo >= 80e-6].sum() == 0.0 and f[lo < 80e-6].min() >= 0
    ft = hydro.debris_fractions(e, k.ea1, k.eb1, k.ea2, k.eb2, k.d_max_debris, 0.3, d_trunc=30e-6)
    assert ft.sum() == pytest.approx(1.0, abs=1e-14) and ft[lo >= 30e-6].sum() == 0.0


# ------------------------------------------------------------------ conservation

@pytest.mark.parametrize("name,scheme,dt", [("fb-2", "thesis", 0.5), ("cfb-3", "thesis", 0.5),
                                            ("cfb-3", "fast", 60.0), ("fb-10", "fast", 30.0),
                                            ("cfb-11", "thesis", 0.5)])
def test_mass_balance_closes_to_1e9(name, scheme, dt):
    res = run_raw(small(name, t_days=0.05 if scheme == "thesis" else 1.0), scheme=scheme, dt=dt)
    assert res.mass_balance_rel_error < 1e-9
    if name.startswith("fb"):
        assert res.mass_lost > 0
    else:  # the cyclone circulates solids
        assert res.time_series()["circulation_rate_kg_s"].max() > 0
    tot_att = sum(res.attrition.values())
    assert tot_att > 0


def test_make_up_restores_reference_mass_and_is_conserved():
    # breakability x100 (cfb-11) loses 0.5 % quickly: make-ups happen, balance still closes
    res = run_raw(case("cfb-11", t_days=1.0, psd_times_days=[]), scheme="fast", dt=60.0)
    assert res.n_makeups >= 1
    assert res.mass_makeup == pytest.approx(sum(m for _, m in res.makeups), rel=1e-12)
    assert all(m >= 0.005 * 3.2 * (1 - 1e-9) for _, m in res.makeups)
    assert res.mass_balance_rel_error < 1e-9


def test_schedule_changes_conserve_mass():
    raw = small("cfb-3", t_days=0.06)
    raw["schedule"] = [{"t_start_days": 0, "t_end_days": 0.02, "u_jet": 55},
                       {"t_start_days": 0.02, "t_end_days": 0.04, "u_jet": 95},
                       {"t_start_days": 0.04, "t_end_days": 0.06, "u_jet": 75, "q_pb": 0.0005}]
    for scheme, dt in (("thesis", 0.5), ("fast", 20.0)):
        res = run_raw(copy.deepcopy(raw), scheme=scheme, dt=dt)
        assert res.mass_balance_rel_error < 1e-9
        assert len(res.segments) == 3


# ------------------------------------------------------------------ analytic solutions

def _erosion_raw():
    """One populated wide class, bubbling bed only (no jet, X_jet = 0), no entrainment, fixed u_mf, debris kept
    below the minimum mother size: the class erodes at the constant rate R_bb (Eq 6-54)."""
    raw = case("fb-2", edges_um=[0, 10, 20, 30, 40, 50, 100, 200, 400], t_days=1.0, psd_times_days=[],
               u_mf_m_s=0.05)
    raw["units"][0].update(u_jet=0.0, q_pb=0.002, entrainment="none")
    raw["material"]["breakability"] = 1000.0
    raw["kernels"] = {"d_max_debris": 40e-6}
    raw["initial_psd"] = {"mass_kg": 3.2, "kind": "table", "edges_um": [0, 10, 20, 30, 40, 50, 100, 200, 400],
                          "fractions": [0, 0, 0, 0, 0, 0, 0, 1]}
    return raw


def _rate(raw):
    k = AttritionKernels().scaled(1000.0)
    u_sup = 0.002 / (math.pi * 0.1 ** 2 / 4)
    return k.alpha_H_Kc2 * k.c_bb * (u_sup - 0.05)


def test_pure_erosion_follows_exponential_mass_and_cube_root_size():
    raw = _erosion_raw()
    rdot = _rate(raw)
    res = run_raw(raw, scheme="fast", dt=600.0)
    t = res.t_end_s
    m0 = 3.2
    assert rdot * t > 0.3  # a real test: mass falls by more than a quarter
    assert res.bed_m[-1] == pytest.approx(m0 * math.exp(-rdot * t), rel=1e-10)
    d0 = 300e-6  # initial size = class midpoint
    assert res.bed_sizes[-1] == pytest.approx(d0 * math.exp(-rdot * t / 3), rel=1e-10)
    # the debris is all the bed lost by the class, and sits below d_max_debris
    assert res.attrition["bubbling_bed"] == pytest.approx(m0 - res.bed_m[-1], rel=1e-10)
    assert res.bed_m[:4].sum() == pytest.approx(m0 - res.bed_m[-1], rel=1e-10)


def test_thesis_euler_converges_first_order_to_exponential():
    raw = _erosion_raw()
    raw["simulation"]["t_days"] = 0.25
    rdot = _rate(raw)
    errs = []
    for dt in (2.0, 1.0, 0.5):
        res = run_raw(copy.deepcopy(raw), scheme="thesis", dt=dt)
        exact = 3.2 * math.exp(-rdot * res.t_end_s)
        errs.append(abs(res.bed_m[-1] - exact) / exact)
    assert errs[0] > errs[1] > errs[2] > 0
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.05)
    assert errs[1] / errs[2] == pytest.approx(2.0, rel=0.05)


def test_no_attrition_no_entrainment_leaves_psd_unchanged():
    for name in ("fb-2", "cfb-3"):
        raw = small(name, t_days=0.05)
        raw["kernels"] = {"c_jet": 0.0, "c_bb": 0.0, "c_cyc": 0.0}
        raw["units"][0]["entrainment"] = "none"
        m = build(pbm.parse(raw))
        res = run(m, scheme="thesis")
        np.testing.assert_array_equal(res.bed_m, m.x0 * 3.2)
        assert res.mass_lost == 0.0 and sum(res.attrition.values()) == 0.0


def test_entrainment_only_removes_classes_slower_than_u_sup():
    raw = small("fb-2", t_days=0.05)
    raw["kernels"] = {"c_jet": 0.0, "c_bb": 0.0}
    m = build(pbm.parse(raw))
    res = run(m, scheme="thesis")
    u_sup = res.segments[0].u_sup
    vt = np.array([fl.terminal_velocity(d, 3300.0, m.rho_g, m.mu_g, g=9.8) for d in m.mid])
    changed = res.bed_m != m.x0 * 3.2
    assert changed.any()
    assert np.all(vt[changed] < u_sup)
    assert np.all(res.bed_m[vt >= u_sup] == (m.x0 * 3.2)[vt >= u_sup])
    assert res.mass_lost > 0


# ------------------------------------------------------------------ numerics

def test_thesis_scheme_refuses_dt_above_dt_max():
    raw = small("cfb-3")
    with pytest.raises(InputError) as e:
        run_raw(raw, scheme="thesis", dt=5.0)
    assert e.value.field == "simulation.dt_s" and "dt_max" in str(e.value)


def test_substep_guard_reports():
    raw = _erosion_raw()
    raw["material"]["breakability"] = 1e8  # R_bb dt = 1.4 at dt = 2 s
    raw["simulation"]["t_days"] = 0.001
    res = run_raw(raw, scheme="thesis", dt=2.0)
    assert res.guard_counts["substeps"] > 0
    assert any(f.kind == "substep" for f in res.flags)
    assert np.all(res.bed_m >= 0)
    assert res.mass_balance_rel_error < 1e-9


def test_fast_scheme_agrees_with_thesis_scheme_at_small_dt():
    raw = small("cfb-10", t_days=0.1)
    a = run_raw(copy.deepcopy(raw), scheme="thesis", dt=0.1)
    b = run_raw(copy.deepcopy(raw), scheme="fast", dt=0.1)
    assert b.bed_d32_um == pytest.approx(a.bed_d32_um, rel=5e-3)
    assert b.bed_d43_um == pytest.approx(a.bed_d43_um, rel=5e-3)
    assert b.mass_lost == pytest.approx(a.mass_lost, rel=5e-3)


def test_convergence_in_time_step_on_a_full_case():
    lost = []
    for dt in (1.0, 0.5, 0.25):
        res = run_raw(small("fb-9", t_days=0.05), scheme="thesis", dt=dt)
        lost.append(res.attrition["jet"] + res.attrition["bubbling_bed"])
    assert abs(lost[1] - lost[2]) < abs(lost[0] - lost[1]) or abs(lost[1] - lost[2]) < 1e-6 * lost[2]


def test_solution_independent_of_class_count():
    # thesis 7.2.4 asks for the class-count sensitivity: halving the class width (196 -> 392 classes) changes
    # bed d32, d43, the loss and the attrition by less than 0.5 %, and the attrition converges monotonically
    out = {}
    for n in (98, 196, 392):
        res = run_raw(case("fb-9", n_classes=n, t_days=0.5, psd_times_days=[]), scheme="fast", dt=60.0)
        out[n] = (res.bed_d32_um, res.bed_d43_um, res.mass_lost, sum(res.attrition.values()))
    for a, b in zip(out[196], out[392]):
        assert abs(a - b) / b < 5e-3
    att = [out[n][3] for n in (98, 196, 392)]
    assert att[0] > att[1] > att[2]


def test_fast_scheme_at_large_dt_agrees_with_thesis_scheme():
    # the fast scheme at dt = 60 s (quasi-steady, sub-cycled circulation loop) against the thesis scheme at 0.5 s
    raw = case("cfb-3", n_classes=196, t_days=0.5, psd_times_days=[])
    a = run_raw(copy.deepcopy(raw), scheme="thesis", dt=0.5)
    b = run_raw(copy.deepcopy(raw), scheme="fast", dt=60.0)
    assert a.mass_lost > 0 and a.holdups["recycle"] > 0
    assert b.bed_d32_um == pytest.approx(a.bed_d32_um, rel=5e-3)
    assert b.bed_d43_um == pytest.approx(a.bed_d43_um, rel=5e-3)
    assert b.mass_lost == pytest.approx(a.mass_lost, rel=5e-3)
    assert b.holdups["recycle"] == pytest.approx(a.holdups["recycle"], rel=2e-2)
    assert b.n_makeups == a.n_makeups


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=12, deadline=None)
@given(chi=st.sampled_from([0.01, 1.0, 100.0, 1e4]), u_jet=st.sampled_from([30.0, 55.0, 115.0]),
       scheme_dt=st.sampled_from([("thesis", 0.5), ("thesis", 1.0), ("fast", 0.5), ("fast", 7.0), ("fast", 300.0)]),
       cfb=st.booleans(), q_pb=st.sampled_from([0.0, 0.0008]))
def test_mass_balance_property(chi, u_jet, scheme_dt, cfb, q_pb):
    raw = small("cfb-3" if cfb else "fb-2", n=49, t_days=0.02)
    raw["material"]["breakability"] = chi
    raw["units"][0].update(u_jet=u_jet, q_pb=q_pb)
    scheme, dt = scheme_dt
    m = build(pbm.parse(raw))
    try:
        res = run(m, scheme=scheme, dt=dt)
    except InputError as e:  # dt above dt_max for the thesis scheme is refused, never run
        assert scheme == "thesis" and e.field == "simulation.dt_s"
        return
    assert res.mass_balance_rel_error < 1e-9
    assert np.all(res.bed_m >= 0) and np.all(res.bed_n >= 0)


def test_initial_gaussian_reproduces_printed_statistics():
    # Fig 6-13: the Gaussian on 490 classes has d32 = 294.7 um and mean 338.8 um
    m = build(pbm.build_case("cfb-3"))
    mid = m.mid * 1e6
    assert (m.x0 * mid).sum() == pytest.approx(338.8, abs=1e-6)
    assert 1.0 / (m.x0 / mid).sum() == pytest.approx(294.7, abs=1e-6)
    assert m.x0.sum() == pytest.approx(1.0, abs=1e-14)


def test_maximum_elutriated_size_53_um_at_0_243_m_s():
    # Table 6-2: d_p,max_elut (calculated) = 53 um at u_sup = 0.243 m/s
    m = build(pbm.build_case("validation"))
    assert m.d_max_elutriated(0.243) * 1e6 == pytest.approx(53.0, abs=0.5)
