"""Round trips: cyclone campaigns generated from known parameters (thesis Table 4-1 matrix) are reduced back.

Two generator models (see docs/decisions.md): ``line`` is Eq 4-3 with its constant term and the Table 6-4
constants (c_cyc = 1.67e-6, b_cyc = 4.95e-5, αH/K_c² = 2.69e-5; the example campaign of raw_data/cyclone/), and
``power`` is a pure power law with the Table 4-2 indices (2.75, −0.21, −0.87). The thesis's own numbers cannot
satisfy both at once, so each is recovered from the campaign generated with it.
"""
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labreduce.kinds.cyclone import reduce
from labreduce.kinds.cyclone.reduction import joint_power_law, one_variable_index, unification_fit

from cyclone_helpers import campaign_means, synthetic_campaign, write_synthetic_campaign

ROOT = Path(__file__).resolve().parents[1]
C_CYC, B_CYC = 1.67e-6, 4.95e-5
THESIS = {"u": 2.75, "mu": -0.21, "d": -0.87}


@pytest.fixture(scope="module")
def example():
    return reduce(ROOT / "raw_data" / "cyclone")


@pytest.fixture(scope="module")
def example_full():
    return reduce(ROOT / "raw_data" / "cyclone", model_selection="full")


@pytest.fixture(scope="module")
def power_campaign(tmp_path_factory):
    d = tmp_path_factory.mktemp("cyc_power")
    write_synthetic_campaign(d, fmt="csv", seed=11, model="power")
    return reduce(d)


def test_example_campaign_recovers_c_and_b(example):
    # the round trip of the generating line is asserted on the full fit (the line with intercept), which the
    # reduction keeps next to the line it uses
    k = example.to_json()["kernel"]["full_model"]
    assert k["c_cyc_ci95"][0] <= C_CYC <= k["c_cyc_ci95"][1]
    assert k["b_cyc_ci95"][0] <= B_CYC <= k["b_cyc_ci95"][1]
    # the interval is informative: c_cyc known to better than ±15 %
    assert (k["c_cyc_ci95"][1] - k["c_cyc_ci95"][0]) / 2 < 0.15 * C_CYC
    assert k["n"] == 16  # 20 tests of Table 4-1 minus the four at 12 m/s


def test_example_campaign_switches_to_the_line_through_the_origin(example):
    # b_cyc = 4.95e-5 is within the noise of the example: the F-test of the default estimator (WLS on the passes'
    # SEs, textbook errors) does not reject b_cyc = 0 (p ≈ 0.15), so under the default policy the kernel is the
    # line through the origin
    k = example.to_json()["kernel"]
    ms = k["model_selection"]
    assert k["fit_weighting"] == "passes" and k["method"].startswith("WLS, weights 1/SE²")
    assert ms["policy"] == "simplest" and ms["used"] == "line through the origin"
    assert ms["p_value"] == pytest.approx(0.154, abs=0.005) and ms["F"] == pytest.approx(2.276, abs=0.005)
    assert k["through_origin"] and k["b_cyc"] == 0.0 and k["u_cyc0_m_s"] is None
    assert k["n"] == 16 and k["full_model"]["used"] is False
    # the slope through the origin lies inside the full fit's interval
    assert k["full_model"]["c_cyc_ci95"][0] <= k["c_cyc"] <= k["full_model"]["c_cyc_ci95"][1]


def test_example_campaign_with_the_thesis_ols_gives_the_earlier_numbers():
    # fit_weighting=ols is the thesis's estimator and the previous default: the same comparison (p ≈ 0.47)
    k = reduce(ROOT / "raw_data" / "cyclone", fit_weighting="ols").to_json()["kernel"]
    ms = k["model_selection"]
    assert k["method"] == "OLS through the origin" and k["full_model"]["method"] == "OLS"
    assert ms["p_value"] == pytest.approx(0.474, abs=0.005) and ms["F"] == pytest.approx(0.541, abs=0.005)
    assert k["through_origin"] and k["c_cyc"] == pytest.approx(1.604e-6, rel=5e-4)


