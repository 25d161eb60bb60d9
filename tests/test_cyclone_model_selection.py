"""Cyclone unification line: the reduction keeps the simplest line the data do not reject (issue 8).

The nested pair is the line with intercept R = c_cyc X − b_cyc (Fig 4-13) and the line through the origin R = c_cyc X
(b_cyc = 0, no transition velocity). Campaigns are generated from known lines (``synthetic_campaign(b_cyc=...)``).
"""
import json

import numpy as np
import pytest
from scipy import stats

from labreduce.core.errors import InputError
from labreduce.kinds.cyclone import reduce
from labreduce.fits.modelselect import SelectionPolicy
from labreduce.physics.cyclone import lumped_group
from labreduce.kinds.cyclone.reduction import select_unification, unification_fit

from cyclone_helpers import default_unification, synthetic_campaign, write_synthetic_campaign

C_CYC = 1.67e-6
ALPHA_H = 2.69e-5


def _campaign(tmp_path_factory, name, **kw):
    d = tmp_path_factory.mktemp(name)
    write_synthetic_campaign(d, fmt="csv", **kw)
    return d


#: Campaigns generated from the line through the origin: every seed of a range, none picked to pass.
ORIGIN_SEEDS = range(40)


@pytest.fixture(scope="module")
def origin_truths(tmp_path_factory):
    """(seed, folder, result) of 40 campaigns generated from the line through the origin (b_cyc = 0), reduced by
    the product with its default settings (fit_weighting=passes, model_selection=simplest, F-test at 0.05)."""
    out = []
    for seed in ORIGIN_SEEDS:
        d = _campaign(tmp_path_factory, f"cyc_b0_{seed}", seed=seed, b_cyc=0.0)
        out.append((seed, d, reduce(d)))
    return out


@pytest.fixture(scope="module")
def one_origin(tmp_path_factory):
    """(folder, result) of one b_cyc = 0 campaign (seed 0, the first of ORIGIN_SEEDS) for the settings tests, which
    hold whichever line the default keeps."""
    d = _campaign(tmp_path_factory, "cyc_b0_settings", seed=0, b_cyc=0.0)
    return d, reduce(d)


#: Campaigns generated with a clearly non-zero intercept (b_cyc = 2.5e-4, five times Table 6-4's).
INTERCEPT_SEEDS = range(22, 32)


@pytest.fixture(scope="module")
def intercept_truths(tmp_path_factory):
    return [reduce(_campaign(tmp_path_factory, f"cyc_b25_{seed}", seed=seed, b_cyc=2.5e-4))
            for seed in INTERCEPT_SEEDS]


def _kernel(res):
    from labreduce.kinds import get
    from labreduce.campaign.kernels import kernels_from_results

    return kernels_from_results([(get("cyclone"), res)]).find("cyclone")


def _section_text(res, full: bool = False) -> str:
    """Text of the report section "Unification line and cyclone kernel": its blocks before the figure
    (``kernel_section_blocks``, what report_sections puts there), or with ``full`` the section of report_sections."""
    from labreduce.kinds.cyclone.report import kernel_section_blocks

    blocks = (next(s for s in res.report_sections() if s.title == "Unification line and cyclone kernel").blocks
              if full else kernel_section_blocks(res))
    return " ".join(getattr(b, "text", "") for b in blocks)


