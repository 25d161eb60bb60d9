"""Encodings (UTF-8, UTF-16 with BOM, cp1252), delimiters (comma, tab, semicolon) and decimal comma: the same
real export re-written in each form reads to the same distribution; the two-column and size-class exports."""
from pathlib import Path

import numpy as np
import pytest

from labreduce.readers.psd import read_psd, sniff
from labreduce.psd import stats as S
from conftest import SHARED_DATA, need_shared

PSD_DIR = SHARED_DATA / "psd_exports"
MALVERN = PSD_DIR / "paddy-r__PSD-Analyser__example1.csv"


def _rewrite(src: Path, dest: Path, delimiter: str, decimal: str, encoding: str):
    import csv
    import io

    rows = list(csv.reader(io.StringIO(src.read_text())))
    buf = io.StringIO()
    w = csv.writer(buf, delimiter=delimiter, lineterminator="\r\n")  # quotes cells holding the delimiter
    for r in rows:
        w.writerow([c.replace(".", ",") if decimal == "," and c.replace(".", "", 1).replace("-", "", 1).isdigit()
                    else c for c in r])
    dest.write_bytes(buf.getvalue().encode(encoding))
    return dest


@need_shared
@pytest.mark.parametrize("delimiter,decimal,encoding", [("\t", ".", "utf-16"), (";", ",", "cp1252"),
                                                         ("\t", ",", "utf-8-sig"), (",", ".", "utf-16")])
def test_mastersizer_csv_variants(tmp_path, delimiter, decimal, encoding):
    ref = read_psd(MALVERN)
    f = _rewrite(MALVERN, tmp_path / "x.txt", delimiter, decimal, encoding)
    assert sniff(f) == "mastersizer_csv"
    d = read_psd(f)
    assert d.meta["decimal"] == decimal and d.meta["delimiter"] == delimiter
    p, q = d.distributions()[0], ref.distributions()[0]
    assert np.allclose(p.edges_um, q.edges_um) and np.allclose(p.fractions, q.fractions)
    assert d.records[0]["reported"] == ref.records[0]["reported"]
    assert d.records[0]["obscuration_pct"] == 12.26


def test_size_classes_export(tmp_path):
    # Mastersizer 3000 "Size Classes (µm) / Volume Density (%)": the last size is the top edge (density 0)
    sizes = np.geomspace(1, 1000, 31)
    dens = np.r_[np.diff(np.linspace(0, 100, 31)) * 0 + 100 / 30, 0.0]
    text = "Size Classes (µm)\tVolume Density (%)\n" + "\n".join(f"{x:.4f}\t{v:.6f}" for x, v in zip(sizes, dens))
    f = tmp_path / "ms3000.txt"
    f.write_bytes(text.encode("utf-16"))
    assert sniff(f) == "mastersizer_size_classes"
    p = read_psd(f).distributions()[0]
    assert p.n_classes == 30 and np.allclose(p.edges_um, sizes, rtol=1e-4)
    assert S.percentile(p, 50, "log") == pytest.approx(np.sqrt(1000), rel=1e-4)  # uniform in log: median at √1000
    bad = tmp_path / "ms3000_bad.txt"
    bad.write_bytes(text.rsplit("\t", 1)[0].encode("utf-16") + "\t1.5".encode("utf-16-le"))
    from labreduce.core.errors import InputError

    with pytest.raises(InputError, match="last size row"):
        read_psd(bad)


def test_two_column_decimal_comma_semicolon_cp1252(tmp_path):
    f = tmp_path / "plain.csv"
    f.write_bytes("Größe µm;Volumen %\n1,0;10,0\n2,0;40,0\n4,0;50,0\n8,0;0\n".encode("cp1252"))
    assert sniff(f) == "two_column_csv"
    d = read_psd(f)
    assert d.meta["encoding"] == "cp1252" and d.meta["decimal"] == ","
    p = d.distributions()[0]
    assert list(p.edges_um) == [1, 2, 4, 8] and np.allclose(p.fractions, [0.1, 0.4, 0.5])


def test_two_column_cumulative(tmp_path):
    f = tmp_path / "cum.csv"
    f.write_text("size_um,cumulative_passing_pct\n10,0\n20,25\n40,75\n80,100\n")
    p = read_psd(f).distributions()[0]
    assert list(p.edges_um) == [10, 20, 40, 80] and np.allclose(p.fractions, [0.25, 0.5, 0.25])
    assert S.percentile(p, 50, "linear") == pytest.approx(30.0)


def test_sieve_semicolon_decimal_comma(tmp_path):
    f = tmp_path / "sieb.csv"
    f.write_text("mesh_um;retained_g\n500;0\n355;12,5\n250;50,0\n180;30,0\npan;7,5\n")
    d = read_psd(f)
    p = d.distributions()[0]
    assert list(p.edges_um[:-1]) == [0, 180, 250, 355, 500]
    assert np.allclose(p.fractions, [0.075, 0.3, 0.5, 0.125, 0.0])
    assert d.records[0]["total_retained"] == pytest.approx(100.0)


def test_debris_psd_matches_the_pbm_helper():
    """labreduce.psd.debris and the PBM's own discretisation give the same class fractions."""
    pytest.importorskip("labreduce.pbm.hydro")
    from labreduce.pbm.hydro import debris_fractions
    from labreduce.psd.debris import THESIS_BETAS, debris_psd_fractions

    e = np.concatenate([[0.0], np.geomspace(1, 735, 82)])
    for beta, trunc in ((0.92, None), (0.3, 40.0)):
        a = debris_fractions(e * 1e-6, 1.64, 49.83, 3.07, 4.78, 80e-6, beta,
                             d_trunc=None if trunc is None else trunc * 1e-6)
        b = debris_psd_fractions(e, {**THESIS_BETAS, "beta": beta}, d_trunc_um=trunc)
        assert np.allclose(a, b, atol=1e-14)
