"""EDX: stoichiometric Mn/O from atomic masses (Table 2-1b), mixture inversion, mean-of-ratios vs ratio-of-means."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd
import pytest

from labreduce.cli.main import main
from labreduce.kinds.edx import reduce_edx
from labreduce.kinds.edx import reduction as edx

ROOT = Path(__file__).resolve().parents[1]

TABLE_2_1B = {"MnO": 3.43, "MnO2": 1.71, "Mn2O3": 2.29, "Mn3O4": 2.56, "MnO3": 1.14, "Mn2O7": 0.98}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("gen_char", ROOT / "scripts" / "generate_characterisation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path_factory.mktemp("campaign") / "characterisation"
    mod.main(out)
    return out


@pytest.mark.parametrize("oxide", sorted(TABLE_2_1B))
def test_stoichiometric_ratios_match_table_2_1b(oxide):
    r = edx.stoichiometric_mn_o(oxide)
    if oxide == "Mn3O4":  # printed 2.56; 3 x 54.938 / (4 x 15.999) = 2.575 (spec ambiguity 10)
        assert r == pytest.approx(2.575, abs=5e-4)
    else:
        # Table 2-1b truncates or rounds to 2 decimals (MnO2: 1.717 printed 1.71)
        assert abs(r - TABLE_2_1B[oxide]) < 0.01


def test_binary_mixture_inverts_a_constructed_mixture():
    a, b = edx.mass_fractions("MnO2"), edx.mass_fractions("MnO")
    w = 0.83
    ratio = (w * a["Mn"] + (1 - w) * b["Mn"]) / (w * a["O"] + (1 - w) * b["O"])
    assert edx.binary_mixture_fraction(ratio, "MnO2", "MnO") == pytest.approx(w, rel=1e-12)
    # the thesis's Mn/O = 2.01 is ~75 wt% MnO2 by this balance, not the 83 % it states (spec, Section 2.2)
    assert edx.binary_mixture_fraction(2.01, "MnO2", "MnO") == pytest.approx(0.749, abs=0.002)


def test_generated_spectra_reproduce_table_2_1(campaign):
    r = reduce_edx(campaign / "edx")
    mv = r.material_values()
    f, e = mv["F-CLC"], mv["E-CLC"]
    assert f["n_spectra"] == e["n_spectra"] == 16
    assert f["elements_wt_pct"]["Mn"]["mean"] == pytest.approx(57.5, abs=1e-3)
    assert f["elements_wt_pct"]["O"]["mean"] == pytest.approx(29.0, abs=1e-3)
    # the two Mn/O definitions differ as the thesis's 2.01 vs 57.5/29 = 1.98 do
    assert f["mn_o_ratio_of_means"] == pytest.approx(57.5 / 29, abs=1e-4)
    assert f["mn_o_mean_of_ratios"]["mean"] == pytest.approx(2.01, abs=1e-3)
    assert e["mn_o_mean_of_ratios"]["mean"] == pytest.approx(2.43, abs=1e-3)
    assert e["nearest_oxide"] == "Mn3O4"  # as the thesis attributes E-CLC
    r2 = reduce_edx(campaign / "edx", mn_o_ratio="ratio_of_means")
    assert r2.material_values()["F-CLC"]["mn_o_ratio"] == pytest.approx(57.5 / 29, abs=1e-4)
    assert "traces" in r.table_2_1a().set_index("material").loc["F-CLC"].tolist()


def test_spectrum_without_oxygen_exit_2(tmp_path, capsys):
    d = tmp_path / "edx"
    d.mkdir()
    pd.DataFrame([{"material": "X", "spectrum": "1", "Mn": 60, "O": 30, "C": 10},
                  {"material": "X", "spectrum": "2", "Mn": 90, "O": 0, "C": 10}]).to_csv(d / "edx.csv", index=False)
    assert main(["reduce", "edx", str(d)]) == 2
    err = capsys.readouterr().err
    assert "edx.csv" in err and "row 3" in err and "oxygen" in err


def test_total_mismatch_is_flagged(tmp_path):
    d = tmp_path / "edx"
    d.mkdir()
    pd.DataFrame([{"material": "X", "spectrum": "1", "Mn": 60, "O": 30, "C": 10, "Total": 105}]).to_csv(
        d / "edx.csv", index=False)
    assert [f.kind for f in reduce_edx(d).flags] == ["total_mismatch"]


def test_export_statistics_rows_skipped_and_material_from_folder(tmp_path):
    d = tmp_path / "edx" / "F-CLC"
    d.mkdir(parents=True)
    rows = [{"spectrum": "Spectrum 1", "Mn": 58, "O": 29, "C": 13},
            {"spectrum": "Spectrum 2", "Mn": 57, "O": 30, "C": 13},
            {"spectrum": "Mean", "Mn": 57.5, "O": 29.5, "C": 13},
            {"spectrum": "Std. deviation", "Mn": 0.7, "O": 0.7, "C": 0}]
    pd.DataFrame(rows).to_csv(d / "edx.csv", index=False)
    r = reduce_edx(tmp_path / "edx")
    v = r.material_values()["F-CLC"]
    assert v["n_spectra"] == 2
    assert v["mn_o_mean_of_ratios"]["mean"] == pytest.approx((58 / 29 + 57 / 30) / 2)
    assert v["mn_o_ratio_of_means"] == pytest.approx(57.5 / 29.5)
    assert "statistics_rows_skipped" in {f.kind for f in r.flags}
