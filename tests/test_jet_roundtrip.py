"""Round trip: the EXP 1-like generator (known R_bb, c_jet, b_jet, x, y) → workbook → reduction → parameters back.

Truth comes from the published parameters (Table 5-5, Tables 6-2/6-4); each recovered number must lie inside the
interval the reduction reports for it, and steady windows must be found where the generator made them steady.
"""
import importlib.util
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT, run_cli

Z95 = 1.959963984540054


def _generator():
    spec = importlib.util.spec_from_file_location("generate_jet", ROOT / "scripts" / "generate_jet.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def gen():
    return _generator()


@pytest.fixture(scope="module")
def reduced(gen, tmp_path_factory):
    from labreduce.kinds import jet

    d = tmp_path_factory.mktemp("jet")
    gen.write(d, gen.SEED)
    res = jet.reduce(d)
    _, truth = gen.simulate(gen.SEED)
    return res, res.experiments[0], truth


def test_steady_windows_where_the_generator_made_them(reduced):
    res, r, truth = reduced
    segs = r.segments
    doc = res.to_json()["segments"]
    assert len(segs) == len(truth["segments"]) == len(doc)
    for s, t, j in zip(segs.to_dict("records"), truth["segments"], doc):
        assert s["phase"] == t["phase"] and s["u_jet_m_s"] == t["u_jet_m_s"]
        assert s["steady"] == t["steady"], s["segment"]
        if not t["steady"]:
            assert j["rate_per_s"] is None and j["steady_from"] is None and len(j["last_rates_per_s"]) >= 1
            continue
        lag = (s["steady_from"] - t["steady_after"]) / pd.Timedelta(days=1)
        if s["segment"] == 0:
            # slow initial decay: the neighbour criterion accepts it early (docs/decisions.md), never before day 7
            assert (s["steady_from"] - t["start"]) / pd.Timedelta(days=1) > 7
        else:
            assert -1.0 <= lag <= 1.5, (s["segment"], lag)
    # the deliberately short conditioning phase is reported as not steady
    short = [s for s in segs.to_dict("records") if s["n_rates"] <= 2]
    assert short and all(not s["steady"] for s in short)


def test_bubbling_bed_and_jet_rates_within_their_intervals(reduced):
    _, r, truth = reduced
    assert abs(r.R_bb - truth["R_bb_per_s"]) < Z95 * r.R_bb_se
    jt = r.jet_table
    assert len(jt) == 6 and jt["steady"].all()
    for rec in jt.to_dict("records"):
        true = truth["R_jet"][(rec["u_jet_m_s"], rec["d_or_mm"])]
        assert abs(rec["R_jet_per_s"] - true) < Z95 * rec["R_jet_se"], rec


def test_exponents_c_jet_b_jet_and_u_jet0_recovered(reduced):
    _, r, truth = reduced
    f = r.fits["offset_nls"]
    assert f.ci["x"][0] < truth["x"] < f.ci["x"][1]
    assert f.ci["y"][0] < truth["y"] < f.ci["y"][1]
    u = r.unification
    assert (u.x, u.y) == (2.0, 1.7)  # fitted exponents rounded as the thesis's
    assert u.line.slope_ci[0] < truth["c_jet"] < u.line.slope_ci[1]
    assert -u.line.intercept_ci[1] < truth["b_jet_per_s"] < -u.line.intercept_ci[0]
    u0, se = u.u_jet0(0.005)
    assert abs(u0 - truth["u_jet0_5mm"]) < Z95 * se
    assert truth["u_jet0_5mm"] == pytest.approx(13.5, abs=0.05)  # the thesis's 13.5 m/s refers to 5 mm
    # the pure power law (no intercept) over-estimates the exponents when the true line has one
    assert r.fits["loglinear"].exponents["u_jet"] > truth["x"]


def test_json_has_the_documented_keys(reduced):
    res, r, _ = reduced
    doc = json.loads(json.dumps(res.to_json()))
    for k in ("intervals", "segments", "R_bb_per_s", "R_jet", "power_law", "kernel", "design_checks"):
        assert k in doc
    for k in ("t_start", "t_end", "rate_per_s", "bed_mass_kg", "e_percent", "segment"):
        assert k in doc["intervals"][0]
    for k in ("segment", "phase", "u_jet_m_s", "d_or_mm", "steady", "steady_from", "rate_per_s"):
        assert k in doc["segments"][0]
    for k in ("c_jet", "b_jet", "x", "y", "u_jet0_m_s"):
        assert k in doc["kernel"]
    assert set(doc["kernel"]["u_jet0_m_s"]) == {"3", "4", "5"}
    assert all(i["bed_mass_basis"] == "measurement" for i in doc["intervals"])
    not_steady = [s for s in doc["segments"] if not s["steady"]]
    assert not_steady and all(s["rate_per_s"] is None and s["steady_from"] is None for s in not_steady)
    # Eq 5-13: the bed mass falls by exactly the fines collected
    total = sum(i["dm_g"] for i in doc["intervals"]) * 1e-3
    assert doc["intervals"][-1]["bed_mass_kg"] == pytest.approx(3.2 - total, rel=1e-12)


def test_kernel_entries(reduced):
    res, r, truth = reduced
    ks = {k["type"]: k for k in res.kernels()}
    jet = ks["jet"]
    assert jet["parameters"]["c_jet"]["unit"] == "m^-0.7*s^-1"
    assert jet["parameters"]["c_jet"]["value"] == pytest.approx(r.unification.c_jet)
    assert jet["validity"]["u_jet"] == {"min": 30.0, "max": 55.0, "unit": "m/s"}
    m = np.array(jet["covariance"]["matrix"])
    assert np.allclose(m, m.T) and np.all(np.linalg.eigvalsh(m) >= -1e-30)
    bb = ks["bubbling_bed"]
    assert bb["parameters"]["R_bb"]["value"] == pytest.approx(r.R_bb)
    # Eq 6-54 closes: alpha c_bb (u_sup - u_mf) = R_bb
    p = {k: v["value"] for k, v in bb["parameters"].items()}
    assert p["alpha_H_Kc2"] * p["c_bb"] * (p["u_sup_ref"] - p["u_mf_ref"]) == pytest.approx(r.R_bb, rel=1e-12)
    # the kernel-file layer accepts the entries and evaluates them back to the fitted line
    from labreduce import kernels

    ks = kernels.from_entries(res.kernels())
    for row in r.jet_table.to_dict("records"):
        got = kernels.evaluate(ks[f"jet:{r.setup.material}"], u_jet=row["u_jet_m_s"], d_or=row["d_or_m"])
        assert got == pytest.approx(float(r.unification.line.predict(
            r.unification.alpha_H_Kc2 * r.unification.rho_p * row["u_jet_m_s"] ** 2 * row["d_or_m"] ** 1.7)),
            rel=1e-9)


def test_committed_example_is_the_generator_output(gen):
    book = ROOT / "raw_data" / "jet" / "EXP1_F-CLC.xlsx"
    committed = pd.read_excel(book, sheet_name="weighings")
    df, _ = gen.simulate(gen.SEED)
    assert len(committed) == len(df)
    assert np.allclose(committed["filter_mass_g"].to_numpy(float), df["filter_mass_g"].to_numpy(float))
    assert list(committed["phase"]) == list(df["phase"])


def test_cli_reduce_json_and_bed_psd_folder_ignored(gen, tmp_path, capsys):
    d = tmp_path / "jet"
    gen.write(d, gen.SEED)
    (d / "bed_psd").mkdir()
    (d / "bed_psd" / "F-CLC_before.csv").write_text("size_um,volume_percent\n10,1.0\n100,50\n")
    code, out, err = run_cli("reduce", "jet", d, "--json", "--set", "exponents=2,1.7", capsys=capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["material"] == "F-CLC" and doc["settings"]["exponents"] == "2,1.7"
    code, out, err = run_cli("reduce", "jet", d, "--json", "--basis", "initial", "--threshold", "10",
                             capsys=capsys)
    assert code == 0, err
    doc2 = json.loads(out)
    assert doc2["intervals"][-1]["bed_mass_kg"] == 3.2 and doc2["settings"]["steady_threshold_percent"] == 10


def test_campaign_run_writes_outputs(gen, tmp_path, capsys):
    camp = tmp_path / "campaign"
    gen.write(camp / "jet", gen.SEED)
    out = tmp_path / "reports"
    code, _, err = run_cli("run", camp, "--out", out, capsys=capsys)
    assert code == 0, err
    for name in ("loss_rate.png", "unification.png", "jet_power_law.png", "fluidisation_curve.png",
                 "segments.csv", "design_checks.csv", "summary.json"):
        assert (out / "jet" / name).is_file(), name
    pdf = out / "jet_report.pdf"
    assert pdf.is_file()
    from pypdf import PdfReader

    text = " ".join(p.extract_text() for p in PdfReader(pdf).pages)
    assert "NOT STEADY" in text and "Design checks" in text


def test_sensitivity_table_contains_the_main_reading(reduced):
    _, r, _ = reduced
    sv = r.sensitivity
    assert len(sv) == 12
    main = sv[(sv["threshold_percent"] == 15) & (sv["count"] == 2) & (sv["window_from"] == "run_end")].iloc[0]
    assert main["R_bb_per_s"] == pytest.approx(r.R_bb, rel=1e-12)
    assert main["c_jet"] == pytest.approx(r.unification.c_jet, rel=1e-9)
    assert main["x_fit"] == pytest.approx(r.fits["offset_nls"].x, rel=1e-9)
    # a looser threshold never finds fewer steady segments at the same count and window start
    for cnt in (1, 2):
        for wf in ("run_end", "run_start"):
            n = sv[(sv["count"] == cnt) & (sv["window_from"] == wf)].sort_values("threshold_percent")
            assert list(n["steady_segments"]) == sorted(n["steady_segments"])


def test_example_keeps_the_full_form_by_model_selection(reduced):
    """On the example (true b_jet = 1.1e-9, x = 2 ≠ y = 1.7) the data reject both simpler nested laws, so the
    numbers above are those of the thesis's full form under the default model_selection = simplest."""
    res, r, _ = reduced
    sel = r.fits["selection"]
    assert sel.policy.mode == "simplest" and sel.is_full
    assert sel.threshold.kept == "power law with threshold" and sel.threshold.p_value < 0.05
    assert sel.common_exponent.kept == "separate exponents for u_jet and d_or" and sel.common_exponent.p_value < 0.05
    assert r.fits["kept"] is r.fits["offset_nls"] and not r.unification.through_origin
    jet = next(k for k in res.kernels() if k["type"] == "jet")
    assert jet["provenance"]["model_selection"]["used"] == sel.used
    assert jet["parameters"]["b_jet"]["source"] == "fit" and "u_jet0" in jet["parameters"]
