"""Stability of the PBM time integration where explicit Euler fails (issue 8).

Explicit Euler of Eqs 6-7/6-16 is stable only for Δt ≤ Δt_max = min(τ_freeboard, τ_cyc, τ_rec) (Eq 6-26) and for
R_i Δt < 1 per class. The thesis scheme must refuse Δt > Δt_max with the reason, sub-step a class whose R_i Δt is
large and say so; no negative mass, NaN or broken mass balance may reach a result.
"""
from __future__ import annotations

import numpy as np
import pytest

from labreduce import pbm
from labreduce.core.errors import InputError

DAYS = 0.01  # 864 s of bed time: enough for the delay units to fill, short enough for a test


def _case(name: str, breakability: float | None = None):
    raw = pbm.get_case(name)
    if breakability is not None:
        raw["material"]["breakability"] = breakability
    return pbm.parse(raw)


def _assert_physical(res):
    """No negative or non-finite mass in any output the user sees, and the mass balance closes."""
    assert np.all(np.isfinite(res.bed_m)) and np.all(res.bed_m >= 0)
    assert np.all(np.isfinite(res.bed_n)) and np.all(res.bed_n >= 0)
    for unit, m in res.holdups.items():
        assert np.isfinite(m) and m >= -1e-12 * res.mass_initial, unit
    ts = res.time_series()
    mass_cols = [c for c in ts.columns if c.startswith("m_") or c.endswith("_kg") or c.endswith("_kg_s")]
    for c in mass_cols:
        v = ts[c].to_numpy(float)
        v = v[np.isfinite(v)]  # columns of absent units are NaN by design (FB has no cyclone)
        assert np.all(v >= -1e-12 * res.mass_initial), c
    for c in ("m_bed_kg", "bed_d32_um", "bed_d43_um", "mass_lost_cum_kg"):
        assert ts[c].notna().all(), c
    assert np.isfinite(res.bed_d32_um) and np.isfinite(res.bed_d43_um)
    assert res.mass_balance_rel_error < 1e-9


@pytest.mark.parametrize("case", ["fb-2", "cfb-3"])
def test_thesis_scheme_refuses_dt_above_dt_max(case):
    cfg = _case(case)
    probe = pbm.run_config(cfg, scheme="thesis", dt=0.5, t_days=0.001)
    dt_max = probe.dt_max_s
    with pytest.raises(InputError) as ei:
        pbm.run_config(cfg, scheme="thesis", dt=1.5 * dt_max, t_days=DAYS)
    e = ei.value
    assert e.field == "simulation.dt_s"
    assert "dt_max" in str(e) and "Eq 6-26" in str(e)
    # just below the limit it runs
    _assert_physical(pbm.run_config(cfg, scheme="thesis", dt=0.99 * dt_max, t_days=DAYS))


@pytest.mark.parametrize("case", ["fb-10", "cfb-11"])
@pytest.mark.parametrize("dt", [5.0, 60.0, 3600.0])
def test_fast_scheme_far_past_dt_max_stays_physical(case, dt):
    """The ×100 breakable cases with the exact-exponential scheme at Δt up to 2000 × Δt_max."""
    res = pbm.run_config(_case(case), scheme="fast", dt=dt, t_days=max(DAYS, 2 * dt / 86400))
    _assert_physical(res)


def test_large_rate_is_substepped_and_reported():
    """Breakability ×1e5 makes R_i Δt exceed the sub-step limit: the thesis scheme sub-steps (1 − RΔt/k)^k, flags
    it, and stays physical; plain Euler at R Δt > 1 would have produced negative mass."""
    cfg = _case("fb-10", breakability=1e5)
    res = pbm.run_config(cfg, scheme="thesis", dt=5.0, t_days=DAYS)
    assert res.guard_counts["substeps"] > 0
    assert any(f.kind == "substep" and "sub-stepped" in f.message for f in res.flags)
    _assert_physical(res)
    # the sub-stepped Euler converges (first order) to the exact-exponential erosion as Δt shrinks
    ref = pbm.run_config(cfg, scheme="fast", dt=0.1, t_days=DAYS)
    errs = []
    for dt in (5.0, 0.5):
        r = res if dt == 5.0 else pbm.run_config(cfg, scheme="thesis", dt=dt, t_days=DAYS)
        errs.append(abs(r.bed_d32_um / ref.bed_d32_um - 1))
    assert errs[1] < errs[0] / 3


def test_small_dt_needs_no_substeps_for_the_thesis_material():
    res = pbm.run_config(_case("cfb-11"), scheme="thesis", dt=0.5, t_days=DAYS)
    assert res.guard_counts["substeps"] == 0
    assert not any(f.kind == "substep" for f in res.flags)
    _assert_physical(res)


def test_bed_eroded_to_nothing_does_not_crash():
    """Breakability ×1e6: the bed erodes to almost nothing within the run; sub-stepped, flagged, physical."""
    cfg = _case("fb-10", breakability=1e6)
    res = pbm.run_config(cfg, scheme="thesis", dt=0.5, t_days=0.02, n_classes=80)
    assert any(f.kind == "substep" for f in res.flags)
    _assert_physical(res)


def test_cli_refuses_dt_above_dt_max_with_exit_2(capsys):
    from labreduce.cli.main import main

    assert main(["pbm", "run", "--case", "cfb-3", "--dt", "5", "--days", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "dt_max" in err and "--scheme fast" in err


def test_cli_fast_scheme_far_past_dt_max_runs(capsys):
    import json

    from labreduce.cli.main import main

    assert main(["pbm", "run", "--case", "cfb-11", "--scheme", "fast", "--dt", "3600", "--days", "0.5",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    text = json.dumps(doc)
    assert "NaN" not in text and "Infinity" not in text
    assert doc["mass_balance_rel_error"] < 1e-9 and doc["mass_final_kg"] > 0 and doc["bed_d32_um"] > 0
