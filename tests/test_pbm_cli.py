"""PBM command line, flowsheet configuration errors, TOML flowsheets, outputs, kernel adapter, validation."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labreduce import pbm
from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.pbm import cases
from labreduce.pbm.kernels import AttritionKernels, from_kernel_set
from labreduce.kinds.jet.validation import d_saut_um, max_abs_dq3, relative_error_percent

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "labreduce" / "pbm" / "data"
JSON_KEYS = {"case", "scheme", "dt_s", "steps", "wall_s", "t_days", "n_classes", "dt_max_s", "d_min_jet_um",
             "d_min_cyc_um", "mass_initial_kg", "mass_makeup_kg", "mass_lost_kg", "mass_final_kg",
             "mass_balance_rel_error", "attrition_kg", "makeups", "bed_d32_um", "bed_d43_um", "loss_d32_um",
             "numerics", "grid", "discretisation_error"}  # the last three: issue 20


@pytest.fixture(autouse=True)
def _quiet(monkeypatch):
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")


def test_run_case_json_has_exactly_the_issue_keys(capsys):
    rc = main(["pbm", "run", "--case", "cfb-3", "--scheme", "fast", "--dt", "60", "--days", "0.2",
               "--classes", "98", "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == JSON_KEYS
    assert set(doc["attrition_kg"]) == {"jet", "bubbling_bed", "cyclone"}
    assert doc["mass_balance_rel_error"] < 1e-9
    assert doc["n_classes"] == 98 and doc["steps"] == 288


def test_run_writes_time_series_psds_and_figures(tmp_path, capsys):
    out = tmp_path / "o"
    rc = main(["pbm", "run", "--case", "fb-2", "--scheme", "fast", "--dt", "120", "--days", "0.5", "--classes",
               "98", "--out", str(out)])
    assert rc == 0
    import pandas as pd

    ts = pd.read_csv(out / "time_series.csv")
    for col in ("t_days", "m_bed_kg", "loss_rate_kg_s", "attrition_jet_kg_s", "bed_d32_um", "bed_d43_um",
                "elutriate_d32_um", "loss_d32_um", "makeup_kg", "circulation_rate_kg_s", "cyclone_efficiency"):
        assert col in ts.columns
    # the loss rate integrates to the mass lost
    summ = json.loads((out / "summary.json").read_text())
    dt_save = ts["t_s"].diff().iloc[1]
    assert (ts["loss_rate_kg_s"] * dt_save).sum() == pytest.approx(summ["mass_lost_kg"], rel=1e-9)
    psd = pd.read_csv(out / "bed_psd.csv")
    assert any(c.startswith("t_0.25") for c in psd.columns)
    assert np.allclose(psd.iloc[:, 2:].sum().to_numpy(), 1.0, rtol=1e-9)
    assert (out / "time_series.png").stat().st_size > 1000 and (out / "bed_psd.png").exists()


def test_cases_list_all_tables():
    names = cases.case_names()
    assert names[:10] == [f"fb-{i}" for i in range(1, 11)]
    assert [n for n in names if n.startswith("cfb")] == [f"cfb-{i}" for i in range(1, 13)]
    assert "validation" in names
    for n in names:
        pbm.parse(pbm.get_case(n))  # every case validates
    assert main(["pbm", "cases"]) == 0


@pytest.mark.parametrize("edit,field", [
    (lambda r: r["units"].append({"type": "filter"}), "units[3].type"),
    (lambda r: r["units"][1].update(d_cyc=-0.04), "units[1].d_cyc"),
    (lambda r: r["units"][0].update(d_bed=0), "units[0].d_bed"),
    (lambda r: r.update(schedule=[{"t_start_days": 0, "t_end_days": 4}, {"t_start_days": 5, "t_end_days": 10}]),
     "schedule[1].t_start_days"),
    (lambda r: r.update(schedule=[{"t_start_days": 0, "t_end_days": 4}]), "schedule[0].t_end_days"),
    (lambda r: r["simulation"].update(scheme="rk4"), "simulation.scheme"),
    (lambda r: r["units"].pop(2), "units[1].name"),
    (lambda r: r.update(kernels={"c_jett": 1.0}), "kernels.c_jett"),
    (lambda r: r["units"][0].update(colour="red"), "units[0].colour"),
])
def test_bad_configs_name_the_field(edit, field):
    raw = pbm.get_case("cfb-3")
    edit(raw)
    with pytest.raises(InputError) as e:
        pbm.parse(raw)
    assert e.value.field == field


def test_bad_toml_exits_2_naming_field(tmp_path, capsys):
    src = (DATA / "cfb_two_cyclones.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(src.replace('type = "cyclone"\nname = "secondary"', 'type = "scrubber"\nname = "secondary"'))
    assert main(["pbm", "run", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "units[2].type" in err and "scrubber" in err and str(bad) in err


def test_dt_above_dt_max_exits_2(capsys):
    assert main(["pbm", "run", "--case", "cfb-3", "--dt", "5", "--days", "0.01", "--classes", "98"]) == 2
    err = capsys.readouterr().err
    assert "simulation.dt_s" in err and "dt_max" in err


def test_strict_kernel_validity_exits_3(capsys):
    # Table 6-6 cfb-7: u_jet 115 m/s is outside the jet correlation's 30-55 m/s: flagged, exit 3 with --strict
    assert main(["pbm", "run", "--case", "cfb-7", "--days", "0.01", "--classes", "98", "--strict",
                 "--no-error-estimate"]) == 3
    assert "validity" in capsys.readouterr().out


def test_toml_two_cyclones_in_series_conserves_mass():
    cfg = pbm.load_config(DATA / "cfb_two_cyclones.toml")
    assert [c["name"] for c in cfg.cyclones] == ["primary", "secondary"]
    res = pbm.run_config(cfg, scheme="fast", dt=60.0, t_days=2.0, n_classes=98)
    assert res.mass_balance_rel_error < 1e-9
    assert set(res.holdups) == {"bed", "freeboard", "primary", "leg-primary", "secondary", "leg-secondary"}
    assert len(res.segments) == 2 and res.segments[1].seg.u_jet == 75.0


def test_kernel_adapter_reproduces_thesis_defaults():
    kmod = pytest.importorskip("labreduce.kernels")
    k, validity = from_kernel_set(kmod.thesis_kernels())
    ref = AttritionKernels()
    for name, v in ref.to_dict().items():
        assert getattr(k, name) == pytest.approx(v, rel=1e-12), name
    assert "jet" in validity


def test_kernel_file_round_trip_changes_the_run(tmp_path, capsys):
    kmod = pytest.importorskip("labreduce.kernels")
    ks = kmod.thesis_kernels()
    path = tmp_path / "k.json"
    kmod.dump(ks, path)
    doc = json.loads(path.read_text())
    for k in doc["kernels"]:
        if k["type"] == "jet":
            k["parameters"]["c_jet"]["value"] *= 2
    path.write_text(json.dumps(doc))
    args = ["pbm", "run", "--case", "fb-2", "--scheme", "fast", "--dt", "60", "--days", "0.2", "--classes", "98",
            "--json"]
    main(args)
    base = json.loads(capsys.readouterr().out)
    main(args + ["--kernels", str(path)])
    dbl = json.loads(capsys.readouterr().out)
    assert dbl["attrition_kg"]["jet"] == pytest.approx(2 * base["attrition_kg"]["jet"], rel=2e-3)


def test_validation_metrics():
    e = np.array([0, 10, 20, 40.0])
    assert relative_error_percent(100.0, 90.0) == pytest.approx(10.0)
    assert d_saut_um(e, [0, 0, 1]) == pytest.approx(30.0)
    assert max_abs_dq3([1, 0, 0], [0, 0, 1]) == pytest.approx(100.0)
    assert max_abs_dq3([1, 2, 3], [2, 4, 6]) == 0.0


def test_validate_command_on_example_campaign(tmp_path, capsys):
    bp = ROOT / "raw_data" / "jet" / "bed_psd"
    wb = ROOT / "raw_data" / "jet" / "EXP1_F-CLC.xlsx"
    if not (bp / "final.csv").exists() or not wb.exists():
        pytest.skip("example jet campaign not present")
    rc = main(["pbm", "validate", "--initial-psd", str(bp / "initial.csv"), "--final-psd", str(bp / "final.csv"),
               "--history", str(wb), "--dt", "600", "--out", str(tmp_path), "--json"])
    assert rc == 0
    doc = json.loads(capsys.readouterr().out)
    # the bundled final PSD is the model's own output plus noise: a pipeline check, never called a validation
    assert "validation" not in doc and doc["final_psd"] == "synthetic"
    v = doc["synthetic_check"]
    assert set(v) >= {"e_d_av_percent", "e_d_saut_percent", "max_abs_dQ3_percent"}
    assert doc["history_segments"] == 13 and doc["run"]["t_days"] == pytest.approx(67.01, abs=0.01)
    assert doc["run"]["mass_balance_rel_error"] < 1e-9
    # the errors it reports, recomputed here from the PSDs it wrote (own code: class midpoints, mass mean Eq 6-52,
    # Sauter 1/sum(x/d), Eq 6-77 e = |d_exp - d_sim| / d_exp x 100, max |dQ3| at the edges)
    t = pd.read_csv(tmp_path / "validation_psd.csv")
    mid = 0.5 * (t["size_lo_um"] + t["size_hi_um"])

    def mean_sizes(col):
        x = t[col] / t[col].sum()
        return float((x * mid).sum()), float(1.0 / (x / mid).sum())

    (av_exp, s_exp), (av_sim, s_sim) = mean_sizes("final_synthetic"), mean_sizes("final_pbm")
    assert v["d_av_exp_um"] == pytest.approx(av_exp, rel=1e-6) and v["d_saut_exp_um"] == pytest.approx(s_exp, rel=1e-6)
    assert doc["final_bed"]["d_av_um"]["central"] == pytest.approx(av_sim, rel=1e-6)
    assert v["e_d_av_percent"] == pytest.approx(abs(av_exp - av_sim) / av_exp * 100, rel=1e-4, abs=1e-6)
    assert v["e_d_saut_percent"] == pytest.approx(abs(s_exp - s_sim) / s_exp * 100, rel=1e-4, abs=1e-6)
    q = (t["final_synthetic"].cumsum() / t["final_synthetic"].sum() - t["final_pbm"].cumsum() / t["final_pbm"].sum())
    assert v["max_abs_dQ3_percent"] == pytest.approx(float(q.abs().max()) * 100, rel=1e-4)
    # the initial PSD is not the final one: the metric sees the change
    rc = main(["pbm", "validate", "--initial-psd", str(bp / "initial.csv"), "--final-psd", str(bp / "initial.csv"),
               "--history", str(wb), "--dt", "600", "--json"])
    v0 = json.loads(capsys.readouterr().out)["validation"]
    assert v0["max_abs_dQ3_percent"] > 1.0
    assert (tmp_path / "validation_psd.png").exists()


def test_campaign_hook_writes_validation(tmp_path):
    from labreduce.campaign.hooks.pbm_validation import campaign_hook

    if not (ROOT / "raw_data" / "jet" / "bed_psd" / "final.csv").exists():
        pytest.skip("example jet campaign not present")
    doc = campaign_hook(ROOT / "raw_data", tmp_path)
    assert doc and doc["pbm_validation"]["kernels"] == "thesis Table 6-2"
    assert (tmp_path / "pbm_validation" / "validation.json").exists()
    assert campaign_hook(tmp_path / "no_campaign", tmp_path) is None


def test_default_toml_is_the_cfb_3_case():
    cfg = pbm.load_config(DATA / "cfb_default.toml")
    case = pbm.parse(pbm.get_case("cfb-3"))
    assert cfg.cyclones[0] | {"index": 0} == case.cyclones[0] | {"index": 0}
    a = pbm.run_config(cfg, scheme="fast", dt=60.0, t_days=0.5, n_classes=98)
    b = pbm.run_config(case, scheme="fast", dt=60.0, t_days=0.5, n_classes=98)
    assert a.mass_lost == b.mass_lost and np.array_equal(a.bed_m, b.bed_m)


def test_run_report_pdf(tmp_path, capsys):
    pypdf = pytest.importorskip("pypdf")
    rc = main(["pbm", "run", "--case", "cfb-3", "--scheme", "fast", "--dt", "120", "--days", "0.2", "--classes",
               "98", "--out", str(tmp_path), "--report"])
    assert rc == 0
    reader = pypdf.PdfReader(str(tmp_path / "pbm_report.pdf"))
    text = "".join(p.extract_text() for p in reader.pages)
    assert len(reader.pages) >= 4
    assert "Mass balance" in text and "6-26" in text
