"""`labreduce psd ...` through labreduce.cli.main.main."""
import json

import numpy as np
import pytest

from labreduce.cli.main import main
from labreduce.core.io import write_csv
from labreduce.readers.psd import read_psd
from labreduce.psd.debris import THESIS_BETAS, debris_psd
from labreduce.psd.distribution import PSD
from conftest import SHARED_DATA, need_shared

PSD_DIR = SHARED_DATA / "psd_exports"


def _json(capsys):
    return json.loads(capsys.readouterr().out)


@need_shared
def test_stats_json_shape_and_reported(capsys):
    files = [PSD_DIR / "paddy-r__PSD-Analyser__HO16.csv", PSD_DIR / "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls",
             PSD_DIR / "acebulsk__cariboo-lake__GS_ekmantest_Oct10.csv"]
    assert main(["psd", "stats", *map(str, files), "--json"]) == 0
    doc = _json(capsys)
    s = doc["samples"]
    for k in ("file", "name", "record", "basis", "dv10_um", "dv50_um", "dv90_um", "d32_um", "d43_um", "span",
              "reported"):
        assert k in s[0]
    ho16 = s[0]
    assert ho16["reported"]["d43_um"] == 77.278 and ho16["d43_um"] == pytest.approx(77.278, rel=1e-3)
    assert ho16["interpolation"] == "pchip"  # Mastersizer's convention chosen automatically
    ls = s[1]
    assert ls["interpolation"] == "linear" and ls["dv50_um"] == pytest.approx(ls["reported"]["d50_um"], rel=1e-4)
    ms3 = [x for x in s if x["format"] == "mastersizer_result_table"]
    assert len(ms3) == 56 and ms3[0]["dv50_um"] is None and ms3[0]["reported"]["dx50_um"] == 12.0


@need_shared
def test_stats_reports_reader_flags(capsys):
    f = PSD_DIR / "paddy-r__PSD-Analyser__mixed_honite_from_sorby_column.xlsx"
    assert main(["psd", "stats", str(f), "--json"]) == 0
    doc = _json(capsys)
    assert len(doc["samples"]) == 23
    assert [fl["kind"] for fl in doc["flags"]] == ["skipped", "skipped"] and "s16" in doc["flags"][0]["message"]


@need_shared
def test_stats_text_output(capsys):
    assert main(["psd", "stats", str(PSD_DIR / "masseygeo__GrainPy__FS21_001.xlsx")]) == 0
    out = capsys.readouterr().out
    assert "FS21_001" in out and "D[4,3]" in out


def test_fit_json_ranks_by_aic(tmp_path, capsys):
    from labreduce.fits.psd_models import lognormal_cdf

    e = np.concatenate([[0.0], np.geomspace(1, 3000, 80)])
    F = lognormal_cdf(e, 150.0, 1.5)
    F[0] = 0
    f = tmp_path / "ln.csv"
    write_csv(f, PSD(e, np.diff(F)).to_table())
    assert main(["psd", "fit", str(f), "--json"]) == 0
    doc = _json(capsys)
    assert doc["best"] == "lognormal" and doc["ranked_by"] == "aic"
    aics = [x["aic"] for x in doc["fits"]]
    assert aics == sorted(aics)
    par = doc["fits"][0]["parameters"]
    assert par["x50_um"]["value"] == pytest.approx(150.0, rel=1e-5) and par["x50_um"]["unit"] == "um"
    assert main(["psd", "fit", str(f), "--model", "rr", "--json"]) == 0
    assert _json(capsys)["fits"][0]["model"] == "rr"


def test_tidy_csv_round_trip(tmp_path):
    p = debris_psd(None, {**THESIS_BETAS, "beta": 0.92})
    f = tmp_path / "debris.csv"
    write_csv(f, p.to_table())
    q = read_psd(f).distributions()[0]
    assert np.allclose(q.edges_um, p.edges_um) and np.allclose(q.fractions, p.fractions, rtol=1e-8)


def test_deconvolve_beta_cli(tmp_path, capsys):
    p = debris_psd(np.concatenate([[0.0], np.geomspace(0.1, 80.0, 90)]), {**THESIS_BETAS, "beta": 0.92})
    f = tmp_path / "debris.csv"
    write_csv(f, p.to_table())
    assert main(["psd", "deconvolve", str(f), "--kind", "beta", "--d-max", "80", "--max-components", "2",
                 "--json"]) == 0
    doc = _json(capsys)
    assert doc["n_components"] == 2
    c1 = doc["best"]["components"][0]
    assert c1["weight"] == pytest.approx(0.92, rel=1e-5)
    assert c1["parameters"]["e_a"]["value"] == pytest.approx(1.64, rel=1e-4)
    k = doc["kernel"]  # a debris_psd kernel entry the kernel file accepts
    assert k["type"] == "debris_psd" and k["parameters"]["beta"]["value"] == pytest.approx(0.92, rel=1e-5)
    from labreduce.kernels.check import check_kernel, errors

    assert errors(check_kernel(k)) == []


@need_shared
def test_plot_writes_png(tmp_path, capsys):
    out = tmp_path / "psd.png"
    assert main(["psd", "plot", str(PSD_DIR / "paddy-r__PSD-Analyser__HO16.csv"),
                 str(SHARED_DATA / "sieve" / "sthanhe__ParticleDispersion__particleSize_GRANUSIL7020.csv"), "-o",
                 str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@need_shared
def test_replicates_table_2_3_format(capsys):
    f = PSD_DIR / "paddy-r__PSD-Analyser__example2.xlsx"
    assert main(["psd", "stats", str(f), "--replicates", "--interpolation", "linear", "--json"]) == 0
    doc = _json(capsys)
    rep = {r["label"]: r for r in doc["replicates"]}
    assert set(rep) == {"d_10", "d_50", "d_90", "d_Saut", "d_av"}
    d43 = np.array([x["d43_um"] for x in doc["samples"]])
    assert rep["d_av"]["mean"] == pytest.approx(d43.mean())
    assert rep["d_av"]["cv_pct"] == pytest.approx(100 * d43.std(ddof=1) / d43.mean())
    assert rep["d_av"]["table"].endswith("%)") and "(CV=" in rep["d_av"]["table"]
