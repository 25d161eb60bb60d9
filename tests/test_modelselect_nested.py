"""labreduce.fits.modelselect: nested-model comparison (F-test, AICc) on data generated from known models."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from labreduce.core.errors import InputError
from labreduce.fits.modelselect import (aicc_least_squares, compare_common_exponent, compare_intercept,
                                   compare_mixture_components, compare_nested, compare_threshold)

U = np.array([30.0, 42.5, 48.75, 55.0, 55.0, 55.0, 65.0, 75.0])
D = np.array([0.005, 0.005, 0.005, 0.005, 0.004, 0.003, 0.004, 0.003])


def _rates(rng, x, y, b=0.0, rel=0.05, A=1e-7, u=U, d=D):
    return (A * (u / 55) ** x * (d / 0.005) ** y - b) * (1 + rel * rng.standard_normal(len(u)))


def test_f_statistic_matches_statsmodels():
    import statsmodels.api as sm

    rng = np.random.default_rng(11)
    x = np.linspace(1, 10, 12)
    y = 0.3 * x + 0.8 + 0.2 * rng.standard_normal(12)
    full = sm.OLS(y, sm.add_constant(x)).fit()
    simple = sm.OLS(y, x[:, None]).fit()
    F, p, _ = full.compare_f_test(simple)
    c = compare_nested(simple.ssr, 1, full.ssr, 2, 12)
    assert c.F == pytest.approx(F, rel=1e-10)
    assert c.p_value == pytest.approx(p, rel=1e-10)
    cc = compare_intercept(x, y)
    assert cc.F == pytest.approx(F, rel=1e-8) and cc.kept == "line with intercept"


def test_aicc_formula():
    n, k, rss = 10, 3, 2.5
    K = k + 1  # the error variance is a parameter too
    assert aicc_least_squares(rss, n, k) == pytest.approx(n * np.log(rss / n) + 2 * K + 2 * K * (K + 1) / (n - K - 1))
    assert aicc_least_squares(rss, 4, 3) == np.inf


def test_full_model_without_degrees_of_freedom_keeps_simple():
    c = compare_nested(1.0, 2, 0.0, 3, 3)
    assert c.keeps_simple and "no degrees of freedom" in c.reason


def test_too_few_points_is_input_error():
    with pytest.raises(InputError):
        compare_nested(1.0, 3, 0.5, 4, 3)


def test_common_exponent_kept_when_true_and_type_one_error_near_alpha():
    """Data generated with x = y: the F-test rejects the common exponent in about α of the campaigns."""
    rng = np.random.default_rng(12)
    reps = 400
    rejected = sum(not compare_common_exponent(_rates(rng, 1.9, 1.9), {"u_jet": U, "d_or": D},
                                               ("u_jet", "d_or")).keeps_simple for _ in range(reps))
    lo, hi = stats.binom.ppf([0.0005, 0.9995], reps, 0.05)  # 99.9 % band of the rejection count at α = 0.05
    assert lo <= rejected <= hi


def test_separate_exponents_kept_when_they_differ():
    rng = np.random.default_rng(13)
    c = compare_common_exponent(_rates(rng, 2.0, 0.5, rel=0.02), {"u_jet": U, "d_or": D}, ("u_jet", "d_or"))
    assert c.kept == "separate exponents for u_jet and d_or"
    assert c.p_value < 1e-3
    full = c.fits[c.full]
    assert full.params[1] == pytest.approx(2.0, abs=0.2) and full.params[2] == pytest.approx(0.5, abs=0.3)


def test_collinear_pair_keeps_common_exponent_with_reason():
    rng = np.random.default_rng(14)
    d = 0.005 * (U / 55)
    c = compare_common_exponent(_rates(rng, 1.5, 1.5, d=d), {"u_jet": U, "d_or": d}, ("u_jet", "d_or"))
    assert c.keeps_simple and "not identified" in c.reason and "collinear" in c.reason
    # the common exponent itself is recovered
    assert c.fits[c.simple].params[1] == pytest.approx(1.5, abs=0.3)


def test_threshold_detected_when_present_and_dropped_when_absent():
    rng = np.random.default_rng(15)
    b = 0.3e-7  # 30 % of the rate at the reference condition
    got = compare_threshold(_rates(rng, 2.0, 1.7, b=b, rel=0.01), {"u_jet": U, "d_or": D},
                            refs={"u_jet": 55.0, "d_or": 0.005})
    assert got.kept == "power law with threshold"
    thr = got.fits[got.full]
    assert thr.b == pytest.approx(b, rel=0.3)
    reps, rejected = 150, 0
    for _ in range(reps):
        c = compare_threshold(_rates(rng, 2.0, 1.7, rel=0.03), {"u_jet": U, "d_or": D},
                              refs={"u_jet": 55.0, "d_or": 0.005})
        assert c.rss_full <= c.rss_simple * (1 + 1e-9)  # the nested fit starts from the simple one
        rejected += not c.keeps_simple
    assert rejected <= stats.binom.ppf(0.999, reps, 0.05)  # at most α (the F-test is approximate here)


def test_intercept_dropped_for_line_through_origin():
    rng = np.random.default_rng(16)
    x = np.linspace(1, 10, 15)
    y = 0.3 * x * (1 + 0.03 * rng.standard_normal(15))
    c = compare_intercept(x, y, weights=1 / (0.03 * 0.3 * x) ** 2)
    assert c.keeps_simple


def test_aicc_criterion_and_unknown_criterion():
    c = compare_nested(10.0, 2, 1.0, 3, 20, criterion="aicc")
    assert c.kept == "full" and c.delta_aicc > 2
    c = compare_nested(1.01, 2, 1.0, 3, 20, criterion="aicc")
    assert c.keeps_simple
    with pytest.raises(InputError):
        compare_nested(1.0, 2, 0.5, 3, 20, criterion="bayes")


def _psd(weights, mus, sigmas):
    from labreduce.psd.distribution import PSD

    e = np.geomspace(1.0, 200.0, 45)
    f = sum(w * np.diff(stats.norm.cdf(np.log(e), np.log(m), s)) for w, m, s in zip(weights, mus, sigmas))
    return PSD(e, f)


@pytest.mark.parametrize("truth", [1, 2])
def test_mixture_components_recovered(truth):
    from labreduce.fits.mixture import fit_mixture

    psd = _psd([1.0], [20.0], [0.4]) if truth == 1 else _psd([0.4, 0.6], [5.0, 50.0], [0.35, 0.3])
    rng = np.random.default_rng(17)
    # additive noise: the unweighted least squares of fit_mixture assume it (relative noise needs weighting)
    psd = psd.with_fractions(np.clip(psd.fractions + 5e-4 * rng.standard_normal(psd.n_classes), 0, None))
    cands = [fit_mixture(psd, k) for k in (1, 2, 3)]
    sel = compare_mixture_components(cands)
    assert sel.n_components == truth
    assert "AICc" in sel.reason
    assert sel.to_dict()["n_components"] == truth


def test_jet_table_comparisons():
    import pandas as pd

    from labreduce.fits.modelselect import jet_power_law_comparisons

    rng = np.random.default_rng(18)
    R = _rates(rng, 2.0, 1.7, rel=0.03)
    out = jet_power_law_comparisons(pd.DataFrame({"u_jet_m_s": U, "d_or_m": D, "R_jet_per_s": R}))
    assert out["threshold"].keeps_simple
    assert out["common_exponent"].n == len(U)
    # one orifice only: the common-exponent question cannot be asked, and says why
    one = jet_power_law_comparisons(pd.DataFrame({"u_jet_m_s": U, "d_or_m": np.full(len(U), 0.005),
                                                  "R_jet_per_s": R}))
    assert one["common_exponent"].keeps_simple and "single value" in one["common_exponent"].reason


def test_jet_reduction_reports_its_nested_model_comparisons():
    """The jet kind fits the simpler nested alternatives and says which one it keeps and why (issue 8)."""
    from pathlib import Path

    from labreduce.kinds.jet import reduce

    doc = reduce(Path(__file__).resolve().parents[1] / "raw_data" / "jet").to_json()
    ms = doc["power_law"]["model_selection"]
    assert set(ms) >= {"threshold", "common_exponent", "used", "policy"}
    assert ms["policy"] == "simplest"
    for cmp in (ms["threshold"], ms["common_exponent"]):
        assert cmp["kept"] in (cmp["simple"], cmp["full"]) and cmp["reason"]
        assert (cmp["p_value"] < cmp["alpha"]) == (cmp["kept"] == cmp["full"])
        assert cmp["used"] == cmp["kept"]  # policy "simplest": what the data keep is what is used
    # the common-exponent question is asked within the family the threshold question kept
    assert ms["common_exponent"]["family"] == ms["threshold"]["kept"]


def test_aicc_undefined_falls_back_to_the_f_test():
    """With n ≤ K + 1 the AICc correction is infinite: AICc cannot judge, so the F-test decides and says so (a
    strongly rejected simpler model is not kept just because the fuller one has no finite AICc)."""
    from labreduce.fits.modelselect import compare_nested

    c = compare_nested(rss_simple=5.0, k_simple=3, rss_full=0.05, k_full=4, n=6, criterion="aicc")
    assert not math.isfinite(c.aicc_full)
    assert c.kept == "full" and "AICc undefined" in c.reason and c.p_value < 0.05
    c2 = compare_nested(rss_simple=0.051, k_simple=3, rss_full=0.05, k_full=4, n=6, criterion="aicc")
    assert c2.kept == "simple" and "F-test" in c2.reason
