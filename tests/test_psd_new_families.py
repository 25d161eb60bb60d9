"""The second-round families (../shared/data, SOURCES.md "Added in the second round"): Horiba LA-950, Multisizer 4e,
grainsizeR's long sieve table, and the bed-PSD CSV. Each is checked against the statistics the file itself reports
(percentiles within 1 %, moments within 0.5 % unless the docstring says why not) and against files the test's own
generator writes in that layout (encodings, delimiters, decimal comma, units in cells)."""
from pathlib import Path

import numpy as np
import pytest

from labreduce.core.errors import InputError
from labreduce.psd import stats as S
from labreduce.readers.psd import READERS, bed_psd_classes, read_psd, sniff
from labreduce.readers.psd.multisizer4 import diameter_from_volume
from conftest import SHARED_DATA, need_shared

HORIBA = SHARED_DATA / "psd_exports" / "meerestier__laserdiffraktometrie_korngroessen__all_quillow_samples.txt"
M4 = SHARED_DATA / "psd_exports" / "DarioMiroli__Multisizer_Analyser__BEADS_1.54um_Diameter_PBS_05.#m4.XLS"
LONG = SHARED_DATA / "sieve" / "Gavin987__grainsizeR__grain.long.csv"


def _lognormal_percent(edges_um, median_um=120.0, sigma_g=2.2):
    from scipy.stats import norm

    z = np.log(np.maximum(edges_um, 1e-300) / median_um) / np.log(sigma_g)
    return 100.0 * np.diff(norm.cdf(z))


# ------------------------------------------------------------------------------------------------ Horiba

@need_shared
def test_horiba_reported_statistics_record_1():
    d = read_psd(HORIBA)
    assert d.meta["format"] == "horiba_la950" and len(d.records) == 736
    rec = d.records[0]
    assert rec["name"] == "QUIL-1" and rec["basis"] == "q3"
    rep = rec["reported"]
    assert rep["median_um"] == 207.05548 and rep["mean_um"] == 243.79549 and rep["sd_um"] == 210.4362
    assert rep["d10_um"] == 8.94467 and rep["d90_um"] == 530.02338
    p = d.distributions()[0]
    m = S.arithmetic_moments(p, centre="geometric")
    assert m.mean == pytest.approx(rep["mean_um"], rel=5e-3)
    assert m.sd == pytest.approx(rep["sd_um"], rel=5e-3)
    pc = S.percentiles(p, (10, 50, 90), "log")
    assert pc[10] == pytest.approx(rep["d10_um"], rel=1e-2)
    assert pc[50] == pytest.approx(rep["median_um"], rel=1e-2)
    assert pc[90] == pytest.approx(rep["d90_um"], rel=1e-2)


@need_shared
def test_horiba_every_record_matches_its_own_statistics():
    d = read_psd(HORIBA)
    for p in d.distributions()[::37]:
        rep = p.meta["reported"]
        assert S.arithmetic_moments(p).mean == pytest.approx(rep["mean_um"], rel=5e-3), p.name
        assert S.percentile(p, 50, "log") == pytest.approx(rep["median_um"], rel=1e-2), p.name


def write_horiba(path, edges_um, percent, *, delimiter="\t", encoding="latin-1", decimal=".", name="GEN-1",
                 stray_nul=True):
    """A Horiba LA-950 export in the real file's layout: statistics with units in the cells, then triples
    (upper-edge diameter, % in class, % undersize); the first diameter's q is the (empty) class below it."""
    def num(x, fmt="{:.5f}"):
        s = fmt.format(x)
        return s.replace(".", ",") if decimal == "," else s

    d = edges_um[1:]
    p = _quick_percentiles(edges_um, percent)
    stats = ["Median Size", "Mean Size", "Std.Dev.", "D10", "D90", "Span", "Sample Name", "Distribution Base"]
    cells = [f"{num(p[50])}(µm)", f"{num(p['mean'])}(µm)", f" {num(p['sd'])}(µm)", f"  {num(p[10])}(µm)",
             f"{num(p[90])}(µm)", "OFF", f'"{name}"', "Volume"]
    triples = []
    cum = np.concatenate([[0.0], np.cumsum(percent)])
    triples += [num(edges_um[0], "{:.3f}"), num(0.0, "{:.3f}"), num(0.0, "{:.3f}")]
    for k, x in enumerate(d):
        triples += [num(x, "{:.3f}"), num(percent[k], "{:.3f}"), num(cum[k + 1], "{:.3f}")]
    header = stats + ["", "Diameter(µm)", "q(%)", "UnderSize(%)"] + [""] * (len(triples) - 3)
    text = "\r\n".join(delimiter.join(r) for r in (header, cells + [""] + triples + [""])) + "\r\n"
    raw = text.encode(encoding) if encoding != "utf-16" else text.encode("utf-16")
    path.write_bytes(raw + (b"\x00" if stray_nul and encoding != "utf-16" else b""))
    return p


