"""Issue 8 for the impact kind: the breakability line drops its intercept b_sp when the data do not reject the line
through the origin, says so, and exports that; it keeps the intercept when the data need it.

Synthetic campaigns come from the committed generator (scripts/generate_impact.py: the washed F-CLC design of the
example, 4 % relative scatter and 0.05 mg weighing noise) with the slope of Table 3-3 and a chosen b_sp.
"""
import importlib.util
import json

import numpy as np
import pytest

from conftest import RAW, run_cli

SLOPE = 2.69e-5  # m²/J, Table 3-3 washed F-CLC


@pytest.fixture(scope="module")
def generator():
    spec = importlib.util.spec_from_file_location("generate_impact", RAW.parent / "scripts" / "generate_impact.py")
    g = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(g)
    return g


def _reduce(g, seed, b_sp, **settings):
    from labreduce.kinds.impact.reduction import reduce_impact_tables

    saved = dict(g.TRUE)
    g.TRUE[("F-CLC", True)] = (SLOPE, b_sp, 0.0)
    try:
        sh = g.campaign(np.random.default_rng(seed), "F-CLC", True, g.F_CUTS, False, False, False, None)
    finally:
        g.TRUE.clear()
        g.TRUE.update(saved)
    runs = sh["runs"].copy()
    runs["_row"] = np.arange(2, len(runs) + 2)
    return reduce_impact_tables(runs, sh["materials"], None, None, settings)


@pytest.fixture(scope="module")
def no_intercept_campaigns(generator):
    return [_reduce(generator, seed, 0.0) for seed in range(200)]


def test_rejection_rate_without_intercept_is_near_alpha(no_intercept_campaigns):
    """The size of the test: with b_sp = 0 the line through the origin is rejected in about α = 5 % of campaigns
    (binomial: 10 ± 3 of 200)."""
    rejected = np.mean([not r.fits[0].through_origin for r in no_intercept_campaigns])
    assert 0.01 <= rejected <= 0.10


def test_line_through_origin_is_used_and_recovers_the_slope(no_intercept_campaigns):
    kept = [r.fits[0] for r in no_intercept_campaigns if r.fits[0].through_origin]
    assert kept
    for f in kept:
        assert f.b_sp == 0.0 and f.line.intercept_se == 0.0
        assert all(v is None for v in f.v_p0().values())
        assert f.full_line is not None and f.full_line.intercept != 0.0
        assert f.selection.keeps_simple and f.selection.p_value >= 0.05
    cover = np.mean([f.line.slope_ci[0] <= SLOPE <= f.line.slope_ci[1] for f in kept])
    assert cover >= 0.9


def test_through_origin_is_reported_exported_and_flagged(no_intercept_campaigns):
    from labreduce.kernels.model import Kernel

    r = next(r for r in no_intercept_campaigns if r.fits[0].through_origin)
    f = r.fits[0]
    assert any(fl.kind == "model_selection" and "no transition velocity" in fl.message for fl in r.flags)
    assert not any(fl.kind == "transition_undefined" for fl in r.flags)
    doc = r.to_json()["fits"][0]
    assert doc["model_selection"]["used"] == "line through the origin"
    assert doc["model_selection"]["policy"] == "simplest"
    assert doc["full_model"]["b_sp"] == pytest.approx(-f.full_line.intercept)
    assert doc["b_sp"] == 0.0 and doc["b_sp_se"] is None and doc["b_sp_ci95"] is None  # not "0 ± 0"
    assert "through the origin" in r.report() and "b_sp    = 0 [-]  not fitted" in r.report()
    (entry,) = r.kernels()
    assert entry["parameters"]["b_sp"]["value"] == 0.0
    assert entry["parameters"]["b_sp"]["source"].startswith("model selection")
    assert entry["covariance"]["names"] == ["alpha_H_Kc2"]
    assert entry["provenance"]["model_selection"]["kept"] == "line through the origin"
    k = Kernel.from_dict(entry)
    d, v = 377.5e-6, 20.0
    assert float(k.evaluate(d_p=d, v_p=v, rho_p=3300.0)) == pytest.approx(f.slope * 3300.0 * d * v * v, rel=1e-9)


