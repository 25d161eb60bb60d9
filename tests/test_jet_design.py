"""Design quantities of Tables 5-3/5-4 (u_sup, h_jet, Q split within 1 %) and the §5.3.1 checks."""
import pytest

from labreduce.kinds.jet.design import Setup, condition_table, design_checks
from labreduce.kinds.jet.reduction import DEFAULT_SETTINGS

CONDS = [(30, 5), (42.5, 5), (48.75, 5), (55, 3), (55, 4), (55, 5)]
# Table 5-3 (F-CLC); Q_jet(55, 4 mm) printed 0.0006 is a typo for 0.00069 (Table 5-4, and Q_pb = Q_tot - Q_jet)
F_QJET = [0.00059, 0.00083, 0.00096, 0.00039, 0.00069, 0.00108]
F_QPB = [0.00130, 0.00106, 0.00093, 0.00150, 0.001209, 0.00081]
F_HJET = [0.0482, 0.0562, 0.0597, 0.0362, 0.0495, 0.063]
E_QPB = [0.00113, 0.00089, 0.00076, 0.00133, 0.00103, 0.00064]


def fclc(**kw):
    base = dict(material="F-CLC", m_bed0=3.2, d_bed=0.1, h_tot=0.986, h_bed=0.243, T=293.15, P=101325.0, gas="air",
                rho_p=3300.0, d_p_saut=262e-6, u_sup=0.243, q_tot=0.00189, tdh=0.260, rho_g=1.2, mu_g=1.81e-5,
                alpha_H_Kc2=2.69e-5)
    base.update(kw)
    return Setup(**base)


def eclc(**kw):
    base = dict(material="E-CLC", m_bed0=3.2, d_bed=0.1, h_tot=0.986, h_bed=0.265, T=293.15, P=101325.0, gas="air",
                rho_p=3000.0, d_p_saut=160e-6, u_sup=0.222, q_tot=0.00172, tdh=0.600, rho_g=1.2, mu_g=1.81e-5)
    base.update(kw)
    return Setup(**base)


def _table(setup):
    return condition_table(setup, [(0.0, float("nan"))] + [(u, d * 1e-3) for u, d in CONDS])


def test_table_5_3_flow_split_and_jet_height_within_1_percent():
    t = _table(fclc())
    assert t["Q_pb_m3_s"].iloc[0] == pytest.approx(0.00189, rel=1e-12)  # porous base only: all the flow
    assert t["u_sup_m_s"].iloc[0] == pytest.approx(0.243, rel=1e-12)
    jets = t.iloc[1:]
    for got, exp in zip(jets["Q_jet_m3_s"], F_QJET):
        assert got == pytest.approx(exp, rel=0.01)
    for got, exp in zip(jets["Q_pb_m3_s"], F_QPB):
        assert got == pytest.approx(exp, rel=0.01)
    for got, exp in zip(jets["h_jet_m"], F_HJET):
        assert got == pytest.approx(exp, rel=0.01)
    # X_jet = h_jet / h_bed = 0.26 at 55 m/s, 5 mm (Ch. 6)
    assert jets["X_jet"].iloc[-1] == pytest.approx(0.26, abs=0.005)


def test_table_5_4_flow_split_within_1_percent():
    t = _table(eclc())
    for got, exp in zip(t.iloc[1:]["Q_pb_m3_s"], E_QPB):
        assert got == pytest.approx(exp, rel=0.01)


def test_u_sup_from_terminal_velocity_when_no_flow_is_given():
    s = fclc(u_sup=None, q_tot=None, rho_g=1.184, mu_g=1.849e-5)
    assert s.superficial_velocity() == pytest.approx(0.243, rel=0.005)
    assert s.total_flow() == pytest.approx(s.superficial_velocity() * 3.141592653589793 * 0.1 ** 2 / 4, rel=1e-12)


def _status(checks, prefix):
    row = checks[checks["criterion"].str.startswith(prefix)]
    assert len(row) == 1, prefix
    return row.iloc[0]["status"]


def test_fclc_checks_pass_except_slugging_ratio():
    s = fclc()
    checks, flags, derived = design_checks(s, _table(s), DEFAULT_SETTINGS)
    assert _status(checks, "a)") == "pass"  # 0.743 m freeboard vs 0.260 m TDH
    assert _status(checks, "b)") == "pass"
    assert _status(checks, "e)") == "pass"  # min Q_pb 0.00081 >= Q_mf
    assert _status(checks, "entrainment") == "pass"
    assert _status(checks, "d)") == "fail"  # 2.43 d_bed > 2 d_bed (thesis: no slugging observed)
    assert not any("TDH" in f.where for f in flags)
    assert derived["u_mf_theor_m_s"] == pytest.approx(0.069, rel=0.01)
    assert derived["u_sup_m_s"] / derived["u_mf_theor_m_s"] == pytest.approx(3.5, rel=0.02)  # Table 5-3


def test_eclc_freeboard_case_is_flagged():
    s = eclc()
    checks, flags, _ = design_checks(s, _table(s), DEFAULT_SETTINGS)
    assert _status(checks, "a)") == "marginal"  # 0.721 m freeboard is only 20 % above the 0.600 m TDH
    tdh_flags = [f for f in flags if "TDH" in f.where]
    assert len(tdh_flags) == 1 and "20 %" in tdh_flags[0].message
    s2 = eclc(h_bed=0.45)  # freeboard 0.536 m < TDH: a failure, not a warning
    checks2, flags2, _ = design_checks(s2, _table(s2), DEFAULT_SETTINGS)
    assert _status(checks2, "a)") == "fail"
    assert any(f.level == "error" for f in flags2 if "TDH" in f.where)


def test_background_flow_below_minimum_fluidisation_fails():
    s = fclc(u_mf_exp=0.15)  # Q_mf = 0.00118 > smallest Q_pb 0.00081
    checks, flags, _ = design_checks(s, _table(s), DEFAULT_SETTINGS)
    assert _status(checks, "e)") == "fail"
    assert any("criterion (e)" in f.where for f in flags)
