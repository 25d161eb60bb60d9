"""`labreduce kernels ...` commands, the `labreduce run` hook, and the shipped JSON schema."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from labreduce import kernels as K
from labreduce.cli.main import main
from labreduce.campaign.hooks.kernels import write_campaign_kernels

from test_kernels_format import FakeKind, FakeResult, jet_fit_entry, single_particle_fit_entry


@pytest.fixture()
def thesis_file(tmp_path):
    p = tmp_path / "thesis.json"
    assert main(["kernels", "export", "--thesis", "-o", str(p)]) == 0
    return p


def test_export_thesis_check_show(thesis_file, capsys):
    capsys.readouterr()
    assert main(["kernels", "check", str(thesis_file)]) == 0
    assert "OK (6 kernel(s), 0 error(s)" in capsys.readouterr().out
    assert main(["kernels", "show", str(thesis_file)]) == 0
    out = capsys.readouterr().out
    assert "c_jet" in out and "m^-0.7/s" in out and "Table 6-4" in out
    assert main(["kernels", "show", "--json", str(thesis_file)]) == 0
    doc = json.loads(capsys.readouterr().out)
    jet = next(k for k in doc["kernels"] if k["name"] == "jet")
    assert jet["params_si"]["d_or_ref"] == pytest.approx(0.005)
    assert K.load(thesis_file).names == K.thesis_kernels().names


def test_export_validation_case_and_eclc(tmp_path):
    p = tmp_path / "v.json"
    assert main(["kernels", "export", "--thesis", "--case", "validation", "--with-eclc", "-o", str(p)]) == 0
    ks = K.load(p)
    assert ks["bubbling_bed"].params_si["c_bb"] == 4.85e-4
    assert ks["single_particle:E-CLC"].params_si["alpha_H_Kc2"] == 1.05e-4
    # the PBM's material is F-CLC: picking per material never mixes the two
    assert ks.pick("single_particle", material="F-CLC").params_si["alpha_H_Kc2"] == 2.69e-5


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["kernels"][1]["parameters"].pop("c_jet"), "kernels[1].parameters.c_jet"),
    (lambda d: d["kernels"][3]["parameters"]["c_cyc"].update(unit="kg*s/flurb^2"), "kernels[3].parameters.c_cyc.unit"),
    (lambda d: d["kernels"][1]["parameters"]["y"].update(unit="m/s"), "kernels[1].parameters.y.unit"),
    (lambda d: d["kernels"][4]["parameters"]["d_max"].update(unit="kg"), "kernels[4].parameters.d_max.unit"),
    (lambda d: d.update(schema_version=99), "schema_version"),
])
def test_bad_files_exit_2_naming_the_field(thesis_file, tmp_path, capsys, edit, field):
    doc = json.loads(thesis_file.read_text())
    edit(doc)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["kernels", "check", str(bad)]) == 2
    cap = capsys.readouterr()
    assert f"field '{field}'" in cap.err and "FAILED" in cap.out
    assert main(["kernels", "show", str(bad)]) == 2
    assert f"field '{field}'" in capsys.readouterr().err
    assert main(["kernels", "check", "--json", str(bad)]) == 2
    probs = json.loads(capsys.readouterr().out)["problems"]
    assert probs[0]["field"] == field and probs[0]["level"] == "error"


def test_check_strict_fails_on_warnings(thesis_file, tmp_path, capsys):
    doc = json.loads(thesis_file.read_text())
    doc["kernels"][0]["validity"]["humidity"] = {"min": 0, "max": 60, "unit": "percent"}
    p = tmp_path / "w.json"
    p.write_text(json.dumps(doc))
    assert main(["kernels", "check", str(p)]) == 0
    assert main(["kernels", "check", "--strict", str(p)]) == 2
    assert "validity.humidity" in capsys.readouterr().err


def test_eval_inside_warning_and_strict(thesis_file, capsys):
    capsys.readouterr()
    assert main(["kernels", "eval", "--json", str(thesis_file), "jet", "u_jet=55", "d_or=5 mm"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["R_jet"] == pytest.approx(K.evaluate(K.thesis_kernels()["jet"], u_jet=55.0, d_or=0.005), rel=1e-12)
    assert doc["transition_velocity_m_s"] == pytest.approx(13.52, abs=0.01)
    assert main(["kernels", "eval", str(thesis_file), "jet", "u_jet=115", "d_or=0.005"]) == 0
    assert "outside its validity range" in capsys.readouterr().err
    assert main(["kernels", "eval", "--strict", str(thesis_file), "jet", "u_jet=115", "d_or=0.005"]) == 2
    assert "field 'jet.validity.u_jet'" in capsys.readouterr().err
    assert main(["kernels", "eval", str(thesis_file), "jet", "u_jet=55 kg", "d_or=0.005"]) == 2


def test_export_usage_errors(tmp_path, capsys):
    assert main(["kernels", "export", "-o", str(tmp_path / "k.json")]) == 2
    assert main(["kernels", "export", str(tmp_path), "--thesis", "-o", str(tmp_path / "k.json")]) == 2
    assert main(["kernels", "export", str(tmp_path / "nope"), "-o", str(tmp_path / "k.json")]) == 2
    assert not (tmp_path / "k.json").exists()


def test_export_campaign_collects_reduction_kernels(tmp_path, monkeypatch, capsys):
    from labreduce import kinds

    sp, *_ = single_particle_fit_entry()
    jet, *_ = jet_fit_entry()
    raw = tmp_path / "campaign" / "impact" / "runs.csv"
    raw.parent.mkdir(parents=True)
    raw.write_text("run_id\n1\n")

    class Kind(FakeKind):
        def reduce(self, folder, **settings):
            return FakeResult(self.name, [sp] if self.name == "impact" else [jet, jet], files=[raw])

    monkeypatch.setattr(kinds, "find_in_campaign",
                        lambda c: [(Kind("impact"), raw.parent), (Kind("jet"), raw.parent)])
    out = tmp_path / "k.json"
    assert main(["kernels", "export", str(tmp_path / "campaign"), "-o", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["names"] == ["single_particle:F-CLC", "jet:F-CLC", "jet:F-CLC#2"]
    ks = K.load(out)
    assert ks.provenance["raw_files"][0]["path"] == str(raw)
    assert len(ks.provenance["raw_files"][0]["sha256"]) == 64


def test_run_hook_writes_kernels_json_and_skips_bad_entries(tmp_path, capsys):
    sp, *_ = single_particle_fit_entry()
    bad = json.loads(json.dumps(sp))
    bad["parameters"]["b_sp"]["unit"] = "m/s"
    results = [(FakeKind("impact"), FakeResult("impact", [sp, bad]))]
    extra = write_campaign_kernels(tmp_path / "campaign", tmp_path / "reports", results)
    path = tmp_path / "reports" / "kernels.json"
    # named relative to the output folder, so the run summary is the same wherever it is written
    assert extra["kernels"]["path"] == "kernels.json" and path.is_file() and extra["kernels"]["n"] == 1
    assert extra["kernels"]["skipped"] == 1
    ks = K.load(path)
    assert ks.names == ["single_particle:F-CLC"]
    skipped = ks.provenance["skipped"][0]
    assert skipped["experiment"] == "impact" and "b_sp.unit" in skipped["error"]
    assert "not exported" in capsys.readouterr().err
    # a campaign without kernel-producing experiments still gets a (valid, empty) kernel file
    write_campaign_kernels(tmp_path / "c", tmp_path / "r2", [])
    assert len(K.load(tmp_path / "r2" / "kernels.json")) == 0


def test_hook_is_registered():
    from labreduce.campaign.hooks import all_hooks

    assert write_campaign_kernels in all_hooks()


def test_shipped_schema_agrees_with_the_checks(thesis_file):
    jsonschema = pytest.importorskip("jsonschema")
    assert K.SCHEMA_FILE.is_file()
    schema = json.loads(K.SCHEMA_FILE.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    doc = json.loads(thesis_file.read_text())
    jsonschema.validate(doc, schema)
    from labreduce.kernels.check import schema_problems

    for edit in (lambda d: d["kernels"][1]["parameters"].pop("c_jet"),
                 lambda d: d.update(schema_version=2),
                 lambda d: d["kernels"][0].update(source="guess"),
                 lambda d: d["kernels"][5]["parameters"].pop("beta")):
        d = json.loads(thesis_file.read_text())
        edit(d)
        assert schema_problems(d), "schema should refuse it too"
        assert [p for p in K.check(d) if p.level == "error"]


def test_package_data_ships_the_schema():
    import tomllib

    root = Path(__file__).resolve().parents[1]
    cfg = tomllib.loads((root / "pyproject.toml").read_text())
    globs = cfg["tool"]["setuptools"]["package-data"]["labreduce"]
    assert any(K.SCHEMA_FILE.relative_to(root / "labreduce").match(g) for g in globs)


def test_source_date_epoch_gives_identical_files(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert main(["kernels", "export", "--thesis", "-o", str(a)]) == 0
    assert main(["kernels", "export", "--thesis", "-o", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert K.load(a).created == "2023-11-14T22:13:20Z"


def test_nan_covariance_is_dropped_not_the_kernel(tmp_path):
    import numpy as np

    sp, *_ = single_particle_fit_entry()
    sp["covariance"]["matrix"] = [[np.nan, np.nan], [np.nan, np.nan]]
    sp["parameters"]["b_sp"]["stderr"] = float("nan")
    write_campaign_kernels(tmp_path / "c", tmp_path / "r", [(FakeKind("impact"), FakeResult("impact", [sp]))])
    k = K.load(tmp_path / "r" / "kernels.json").find("single_particle")
    assert k.covariance is None and k.parameters["b_sp"].stderr is None
    assert "covariance not finite" in k.notes


def test_eval_of_a_kernel_without_intercept_says_no_transition_velocity(thesis_file, tmp_path, capsys):
    """A zero intercept (what the model selection exports) means no transition velocity, not 0 m/s."""
    doc = json.loads(thesis_file.read_text())
    jet = next(k for k in doc["kernels"] if k["type"] == "jet")
    jet["parameters"]["b_jet"] = {"value": 0.0, "unit": "1/s", "source": "model selection (test)"}
    jet["parameters"].pop("u_jet0", None)
    jet["covariance"] = None
    p = tmp_path / "origin.json"
    p.write_text(json.dumps(doc))
    capsys.readouterr()
    assert main(["kernels", "eval", "--json", str(p), "jet", "u_jet=55", "d_or=5 mm"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["transition_velocity_m_s"] is None and out["transition_velocity"].startswith("none")
    assert main(["kernels", "eval", str(p), "jet", "u_jet=55", "d_or=5 mm"]) == 0
    text = capsys.readouterr().out
    assert "no transition velocity" in text and "0 m/s" not in text
