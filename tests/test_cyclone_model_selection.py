"""Cyclone unification line: the reduction keeps the simplest line the data do not reject (issue 8).

The nested pair is the line with intercept R = c_cyc X − b_cyc (Fig 4-13) and the line through the origin R = c_cyc X
(b_cyc = 0, no transition velocity). Campaigns are generated from known lines (``synthetic_campaign(b_cyc=...)``).
"""
import json

import numpy as np
import pytest

from labreduce.errors import InputError
from labreduce.experiments.cyclone import reduce, synthetic_campaign, write_synthetic_campaign
from labreduce.modelselect import SelectionPolicy
from labreduce.physics.cyclone import lumped_group
from labreduce.reductions.cyclone import select_unification, unification_fit

C_CYC = 1.67e-6
ALPHA_H = 2.69e-5


def _campaign(tmp_path_factory, name, **kw):
    d = tmp_path_factory.mktemp(name)
    write_synthetic_campaign(d, fmt="csv", **kw)
    return d


@pytest.fixture(scope="module")
def origin_truth(tmp_path_factory):
    """Campaign generated from the line through the origin (b_cyc = 0). Seed 23: the earlier seed 21 is one of
    the ~3 % false alarms of the default estimator's F-test (WLS on the passes' SEs, p = 0.03; OLS p = 0.13)."""
    return reduce(_campaign(tmp_path_factory, "cyc_b0", seed=23, b_cyc=0.0))


@pytest.fixture(scope="module")
def intercept_truth(tmp_path_factory):
    """Campaign generated with a clearly non-zero intercept (b_cyc = 2.5e-4, five times Table 6-4's)."""
    return reduce(_campaign(tmp_path_factory, "cyc_b25", seed=22, b_cyc=2.5e-4))


def _kernel(res):
    from labreduce.experiments import get
    from labreduce.kernels.export import kernels_from_results

    return kernels_from_results([(get("cyclone"), res)]).find("cyclone")


def test_line_through_origin_truth_is_kept_and_exported(origin_truth):
    u = origin_truth.unification
    assert u.through_origin and u.b_cyc == 0.0 and u.full is not None
    assert u.c_cyc_ci[0] <= C_CYC <= u.c_cyc_ci[1]
    assert u.selection.keeps_simple and u.selection.p_value >= 0.05
    e = origin_truth.kernels()[0]
    b = e["parameters"]["b_cyc"]
    assert b["value"] == 0.0 and "stderr" not in b and b["source"].startswith("model selection (")
    assert e["covariance"]["names"] == ["c_cyc"]
    assert e["covariance"]["matrix"] == [[pytest.approx(u.c_cyc_se ** 2, rel=1e-12)]]
    ms = e["provenance"]["model_selection"]
    assert ms["used"] == "line through the origin" and ms["policy"] == "simplest"
    # through the kernel file: the same line, R ∝ X
    from labreduce.kernels.evaluate import evaluate

    k = _kernel(origin_truth)
    X = lumped_group(20.0, 377.5e-6, 0.1, ALPHA_H)
    assert evaluate(k, u_cyc_in=20.0, d_p=377.5e-6, mu=0.1) == pytest.approx(u.c_cyc * X, rel=1e-12)
    assert k.provenance["model_selection"]["p_value"] == pytest.approx(u.selection.p_value)


def test_line_through_origin_is_reported_in_words(origin_truth):
    doc = origin_truth.to_json()
    k = doc["kernel"]
    assert k["u_cyc0_m_s"] is None and k["transition_velocity"].startswith("none")
    assert doc["model_selection"]["unification_intercept"]["used"] == "line through the origin"
    assert "no transition velocity" in origin_truth.report()
    sec = next(s for s in origin_truth.report_sections() if s.title == "Unification line and cyclone kernel")
    text = " ".join(getattr(b, "text", "") for b in sec.blocks)
    assert "b_cyc = 0: the data do not support an intercept" in text and "no transition velocity" in text
    assert "p = " in text and "≥ 0.05" in text and "AICc" in text
    kt = origin_truth.tables()["kernel"]
    assert kt.loc[kt["parameter"] == "b_cyc", "source"].iloc[0].startswith("model selection")
    assert not kt["parameter"].str.startswith("u_cyc0[").any()
    assert (kt["parameter"] == "b_cyc (full model, not used)").sum() == 1
    rows = {r["quantity"]: r for r in origin_truth.summary_rows()}
    assert "b_cyc" not in rows and any(q.startswith("b_cyc (0: line through the origin") for q in rows)
    assert any(f.kind == "model_selection" for f in origin_truth.flags)


