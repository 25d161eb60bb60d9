"""The psd experiment kind: `labreduce run` picks up psd/, and the generated debris PSD returns its two betas."""
import json

import pytest

from conftest import RAW, run_cli


@pytest.fixture(scope="module")
def result():
    from labreduce.kinds.psd import reduce

    return reduce(RAW / "psd")


def test_every_file_has_statistics(result):
    names = {s["file"].split("/")[-1] for s in result.samples}
    assert names == {"debris_filter_fines_55ms.txt", "debris_cyclone_catchpot.txt"}
    for s in result.samples:
        assert s["dv10_um"] < s["dv50_um"] < s["dv90_um"]
        assert s["d32_um"] <= s["d43_um"]


def test_filter_fines_deconvolve_to_the_thesis_two_betas(result):
    m = next(x for x in result.mixtures if x["file"].endswith("debris_filter_fines_55ms.txt"))
    assert m["n_components"] == 2
    c = sorted(m["components"], key=lambda c: -c["weight"])
    assert c[0]["weight"] == pytest.approx(0.92, abs=0.02)  # β of the generator (Eq 6-62 at X_jet 0.26)
    assert c[0]["params"]["e_a"] == pytest.approx(1.64, rel=0.1)
    assert c[0]["params"]["e_b"] == pytest.approx(49.83, rel=0.1)
    assert c[1]["params"]["e_a"] == pytest.approx(3.07, rel=0.1)
    assert c[1]["params"]["e_b"] == pytest.approx(4.78, rel=0.1)
    assert any(k["type"] == "debris_psd" for k in result.kernels())


def test_cyclone_catchpot_returns_two_betas_in_thesis_proportion(result):
    m = next(x for x in result.mixtures if x["file"].endswith("debris_cyclone_catchpot.txt"))
    assert m["n_components"] == 2
    w = sorted(c["weight"] for c in m["components"])
    assert w == pytest.approx([0.3, 0.7], abs=0.02)  # β = 0.3 for cyclone debris (Sec. 6.2.7.3)


def test_models_ranked_by_aic(result):
    for rec in {(f["file"], f["record"]) for f in result.fits}:
        ranked = sorted((f for f in result.fits if (f["file"], f["record"]) == rec), key=lambda f: f["rank"])
        assert [f["aic"] for f in ranked] == sorted(f["aic"] for f in ranked)


def test_reduce_psd_cli(capsys, tmp_path):
    code, out, err = run_cli("reduce", "psd", RAW / "psd", "--json", "--out", tmp_path, capsys=capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["samples"]) == 2
    assert (tmp_path / "psd_report.pdf").is_file() and (tmp_path / "psd" / "statistics.csv").is_file()


def test_text_report_gives_numbers_with_units(result):
    text = result.report()
    s = result.samples[0]
    assert f"Dv50 {s['dv50_um']:.4g} µm" in text
    assert text.count("beta component") == len(result.mixtures)


def test_statistics_and_figure_come_from_the_psd_layer(result):
    """The kind and ``labreduce psd stats`` give the same per-record statistics (psd/samples.py), and the figure
    draws every record the kind read (psd/figures.py), without reading the files again."""
    from labreduce.cli.psd import sample_stats

    again = [s for f in result.files for s in sample_stats(f, "auto")]
    assert json.dumps(again, sort_keys=True) == json.dumps(result.samples, sort_keys=True)
    assert len(result.curves) == len(result.samples)
    assert set(result.figures()) == {"psd_overlay"}
