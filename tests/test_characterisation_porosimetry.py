"""Mercury porosimetry: density relations, Table 2-4 round trip, bad rows exit 2."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd
import pytest

from labreduce.cli.main import main
from labreduce.kinds.porosimetry import reduce_porosimetry
from labreduce.kinds.porosimetry import reduction as por

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("gen_char", ROOT / "scripts" / "generate_characterisation.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path_factory.mktemp("campaign") / "characterisation"
    mod.main(out)
    return out


def test_envelope_from_bulk_and_porosity_by_hand():
    # 1 g of particles of envelope 3.3 g/ml in a bed of bulk 1.9 g/ml: V_inter = 1/1.9 - 1/3.3 ml/g
    v = 1 / 1.9 - 1 / 3.3
    assert por.envelope_from_bulk(1.9, v) == pytest.approx(3.3, rel=1e-12)
    assert por.intraparticle_porosity(3.3, 3.6) == pytest.approx(1 - 3.3 / 3.6)
    assert por.envelope_from_bulk(1.0, 1.5) != por.envelope_from_bulk(1.0, 1.5)  # NaN: more intrusion than volume


def test_table_2_4_round_trip(campaign):
    r = reduce_porosimetry(campaign / "porosimetry")
    mv = r.material_values()
    # the generator sets the run envelope densities to sample mean 3300 / 3000 kg/m³ (Table 2-4); only the
    # rounding of the exported g/ml values (5 decimals) separates the reduction from them
    assert mv["F-CLC"]["envelope_density_kg_m3"]["mean"] == pytest.approx(3300, abs=0.1)
    assert mv["E-CLC"]["envelope_density_kg_m3"]["mean"] == pytest.approx(3000, abs=0.1)
    assert r.to_json()["table_2_4"] == {"E-CLC": "3000 kg/m³", "F-CLC": "3300 kg/m³"}
    # E-CLC is the more porous (thesis Section 2.4); total-intrusion consistency raises no flag
    assert mv["E-CLC"]["porosity"]["mean"] > mv["F-CLC"]["porosity"]["mean"]
    assert not [f for f in r.flags if f.kind == "intrusion_mismatch"]


def _csv(tmp_path, rows):
    d = tmp_path / "poro"
    d.mkdir()
    pd.DataFrame(rows).to_csv(d / "porosimetry.csv", index=False)
    return d


def test_skeletal_below_envelope_exit_2_with_row(tmp_path, capsys):
    d = _csv(tmp_path, [{"sample": "a", "material": "X", "bulk_density_g_ml": 1.9, "skeletal_density_g_ml": 3.6,
                         "envelope_density_g_ml": 3.3},
                        {"sample": "b", "material": "X", "bulk_density_g_ml": 1.9, "skeletal_density_g_ml": 3.1,
                         "envelope_density_g_ml": 3.3}])
    assert main(["reduce", "porosimetry", str(d)]) == 2
    err = capsys.readouterr().err
    assert "porosimetry.csv" in err and "row 3" in err and "skeletal density below the envelope" in err


def test_envelope_undeterminable_exit_2(tmp_path, capsys):
    d = _csv(tmp_path, [{"sample": "a", "material": "X", "bulk_density_g_ml": 1.9, "skeletal_density_g_ml": 3.6}])
    assert main(["reduce", "porosimetry", str(d)]) == 2
    assert "row 2" in capsys.readouterr().err


def test_stated_porosity_mismatch_is_flagged(tmp_path):
    d = _csv(tmp_path, [{"sample": "a", "material": "X", "bulk_density_g_ml": 1.9, "skeletal_density_g_ml": 3.6,
                         "envelope_density_g_ml": 3.3, "porosity_pct": 20.0}])
    r = reduce_porosimetry(d)
    assert [f.kind for f in r.flags if f.kind == "porosity_mismatch"] == ["porosity_mismatch"]
    assert r.runs["porosity"].iloc[0] == pytest.approx(1 - 3.3 / 3.6)
