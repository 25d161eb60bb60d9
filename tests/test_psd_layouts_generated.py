"""Layouts written by our own generator (tests/psd_layouts.py) from their description, read back against the
truth the generator computed without the code under test: Mastersizer 3000 CSV, CAMSIZER X2 English labels,
Multisizer 4 native .#m4, LS report with only a volume table, Horiba LA-950."""
import numpy as np
import pytest

from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.psd import stats as S
from labreduce.psd.samples import record_stats
from labreduce.readers.psd import read_psd, sniff
from tests import psd_layouts as L
from tests.conftest import need_shared


def _rel(a, b):
    return abs(a / b - 1)


# ------------------------------------------------------------------------------------ Mastersizer 3000

def test_ms3000_csv_dx_are_log_linear_on_lower_edges(tmp_path):
    edges = L.geometric_grid(0.01, 3500.0, 100)
    f = L.bimodal_fractions(edges, 8.0, 0.5, 120.0, 0.6, 0.4)
    path = L.write_ms3000_csv(tmp_path / "ms3.csv", f, edges_um=edges)
    truth = L.ms3000_truth(edges, f)
    assert sniff(path) == "mastersizer3000_csv"
    data = read_psd(path)
    assert data.meta["percentiles"] == "log"
    s = record_stats(data, str(path))[0]
    rep = s["reported"]
    for k in ("dx10_um", "dx50_um", "dx90_um"):
        assert _rel(rep[k], truth[k]) < 1e-5  # the file's own values, as printed (6 digits)
        assert _rel(s[k.replace("dx", "dv")], rep[k]) < 1e-4, k  # reproduced by the variant's own convention
    assert _rel(s["d43_um"], rep["d43_um"]) < 5e-3 and _rel(s["d32_um"], rep["d32_um"]) < 5e-3
    # the convention matters: linear interpolation misses the printed Dx10 by far more than the tolerance
    p = data.distributions()[0]
    assert _rel(S.percentile(p, 10, "linear"), rep["dx10_um"]) > 1e-3
    # sizes are lower edges: read as upper edges, Dx50 would move one grid ratio (8 %)
    assert p.edges_um[0] == pytest.approx(0.01) and p.n_classes == 100
    assert data.records[0]["name"] == "MS3-synthetic" and data.records[0]["obscuration_pct"] == 8.52


@pytest.mark.parametrize("scatter_rows", [40, 150])
def test_ms3000_scatter_columns_of_another_length_are_ignored(tmp_path, scatter_rows):
    path = L.write_ms3000_csv(tmp_path / "ms3.csv", scatter_rows=scatter_rows)
    p = read_psd(path).distributions()[0]
    assert p.n_classes == 100 and p.fractions.sum() == pytest.approx(1.0)


def test_ms3000_last_density_closes_one_ratio_higher_and_is_flagged(tmp_path):
    edges = L.geometric_grid(0.01, 3500.0, 100)
    f = L.lognormal_fractions(edges, 45.0, 0.7)
    path = L.write_ms3000_csv(tmp_path / "ms3.csv", f * 0.999, edges_um=edges, last_density=0.1)
    data = read_psd(path)
    assert data.distributions()[0].n_classes == 101 and any(fl.kind == "edge" for fl in data.flags)


def test_ms3000_number_density_is_a_number_basis(tmp_path):
    path = L.write_ms3000_csv(tmp_path / "ms3.csv")
    path.write_text(path.read_text(encoding="utf-8").replace("VolumeDensity", "NumberDensity"), encoding="utf-8")
    assert read_psd(path).distributions()[0].basis == "q0"


# -------------------------------------------------------------------------------- CAMSIZER, English

def test_camsizer_english_labels_go_to_reported(tmp_path):
    path = L.write_camsizer_english(tmp_path / "en.xle")
    data = read_psd(path)
    assert data.meta["format"] == "camsizer_xle"
    s = record_stats(data, str(path))[0]
    rep = s["reported"]
    for p in (10, 50, 90):
        assert f"x{p}_um" in rep and _rel(s[f"dv{p}_um"], rep[f"x{p}_um"]) < 2e-4, p
    assert rep["q3_at_1000um_pct"] > 90 and rep["span"] == 1.234 and rep["mv3_um"] == 400.0
    assert rep["shape_means"] == {"SPHT3": 0.854, "b/l3": 0.735}


# -------------------------------------------------------------------------- Multisizer 4 native .#m4

