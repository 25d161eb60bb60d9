"""`labreduce psd stats` on a folder (one row per sample, skipped files listed), the distribution basis kept from
the file and converted class by class on request (--basis), and sieve tables (wide and long; g, %, mm, µm, φ;
open pan labels) with Folk & Ward in φ as GRADISTAT / G2Sd compute it (to 0.01 φ)."""
import json
import math

import numpy as np
import pytest

from labreduce.cli.main import main
from labreduce.psd.samples import record_stats
from labreduce.readers.psd import read_psd
from tests import psd_layouts as L
from tests.conftest import need_shared

OPENINGS_MM = [2.0, 1.4, 1.0, 0.71, 0.5, 0.355, 0.25, 0.18, 0.125, 0.09, 0.063]
SAMPLES = {"A": [0.5, 2.1, 6.0, 14.2, 22.5, 21.0, 15.3, 9.1, 4.9, 2.2, 1.2, 1.0],
           "B": [0.2, 0.6, 1.5, 3.3, 7.8, 15.1, 24.6, 22.0, 13.4, 6.9, 3.1, 1.5]}


def _json(capsys, *argv):
    rc = main(["psd", "stats", *argv, "--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_folder_gives_one_row_per_sample_and_lists_what_it_skipped(tmp_path, capsys):
    L.write_horiba(tmp_path / "h.txt", n_records=3)
    L.write_ms3000_csv(tmp_path / "m.csv")
    L.write_sieve_wide(tmp_path / "s.csv", SAMPLES, OPENINGS_MM)
    (tmp_path / "notes.txt").write_text("not an export\n")
    doc = _json(capsys, str(tmp_path))
    assert len(doc["samples"]) == 3 + 1 + 2
    assert [k["file"].rsplit("/", 1)[-1] for k in doc["skipped"]] == ["notes.txt"]
    assert {s["format"] for s in doc["samples"]} == {"horiba_la950", "mastersizer3000_csv", "sieve"}


def test_folder_with_nothing_readable_is_exit_2(tmp_path, capsys):
    (tmp_path / "a.txt").write_text("hello\n")
    rc = main(["psd", "stats", str(tmp_path)])
    assert rc == 2 and "no file in the folder" in capsys.readouterr().err


def test_number_basis_is_converted_class_by_class(tmp_path, capsys):
    # a volume log-normal (median 40 µm, σ 0.5): its number median is 40 exp(-3σ²) (Hatch-Choate), which the
    # class-by-class conversion on a fine grid approaches; the moment means do not depend on the basis asked
    edges = L.geometric_grid(0.05, 5000.0, 400)
    f = L.lognormal_fractions(edges, 40.0, 0.5)
    path = L.write_ms3000_csv(tmp_path / "m.csv", f, edges_um=edges)
    vol = _json(capsys, str(path))["samples"][0]
    num = _json(capsys, str(path), "--basis", "number")["samples"][0]
    assert num["basis_name"] == "number" and vol["basis_name"] == "volume" and num["source_basis_name"] == "volume"
    assert num["dn50_um"] == pytest.approx(40.0 * math.exp(-3 * 0.25), rel=0.01)
    assert vol["dv50_um"] == pytest.approx(40.0, rel=1e-3)
    assert num["d43_um"] == pytest.approx(vol["d43_um"], rel=1e-9)


def test_basis_kept_from_the_file(tmp_path):
    path, *_ = L.write_multisizer_run(tmp_path / "x.#m4")
    s = record_stats(read_psd(path), str(path))[0]
    assert s["source_basis_name"] == "number" and s["basis_name"] == "volume"
    sv = L.write_sieve_long(tmp_path / "l.csv", SAMPLES, OPENINGS_MM)
    assert {r["source_basis_name"] for r in record_stats(read_psd(sv), str(sv))} == {"mass"}


@pytest.mark.parametrize("unit", ["mm", "um", "phi"])
def test_wide_sieve_folk_ward_as_gradistat(tmp_path, unit):
    path = L.write_sieve_wide(tmp_path / "w.csv", SAMPLES, OPENINGS_MM, unit=unit)
    rows = record_stats(read_psd(path), str(path))
    assert [r["name"] for r in rows] == ["A_g", "B_g"]
    for r, name in zip(rows, SAMPLES):
        truth = L.folk_ward_phi(OPENINGS_MM, SAMPLES[name])
        fw = r["folk_ward"]
        for k in ("mean_phi", "sorting_phi", "skewness", "kurtosis"):
            assert abs(fw[k] - truth[k]) < 0.005, (unit, name, k, fw[k], truth[k])  # better than 0.01 φ


@pytest.mark.parametrize("percent, pan", [(True, "pan"), (False, "<0.063")])
def test_long_sieve_folk_ward_as_gradistat(tmp_path, percent, pan):
    path = L.write_sieve_long(tmp_path / "l.csv", SAMPLES, OPENINGS_MM, percent=percent, pan_label=pan)
    rows = record_stats(read_psd(path), str(path))
    for r in rows:
        truth = L.folk_ward_phi(OPENINGS_MM, SAMPLES[r["name"]])
        assert abs(r["folk_ward"]["mean_phi"] - truth["mean_phi"]) < 0.005
        assert abs(r["folk_ward"]["sorting_phi"] - truth["sorting_phi"]) < 0.005


@need_shared
def test_real_wide_sieve_table_with_pan_and_phi(shared_data):
    d = read_psd(shared_data / "sieve" / "HannahBuckland__SwanseaCoulterLPS__sieve_data.csv")
    assert len(d.records) == 16 and all(r["basis_name"] == "mass" for r in d.records)
    assert all(r["pan"] for r in d.records) and np.allclose(d.records[0]["sieves_um"], [177, 125], rtol=0.01)