def test_model_selection_full_gives_the_full_fit_exactly(example, example_full):
    full, used = example.unification.full, example_full.unification
    assert not used.through_origin and used.full is None
    assert (used.c_cyc, used.b_cyc, used.c_cyc_se, used.b_cyc_se) == (full.c_cyc, full.b_cyc, full.c_cyc_se,
                                                                      full.b_cyc_se)
    np.testing.assert_array_equal(used.covariance, full.covariance)
    k = example_full.to_json()["kernel"]
    assert k["model_selection"]["policy"] == "full" and k["model_selection"]["used"] == "line with intercept"
    assert k["model_selection"]["kept"] == "line through the origin"  # the comparison is still reported
    assert k["c_cyc_ci95"][0] <= C_CYC <= k["c_cyc_ci95"][1]
    assert k["b_cyc_ci95"][0] <= B_CYC <= k["b_cyc_ci95"][1]


def test_example_campaign_is_what_the_script_generates(example, tmp_path):
    # the committed raw data are reproducible from the committed generator and seed
    write_synthetic_campaign(tmp_path, fmt="csv", seed=4, model="line")
    again = reduce(tmp_path)
    cols = ["test_id", "pass_no", "m_feed_g", "m_mother_g", "m_debris_g", "filter_gain_g"]
    a = example.passes[cols].sort_values(["test_id", "pass_no"]).reset_index(drop=True)
    b = again.passes[cols].sort_values(["test_id", "pass_no"]).reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=False, rtol=0, atol=1e-9)


def test_12_m_s_tests_are_excluded_as_in_the_thesis(example):
    c = example.conditions
    slow = c[c["gas_velocity_m_s"] < 14]
    assert len(slow) == 4
    assert not slow["in_fits"].any()
    assert all(len(x) == 20 for x in slow["excluded_passes"])
    assert c[c["gas_velocity_m_s"] > 14]["in_fits"].all()
    assert sum(f.kind == "excluded" for f in example.flags) == 4


def test_computed_velocity_and_loading(example):
    # the size-series workbook gives flows only: u = Q/(a b), μ = ṁ_s/(ρ_f Q)
    c = example.conditions
    s = c[c["source"].str.startswith("size_series_20ms")]
    assert len(s) == 4
    assert s["gas_velocity_m_s"].to_numpy() == pytest.approx(20.0, rel=1e-3)
    assert s["solids_loading"].to_numpy() == pytest.approx(0.1, rel=2e-3)


def test_trends_recover_the_linear_decline(example):
    truth = synthetic_campaign(seed=4, model="line")["truth"].set_index("test_id")
    c = example.conditions[example.conditions["in_fits"]]
    inside = [lo <= truth.loc[r.test_id, "trend_per_pass"] <= hi
              for r, (lo, hi) in zip(c.itertuples(), c["R_trend_ci95"])]
    assert (c["R_trend_per_pass"] < 0).all()
    assert sum(inside) >= 13  # 95 % intervals: at least 13 of 16 (binomial P(fewer) < 1 %)


def test_power_campaign_recovers_table_4_2_exponents(power_campaign):
    pl = power_campaign.to_json()["power_law"]
    assert pl["method"].startswith("joint")
    for k, e in THESIS.items():
        lo, hi = pl[f"exp_{k}_ci95"]
        assert lo <= e <= hi, (k, lo, hi)
        ov = pl["one_variable"][k]
        assert ov["ci95"][0] <= e <= ov["ci95"][1], (k, ov)
    assert len(pl["one_variable"]["d"]["levels"]) == 1  # size at 20 m/s, μ 0.1 only (Table 4-2: CV n.a.)


def test_line_campaign_power_law_matches_exact_model():
    # exponents of the line model itself (noise-free means) lie inside the noisy campaign's joint intervals
    exact = campaign_means(synthetic_campaign(seed=4, model="line", noise=False))
    noisy = campaign_means(synthetic_campaign(seed=4, model="line"))
    e0 = joint_power_law(exact.R, exact.u, exact.mu, exact.d_p)
    e1 = joint_power_law(noisy.R, noisy.u, noisy.mu, noisy.d_p)
    for k in ("u", "mu", "d"):
        assert e1.exponents_ci[k][0] <= e0.exponents[k] <= e1.exponents_ci[k][1]
    # the constant term steepens the local velocity index above the lumped group's 3
    assert e0.exponents["u"] > 3.0