def _assert_origin_line_kept_and_exported(res):
    """The line through the origin is what every output of ``res`` uses: the fit, the kernel entry and file, the
    JSON, the text and PDF report, the tables, the summary rows and the flags."""
    from labreduce.kernels.evaluate import evaluate

    u = res.unification
    assert u.through_origin and u.b_cyc == 0.0 and u.full is not None and not u.full.through_origin
    assert u.selection.keeps_simple and u.selection.p_value >= 0.05 and u.policy == "simplest"
    e = res.kernels()[0]
    b = e["parameters"]["b_cyc"]
    assert b["value"] == 0.0 and "stderr" not in b and b["source"].startswith("model selection (")
    assert e["covariance"]["names"] == ["c_cyc"]
    assert e["covariance"]["matrix"] == [[pytest.approx(u.c_cyc_se ** 2, rel=1e-12)]]
    ms = e["provenance"]["model_selection"]
    assert ms["used"] == "line through the origin" and ms["policy"] == "simplest"
    # through the kernel file: the same line, R ∝ X
    k = _kernel(res)
    X = lumped_group(20.0, 377.5e-6, 0.1, ALPHA_H)
    assert evaluate(k, u_cyc_in=20.0, d_p=377.5e-6, mu=0.1) == pytest.approx(u.c_cyc * X, rel=1e-12)
    assert k.provenance["model_selection"]["p_value"] == pytest.approx(u.selection.p_value)
    doc = res.to_json()
    kj = doc["kernel"]
    assert kj["u_cyc0_m_s"] is None and kj["transition_velocity"].startswith("none")
    assert kj["model_selection"]["used"] == "line through the origin" and kj["model_selection"]["policy"] == "simplest"
    assert "no transition velocity" in res.report()
    text = _section_text(res)
    assert "b_cyc = 0: the data do not support an intercept" in text and "no transition velocity" in text
    assert "p = " in text and "≥ 0.05" in text and "AICc" in text
    kt = res.tables()["kernel"]
    assert kt.loc[kt["parameter"] == "b_cyc", "source"].iloc[0].startswith("model selection")
    assert not kt["parameter"].str.startswith("u_cyc0[").any()
    assert (kt["parameter"] == "b_cyc (full model, not used)").sum() == 1
    rows = {r["quantity"]: r for r in res.summary_rows()}
    assert "b_cyc" not in rows and any(q.startswith("b_cyc (0: line through the origin") for q in rows)
    assert any(f.kind == "model_selection" for f in res.flags)


def _assert_intercept_line_kept_and_exported(res):
    """The line with intercept (the data rejected the line through the origin) is what every output uses."""
    u = res.unification
    assert not u.through_origin and u.full is None and u.policy == "simplest"
    assert u.selection.kept == "line with intercept" and u.selection.p_value < 0.05
    e = res.kernels()[0]
    assert e["parameters"]["b_cyc"]["source"] == "fit" and e["parameters"]["b_cyc"]["stderr"] == u.b_cyc_se
    assert e["covariance"]["names"] == ["c_cyc", "b_cyc"]
    assert e["provenance"]["model_selection"]["used"] == "line with intercept"
    kj = res.to_json()["kernel"]
    assert kj["model_selection"]["used"] == "line with intercept" and kj["full_model"]["used"] is True
    text = _section_text(res)
    assert "The data reject the line through the origin" in text and "< 0.05" in text
    rows = {r["quantity"]: r for r in res.summary_rows()}
    assert "b_cyc" in rows and rows["b_cyc"]["value"] == u.b_cyc
    assert not any(f.kind == "model_selection" for f in res.flags)


def test_line_through_origin_truth_is_kept_at_rate_one_minus_alpha_and_exported(origin_truths):
    """Over 40 campaigns of the b_cyc = 0 truth, the reduction keeps the line through the origin in about 1 − α of
    them (benchmark: the default estimator's test rejects in 3.3 % of campaigns); binomial(40, 0.05): P(more than
    6 rejections) ≈ 0.3 %. Every output of every campaign follows the line kept (the through-origin assertions
    where it was kept, the with-intercept ones where it was rejected)."""
    rejected = 0
    for seed, _, res in origin_truths:
        if res.unification.through_origin:
            _assert_origin_line_kept_and_exported(res)
        else:
            rejected += 1
            _assert_intercept_line_kept_and_exported(res)
    assert rejected <= stats.binom.ppf(0.997, len(ORIGIN_SEEDS), 0.05), rejected
    # the PDF report's section (figures drawn) is the blocks checked above: the first campaign of each outcome
    firsts = {}
    for _, _, res in origin_truths:
        firsts.setdefault(res.unification.through_origin, res)
    for res in firsts.values():
        assert _section_text(res, full=True).startswith(_section_text(res))
    # the 95 % interval of c_cyc (of the line kept) covers the generating value: binomial(40, 0.95), P(X < 34) < 1 %
    covered = sum(r.unification.c_cyc_ci[0] <= C_CYC <= r.unification.c_cyc_ci[1] for _, _, r in origin_truths)
    assert covered >= 34, covered


