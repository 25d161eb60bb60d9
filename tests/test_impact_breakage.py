"""Extents of breakage: definitions, ordering and invariances (property-based)."""
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from labreduce.physics.breakage import extent_of_breakage
from labreduce.kinds.impact.reduction import schumann_curve


def test_definitions_on_a_hand_case():
    e = extent_of_breakage(10.0, 9.0, 0.8)
    assert e["R_minus"] == pytest.approx(0.08)
    assert e["R_plus"] == pytest.approx(0.10)
    assert e["R_star"] == pytest.approx(0.8 / 9.8)
    assert e["R"] == pytest.approx(0.09)
    assert e["loss"] == pytest.approx(0.2)
    assert e["error_band"] == pytest.approx(0.2)


@settings(max_examples=200, deadline=None)
@given(m_f=st.floats(0.01, 100), frac_mp=st.floats(0, 1), frac_de=st.floats(0, 1))
def test_ordering_holds_when_nothing_is_gained(m_f, frac_mp, frac_de):
    m_mp = m_f * frac_mp
    m_de = (m_f - m_mp) * frac_de  # loss >= 0
    e = extent_of_breakage(m_f, m_mp, m_de)
    if m_mp + m_de > 0:
        assert e["R_minus"] <= e["R_star"] + 1e-12
        assert e["R_star"] <= e["R_plus"] + 1e-12
    assert e["loss"] >= -1e-12


@settings(max_examples=100, deadline=None)
@given(m_f=st.floats(0.1, 100), frac_de=st.floats(0, 0.5), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_no_loss_makes_all_definitions_equal_and_unit_invariant(m_f, frac_de, scale):
    m_de = m_f * frac_de
    e = extent_of_breakage(m_f * scale, (m_f - m_de) * scale, m_de * scale)
    for k in ("R_minus", "R_plus", "R_star", "R"):
        assert e[k] == pytest.approx(frac_de, abs=1e-9)


def test_schumann_curve_cumulative_undersize():
    c = schumann_curve([355, 300, 250, 0], [9.0, 0.6, 0.3, 0.1], 355)
    assert list(c["sieve_um"]) == [250, 300, 355]
    assert c["undersize_percent"].tolist() == pytest.approx([1.0, 4.0, 10.0])
    assert c["d_over_df"].iloc[-1] == pytest.approx(1.0)