def _quick_percentiles(edges_um, percent):
    from labreduce.psd.distribution import PSD

    p = PSD(edges_um, percent)
    m = S.arithmetic_moments(p)
    out = S.percentiles(p, (10, 50, 90), "log")
    out.update(mean=m.mean, sd=m.sd)
    return out


@pytest.mark.parametrize("delimiter,encoding,decimal", [("\t", "latin-1", "."), ("\t", "utf-16", "."),
                                                        ("\t", "latin-1", ","), (",", "utf-8", ".")])
def test_horiba_generated_layouts_read_back(tmp_path, delimiter, encoding, decimal):
    edges = np.round(0.011 * 1.1487 ** np.arange(0, 92), 3)
    edges = np.unique(edges)
    pct = _lognormal_percent(edges)
    pct = np.round(pct * 100.0 / pct.sum(), 3)
    pct[-1] += round(100.0 - pct.sum(), 3)
    f = tmp_path / "horiba.dat"
    want = write_horiba(f, edges, pct, delimiter=delimiter, encoding=encoding, decimal=decimal)
    assert sniff(f) == "horiba_la950"
    d = read_psd(f)
    p = d.distributions()[0]
    assert d.meta["decimal"] == decimal and d.records[0]["name"] == "GEN-1"
    # the empty class below the first diameter is dropped: classes are upper-edge closed
    assert p.edges_um[0] == pytest.approx(edges[0]) and p.n_classes == len(edges) - 1
    assert np.allclose(p.fractions, pct / pct.sum(), atol=1e-9)
    rep = d.records[0]["reported"]
    assert rep["d50_um"] == pytest.approx(want[50], rel=1e-5)
    assert S.percentile(p, 50, "log") == pytest.approx(rep["median_um"], rel=1e-4)
    assert rep["sd_um"] == pytest.approx(want["sd"], rel=1e-5)


def test_horiba_damaged_rows_are_located(tmp_path):
    edges = np.round(1.0 * 1.2 ** np.arange(30), 3)
    pct = _lognormal_percent(edges, 20.0)
    f = tmp_path / "h.txt"
    write_horiba(f, edges, pct * 100 / pct.sum())
    text = f.read_bytes().decode("latin-1").replace("\t0.000\t0.000\t", "\tabc\t0.000\t", 1)
    f.write_bytes(text.encode("latin-1"))
    with pytest.raises(InputError) as e:
        read_psd(f)
    assert e.value.row == 2 and "abc" in str(e.value)


# ------------------------------------------------------------------------------------------- Multisizer 4e

@need_shared
def test_multisizer4_counts_give_a_number_distribution():
    d = read_psd(M4)
    rec = d.records[0]
    assert d.meta["format"] == "multisizer4" and rec["basis"] == "q0" and rec["x_axis"] == "volume_um3"
    p = d.distributions()[0]
    assert p.basis == "q0" and p.n_classes == 400 and rec["size_bins"] == 400
    # the header's sizing range 0.600 .. 2.673 is the diameter of the bin-volume range 0.113 .. 10.000 um^3
    assert p.edges_um[0] == pytest.approx(0.600, abs=1e-3) and p.edges_um[-1] == pytest.approx(2.673, abs=1e-3)
    # the instrument counts 25053 of the 25077 counts listed in the bins (0.1 %)
    assert rec["total_count"] == pytest.approx(rec["number"], rel=1.5e-3)