def test_clear_intercept_is_kept_and_recovered(intercept_truths):
    # the test's power against b_cyc = 2.5e-4 is ~100 % (test_cyclone_weighting: ≥ 98 of 100): every campaign keeps
    # and exports the line with intercept; the 95 % intervals cover the generating values in most of them
    # (binomial(10, 0.95): P(X < 8) ≈ 1.2 %)
    hit_b = hit_c = 0
    for res in intercept_truths:
        _assert_intercept_line_kept_and_exported(res)
        u = res.unification
        hit_b += u.b_cyc_ci[0] <= 2.5e-4 <= u.b_cyc_ci[1]
        hit_c += u.c_cyc_ci[0] <= C_CYC <= u.c_cyc_ci[1]
        k = res.to_json()["kernel"]
        assert k["u_cyc0_m_s"] and all(v > 0 for v in k["u_cyc0_m_s"].values())
        assert k["full_model"]["used"] is True and k["full_model"]["b_cyc"] == u.b_cyc
        cov = np.array(res.kernels()[0]["covariance"]["matrix"])
        assert cov.shape == (2, 2) and cov.ravel() == pytest.approx(u.covariance.ravel(), rel=1e-12)
    assert hit_b >= 8 and hit_c >= 8, (hit_b, hit_c)


def _design():
    """The 16 Table 4-1 conditions in fits (12 m/s left out) of the example campaign."""
    t = synthetic_campaign(seed=4, noise=False)["truth"]
    t = t[t["detectable"]]
    return (t["gas_velocity_m_s"].to_numpy(float), t["d_um"].to_numpy(float) * 1e-6,
            t["solids_loading"].to_numpy(float))


def test_rejection_rate_of_the_true_line_through_origin_is_near_alpha():
    # the comparison itself, on the thesis's estimator (fit_weighting=ols): under Gaussian scatter of constant
    # variance its F-test is exact, so the line through the origin is rejected in about α of the repeats;
    # model_selection=full always gives the line with intercept
    u, d, mu = _design()
    X = lumped_group(u, d, mu, ALPHA_H)
    rng = np.random.default_rng(2026)
    simplest, full = SelectionPolicy(), SelectionPolicy(mode="full")
    rejected = 0
    for _ in range(200):
        R = C_CYC * X + rng.normal(0.0, 1e-4, len(X))
        kept = select_unification(unification_fit(R, u, d, mu, ALPHA_H, weighting="ols"), simplest)
        rejected += not kept.through_origin
        forced = select_unification(unification_fit(R, u, d, mu, ALPHA_H, weighting="ols"), full)
        assert not forced.through_origin and forced.b_cyc != 0.0 and forced.selection is not None
    # binomial(200, 0.05): P(X < 2) ≈ 5e-4, P(X > 20) ≈ 1e-3
    assert 2 <= rejected <= 20, rejected


def test_helper_fits_the_line_the_reduction_fits(tmp_path_factory):
    # the many-seed tests below start from the in-memory campaign (tests/cyclone_helpers.py); it fits the line the
    # product fits from the written files (the size series' velocity and loading, which the reduction computes from
    # the recorded flows, differ by ~1e-6 relative). Seed 21 is one the default estimator rejects (p = 0.03).
    for seed in (0, 1, 2, 21):
        res = reduce(_campaign(tmp_path_factory, f"cyc_helper_{seed}", seed=seed, b_cyc=0.0))
        u = default_unification(synthetic_campaign(seed=seed, b_cyc=0.0))
        assert u.line.n == res.unification.line.n and u.method == res.unification.method
        assert u.unification_full.c_cyc == pytest.approx(res.unification_full.c_cyc, rel=1e-4)
        assert u.selection.p_value == pytest.approx(res.unification.selection.p_value, abs=1e-3)
        if abs(res.unification.selection.p_value - 0.05) > 1e-3:
            assert u.through_origin == res.unification.through_origin