def test_multisizer_run_counts_are_a_number_distribution(tmp_path):
    path, truth, counts, d_edges = L.write_multisizer_run(tmp_path / "x.#m4")
    data = read_psd(path)
    assert data.meta["format"] == "multisizer4_run"
    p = data.distributions()[0]
    assert p.basis == "q0" and p.n_classes == 400 and np.allclose(p.edges_um, d_edges, rtol=1e-5)
    rec = data.records[0]
    assert rec["total_count"] == counts.sum() and rec["x_axis"] == "volume_um3"
    rep = rec["reported"]
    assert rep["mean_um3"] == pytest.approx(truth["mean_um3"], rel=1e-5)
    assert rep["median_um"] == pytest.approx((6 * truth["median_um3"] / np.pi) ** (1 / 3), rel=1e-5)
    # the number median of the read distribution is the printed one (as a diameter) within 1 %
    assert _rel(S.percentile(p, 50, "linear"), rep["median_um"]) < 0.01
    assert rep["x90_um3"] == pytest.approx(truth["d90_um3"], rel=1e-5)


def test_multisizer_run_diameter_axis_and_unknown_axis(tmp_path):
    path, *_ = L.write_multisizer_run(tmp_path / "d.#m4", xscale=70, with_top_height=False)
    rep = read_psd(path).records[0]["reported"]
    assert "mean_um" in rep and "mean_um3" not in rep
    bad, *_ = L.write_multisizer_run(tmp_path / "u.#m4", xscale=99)
    bad.write_text(bad.read_text(encoding="cp1252").replace("MinSize= 0.113", "MinSize= 0.2"), encoding="cp1252")
    with pytest.raises(InputError, match="x-axis scale"):
        read_psd(bad)


def test_multisizer_run_heights_not_pairing_with_diameters(tmp_path, capsys):
    path, *_ = L.write_multisizer_run(tmp_path / "x.#m4")
    lines = path.read_bytes().decode("cp1252").split("\r\n")
    i = lines.index("[#Binheight]")
    path.write_bytes("\r\n".join(lines[: i + 100] + lines[i + 402:]).encode("cp1252"))
    rc = main(["psd", "stats", str(path)])
    err = capsys.readouterr().err
    assert rc == 2 and "multisizer4_run" in err and "do not pair up" in err


# ---------------------------------------------------------------------------- LS report, volume only

@pytest.mark.parametrize("kind", ["Diff.", "Cum. <"])
def test_ls_report_with_only_a_volume_table_gives_statistics(tmp_path, kind):
    edges = L.geometric_grid(0.04, 2000.0, 116)
    f = L.bimodal_fractions(edges, 3.0, 0.6, 80.0, 0.8, 0.6)
    path = L.write_ls_report_volume_only(tmp_path / "r.txt", f, edges_um=edges, kind=kind)
    data = read_psd(path)
    s = record_stats(data, str(path))[0]
    for p in (10, 50, 90):
        assert _rel(s[f"dv{p}_um"], L.percentile_linear(edges, f, p)) < 1e-4
    assert _rel(s["d43_um"], L.d43(edges, f)) < 1e-4
    assert "computed from this table" in data.meta["note"]


def test_ls_report_with_neither_statistics_nor_table_says_why_not(tmp_path, capsys):
    path = tmp_path / "r.txt"
    path.write_text("LS\t14:14  19 Jan 2026\r\nFile name:\tX.$ls\r\nOptical model:\tFraunhofer\r\n", encoding="cp1252")
    rc = main(["psd", "stats", str(path)])
    err = capsys.readouterr().err
    assert rc == 2 and "neither statistics nor a volume table" in err


# -------------------------------------------------------------------------------------------- Horiba

@pytest.mark.parametrize("delimiter", ["\t", ","])
def test_generated_horiba_reproduces_its_statistics(tmp_path, delimiter):
    path = L.write_horiba(tmp_path / "h.txt", n_records=4, delimiter=delimiter)
    data = read_psd(path)
    rows = record_stats(data, str(path))
    assert len(rows) == 4
    for s in rows:
        rep = s["reported"]
        assert _rel(s["dv50_um"], rep["median_um"]) < 1e-4 and _rel(s["dv10_um"], rep["d10_um"]) < 1e-4
        assert _rel(s["mean_um"], rep["mean_um"]) < 1e-4 and _rel(s["sd_um"], rep["sd_um"]) < 1e-4


@need_shared
def test_real_camsizer_chinese_labels_give_q3_at_x_and_shape_means(shared_data):
    rep = read_psd(shared_data / "psd_exports" / "SKLEC-LAOLee__GS-Package__1_xc_min.xle").records[0]["reported"]
    assert rep["q3_at_1000um_pct"] == 94.3 and rep["q3_at_4000um_pct"] == 98.2  # 'Q3 [%] 当 x=1000.00 µm'
    assert rep["shape_means"]["SPHT3"] == 0.854 and rep["shape_means"]["RDNS_C3"] == 0.540  # '平均值 SPHT3'
    assert rep["x50_um"] == 367.27