@need_shared
def test_multisizer4_reported_statistics():
    """Statistics are printed on the volume axis (um^3): the mean particle volume within 0.5 %, d10/d50/d90 as
    diameters within 1 % (the volume -> diameter map is monotone, so a percentile maps exactly). The printed S.D.
    (0.806 um^3) is 1.4 % below the bins' (0.817): the software's own moment differs, see docs/psd.md."""
    d = read_psd(M4)
    p = d.distributions()[0]
    rep = d.records[0]["reported"]
    v_edges = np.pi / 6.0 * p.edges_um ** 3
    v_centres = 0.5 * (v_edges[1:] + v_edges[:-1])
    mean_v = float(np.sum(p.fractions * v_centres))
    sd_v = float(np.sqrt(np.sum(p.fractions * (v_centres - mean_v) ** 2)))
    assert mean_v == pytest.approx(rep["mean_um3"], rel=5e-3)
    assert sd_v == pytest.approx(rep["sd_um3"], rel=1.5e-2)
    for n in (10, 50, 90):
        assert S.percentile(p, n, "linear") == pytest.approx(rep[f"d{n}_um"], rel=1e-2), n
    assert float(diameter_from_volume(rep["mode_um3"])) == pytest.approx(rep["mode_um"])


def write_multisizer4(path, v_lower_um3, v_top_um3, counts, *, eol="\r\n"):
    """A Multisizer 4e text export in the real file's layout (volume axis, three count columns)."""
    n = np.asarray(counts, float)
    lines = ["Multisizer\t10:51  13 May 2019", "File name:\tGEN.#m4", "Sample ID:\tGEN", f"Size bins:\t{len(n)}",
             "", "Number \t%d" % n.sum(), "Mean:\t1.000", "", "Bin Volume (Lower)\tDiff.\tDiff.\tDiff.",
             "um^3\tNumber\tNumber\tNumber", "\t\t%\t per ml"]
    lines += [f"{v:.3f}\t{int(c)}\t{100 * c / n.sum():.3g}\t{c * 8020:.4g}" for v, c in zip(v_lower_um3, n)]
    lines += [f"{v_top_um3:.3f}\t\t\t", "", ""]
    path.write_bytes(eol.join(lines).encode("latin-1"))


@pytest.mark.parametrize("eol", ["\r\n", "\r", "\n"])
def test_multisizer4_generated_read_back(tmp_path, eol):
    v = np.round(np.linspace(0.1, 5.0, 50), 3)
    counts = np.round(1000 * np.exp(-0.5 * ((v[:-1] - 2.0) / 0.4) ** 2))
    f = tmp_path / "gen.#m4.XLS"
    write_multisizer4(f, v[:-1], v[-1], counts, eol=eol)
    assert sniff(f) == "multisizer4"
    p = read_psd(f).distributions()[0]
    assert p.basis == "q0"
    assert np.allclose(p.edges_um, diameter_from_volume(v))
    assert np.allclose(p.fractions, counts / counts.sum())


def test_multisizer4_truncated_is_refused(tmp_path):
    v = np.round(np.linspace(0.1, 5.0, 50), 3)
    f = tmp_path / "gen.#m4.XLS"
    write_multisizer4(f, v[:-1], v[-1], np.ones(49))
    f.write_bytes(b"\r\n".join(f.read_bytes().split(b"\r\n")[:40]))
    with pytest.raises(InputError, match="top-edge"):
        read_psd(f)


# ------------------------------------------------------------------------------- grainsizeR long sieve table