def test_rejection_rate_of_the_default_estimator_under_the_generator_noise_is_near_alpha():
    # the product's default estimator (fit_weighting=passes: WLS on each test's mean SE over its passes, textbook
    # errors) on 200 campaigns of the b_cyc = 0 truth with the generator's log-normal scatter and the 40-pass
    # extension test: the line through the origin is rejected in about α of them (benchmark: 3.3 %).
    # binomial(200, 0.05): P(X > 20) ≈ 1e-3; a test that never rejects (P(X = 0) ≈ 1e-3 at 3.3 %) would be useless.
    # model_selection=full always gives the line with intercept.
    rejected = 0
    for seed in range(500, 700):
        camp = synthetic_campaign(seed=seed, b_cyc=0.0)
        kept = default_unification(camp)
        assert kept.weighting == "passes" and kept.cov_type == "nonrobust" and kept.selection.n == 16
        rejected += not kept.through_origin
        if seed < 520:
            forced = default_unification(camp, SelectionPolicy(mode="full"))
            assert not forced.through_origin and forced.policy == "full" and forced.selection is not None
    assert 1 <= rejected <= 20, rejected


def test_policy_and_criterion_settings(one_origin):
    d, simplest = one_origin
    full = reduce(d, model_selection="full")
    assert not full.unification.through_origin and full.unification.policy == "full"
    assert full.unification.c_cyc == simplest.unification_full.c_cyc  # whichever line the default kept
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


def test_selection_alpha_gets_the_message_of_the_other_kinds(one_origin, tmp_path_factory):
    import pandas as pd

    d, _ = one_origin
    with pytest.raises(InputError) as e:
        reduce(d, selection_alpha="abc")
    assert e.value.field == "selection_alpha" and e.value.got == "abc"
    assert e.value.message == "significance level out of range" and e.value.expected == "a number in (0, 0.5)"
    assert reduce(d, selection_alpha="0.01").settings["selection_alpha"] == 0.01
    # from a workbook's settings sheet: the same message, located at the sheet's row
    d2 = _campaign(tmp_path_factory, "cyc_alpha_sheet", seed=0, b_cyc=0.0)
    f = sorted(d2.iterdir())[0] / "settings.csv"
    s = pd.read_csv(f)
    pd.concat([s, pd.DataFrame([{"setting": "selection_alpha", "value": "abc"}])]).to_csv(f, index=False)
    with pytest.raises(InputError) as e:
        reduce(d2)
    assert e.value.message == "significance level out of range" and e.value.field == "selection_alpha"
    assert e.value.sheet == "settings" and e.value.row == len(s) + 2 and e.value.column == "value"


def test_a_fit_no_selection_looked_at_says_so(one_origin):
    import dataclasses

    from labreduce.kinds.cyclone.report import kernel_section_blocks

    _, res = one_origin
    c = res.conditions[res.conditions["in_fits"]]
    bare = unification_fit(c["R_mean"].to_numpy(float), c["gas_velocity_m_s"].to_numpy(float),
                           c["d_um"].to_numpy(float) * 1e-6, c["solids_loading"].to_numpy(float), ALPHA_H)
    assert bare.policy is None and bare.selection is None and bare.selection_dict() is None
    assert "the kernel uses" not in bare.report() and "policy" not in bare.report()
    # a result carrying it: JSON, kernel entry and report have no model-selection entry rather than a made-up one
    r = dataclasses.replace(res, unification=bare)
    assert r.to_json()["kernel"]["model_selection"] is None and "model_selection" not in r.to_json()
    assert "provenance" not in r.kernels()[0]
    text = " ".join(getattr(b, "text", "") for b in kernel_section_blocks(r))
    assert "Is the intercept needed?" not in text and "Kernel: R = c_cyc X − b_cyc" in text
    # every selected line names its policy
    assert res.unification.policy == "simplest" and res.unification_full.policy == "simplest"