def test_full_policy_keeps_the_intercept(generator, no_intercept_campaigns):
    r = next(r for r in no_intercept_campaigns if r.fits[0].through_origin)
    seed = no_intercept_campaigns.index(r)
    full = _reduce(generator, seed, 0.0, model_selection="full").fits[0]
    assert not full.through_origin
    assert full.b_sp == pytest.approx(-r.fits[0].full_line.intercept, rel=1e-12)
    assert full.selection.keeps_simple  # still compared and reported, just not applied
    assert full.to_dict()["model_selection"]["policy"] == "full"
    assert "full_model" not in full.to_dict()


def test_a_real_intercept_is_kept_and_recovered(generator):
    """b_sp = 5e-5 (twice Table 3-3's, v_p0 ≈ 1.2 m/s for 355-400 µm) still leaves every run of the design above its
    transition (smallest αH/K_c²·X is 6.9e-5), so the line is the truth. The test should keep the intercept in most
    campaigns (power ≈ 0.9 here), and its interval should cover b_sp about 95 % of the time."""
    b_true = 5.0e-5
    fits = [_reduce(generator, seed, b_true).fits[0] for seed in range(40)]
    kept = [f for f in fits if not f.through_origin]
    assert len(kept) >= 0.75 * len(fits)
    assert all(f.transition_defined for f in kept)
    full = [f.full_line or f.line for f in fits]
    assert np.mean([-ln.intercept_ci[1] <= b_true <= -ln.intercept_ci[0] for ln in full]) >= 0.85


def test_test_and_interval_agree_on_the_example(capsys):
    """The HC3 Wald F-test is the squared t-test of b_sp: the intercept is dropped exactly when its 95 % interval
    contains zero."""
    from labreduce.kinds.impact import reduce

    r = reduce(RAW / "impact")
    for f in r.fits:
        lo, hi = (f.full_line or f.line).intercept_ci
        assert (lo <= 0.0 <= hi) == f.through_origin
        assert f.selection.F == pytest.approx(((f.full_line or f.line).intercept
                                               / (f.full_line or f.line).intercept_se) ** 2, rel=1e-9)


def test_cli_policy_option_and_bad_value(capsys):
    code, out, err = run_cli("reduce", "impact", RAW / "impact", "--model-selection", "full", "--json", capsys=capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert all(f["model_selection"]["policy"] == "full" for f in doc["fits"])
    code, out, err = run_cli("reduce", "impact", RAW / "impact", "--set", "model_selection=smallest", capsys=capsys)
    assert code == 2
    assert "model_selection" in err and "simplest or full" in err


def test_test_and_interval_agree_on_small_samples():
    """At n = 6..12 a z-interval would be narrower than the F(1, n − 2) test: the robust intervals are Student t, so
    'intercept dropped' and 'its 95 % interval contains zero' are the same statement for every sample."""
    from labreduce.fits.linear import fit_line
    from labreduce.fits.modelselect import SelectionPolicy
    from labreduce.kinds.impact.reduction import select_breakability_line

    rng = np.random.default_rng(0)
    for _ in range(200):
        n = int(rng.integers(6, 13))
        x = np.arange(1.0, n + 1)
        y = 2 * x + rng.normal(0.5, 0.6) + rng.normal(0, 1, n) * (1 + 0.1 * x)
        line = fit_line(x, y, cov_type="HC3")
        used, full, cmp = select_breakability_line(line, SelectionPolicy(), "HC3")
        lo, hi = full.intercept_ci
        assert (lo <= 0.0 <= hi) == used.through_origin
        assert used.through_origin == (cmp.p_value >= 0.05)