def test_interval_coverage_over_seeds():
    # the reported 95 % intervals are honest: over 40 generated campaigns they cover the generating values
    n = 40
    hit_c = hit_b = 0
    hit_e = {k: 0 for k in THESIS}
    for seed in range(100, 100 + n):
        m = campaign_means(synthetic_campaign(seed=seed, model="line"))
        f = unification_fit(m.R, m.u, m.d_p, m.mu, 2.69e-5, weighting="ols")  # the thesis's estimator
        hit_c += f.c_cyc_ci[0] <= C_CYC <= f.c_cyc_ci[1]
        hit_b += f.b_cyc_ci[0] <= B_CYC <= f.b_cyc_ci[1]
        m = campaign_means(synthetic_campaign(seed=seed, model="power"))
        j = joint_power_law(m.R, m.u, m.mu, m.d_p)
        for k, e in THESIS.items():
            hit_e[k] += j.exponents_ci[k][0] <= e <= j.exponents_ci[k][1]
    # binomial(40, 0.95): P(X < 34) ≈ 0.9 %
    assert hit_c >= 34 and hit_b >= 34
    assert all(h >= 34 for h in hit_e.values()), hit_e


def test_pass_chaining_in_generated_data(example):
    p = example.passes.sort_values(["test_id", "pass_no"])
    assert np.nanmax(np.abs(p["chain_diff_g"])) <= 1e-9
    assert (p["loss_g"] > 0).mean() > 0.95  # realistic handling losses: R⁻ < R⁺
    band = p.loc[~p["excluded"], "error_band"]
    assert 0.1 < band.median() < 0.6


def test_generator_is_byte_reproducible(tmp_path):
    from labreduce.core.io import sha256

    for f in write_synthetic_campaign(tmp_path, seed=4, model="line"):
        assert sha256(f) == sha256(ROOT / "raw_data" / "cyclone" / f.name), f.name


@pytest.mark.parametrize("policy", ["simplest", "full"])
def test_kernel_entry_loads_and_evaluates_like_the_fit(example, example_full, policy):
    from labreduce.kinds import get
    from labreduce.kernels.evaluate import evaluate, threshold
    from labreduce.campaign.kernels import kernels_from_results

    res = example if policy == "simplest" else example_full
    ks = kernels_from_results([(get("cyclone"), res)])
    assert "skipped" not in ks.provenance
    k = ks.find("cyclone")
    uni = res.unification
    R = evaluate(k, u_cyc_in=20.0, d_p=377.5e-6, mu=0.1)
    assert R == pytest.approx(uni.c_cyc * 2.69e-5 * 20.0 ** 3 / (377.5e-6 * 0.1 ** 0.2) - uni.b_cyc, rel=1e-9)
    assert k.provenance["model_selection"]["policy"] == policy
    rows = {r["quantity"]: r for r in res.summary_rows()}
    assert rows["c_cyc"]["value"] == k.params_si["c_cyc"]
    if policy == "full":
        u0 = res.to_json()["kernel"]["u_cyc0_m_s"]["377.5|0.1"]
        assert threshold(k, d_p=377.5e-6, mu=0.1) == pytest.approx(u0, rel=1e-9)
        assert rows["c_cyc"]["ci95_lo"] <= C_CYC <= rows["c_cyc"]["ci95_hi"]
    else:
        # b_cyc = 0: the kernel library's threshold is 0 (attrition at any velocity); the reduction reports none
        assert k.params_si["b_cyc"] == 0.0 and threshold(k, d_p=377.5e-6, mu=0.1) == 0.0
        assert res.to_json()["kernel"]["u_cyc0_m_s"] is None
        assert not any(q.startswith("u_cyc0") for q in rows)


def test_extension_test_after_wall_cleaning_gives_parallel_lines(example):
    # thesis Fig 4-8: 40 passes at 20 m/s, μ 0.1, walls cleaned before pass 21, "almost two parallel straight lines"
    tid = "F-355-400-u20-mu0.1"
    tr = example.trends[tid]
    assert sorted(tr.intercepts) == [0, 1]
    truth = synthetic_campaign(seed=4, model="line")["truth"].set_index("test_id").loc[tid, "trend_per_pass"]
    assert tr.slope_ci[0] <= truth <= tr.slope_ci[1]
    # the decline restarts: the second line at pass 21 is where the first was at pass 1
    assert tr.predict(21, 1) == pytest.approx(tr.predict(1, 0), rel=0.1)
    c = example.conditions.set_index("test_id").loc[tid]
    assert c["n_passes"] == 40
    assert any(f.kind == "wall_cleaned" and tid in f.where for f in example.flags)
