"""Fits that the data cannot identify give InputError or an error-level flag, never a number (issue 8).

Cases: one velocity only, collinear u and d_or, fewer points than parameters, all debris below the balance
resolution, a zero or negative rate under a logarithm; for labreduce.fits.powerlaw and the impact, cyclone and
jet reductions.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from labreduce.core.errors import InputError
from labreduce.fits.powerlaw import fit_power_law_loglinear, fit_power_law_nls
from labreduce.readers.workbook import read_workbook, write_workbook

ROOT = Path(__file__).resolve().parents[1]
FITS = [fit_power_law_loglinear, fit_power_law_nls]


def _jet_data(rng, u, d, x=2.0, y=1.7, A=1e-7):
    u, d = np.asarray(u, float), np.asarray(d, float)
    return A * (u / 55) ** x * (d / 0.005) ** y * (1 + 0.03 * rng.standard_normal(len(u)))


# ------------------------------------------------------------------------------------------ powerlaw module

@pytest.mark.parametrize("fit", FITS)
def test_one_velocity_only_is_not_identified(fit):
    rng = np.random.default_rng(1)
    u = np.full(6, 55.0)
    with pytest.raises(InputError, match="single value"):
        fit(_jet_data(rng, u, np.full(6, 0.005)), {"u_jet": u})


@pytest.mark.parametrize("fit", FITS)
def test_collinear_velocity_and_orifice_are_not_identified(fit):
    rng = np.random.default_rng(2)
    u = np.array([30.0, 40, 50, 55, 60, 70])
    d = 0.005 * (u / 55) ** 0.5  # every run changed both together: ln d = const + 0.5 ln u
    with pytest.raises(InputError, match="collinear"):
        fit(_jet_data(rng, u, d), {"u_jet": u, "d_or": d})


@pytest.mark.parametrize("fit", FITS)
def test_fewer_points_than_parameters(fit):
    rng = np.random.default_rng(3)
    u, d = np.array([40.0, 55, 70]), np.array([0.003, 0.005, 0.004])
    with pytest.raises(InputError, match="point"):
        fit(_jet_data(rng, u, d), {"u_jet": u, "d_or": d})


@pytest.mark.parametrize("fit", FITS)
@pytest.mark.parametrize("bad", [0.0, -1e-8, np.nan])
def test_zero_or_negative_rate_under_log(fit, bad):
    rng = np.random.default_rng(4)
    u = np.array([30.0, 40, 50, 55, 60, 70])
    R = _jet_data(rng, u, np.full(6, 0.005))
    R[2] = bad
    with pytest.raises(InputError, match="logarithm"):
        fit(R, {"u_jet": u})


def test_zero_explanatory_value_under_log():
    u = np.array([0.0, 40, 50, 55, 60, 70])
    with pytest.raises(InputError, match="logarithm"):
        fit_power_law_loglinear(np.ones(6), {"u_jet": u})


# ------------------------------------------------------------------------------------------ impact

def test_impact_line_one_energy_only():
    from labreduce.kinds.impact.reduction import breakability_line

    X = np.full(5, 120.0)
    R = np.array([0.01, 0.011, 0.012, 0.009, 0.010])
    for w in ("ols", "relative"):
        with pytest.raises(InputError, match="abscissa"):
            breakability_line(X, R, 1e-4, w)
    with pytest.raises(InputError, match="point"):
        breakability_line([100.0, 200.0], [0.01, 0.02], 1e-4, "relative")


def test_impact_campaign_with_one_velocity_flags_instead_of_fitting(tmp_path):
    from labreduce.kinds import impact as ie

    book = read_workbook(ROOT / "raw_data" / "impact" / "impact_F-CLC_washed.xlsx", ie.SCHEMA)
    sheets = {k: v.drop(columns=["_row"]) for k, v in book.sheets.items()}
    runs = sheets["runs"]
    one = runs[(runs["velocity_m_s"] == runs["velocity_m_s"].iloc[0])
               & (runs["feed_lo_um"] == runs["feed_lo_um"].iloc[0]) & (runs["angle_deg"] == 90)
               & (runs["impact_no"] == 1)]
    assert len(one) >= 2 and one["velocity_m_s"].nunique() == 1
    sheets["runs"] = one
    sheets.pop("sieve_analysis")
    write_workbook(tmp_path / "one_velocity.xlsx", sheets)
    res = ie.reduce(tmp_path / "one_velocity.xlsx")
    assert res.fits == []
    bad = [f for f in res.flags if f.kind == "fit_not_identified"]
    assert bad and all(f.level == "error" for f in bad)
    assert not any(k.get("type") == "single_particle" for k in _kernels_or_empty(res))


def _kernels_or_empty(res):
    try:
        return res.kernels()
    except InputError:
        return []


# ------------------------------------------------------------------------------------------ cyclone

def test_cyclone_all_debris_below_resolution(tmp_path):
    from labreduce.kinds import cyclone as ce

    book = read_workbook(ROOT / "raw_data" / "cyclone" / "velocity_loading_355-400.xlsx", ce.SCHEMA)
    sheets = {k: v.drop(columns=["_row"]) for k, v in book.sheets.items()}
    sheets["passes"]["m_debris_g"] = 0.0
    sheets["passes"]["filter_gain_g"] = 0.0
    write_workbook(tmp_path / "no_debris.xlsx", sheets)
    res = ce.reduce(tmp_path / "no_debris.xlsx")
    assert res.passes["excluded"].all()
    assert not res.conditions["in_fits"].any()
    assert res.unification is None and res.joint is None
    assert any(f.where == "power laws and unification line" and "nothing fitted" in f.message for f in res.flags)
    assert not any(k.get("type") == "cyclone" for k in _kernels_or_empty(res))


def test_cyclone_unification_one_velocity_only():
    from labreduce.kinds.cyclone.reduction import joint_power_law, unification_fit

    u = np.full(4, 20.0)
    mu = np.full(4, 0.3)
    d = np.full(4, 377.5e-6)
    R = np.array([1e-3, 1.1e-3, 0.9e-3, 1.05e-3])
    with pytest.raises(InputError):
        unification_fit(R, u, d, mu, 2.69e-5)
    with pytest.raises(InputError, match="single value"):
        joint_power_law(R, u, np.array([0.1, 0.3, 0.6, 1.0]), d)


def test_cyclone_collinear_velocity_and_loading():
    from labreduce.kinds.cyclone.reduction import joint_power_law

    u = np.array([16.0, 20, 24, 16, 20, 24])
    mu = 0.3 * (u / 20) ** 2  # loading always changed with the velocity
    d = np.array([300e-6, 300e-6, 300e-6, 400e-6, 400e-6, 400e-6])
    R = 1e-3 * (u / 20) ** 3 * (1 + 0.02 * np.random.default_rng(5).standard_normal(6))
    with pytest.raises(InputError, match="collinear"):
        joint_power_law(R, u, mu, d)


# ------------------------------------------------------------------------------------------ jet

def test_jet_power_law_fits_flag_one_orifice_collinear():
    """The jet kind's log-linear/NLS fits on collinear u_jet and d_or: flag, no numbers."""
    import pandas as pd

    from labreduce.kinds.jet.fits import jet_power_law_fits

    rng = np.random.default_rng(6)
    u = np.array([30.0, 40, 50, 55, 60, 70])
    d = 0.005 * (u / 55)
    table = pd.DataFrame({"u_jet_m_s": u, "d_or_m": d, "R_jet_per_s": _jet_data(rng, u, d)})
    flags = []
    try:
        out = jet_power_law_fits(table.iloc[:4], 55.0, 0.005, flags)  # 4 conditions: offset law not attempted
    except InputError:
        return
    assert out["loglinear"] is None and out["nls"] is None
    assert any(f.kind == "not_fitted" and "collinear" in f.message for f in flags)