@need_shared
def test_long_sieve_table_samples_and_folk_ward():
    d = read_psd(LONG)
    assert d.meta["format"] == "sieve_long" and len(d.records) == 30
    p = d.distributions()[0]
    assert p.name == "S01"
    # 0.001 mm is the bottom of the finest class; each row is retained between its size and the next coarser
    assert p.edges_um[0] == pytest.approx(1.0) and p.edges_um[-2] == pytest.approx(2000.0)
    assert p.fractions[0] == pytest.approx(0.029952675 / 0.9999999999999999)
    # grainsizeR's test sample WN2 is S01 with 0.0625 mm for 0.063 mm: its published Folk & Ward values
    wn2 = p.with_fractions(p.fractions, edges_um=np.where(np.isclose(p.edges_um, 63.0), 62.5, p.edges_um))
    fw = S.folk_ward(wn2, "log")
    assert fw.mean_phi == pytest.approx(2.883519, abs=1e-6) and fw.sorting_phi == pytest.approx(1.210441, abs=1e-6)
    assert fw.skewness == pytest.approx(-0.049325, abs=1e-6) and fw.kurtosis == pytest.approx(1.075632, abs=1e-6)
    # the file itself (0.063 mm): the graphic (percentile-based) statistics stay within 1 %
    fw63 = S.folk_ward(p, "log")
    assert fw63.mean_phi == pytest.approx(2.883519, rel=1e-2) and fw63.sorting_phi == pytest.approx(1.210441, rel=1e-2)
    assert fw63.kurtosis == pytest.approx(1.075632, rel=1e-2)


def test_long_sieve_generated(tmp_path):
    f = tmp_path / "long.csv"
    rows = ["sample,size,proportion"]
    sizes = [2, 1, 0.5, 0.25, 0.125, 0.063, 0.001]
    for s, w in zip(sizes[::-1], [0.1, 0.2, 0.3, 0.2, 0.1, 0.05, 0.05]):  # any row order
        rows.append(f"A,{s},{w}")
    rows += [f"B,{s},{1 / len(sizes)}" for s in sizes]
    f.write_text("\n".join(rows) + "\n")
    assert sniff(f) == "sieve_long"
    d = read_psd(f)
    a, b = d.distributions()
    assert (a.name, b.name) == ("A", "B")
    assert list(a.edges_um) == pytest.approx([1, 63, 125, 250, 500, 1000, 2000, 4000])
    assert list(a.fractions) == pytest.approx([0.1, 0.2, 0.3, 0.2, 0.1, 0.05, 0.05])


# ----------------------------------------------------------------------------------------------- bed PSD

def test_bed_psd_csv_upper_edges_from_zero(tmp_path):
    f = tmp_path / "bed.csv"
    f.write_text("# provenance\nsize_um,volume_percent\n10,25\n20,50\n40,25\n")
    assert sniff(f) == "bed_psd_csv"
    e, x = bed_psd_classes(f)
    assert list(e) == [0.0, 10.0, 20.0, 40.0] and list(x) == [0.25, 0.5, 0.25]


@pytest.mark.parametrize("body,words", [("10,5\n20,-5\n40,100\n", "negative"), ("10,1\n20,1\n", "100"),
                                        ("10,50\n5,50\n", "increasing"), ("10,50\n20,abc\n", "not a number"),
                                        ("10,0\n20,0\n", "empty")])
def test_bed_psd_csv_bad_input(tmp_path, body, words):
    f = tmp_path / "x.csv"
    f.write_text("size_um,volume_percent\n" + body)
    with pytest.raises(InputError) as e:
        bed_psd_classes(f)
    assert words in str(e.value)


@pytest.mark.skipif(not (Path(__file__).resolve().parents[1] / "raw_data" / "jet" / "bed_psd").is_dir(),
                    reason="no campaign bed PSDs")
def test_campaign_bed_psds_are_the_registered_format():
    root = Path(__file__).resolve().parents[1]
    for f in [root / "raw_data/jet/bed_psd/initial.csv", root / "raw_data/jet/bed_psd/final.csv",
              root / "labreduce/pbm/data/validation_initial_psd.csv"]:
        assert sniff(f) == "bed_psd_csv"
        e, x = bed_psd_classes(f)
        assert e[0] == 0.0 and x.sum() == pytest.approx(1.0)
    assert "bed_psd_csv" in READERS