def test_clear_intercept_is_kept_and_recovered(intercept_truth):
    u = intercept_truth.unification
    assert not u.through_origin and u.full is None
    assert u.selection.kept == "line with intercept" and u.selection.p_value < 0.05
    assert u.b_cyc_ci[0] <= 2.5e-4 <= u.b_cyc_ci[1]
    assert u.c_cyc_ci[0] <= C_CYC <= u.c_cyc_ci[1]
    e = intercept_truth.kernels()[0]
    assert e["parameters"]["b_cyc"]["source"] == "fit" and e["parameters"]["b_cyc"]["stderr"] == u.b_cyc_se
    assert e["covariance"]["names"] == ["c_cyc", "b_cyc"]
    assert e["provenance"]["model_selection"]["used"] == "line with intercept"
    k = intercept_truth.to_json()["kernel"]
    assert k["u_cyc0_m_s"] and all(v > 0 for v in k["u_cyc0_m_s"].values())
    assert k["full_model"]["used"] is True and k["full_model"]["b_cyc"] == u.b_cyc


def _design():
    """The 16 Table 4-1 conditions in fits (12 m/s left out) of the example campaign."""
    t = synthetic_campaign(seed=4, noise=False)["truth"]
    t = t[t["detectable"]]
    return (t["gas_velocity_m_s"].to_numpy(float), t["d_um"].to_numpy(float) * 1e-6,
            t["solids_loading"].to_numpy(float))


def test_rejection_rate_of_the_true_line_through_origin_is_near_alpha():
    # Gaussian scatter of constant variance: the OLS F-test is exact, so the line through the origin is rejected
    # in about α of the repeats; model_selection=full always gives the line with intercept
    u, d, mu = _design()
    X = lumped_group(u, d, mu, ALPHA_H)
    rng = np.random.default_rng(2026)
    simplest, full = SelectionPolicy(), SelectionPolicy(mode="full")
    rejected = 0
    for _ in range(200):
        R = C_CYC * X + rng.normal(0.0, 1e-4, len(X))
        kept = select_unification(unification_fit(R, u, d, mu, ALPHA_H), simplest)
        rejected += not kept.through_origin
        forced = select_unification(unification_fit(R, u, d, mu, ALPHA_H), full)
        assert not forced.through_origin and forced.b_cyc != 0.0 and forced.selection is not None
    # binomial(200, 0.05): P(X < 2) ≈ 5e-4, P(X > 20) ≈ 1e-3
    assert 2 <= rejected <= 20, rejected


def test_rejection_rate_under_the_generator_noise_is_at_most_alpha():
    # the campaign's scatter is log-normal (σ ∝ R): OLS overstates the intercept's error there, so the test is
    # conservative; it must still not reject the true line through the origin more often than α
    from test_cyclone_roundtrip import _means

    rejected = 0
    for seed in range(500, 700):
        m = _means(synthetic_campaign(seed=seed, b_cyc=0.0))
        f = unification_fit(m.R, m.gas_velocity_m_s, m.d_um * 1e-6, m.solids_loading, ALPHA_H)
        rejected += not select_unification(f, SelectionPolicy()).through_origin
    assert rejected <= 20, rejected  # ≤ 0.1 of 200


def test_policy_and_criterion_settings(tmp_path_factory, origin_truth):
    d = _campaign(tmp_path_factory, "cyc_policy", seed=23, b_cyc=0.0)
    full = reduce(d, model_selection="full")
    assert not full.unification.through_origin
    assert full.unification.c_cyc == origin_truth.unification.full.c_cyc
    assert full.kernels()[0]["provenance"]["model_selection"]["policy"] == "full"
    aic = reduce(d, selection_criterion="aicc")
    assert aic.unification.selection.criterion == "aicc" and aic.settings["selection_criterion"] == "aicc"
    for key, bad in (("model_selection", "cleverest"), ("selection_criterion", "BIC"), ("selection_alpha", 0.9)):
        with pytest.raises(InputError) as e:
            reduce(d, **{key: bad})
        assert e.value.field == key


def test_unknown_policy_exits_2_naming_the_setting(tmp_path_factory, capsys):
    from labreduce.cli.main import main

    d = _campaign(tmp_path_factory, "cyc_cli", seed=21, b_cyc=0.0)
    assert main(["reduce", "cyclone", str(d), "--set", "model_selection=cleverest"]) == 2
    assert "model_selection" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # argparse refuses a choice outside simplest/full
        main(["reduce", "cyclone", str(d), "--model-selection", "cleverest"])
    assert e.value.code == 2


def test_workbook_settings_sheet_reaches_the_policy(tmp_path_factory):
    import pandas as pd

    d = _campaign(tmp_path_factory, "cyc_sheet", seed=21, b_cyc=0.0)
    for book in d.iterdir():
        f = book / "settings.csv"
        s = pd.read_csv(f)
        pd.concat([s, pd.DataFrame([{"setting": "model_selection", "value": "full"}])]).to_csv(f, index=False)
    r = reduce(d)
    assert r.settings["model_selection"] == "full" and not r.unification.through_origin
    assert json.loads(json.dumps(r.to_json(), default=str))["kernel"]["model_selection"]["policy"] == "full"