def test_jet_power_law_zero_rates_excluded_with_flag():
    import pandas as pd

    from labreduce.kinds.jet.fits import jet_power_law_fits

    rng = np.random.default_rng(7)
    u = np.array([30.0, 40, 50, 55, 60, 70, 55, 55])
    d = np.array([0.005] * 6 + [0.003, 0.004])
    R = _jet_data(rng, u, d)
    R[0] = 0.0
    R[1] = -2e-9
    flags = []
    out = jet_power_law_fits(pd.DataFrame({"u_jet_m_s": u, "d_or_m": d, "R_jet_per_s": R}), 55.0, 0.005, flags)
    assert any(f.kind == "excluded" and "2 condition(s)" in f.message for f in flags)
    assert out["loglinear"].n == 6


def test_jet_offset_power_law_one_orifice_is_refused():
    from labreduce.kinds.jet.fits import fit_offset_power_law

    rng = np.random.default_rng(8)
    u = np.array([30.0, 40, 50, 55, 60, 70])
    d = np.full(6, 0.005)
    with pytest.raises(InputError):
        fit_offset_power_law(_jet_data(rng, u, d) - 1e-9, u, d, 55.0, 0.005)


def test_jet_offset_power_law_collinear_is_refused():
    from labreduce.kinds.jet.fits import fit_offset_power_law

    rng = np.random.default_rng(9)
    u = np.array([30.0, 40, 50, 55, 60, 70])
    d = 0.005 * (u / 55)
    with pytest.raises(InputError):
        fit_offset_power_law(_jet_data(rng, u, d) - 1e-9, u, d, 55.0, 0.005)


# ------------------------------------------------------------------------------------------ steady state

def test_steady_state_zero_or_sign_changing_rates_never_steady():
    from labreduce.kinds.jet.steady import steady_state_window

    for r in ([0.0, 0.0, 0.0, 0.0], [-1e-9, 1e-9, -1e-9, 1e-9, -1e-9], [1e-9, np.nan, np.nan, np.nan]):
        w = steady_state_window(r, 15.0, 2)
        assert not w.steady and w.start is None
    assert not steady_state_window([], 15.0, 2).steady


def test_steady_state_negative_rates_not_steady():
    from labreduce.kinds.jet.steady import steady_state_window

    w = steady_state_window([-1.0e-9, -1.5e-9, -0.8e-9, -1.2e-9, -0.9e-9], 15.0, 2)
    assert not w.steady
