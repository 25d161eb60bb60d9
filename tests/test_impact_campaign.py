"""The bundled impact campaign end to end: round trip of the generating parameters, CLI, outputs, integrity."""
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from conftest import RAW, run_cli

GENERATING = {("F-CLC", True): (2.69e-5, 2.32e-5), ("E-CLC", True): (1.05e-4, 1.30e-4)}


@pytest.fixture(scope="module")
def impact_result():
    from labreduce.kinds.impact import reduce

    return reduce(RAW / "impact")


def test_generator_is_reproducible(tmp_path):
    """raw_data/impact is exactly what the committed generator writes (fixed seed)."""
    import subprocess
    import sys

    subprocess.run([sys.executable, str(RAW.parent / "scripts" / "generate_impact.py"), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    from labreduce.kinds.impact import reduce

    a = reduce(tmp_path).to_json()
    b = reduce(RAW / "impact").to_json()
    assert a["fits"] == b["fits"]
    assert [r["R"] for r in a["runs"]] == [r["R"] for r in b["runs"]]


@pytest.mark.parametrize("key", list(GENERATING))
def test_round_trip_recovers_generating_parameters(impact_result, key):
    fit = next(f for f in impact_result.fits if (f.material, f.washed) == key)
    slope, b_sp = GENERATING[key]
    lo, hi = fit.line.slope_ci
    assert lo <= slope <= hi
    blo, bhi = fit.b_sp_ci
    assert blo <= b_sp <= bhi
    assert fit.transition_defined


def test_non_washed_material_has_no_transition_velocity(impact_result):
    fit = next(f for f in impact_result.fits if (f.material, f.washed) == ("F-CLC", False))
    assert fit.b_sp < 0
    assert all(v is None for v in fit.v_p0().values())
    assert any(fl.kind == "transition_undefined" for fl in impact_result.flags)


def test_ols_is_selectable_and_differs(impact_result):
    from labreduce.kinds.impact import reduce

    ols = reduce(RAW / "impact", fit_weighting="ols", model_selection="full")  # the estimator, not the selection
    f_ols = next(f for f in ols.fits if (f.material, f.washed) == ("F-CLC", True))
    f_rel = next(f for f in impact_result.fits if (f.material, f.washed) == ("F-CLC", True))
    assert f_ols.line.method == "OLS"
    assert f_ols.b_sp != f_rel.b_sp


def test_error_bands_are_of_thesis_size(impact_result):
    band = impact_result.runs["error_band"].dropna()
    assert 0.15 < band.quantile(0.95) < 0.35  # thesis: maximum bands 22-28 %


def test_angle_and_fatigue_tables(impact_result):
    a = impact_result.angle_table
    assert set(a["angle_deg"]) >= {30, 45, 60, 90}
    th = np.deg2rad(a["angle_deg"])
    assert np.allclose(a["R_sin"], a["R"] * np.sin(th))
    f = impact_result.fatigue_table
    assert set(f["impact_no"]) == set(range(1, 7))


def test_schumann_points_lie_below_threshold(impact_result):
    s = impact_result.schumann
    at_cut = s[np.isclose(s["d_over_df"], s["cutoff_over_df"])]
    assert len(at_cut) > 0
    assert (at_cut["undersize_percent"] < 100 * at_cut["R_prime"]).all()


def test_reduce_json_document(capsys):
    code, out, err = run_cli("reduce", "impact", RAW / "impact", "--json", capsys=capsys)
    assert code == 0, err
    doc = json.loads(out)
    run_keys = {"run_id", "R_minus", "R_plus", "R_star", "R", "loss_g", "error_band", "X_J_m2", "R_prime",
                "fragmentation"}
    assert run_keys <= set(doc["runs"][0])
    fit_keys = {"material", "washed", "r_definition", "slope_m2_J", "slope_se", "b_sp", "b_sp_se", "r2", "n",
                "v_p0_m_s"}
    assert all(fit_keys <= set(f) for f in doc["fits"])
    f = next(f for f in doc["fits"] if f["material"] == "F-CLC" and f["washed"])
    assert set(f["v_p0_m_s"]) == {"355-400", "300-355", "250-280", "212-250", "180-212"}


def _tree_digest(d: Path) -> dict:
    return {str(p.relative_to(d)): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.rglob("*"))
            if p.is_file()}


def test_run_writes_outputs_reproducibly_and_never_touches_raw_data(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1577836800")  # provenance times come from here when set
    campaign = tmp_path / "campaign"  # the impact part of raw_data only, linked not copied
    campaign.mkdir()
    (campaign / "impact").symlink_to(RAW / "impact", target_is_directory=True)
    before = _tree_digest(RAW / "impact")
    out1, out2 = tmp_path / "a", tmp_path / "b"
    code, _, err = run_cli("run", campaign, "--out", out1, capsys=capsys)
    assert code == 0, err
    # the rerun without PDFs: their byte-identity across runs is the golden test of reports/examples/ (the same
    # impact workbooks, another process)
    code, _, err = run_cli("run", campaign, "--out", out2, "--no-report", capsys=capsys)
    assert code == 0, err
    assert _tree_digest(RAW / "impact") == before
    d1, d2 = _tree_digest(out1), _tree_digest(out2)
    assert "impact_report.pdf" in d1 and "impact/runs.csv" in d1 and "impact/summary.json" in d1
    # byte-identical reruns: tables, figures, the kind's JSON (the top summary lists the PDFs written, so differs)
    same = [k for k in d1 if not k.endswith(".pdf") and k not in ("summary.json", "labreduce_outputs.json")]
    assert len(same) > 10 and {k: d1[k] for k in same} == {k: d2[k] for k in same}
    assert not list(out1.rglob(".*.tmp")) and not [p for p in out1.rglob(".*") if p.is_file()]


def test_template_round_trip(tmp_path, capsys):
    """The blank workbook, once filled, reduces; its example row alone is a valid run."""
    t = tmp_path / "impact.xlsx"
    code, out, err = run_cli("template", "impact", "-o", t, capsys=capsys)
    assert code == 0, err
    import openpyxl

    wb = openpyxl.load_workbook(t)
    assert wb.sheetnames[0] == "instructions"
    assert {"runs", "materials", "sit_calibration", "sieve_analysis"} <= set(wb.sheetnames)
    from labreduce.kinds.impact import SCHEMA, reduce
    from labreduce.readers.workbook import read_workbook
    from template_helpers import fill_from_examples

    fill_from_examples(t, SCHEMA)  # the example rows are on the 'example' sheet (issue 19): copy them in
    wbk = read_workbook(t, SCHEMA)
    assert list(wbk["runs"]["run_id"]) == ["F-W-355-v08"]
    res = reduce(t)
    assert res.runs["cutoff_um"].iloc[0] == 300


def test_help_and_version(capsys):
    for args in (["--help"], ["run", "--help"], ["reduce", "impact", "--help"], ["template", "impact", "--help"]):
        with pytest.raises(SystemExit) as e:
            run_cli(*args)
        assert e.value.code == 0
    with pytest.raises(SystemExit) as e:
        run_cli("--version")
    assert e.value.code == 0
    assert "labreduce" in capsys.readouterr().out
