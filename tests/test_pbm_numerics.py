"""PBM numerics (issue 20): the converged preset on the geometric grid converges at an observed order above 1,
``--numerics thesis`` is the thesis's numerics bit for bit, every CLI run reports its estimated discretisation
error, and the sensitivity command runs one alternative per open choice."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import run_cli

from labreduce import pbm
from labreduce.pbm import numerics, sensitivity

ROOT = Path(__file__).resolve().parents[1]


def _order(q):
    """Observed order from three runs on N, 2N, 4N classes."""
    return math.log2(abs(q[0] - q[1]) / abs(q[1] - q[2]))


def test_geometric_grid_converges_faster_than_first_order():
    """Mass lost and bed d32 of cfb-3 (1 day) on 25, 50, 100 geometric classes: the differences shrink by more
    than 2^1.5 per doubling (a first-order method, or a grid that misses the fines, would not)."""
    runs = [pbm.run_config(pbm.build_case("cfb-3"), numerics="converged", n_classes=n, t_days=1.0)
            for n in (25, 50, 100)]
    assert _order([r.mass_lost for r in runs]) > 1.5
    assert _order([r.bed_d32_um for r in runs]) > 1.5
    for r in runs:
        assert r.mass_balance_rel_error < 1e-12


def test_geometric_grid_edges():
    cfg = pbm.build_case("cfb-3")
    numerics.apply(cfg, "converged")
    m = pbm.build(cfg, n_classes=50)
    e = m.edges * 1e6
    assert e[0] == 0.0 and e[1] == pytest.approx(0.2) and e[-1] == pytest.approx(735.0) and len(e) == 51
    ratios = e[2:] / e[1:-1]
    assert np.allclose(ratios, ratios[0], rtol=1e-12)
    for n in (50, 51):  # the companion: every other edge, both ends kept, half the classes
        edges = pbm.build(cfg, n_classes=n).edges
        c = numerics.coarse_edges(edges)
        assert c[0] == 0.0 and c[-1] == edges[-1] and set(c) <= set(edges) and len(c) - 1 == math.ceil(n / 2)


def test_thesis_numerics_are_bit_identical_to_the_golden_reference():
    """``numerics="thesis"`` is the code before issue 20 (tests/golden/pbm_reference_648b334.npz, cfb3_thesis)."""
    ref = np.load(ROOT / "tests" / "golden" / "pbm_reference_648b334.npz")
    r = pbm.run_case("cfb-3", numerics="thesis", scheme="thesis", dt=0.5, t_days=0.005)
    got = np.array([r.steps, r.t_end_s, r.mass_makeup, r.mass_lost, r.n_makeups, *r.attrition.values(),
                    *r.guard_counts.values()], float)
    assert np.array_equal(got, ref["cfb3_thesis.scalars"])
    assert np.array_equal(r.bed_m, ref["cfb3_thesis.bed_m"])


def test_cli_reports_its_discretisation_error(capsys, tmp_path):
    code, out, err = run_cli("pbm", "run", "--case", "cfb-3", "--days", "0.3", "--json", "--out", tmp_path / "o",
                             "--no-figures", capsys=capsys)
    assert code == 0, err
    doc = json.loads(out)
    est = doc["discretisation_error"]
    assert doc["numerics"] == "converged" and doc["grid"] == "geometric"
    assert est["n_classes"] == numerics.CONVERGED["n_classes"] and est["n_classes_companion"] == est["n_classes"] // 2
    assert est["within_tolerance"] and 0 <= est["worst"] < numerics.ERROR_TOLERANCE
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["discretisation_error"] == est


def test_relative_errors_richardson_form():
    fine = {"bed_d32_um": 100.0, "bed_d43_um": 200.0, "mass_lost_kg": 1.0, "makeup_times": [10.0, 20.0]}
    coarse = {"bed_d32_um": 101.0, "bed_d43_um": 200.0, "mass_lost_kg": 0.9, "makeup_times": [11.0, 20.0]}
    e = numerics.relative_errors(fine, coarse)
    assert e == pytest.approx({"bed_d32_um": 0.01, "bed_d43_um": 0.0, "mass_lost_kg": 0.1, "makeup_times": 0.1})
    assert numerics.relative_errors(fine, coarse, order=2.0)["bed_d32_um"] == pytest.approx(0.01 / 3)
    coarse["makeup_times"] = [10.0]
    assert math.isinf(numerics.relative_errors(fine, coarse)["makeup_times"])


def test_sensitivity_runs_each_alternative_and_a_no_op_changes_nothing():
    alts = (sensitivity.Alternative("no-op", "gas.T_K", 298.15, 298.15, "test"),
            sensitivity.ALTERNATIVES[0])
    s = sensitivity.run("cfb-3", t_days=0.3, n_classes=50, alternatives=alts)
    noop, fact = s.rows
    assert all(v == 0.0 or (isinstance(v, float) and math.isnan(v)) for v in noop["change_pct"].values())
    assert abs(fact["change_pct"]["mass_lost_kg"]) > 1.0  # the debris normalisation moves the loss
    assert {"choice", "alternative", "mass_lost_kg_change_pct"} <= set(s.table().columns)
    assert "debris beta normalisation" in s.report()


def test_sensitivity_cli_json(capsys):
    code, out, err = run_cli("pbm", "sensitivity", "--case", "nope", capsys=capsys)
    assert code == 2 and "case" in err
