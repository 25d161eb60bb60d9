"""The estimator of the cyclone unification line (settings fit_weighting, fit_errors).

``passes`` (default): WLS with 1/SE² of each test's mean over its passes; ``ols``: the thesis's fit (and the
previous default); ``relative``: FGLS for var(R) = s₀² + c²R̂² (the impact kind's estimator). The intercept test
uses the estimator's weights and errors. benchmarks/cyclone_unification.py has the full Monte Carlo.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from labreduce.core.errors import InputError
from labreduce.kinds.cyclone import reduce
from labreduce.fits.linear import fit_line
from labreduce.fits.modelselect import SelectionPolicy
from labreduce.physics.cyclone import lumped_group
from labreduce.kinds.cyclone.reduction import (mean_extent_se, pass_trend, select_unification, unification_fit,
                                          unification_line)

from cyclone_helpers import campaign_means, synthetic_campaign

ROOT = Path(__file__).resolve().parents[1]
RAW = ROOT / "raw_data" / "cyclone"
C_CYC, B_CYC, ALPHA_H = 1.67e-6, 4.95e-5, 2.69e-5


@pytest.fixture(scope="module")
def example():
    return reduce(RAW)


def _means(seed: int, b_cyc: float):
    """The reduction's per-test means and SEs (tests/cyclone_helpers.py) of a synthetic campaign without the 40-pass
    extension test, and its resolution floor of a mean."""
    return campaign_means(synthetic_campaign(seed=seed, b_cyc=b_cyc, extension=False))


def _fit(m, weighting, cov_type, policy=SelectionPolicy()):
    full = unification_fit(m.R, m.u, m.d_p, m.mu, ALPHA_H, weighting=weighting, cov_type=cov_type, R_se=m.R_se,
                           r_floor=m.r_floor)
    return select_unification(full, policy)


def test_mean_extent_se_is_the_scatter_about_the_trend():
    rng = np.random.default_rng(7)
    n = np.arange(1, 21, dtype=float)
    trend = 2e-3 - 2e-5 * n
    # a pure decline over passes is not noise: SE 0 about the trend (the plain SD would not be)
    tr = pass_trend(n, trend)
    assert mean_extent_se(n, trend, tr) == pytest.approx(0.0, abs=1e-15)
    assert mean_extent_se(n, trend) > 1e-5
    ses = []
    for _ in range(300):
        R = trend + rng.normal(0, 1e-4, n.size)
        ses.append(mean_extent_se(n, R, pass_trend(n, R)))
    assert np.sqrt(np.mean(np.square(ses))) == pytest.approx(1e-4 / np.sqrt(20), rel=0.05)
    # parallel lines after a wall cleaning (segments): the same about each segment's line
    seg = (n > 10).astype(int)
    R = trend + 1e-3 * seg + rng.normal(0, 1e-4, n.size)
    st = pass_trend(n, R, seg)
    resid = R - st.slope * n - np.where(seg == 1, st.intercepts[1], st.intercepts[0])
    assert mean_extent_se(n, R, st) == pytest.approx(np.sqrt(np.sum(resid ** 2) / 17 / 20), rel=1e-12)


@pytest.mark.parametrize("weighting, method", [("passes", "WLS, weights 1/SE² of each test's mean over its passes, "
                                                "nonrobust errors"), ("relative", "FGLS, var(R) = s0² + c²·R̂²")])
def test_weighted_fits_recover_the_generating_line(weighting, method):
    # the example campaign (generated with c_cyc = 1.67e-6, b_cyc = 4.95e-5): the line with intercept brackets both
    res = reduce(RAW, fit_weighting=weighting, model_selection="full")
    u = res.unification
    assert u.method.startswith(method) and u.line.weighted and u.weighting == weighting
    assert u.cov_type == ("nonrobust" if weighting == "passes" else "HC3")  # fit_errors=auto
    assert u.c_cyc_ci[0] <= C_CYC <= u.c_cyc_ci[1]
    assert u.b_cyc_ci[0] <= B_CYC <= u.b_cyc_ci[1]
    assert (u.c_cyc_ci[1] - u.c_cyc_ci[0]) / 2 < 0.1 * C_CYC
    # a clearly non-zero intercept (five times Table 6-4's) over 100 synthetic campaigns: kept every time, and the
    # 95 % intervals cover both generating values in ≥ 88 of them (binomial(100, 0.95): P(X < 88) ≈ 0.8 %)
    kept = hit_b = hit_c = 0
    for seed in range(5000, 5100):
        k = _fit(_means(seed, 2.5e-4), weighting, u.cov_type)
        kept += not k.through_origin
        f = k.unification_full
        hit_b += f.b_cyc_ci[0] <= 2.5e-4 <= f.b_cyc_ci[1]
        hit_c += f.c_cyc_ci[0] <= C_CYC <= f.c_cyc_ci[1]
    assert kept >= 98 and hit_b >= 88 and hit_c >= 88, (kept, hit_b, hit_c)


@pytest.mark.parametrize("weighting, cov_type", [("relative", "HC3")])
def test_intercept_test_size_is_near_alpha(weighting, cov_type):
    # 200 campaigns from the line through the origin: the estimator's own F-test (HC3 Wald for FGLS) rejects it in
    # about α = 5 % of them (benchmark: 5.0 %); binomial(200, 0.05): P(X > 20) ≈ 1e-3, and a test that never
    # rejects (P(X = 0) ≈ 1e-3 at 3.3 %) would be useless. The default estimator (passes, benchmark 3.3 %) is tested
    # on the whole campaigns by test_cyclone_model_selection.py
    rejected = 0
    for seed in range(3000, 3200):
        kept = _fit(_means(seed, 0.0), weighting, cov_type)
        assert kept.selection.fits and kept.selection.n == 16
        rejected += not kept.through_origin
    assert 1 <= rejected <= 20, rejected


def test_resolution_floor_comes_before_the_zero_se_check():
    # a test whose passes lie exactly on its trend has SE 0: it is weighted at the resolution floor, not refused
    X = np.array([1.0, 2.0, 3.0, 4.0, 5.0]) * 100.0
    R = C_CYC * X + np.array([1e-5, -2e-5, 1.5e-5, 0.0, -1e-5])
    se = np.array([4e-6, 5e-6, 0.0, 6e-6, 2e-6])
    line = unification_line(X, R, "passes", R_se=se, r_floor=3e-6)
    assert line.weighted and line.n == 5
    assert line.weights == pytest.approx(1.0 / np.maximum(se, 3e-6) ** 2, rel=1e-12)
    ref = fit_line(X, R, weights=1.0 / np.array([4e-6, 5e-6, 3e-6, 6e-6, 3e-6]) ** 2)
    assert (line.slope, line.intercept) == pytest.approx((ref.slope, ref.intercept), rel=1e-12)
    # without a floor a zero SE is still refused (naming the setting), as is a missing one
    for bad, floor in ((se, 0.0), (np.where(se == 0, np.nan, se), 3e-6)):
        with pytest.raises(InputError) as e:
            unification_line(X, R, "passes", R_se=bad, r_floor=floor)
        assert e.value.field == "fit_weighting"


def test_default_estimator_detects_a_twice_larger_intercept_more_often_than_ols():
    # the reason for the default (benchmark: power 92 % against 30 % for OLS at b_cyc = 2 × 4.95e-5)
    hits = {"passes": 0, "ols": 0}
    for seed in range(4000, 4060):
        m = _means(seed, 2 * B_CYC)
        hits["passes"] += not _fit(m, "passes", "nonrobust").through_origin
        hits["ols"] += not _fit(m, "ols", "nonrobust").through_origin
    assert hits["passes"] >= 45 and hits["passes"] > hits["ols"] + 15, hits


def test_ols_setting_is_the_previous_ols_fit_exactly(example):
    ols = reduce(RAW, fit_weighting="ols")
    c = ols.conditions[ols.conditions["in_fits"]]
    R, u, d, mu = (c[k].to_numpy(float) for k in ("R_mean", "gas_velocity_m_s", "d_um", "solids_loading"))
    X = lumped_group(u, d * 1e-6, mu, ALPHA_H)
    prev = fit_line(X, R, what="cyclone unification line (R against the lumped group)")  # the thesis's OLS
    full = ols.unification.unification_full
    assert (full.c_cyc, -full.b_cyc, full.c_cyc_se, full.b_cyc_se) == (prev.slope, prev.intercept, prev.slope_se,
                                                                        prev.intercept_se)
    assert full.method == "OLS" and not full.line.weighted and full.cov_type == "nonrobust"
    kept = ols.unification
    prev0 = fit_line(X, R, through_origin=True)
    assert kept.through_origin and (kept.c_cyc, kept.c_cyc_se) == (prev0.slope, prev0.slope_se)
    assert kept.method == "OLS through the origin"
    # the default (passes) fits the same means with other weights: another line, on the same conditions
    assert example.unification.line.n == kept.line.n and example.unification.c_cyc != kept.c_cyc


def test_bad_setting_values_name_the_setting(capsys):
    from labreduce.cli.main import main

    for key, bad in (("fit_weighting", "median"), ("fit_errors", "HC9")):
        with pytest.raises(InputError) as e:
            reduce(RAW, **{key: bad})
        assert e.value.field == key
    assert main(["reduce", "cyclone", str(RAW), "--set", "fit_weighting=median"]) == 2
    assert "fit_weighting" in capsys.readouterr().err
    r = reduce(RAW, fit_weighting=" Relative ", fit_errors="hc3")  # spelled loosely, normalised
    assert r.settings["fit_weighting"] == "relative" and r.settings["fit_errors"] == "HC3"
    # the CLI options reach the settings
    assert main(["reduce", "cyclone", str(RAW), "--fit-weighting", "ols", "--fit-errors", "HC3", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["kernel"]["full_model"]["method"] == "OLS, HC3 errors"
    assert doc["kernel"]["model_selection"]["reason"].startswith("HC3 Wald F-test")
    with pytest.raises(SystemExit) as e:
        main(["reduce", "cyclone", str(RAW), "--fit-weighting", "median"])
    assert e.value.code == 2


def test_json_report_and_kernel_say_which_estimator_fitted_the_line(example):
    k = example.to_json()["kernel"]
    assert k["fit_weighting"] == "passes" and k["fit_errors"] == "nonrobust"
    assert k["method"] == "WLS, weights 1/SE² of each test's mean over its passes, nonrobust errors, through the origin"
    assert k["full_model"]["method"] == "WLS, weights 1/SE² of each test's mean over its passes, nonrobust errors"
    assert example.to_json()["settings"]["fit_weighting"] == "passes"
    assert all(np.isfinite(c["R_mean_se"]) for c in example.to_json()["conditions"] if c["in_fits"])
    assert "WLS, weights 1/SE²" in example.report()
    assert "fitted by WLS" in example.kernels()[0]["notes"]
    secs = {s.title: " ".join(getattr(b, "text", "") for b in s.blocks) for s in example.report_sections()}
    assert "weighted least squares with weights 1/SE² of each test's mean" in secs["Methods"]
    assert "fitted by WLS" in secs["Unification line and cyclone kernel"]
