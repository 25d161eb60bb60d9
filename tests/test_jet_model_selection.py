"""Jet model selection (issue 8): the reduction keeps the simplest nested power law the data do not reject.

Synthetic campaigns come from scripts/generate_jet.py with its truth changed (module constants B_JET, X_EXP, Y_EXP,
C_JET; what it writes to raw_data by default is untouched): the sleeve-filter weighings go through the whole
reduction (steady windows, R_bb, R_jet, the two comparisons, the unification line, the kernel export). The type-I
rates are measured at the table level (fast), with the rates' standard errors as weights, as the reduction uses.
"""
from __future__ import annotations

import importlib.util
import json

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from conftest import ROOT, run_cli

Z95 = 1.959963984540054
NO_THRESHOLD = "power law without threshold"
WITH_THRESHOLD = "power law with threshold"
COMMON = "common exponent for u_jet and d_or"
SEPARATE = "separate exponents for u_jet and d_or"


def _generator(**truth):
    spec = importlib.util.spec_from_file_location("generate_jet_ms", ROOT / "scripts" / "generate_jet.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    for k, v in truth.items():
        assert hasattr(mod, k), k
        setattr(mod, k, v)
    return mod


def _campaign(tmp_path_factory, name, seed=5, **truth):
    g = _generator(**truth)
    d = tmp_path_factory.mktemp(name)
    g.write(d, seed)
    _, t = g.simulate(seed)
    return d, t


# truths: b = 0 (thesis exponents); b = 0 and x = y; a clear threshold with x = 2, y = 1 (c_jet rescaled so that
# the rate at 55 m/s, 5 mm is the example's)
NO_B = {"B_JET": 0.0}
NO_B_COMMON = {"B_JET": 0.0, "X_EXP": 1.8, "Y_EXP": 1.8}
FULL = {"B_JET": 2.5e-9, "Y_EXP": 1.0, "C_JET": 5.53e-7 * 0.005 ** 0.7}


@pytest.fixture(scope="module")
def no_b(tmp_path_factory):
    from labreduce.kinds import jet

    d, truth = _campaign(tmp_path_factory, "no_b", **NO_B)
    return d, jet.reduce(d, sensitivity=False), truth


def test_no_threshold_truth_keeps_and_exports_the_pure_law(no_b):
    d, res, truth = no_b
    r = res.experiments[0]
    sel = r.fits["selection"]
    assert sel.threshold.kept == NO_THRESHOLD and sel.threshold.p_value >= 0.05
    assert sel.family == NO_THRESHOLD  # the second question is asked within the family kept
    assert not sel.with_threshold and sel.used.startswith(NO_THRESHOLD)
    kept = r.fits["kept"]
    assert kept is not r.fits["offset_nls"] and not kept.with_threshold and kept.b == 0.0
    u = r.unification
    assert u.through_origin and u.b_jet == 0.0 and u.line.intercept_se == 0.0
    assert u.line.slope_ci[0] < truth["c_jet"] < u.line.slope_ci[1]  # c_jet of the truth, now without b
    assert all(v["value"] != v["value"] for v in r.u_jet0_table().values())  # no transition velocity
    # the full form stays available, and its b is compatible with 0
    off = r.fits["offset_nls"]
    assert off.ci["b"][0] < 0 < off.ci["b"][1]
    # the kernel entry: b_jet = 0 from the model selection, no stderr, covariance over c_jet only, no u_jet0
    k = next(e for e in res.kernels() if e["type"] == "jet")
    b = k["parameters"]["b_jet"]
    assert b["value"] == 0.0 and "stderr" not in b and b["source"].startswith("model selection (")
    assert "F-test does not reject" in b["source"]
    assert k["covariance"]["names"] == ["c_jet"] and np.array(k["covariance"]["matrix"]).shape == (1, 1)
    assert "u_jet0" not in k["parameters"] and "no transition velocity" in k["notes"]
    prov = k["provenance"]["model_selection"]
    assert prov["policy"] == "simplest" and prov["used"] == sel.used
    assert prov["threshold"]["used"] == NO_THRESHOLD and prov["threshold"]["p_value"] == sel.threshold.p_value
    # the kernel-file layer accepts it and evaluates it back to the line through the origin
    from labreduce import kernels

    ks = kernels.from_entries(res.kernels())
    for row in r.jet_table.to_dict("records"):
        X = u.alpha_H_Kc2 * u.rho_p * row["u_jet_m_s"] ** u.x * row["d_or_m"] ** u.y
        got = kernels.evaluate(ks["jet:F-CLC"], u_jet=row["u_jet_m_s"], d_or=row["d_or_m"])
        assert got == pytest.approx(u.c_jet * X, rel=1e-9)


def test_no_threshold_json_and_reports_say_which_model_is_used(no_b):
    _, res, _ = no_b
    r = res.experiments[0]
    doc = json.loads(json.dumps(res.to_json()))
    ms = doc["power_law"]["model_selection"]
    assert ms["used"] == r.fits["selection"].used and ms["policy"] == "simplest"
    assert ms["threshold"]["kept"] == ms["threshold"]["used"] == NO_THRESHOLD
    assert doc["power_law"]["kept"]["with_threshold"] is False and doc["power_law"]["kept"]["b_per_s"] == 0.0
    assert doc["power_law"]["offset_nls"]["with_threshold"] is True  # the full fit is still there
    assert doc["kernel"]["b_jet"] == 0.0 and doc["kernel"]["through_origin"] is True
    assert "no transition velocity" in doc["kernel"]["transition_velocity"]
    text = res.report()
    assert "b_jet = 0: the data do not support a threshold term (F = " in text
    assert "no transition velocity" in text
    from labreduce.reports import Paragraph, Table

    blocks = [b for s in res.report_sections() for b in s.blocks]
    para = " ".join(b.text for b in blocks if isinstance(b, Paragraph))
    assert "b_jet = 0: the data do not support a threshold term" in para
    assert "The kernel uses the " + NO_THRESHOLD in para
    kt = next(b for b in blocks if isinstance(b, Table) and b.caption.startswith("Jet kernel"))
    assert "no transition velocity" in " ".join(map(str, kt.df["value"]))


def test_common_exponent_truth_keeps_x_equal_y(tmp_path_factory):
    from labreduce.kinds import jet

    d, truth = _campaign(tmp_path_factory, "common", **NO_B_COMMON)
    r = jet.reduce(d, sensitivity=False).experiments[0]
    sel = r.fits["selection"]
    assert sel.threshold.kept == NO_THRESHOLD
    assert sel.common_exponent.kept == COMMON and sel.common and sel.used == f"{NO_THRESHOLD}, {COMMON}"
    kept = r.fits["kept"]
    assert kept.common and kept.x == kept.y and kept.ci["x"][0] < truth["x"] < kept.ci["x"][1]
    u = r.unification
    assert u.x == u.y == 1.8 and u.through_origin  # rounded common exponent, no intercept
    assert u.line.slope_ci[0] < truth["c_jet"] < u.line.slope_ci[1]
    k = next(e for e in r.kernels() if e["type"] == "jet")
    assert k["parameters"]["x"]["source"].startswith("model selection (x = y")
    assert k["provenance"]["model_selection"]["common_exponent"]["used"] == COMMON


def test_clear_threshold_and_different_exponents_keep_the_full_form(tmp_path_factory):
    from labreduce.kinds import jet

    d, truth = _campaign(tmp_path_factory, "full", **FULL)
    res = jet.reduce(d, sensitivity=False)
    r = res.experiments[0]
    sel = r.fits["selection"]
    assert sel.threshold.kept == WITH_THRESHOLD and sel.common_exponent.kept == SEPARATE and sel.is_full
    assert sel.family == WITH_THRESHOLD
    assert r.fits["kept"] is r.fits["offset_nls"]
    f = r.fits["offset_nls"]
    for k in ("x", "y"):
        assert f.ci[k][0] < truth[k] < f.ci[k][1], k
    u = r.unification
    assert (u.x, u.y) == (2.0, 1.0) and not u.through_origin
    assert u.line.slope_ci[0] < truth["c_jet"] < u.line.slope_ci[1]
    assert -u.line.intercept_ci[1] < truth["b_jet_per_s"] < -u.line.intercept_ci[0]
    ke = next(e for e in res.kernels() if e["type"] == "jet")
    assert ke["parameters"]["b_jet"]["source"] == "fit" and ke["parameters"]["b_jet"]["stderr"] > 0
    assert ke["covariance"]["names"] == ["c_jet", "b_jet"] and "u_jet0" in ke["parameters"]
    assert ke["provenance"]["model_selection"]["used"] == f"{WITH_THRESHOLD}, {SEPARATE}"


def test_model_selection_full_restores_the_thesis_form(no_b):
    """On the b = 0 campaign, model_selection=full gives the offset power law's exponents and the line with an
    intercept, exactly as fitted directly."""
    from labreduce.kinds import jet
    from labreduce.kinds.jet.fits import fit_unification, jet_rate_covariance

    d, simplest, _ = no_b
    r = jet.reduce(d, sensitivity=False, model_selection="full").experiments[0]
    sel = r.fits["selection"]
    assert sel.policy.mode == "full" and sel.is_full and sel.family == WITH_THRESHOLD
    assert sel.threshold.kept == NO_THRESHOLD  # the data would drop b; the policy keeps it
    assert r.fits["kept"] is r.fits["offset_nls"]
    u = r.unification
    assert not u.through_origin and u.b_jet != 0.0
    off = r.fits["offset_nls"]
    good = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    direct = fit_unification(good["R_jet_per_s"], good["u_jet_m_s"], good["d_or_m"], r.setup.alpha_H_Kc2,
                             r.setup.rho_p, round(off.x, 1), round(off.y, 1), r.setup.n_or,
                             sigma=jet_rate_covariance(good["R_tot_se"], r.R_bb_se))
    assert (u.x, u.y) == (direct.x, direct.y)
    assert u.c_jet == pytest.approx(direct.c_jet, rel=1e-12) and u.b_jet == pytest.approx(direct.b_jet, rel=1e-12)
    k = next(e for e in r.kernels() if e["type"] == "jet")
    assert k["parameters"]["b_jet"]["source"] == "fit" and k["provenance"]["model_selection"]["policy"] == "full"
    said = " ".join(sel.sentences())
    assert "model_selection = full" in said and "kept as the policy asks" in said and "b_jet = 0" not in said
    # the full fit is the same under both policies
    assert simplest.experiments[0].fits["offset_nls"].x == off.x


def test_cli_model_selection_option_and_setting(no_b, capsys):
    d, _, _ = no_b
    code, out, err = run_cli("reduce", "jet", d, "--json", "--model-selection", "full", "--set", "sensitivity=false",
                             capsys=capsys)
    assert code == 0, err
    a = json.loads(out)
    assert a["power_law"]["model_selection"]["policy"] == "full" and a["kernel"]["b_jet"] != 0.0
    code, out, err = run_cli("reduce", "jet", d, "--json", "--set", "model_selection=full", "--set",
                             "sensitivity=false", capsys=capsys)
    assert code == 0, err
    b = json.loads(out)
    assert b["kernel"]["b_jet"] == a["kernel"]["b_jet"] and b["kernel"]["c_jet"] == a["kernel"]["c_jet"]
    code, out, err = run_cli("reduce", "jet", d, "--json", "--set", "sensitivity=false", capsys=capsys)
    assert code == 0, err
    assert json.loads(out)["kernel"]["b_jet"] == 0.0
    code, _, err = run_cli("reduce", "jet", d, "--set", "model_selection=sometimes", capsys=capsys)
    assert code == 2 and "model_selection" in err


def test_sensitivity_rows_keep_the_main_form(tmp_path_factory):
    """Every steady-state reading re-reduces with the main result's exponents and line form (b_jet = 0 here),
    and says what its own threshold test gives."""
    from labreduce.kinds import jet

    d, _ = _campaign(tmp_path_factory, "sens", **NO_B)
    r = jet.reduce(d).experiments[0]
    sv = r.sensitivity
    assert r.unification.through_origin
    assert (sv["b_jet_per_s"].dropna() == 0.0).all() and sv["c_jet"].notna().sum() >= 10
    main = sv[(sv["threshold_percent"] == 15) & (sv["count"] == 2) & (sv["window_from"] == "run_end")].iloc[0]
    assert main["c_jet"] == pytest.approx(r.unification.c_jet, rel=1e-9)
    assert main["threshold_p"] == pytest.approx(r.fits["selection"].threshold.p_value, rel=1e-9)
    assert main["threshold_kept"] is not None and not main["threshold_kept"]


# ------------------------------------------------------------------------------------- table level, many seeds

U = np.array([30.0, 42.5, 48.75, 55.0, 55.0, 55.0])  # the example's six conditions (Table 5-3)
D = np.array([5.0, 5.0, 5.0, 5.0, 4.0, 3.0]) * 1e-3


def _table(rng, x, y, b=0.0, rel=0.03):
    """Steady jet rates R = A (u/55)^x (d/5 mm)^y − b with 3 % normal errors of known SE (the weights)."""
    R = 1.8e-8 * (U / 55.0) ** x * (D / 0.005) ** y - b
    se = rel * np.abs(R)
    return pd.DataFrame({"u_jet_m_s": U, "d_or_m": D, "R_jet_per_s": R + se * rng.standard_normal(len(U))}), se


def test_threshold_type_one_error_near_alpha():
    """b = 0 truth: the weighted-NLS F-test rejects the pure law in about α of the campaigns (measured 0.059 over
    1000 seeds); bound: ≤ 0.1 over 200, and not far below α (the test is not vacuous)."""
    from labreduce.fits.modelselect import jet_power_law_comparisons

    rng = np.random.default_rng(2024)
    reps = 200
    rejected = 0
    for _ in range(reps):
        t, se = _table(rng, 2.0, 1.7)
        rejected += not jet_power_law_comparisons(t, se)["threshold"].keeps_simple
    lo = stats.binom.ppf(0.0005, reps, 0.05)
    assert lo <= rejected <= 0.1 * reps


def test_common_exponent_type_one_error_and_policy_full():
    """x = y, b = 0 truth: the common exponent is rejected in about α of the campaigns (NLS with 6 points: the
    F-test is approximate, measured 0.076 over 1000 seeds), ≤ 0.1 over 200, and not so rarely that the test would be
    vacuous (binomial(200, 0.076): P(X < 4) < 5e-4); model_selection=full never uses it."""
    from labreduce.fits.modelselect import SelectionPolicy, jet_power_law_comparisons
    from labreduce.kinds.jet.fits import select_jet_model

    rng = np.random.default_rng(2025)
    reps = 200
    rejected = 0
    for _ in range(reps):
        t, se = _table(rng, 1.8, 1.8)
        c = jet_power_law_comparisons(t, se)
        rejected += not c["common_exponent"].keeps_simple
        if _ < 20:
            full = select_jet_model(jet_power_law_comparisons(t, se, policy=SelectionPolicy("full")),
                                    SelectionPolicy("full"))
            assert full.is_full and full.family == "power law with threshold"
    lo = stats.binom.ppf(0.0005, reps, 0.076)
    assert lo <= rejected <= 0.1 * reps, rejected


def test_clear_threshold_rejected_by_the_table_comparison():
    from labreduce.fits.modelselect import jet_power_law_comparisons

    rng = np.random.default_rng(7)
    kept = 0
    b = []
    for _ in range(20):
        t, se = _table(rng, 2.0, 1.0, b=4e-9, rel=0.02)
        c = jet_power_law_comparisons(t, se)
        kept += c["threshold"].kept == WITH_THRESHOLD and c["common_exponent"].kept == SEPARATE
        b.append(c["threshold"].fits[WITH_THRESHOLD].b)
    assert kept >= 18  # the test has power against a clear threshold
    # every fit recovers the threshold: all 20 positive, at least 18 within 50 % (the scatter of b̂/b is about
    # 0.2), and their median within 15 % (about 2.5 standard errors of a median of 20)
    b = np.array(b)
    assert (b > 0).all() and np.sum(np.abs(b / 4e-9 - 1) < 0.5) >= 18, b
    assert np.median(b) == pytest.approx(4e-9, rel=0.15)


def test_workbook_settings_sheet_reaches_the_policy(tmp_path):
    """model_selection in a workbook's 'settings' sheet is read like the CLI option (b = 0 campaign)."""
    from labreduce.kinds import jet
    from labreduce.readers.workbook import write_workbook

    g = _generator(**NO_B)
    df, _ = g.simulate(5)
    w = df.copy()
    w["timestamp"] = w["timestamp"].dt.strftime("%Y-%m-%d %H:%M")
    sheets = {"weighings": w, "setup": g.setup_sheet(), "materials": g.materials_sheet()}
    for mode, origin in (("full", False), ("simplest", True)):
        book = tmp_path / mode / "EXP1.xlsx"
        book.parent.mkdir()
        write_workbook(book, {**sheets, "settings": pd.DataFrame({"setting": ["model_selection", "sensitivity"],
                                                                  "value": [mode, "false"]})})
        r = jet.reduce(book.parent).experiments[0]
        assert r.settings["model_selection"] == mode and r.unification.through_origin is origin


def test_one_orifice_size_gives_no_fitted_jet_kernel(tmp_path_factory):
    """With one orifice the data cannot identify y: x = y would be an assumption, so no jet kernel is fitted unless
    the exponents are given (then they are exported as a setting, not as a model-selection result)."""
    from labreduce.kinds import jet

    g = _generator()
    g.SCHEDULE = [s if s[2] in (None, 5.0) else (s[0], 30.0 if s[2] == 4.0 else 36.0, 5.0, s[3]) for s in g.SCHEDULE]
    d = tmp_path_factory.mktemp("one_orifice")
    g.write(d, 5)
    r = jet.reduce(d, sensitivity=False)
    assert any(f.kind == "not_fitted" and f.where == "unification" and "one orifice size" in f.message
               for f in r.flags)
    assert [k["type"] for k in r.kernels()] == ["bubbling_bed"]
    given = jet.reduce(d, sensitivity=False, exponents="2,1.7")
    (k,) = [k for k in given.kernels() if k["type"] == "jet"]
    assert (k["parameters"]["x"]["value"], k["parameters"]["y"]["value"]) == (2.0, 1.7)
    assert k["parameters"]["y"]["source"] == "setting (exponents)"
    assert k["validity"]["d_or"]["min"] == k["validity"]["d_or"]["max"] == 5.0
