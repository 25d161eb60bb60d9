"""The EXP 1 validation study (labreduce.studies.validate): the interval loss rates, the reconstructed initial bed,
the synthetic label on every output, and one coarse end-to-end run over the example campaign's history."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labreduce import kernels as kmod
from labreduce.pbm import cases
from labreduce.studies import sampling
from labreduce.studies.validate import (SYNTHETIC_NOTE, ValidationStudy, interval_rates, is_synthetic,
                                        validate_exp1)

ROOT = Path(__file__).resolve().parents[1]
WORKBOOK = ROOT / "raw_data" / "jet" / "EXP1_F-CLC.xlsx"
BED = ROOT / "raw_data" / "jet" / "bed_psd"


def _csv_psd(path):
    """Edges (first from 0) and fractions of a size_um,volume_percent file, read here without labreduce."""
    d = pd.read_csv(path, comment="#")
    e = np.concatenate([[0.0], d["size_um"].to_numpy(float)])
    x = d["volume_percent"].to_numpy(float)
    return e, x / x.sum()


def test_interval_rates_of_a_constant_loss_rate():
    # lost(t) = m0 (1 - exp(-k t)) gives dm/(m(t_end) dt) = (exp(k dt) - 1)/dt exactly on the Eq 5-12 basis
    m0, k = 3.2, 3e-9
    t = np.linspace(0, 60 * 86400, 5000)
    lost = m0 * (1 - np.exp(-k * t))
    ts, te = np.array([0.0, 86400.0, 40 * 86400.0]), np.array([86400.0, 2 * 86400.0, 41 * 86400.0])
    r = interval_rates(t, lost, ts, te, m0)
    assert r == pytest.approx((np.exp(k * 86400.0) - 1) / 86400.0, rel=1e-6)


def test_the_validation_case_starts_from_the_table_6_2_bed():
    raw = cases.validation_case()
    e, x = _csv_psd(raw["initial_psd"]["path"])
    mid = 0.5 * (e[1:] + e[:-1])
    assert 1.0 / np.sum(x / mid) == pytest.approx(126.1, abs=0.05)  # Table 6-2 d_Saut at class midpoints
    assert len(e) - 1 == 82 and e[-1] == pytest.approx(735.0)  # Table 6-2: N = 82 to 735 um
    # the coarse mode carries the F-CLC sieve median (Table 2-3: d50 271 um): Q3 of the coarse part is 50 % there
    coarse = mid > 100
    q = np.cumsum(x[coarse]) / x[coarse].sum()
    assert np.interp(0.5, q, e[1:][coarse]) == pytest.approx(271.0, rel=0.05)
    days = sum(h[0] for h in cases.EXP1_HISTORY)
    assert days == pytest.approx(67.0, abs=0.05)  # "the 67 days of experiment"
    jets = {(u, d) for _, u, d, _ in cases.EXP1_HISTORY if u > 0}
    assert jets == {(30.0, 0.005), (42.5, 0.005), (48.75, 0.005), (55.0, 0.005), (55.0, 0.004), (55.0, 0.003)}


def test_synthetic_mark_is_read_from_the_header(tmp_path):
    assert is_synthetic(BED / "final.csv") and not is_synthetic(BED / "initial.csv")
    f = tmp_path / "m.csv"
    f.write_text("# measured, Mastersizer 3000\nsize_um,volume_percent\n10,50\n20,50\n")
    assert not is_synthetic(f)


def _toy_study(synthetic: bool) -> ValidationStudy:
    e = np.array([0.0, 50.0, 100.0, 200.0])
    w = pd.DataFrame({"t_start_s": [0.0, 86400.0, 2 * 86400.0], "t_end_s": [86400.0, 2 * 86400.0, 3 * 86400.0],
                      "dt_s": [86400.0] * 3, "dm_kg": [1e-3, 1e-3, 2e-3], "cum_loss_kg": [1e-3, 2e-3, 4e-3],
                      "bed_mass_kg": [3.199, 3.198, 3.196], "measured": [True, True, True],
                      "phase": ["porous", "porous", "jet"], "u_jet_m_s": [0.0, 0.0, 55.0],
                      "d_or_m": [np.nan, np.nan, 0.005], "segment": [0, 0, 1]})
    w["rate_per_s"] = w["dm_kg"] / (w["bed_mass_kg"] * w["dt_s"])
    w["rate_pred_per_s"] = w["rate_per_s"] * np.array([2.0, 2.0, 0.5])
    central = {"d_av_um": 120.0, "d_saut_um": 90.0, "x_final": [0.1, 0.4, 0.5], "rates": list(w["rate_pred_per_s"]),
               "mass_lost_kg": 5e-3, "run": {"t_days": 3.0}}
    return ValidationStudy(w, e, np.array([0.1, 0.3, 0.6]), central, [], {"fixed": [], "varied": []}, 0, {},
                           np.array([0.1, 0.4, 0.5]), synthetic)


def test_segment_rates_and_the_synthetic_label_everywhere(tmp_path):
    v = _toy_study(True)
    seg = v.segment_table()
    assert list(seg["ratio_predicted_measured"]) == pytest.approx([2.0, 0.5])
    ls = v.loss_rate_stats()
    assert ls["rms_log_ratio"] == pytest.approx(np.log(2.0))
    doc = v.to_json()
    assert "validation" not in doc and doc["final_psd"] == "synthetic"
    assert doc["synthetic_check"]["note"] == SYNTHETIC_NOTE
    # Eq 6-77 on midpoints 25, 75, 150 um: d_av exp = 0.1*25 + 0.4*75 + 0.5*150 = 107.5 um
    assert doc["synthetic_check"]["d_av_exp_um"] == pytest.approx(107.5)
    assert doc["synthetic_check"]["e_d_av_percent"] == pytest.approx(abs(107.5 - 120.0) / 107.5 * 100)
    assert "SYNTHETIC" in v.report() and "NOT a validation" in v.report()
    sec = v.report_sections()[0]
    assert "not a validation" in sec.blocks[0].text
    fig = v.figure()
    labels = [t.get_text() for a in fig.axes for t in (a.get_legend().get_texts() if a.get_legend() else [])]
    assert any("SYNTHETIC" in s for s in labels) and "SYNTHETIC" in fig._suptitle.get_text()
    v.write(tmp_path)
    assert "final_synthetic" in pd.read_csv(tmp_path / "validation_psd.csv").columns
    assert json.loads((tmp_path / "validation.json").read_text())["final_psd"] == "synthetic"
    m = _toy_study(False).to_json()
    assert m["final_psd"] == "measured" and "validation" in m and "synthetic_check" not in m


@pytest.mark.skipif(not WORKBOOK.exists(), reason="example jet campaign not present")
def test_end_to_end_over_the_example_history_with_bands():
    """Coarse (fast scheme, 6 h steps) but complete: 67 days, every weighing interval compared, the final sizes
    with bands from a jet covariance (30 % on c_jet), the synthetic final PSD labelled."""
    doc = kmod.thesis_kernels("validation").to_dict()
    for k in doc["kernels"]:
        if k["type"] == "jet":
            s = 0.3 * k["parameters"]["c_jet"]["value"]
            k["covariance"] = {"names": ["c_jet"], "matrix": [[s * s]]}
    dist = sampling.distribution(kmod.from_dict(doc), "F-CLC", kernel_set="table6-2")
    v = validate_exp1(WORKBOOK, dist, final_psd=BED / "final.csv", samples=4, seed=3, dt=21600.0, workers=0)
    out = v.to_json()
    assert out["final_psd"] == "synthetic" and "validation" not in out and out["history_segments"] == 13
    assert out["run"]["t_days"] == pytest.approx(67.01, abs=0.25)
    assert out["initial_bed"]["d_saut_um"] == pytest.approx(126.1, abs=0.05)
    w = v.weighings
    assert len(w) > 100 and np.all(np.isfinite(w["rate_pred_per_s"]))
    # the jet raises the loss rate over the porous base, in the model as in the weighings
    seg = v.segment_table()
    jet = seg[seg["phase"] == "jet"]
    porous = seg[(seg["phase"] != "jet") & (seg["t_start_days"] > 15)]
    assert jet["rate_predicted_per_s"].min() > porous["rate_predicted_per_s"].max()
    assert jet["rate_measured_per_s"].min() > porous["rate_measured_per_s"].max()
    # bands from the covariance: the jet's spread reaches the final bed; more jet attrition, smaller d_av
    b = v.size_bands()["d_av_um"]
    assert len(v.samples) == 4 and b["p05"] < b["p95"]
    cj = [dist.draw(i, 3).c_jet for i in range(4)]
    dav = [r["d_av_um"] for r in sorted(v.samples, key=lambda r: r["index"])]
    assert np.argmax(cj) == np.argmin(dav) and np.argmin(cj) == np.argmax(dav)
    assert "e_d_av_percent_band" in out["synthetic_check"]
