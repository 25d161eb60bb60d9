"""Materials registry from the characterisation reductions, and `labreduce run` picking up characterisation/."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from labreduce.cli.main import main
from labreduce.core.io import sha256
from labreduce.kinds.materials import MaterialRecord, load_materials, materials_table

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("gen_char", ROOT / "scripts" / "generate_characterisation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    root = tmp_path_factory.mktemp("campaign")
    mod.main(root / "characterisation")
    return root


def test_load_materials_values_and_provenance(campaign):
    mats = load_materials(campaign)
    assert sorted(mats) == ["E-CLC", "F-CLC"]
    f = mats["F-CLC"]
    assert isinstance(f, MaterialRecord)
    assert f.value("density") == pytest.approx(3300, abs=0.1)  # Table 2-4
    assert f.properties["density"]["unit"] == "kg/m^3" and f.properties["density"]["source"] == "porosimetry"
    h = f.properties["hardness"]
    assert h["unit"] == "Pa" and h["n"] == 12 and abs(h["value"] - 5.2e9) <= 2 * h["sd"] / h["n"] ** 0.5
    # provenance: only the 25 mN indents used, each with its SHA-256
    assert len(h["files"]) == 12 and all("25mN" in p for p in h["files"])
    p = next(iter(h["files"]))
    assert h["files"][p] == sha256(p)
    assert mats["E-CLC"].value("youngs_modulus") == pytest.approx(41.4e9, rel=0.1)
    row = materials_table(mats).set_index("material").loc["E-CLC"]
    assert row["density_kg_m3"] == pytest.approx(3000, abs=0.1)
    # the characterisation folder itself is accepted too
    assert load_materials(campaign / "characterisation")["E-CLC"].value("density") == mats["E-CLC"].value("density")


def _digest(d: Path, kinds=("indentation", "porosimetry", "edx")) -> dict:
    files = [p for p in sorted(d.rglob("*")) if p.is_file() and (p.parent.name in kinds or p.name.startswith(
        tuple(kinds) + ("materials",)))]
    return {str(p.relative_to(d)): sha256(p) for p in files}


def test_run_picks_up_characterisation_folders(campaign, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1577836800")
    out = tmp_path / "reports"
    before = {str(p): sha256(p) for p in sorted(campaign.rglob("*")) if p.is_file()}
    assert main(["run", str(campaign), "--out", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    # raw data untouched, and a second run elsewhere gives byte-identical characterisation outputs
    # (without PDFs: their byte-identity across runs is the golden test of reports/examples/, same kinds)
    assert main(["run", str(campaign), "--out", str(tmp_path / "again"), "--no-report"]) == 0
    capsys.readouterr()
    assert before == {str(p): sha256(p) for p in sorted(campaign.rglob("*")) if p.is_file()}
    d1 = {k: v for k, v in _digest(out).items() if not k.endswith(".pdf")}
    assert len(d1) >= 15 and d1 == _digest(tmp_path / "again")  # tables, figures, JSON of three kinds
    kinds = {e["kind"] for e in doc["experiments"]}
    assert {"indentation", "porosimetry", "edx"} <= kinds
    for k in ("indentation", "porosimetry", "edx"):
        assert (out / f"{k}_report.pdf").stat().st_size > 1000
        assert json.loads((out / "characterisation" / k / "summary.json").read_text())["kind"] == k
    assert (out / "characterisation" / "indentation" / "indentation_summary.csv").exists()
    mats = json.loads((out / "materials.json").read_text())
    assert mats["F-CLC"]["properties"]["density"]["value"] == pytest.approx(3300, abs=0.1)
    assert doc["materials"]["names"] == ["E-CLC", "F-CLC"]


def test_registry_asks_each_result_for_its_properties():
    """The registry imports no kind: any result with ``material_properties()`` contributes (duck-typed), later
    results add to a material's record, results without the method contribute nothing."""
    from labreduce.kinds.materials import material_kinds, materials_from_results, property_record

    class Measured:
        def material_properties(self):
            stat = {"mean": 2.5, "sd": 0.1, "cv": 0.04, "n": 3}
            return {"Z": {"density": property_record(stat, 1000.0, "kg/m^3", "fake", "test", {})}}

    class Other:
        def material_properties(self):
            return {"Z": {"hardness": property_record({"mean": 3.0, "sd": 0.0, "cv": 0.0, "n": 1}, 1e9, "Pa",
                                                      "fake", "test", {})}}

    mats = materials_from_results([("kind", Measured()), Other(), object()])
    assert list(mats) == ["Z"]
    assert mats["Z"].value("density") == 2500.0 and mats["Z"].properties["density"]["sd"] == 100.0
    assert mats["Z"].value("hardness") == 3e9
    assert [k.name for k in material_kinds()] == ["porosimetry", "indentation", "edx"]


def test_campaign_hooks_run_in_their_order():
    """Materials first, the kernel export next, the summary PDF last (it lists the exported kernels): the keys of
    the campaign's summary.json follow this order, so it is part of the byte-identical output."""
    from labreduce.campaign.hooks import all_hooks

    names = [h.__name__ for h in all_hooks()]
    assert names[0] == "write_materials" and names[1] == "write_campaign_kernels"
    assert names[-1] == "write_campaign_summary"
