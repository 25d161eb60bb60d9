"""labreduce.pbm.grid: error bookkeeping of the work-precision sweep and the grid chosen from an accuracy."""
from __future__ import annotations

import math

import pytest

from labreduce.pbm import grid as pbm_grid
from labreduce.core.errors import InputError


def _run(scheme, dt, n, wall, d32, mass, makeups=()):
    return {"scheme": scheme, "dt_s": dt, "n_classes": n, "refused": False, "wall_s": wall, "bed_d32_um": d32,
            "bed_d43_um": 340.0, "mass_lost": mass, "makeup_times": list(makeups), "n_makeups": len(makeups)}


REF = _run("fast", 5.0, 32000, 10.0, 300.0, 1.0, [1000.0])


def _table():
    runs = [_run("thesis", 0.5, 490, 2.0, 300.3, 1.004, [1001.0]),   # 0.1 % d32, 0.4 % mass
            _run("fast", 60.0, 490, 0.05, 301.2, 1.03, [1010.0]),    # 0.4 % d32, 3 % mass
            _run("fast", 60.0, 80, 0.01, 305.0, 1.3, [1100.0]),      # 1.7 % d32, 30 % mass
            _run("fast", 600.0, 80, 0.001, 303.0, 1.3, [])]          # different make-up count
    for r in runs:
        r.update(pbm_grid.relative_errors(r, REF))
    runs.append({"scheme": "thesis", "dt_s": 10.0, "n_classes": 490, "refused": True, "reason": "dt > dt_max"})
    return {"cases": [{"case": "cfb-3", "t_days": 1.0, "reference": REF, "runs": runs}]}


def test_relative_errors():
    r = _run("fast", 60.0, 490, 0.05, 303.0, 0.98, [990.0])
    e = pbm_grid.relative_errors(r, REF)
    assert e["err_bed_d32_um"] == pytest.approx(0.01)
    assert e["err_mass_lost"] == pytest.approx(0.02)
    assert e["err_makeup_times"] == pytest.approx(0.01)
    assert e["error"] == pytest.approx(0.02)
    assert pbm_grid.relative_errors(_run("fast", 1, 80, 1, 300.0, 1.0, []), REF)["err_makeup_times"] == math.inf


def test_choose_grid_picks_cheapest_meeting_tolerance():
    t = _table()
    assert pbm_grid.choose_grid(0.02, table=t) == (80, 600.0, "fast")       # bed metrics only: 1 %
    assert pbm_grid.choose_grid(0.005, table=t) == (490, 60.0, "fast")      # 0.4 %
    assert pbm_grid.choose_grid(0.005, metrics="all", table=t) == (490, 0.5, "thesis")
    assert pbm_grid.choose_grid(0.05, metrics="all", table=t) == (490, 60.0, "fast")
    # a changed number of make-ups never passes when make-up times are among the metrics
    assert pbm_grid.choose_grid(1.0, metrics="all", table=t) == (80, 60.0, "fast")


def test_choose_grid_refuses_impossible_or_bad_tolerance():
    t = _table()
    with pytest.raises(InputError, match="no setting"):
        pbm_grid.choose_grid(1e-4, table=t)
    for bad in (0.0, -0.01, float("nan")):
        with pytest.raises(InputError):
            pbm_grid.choose_grid(bad, table=t)
    with pytest.raises(InputError):
        pbm_grid.choose_grid(0.01, metrics="everything", table=t)


def test_packaged_table_gives_a_grid_for_half_a_percent():
    n, dt, scheme = pbm_grid.choose_grid(0.005)
    assert n >= 80 and dt > 0 and scheme in ("thesis", "fast")
    # a looser tolerance is never more expensive in classes
    assert pbm_grid.choose_grid(0.02)[0] <= n


def test_tiny_sweep_end_to_end():
    """A 3-run sweep of fb-2 over 0.005 days: the thesis scheme past dt_max is refused, the rest have errors."""
    plan = pbm_grid.SweepPlan("fb-2", 0.005, thesis_dt=(0.5, 10.0), fast_dt=(5.0,), classes=(80,), ref_dt=0.5,
                              ref_classes=490)
    res = pbm_grid.sweep(plan)
    runs = {(r["scheme"], r["dt_s"]): r for r in res["runs"]}
    assert runs[("thesis", 10.0)]["refused"] and "dt_max" in runs[("thesis", 10.0)]["reason"]
    for k in (("thesis", 0.5), ("fast", 5.0)):
        assert runs[k]["error"] >= 0 and runs[k]["mass_balance_rel_error"] < 1e-9
    s = pbm_grid.summarise([res])
    assert {"all", "bed", "grid"} <= set(s)
    assert "fb-2" in pbm_grid.class_count_sentence([res])
