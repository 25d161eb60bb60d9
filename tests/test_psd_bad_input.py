"""Damaged and unknown PSD files give InputError and exit code 2 with a message saying what was expected.

The damaged files are made from the real exports in ../shared/data (copied into tmp_path, then broken)."""

import numpy as np
import pytest

from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.readers.psd import read_psd
from conftest import SHARED_DATA, need_shared

PSD_DIR = SHARED_DATA / "psd_exports"
pytestmark = need_shared

MALVERN = PSD_DIR / "paddy-r__PSD-Analyser__example1.csv"
XLE = PSD_DIR / "SKLEC-LAOLee__GS-Package__1_xc_min.xle"
LS = PSD_DIR / "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls"
M3 = PSD_DIR / "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV"


def _exit2(path, capsys, *needles):
    rc = main(["psd", "stats", str(path)])
    err = capsys.readouterr().err
    assert rc == 2, err
    assert err.startswith("labreduce: error:") and err.count("\n") == 1  # one line, no traceback
    for n in needles:
        assert n in err, err
    with pytest.raises(InputError):
        read_psd(path)
    return err


def _malvern_rows():
    lines = MALVERN.read_text().split("\n")
    return lines[:2], lines[2].split(","), lines[3:]


def _write_malvern(tmp_path, data_cells, name="bad.csv"):
    head, _, tail = _malvern_rows()
    f = tmp_path / name
    f.write_text("\n".join(head + [",".join(data_cells)] + tail))
    return f


def _class_slice():
    # columns 30..129 hold the 100 volume-% values (SOURCES.md §1)
    return slice(30, 130)


def test_truncated_mastersizer(tmp_path, capsys):
    f = tmp_path / "cut.csv"
    f.write_text(MALVERN.read_text().split("\n")[0] + "\n")
    _exit2(f, capsys, "size-edge row", "missing or short")


def test_truncated_utf16_camsizer(tmp_path, capsys):
    raw = XLE.read_bytes()
    f = tmp_path / "cut.xle"
    n = len(raw) // 2
    f.write_bytes(raw[: n + 1 - n % 2])  # odd byte count: a UTF-16 code unit is cut
    _exit2(f, capsys, "utf-16", "truncated")


def test_truncated_camsizer_on_a_character_boundary(tmp_path, capsys):
    raw = XLE.read_bytes()
    text = raw.decode("utf-16")
    cut = text[: text.index("\n", text.index("p3 [%]") + 5000)]
    f = tmp_path / "cut2.xle"
    f.write_bytes(cut.encode("utf-16"))
    _exit2(f, capsys, "p3", "100 %")


def test_truncated_ls_run_file(tmp_path, capsys):
    text = LS.read_bytes().decode("cp1252")
    f = tmp_path / "cut.$ls"
    f.write_bytes(text[: text.index("[SizeStats]")].encode("cp1252"))
    _exit2(f, capsys, "[end]")


def test_truncated_multisizer(tmp_path, capsys):
    text = M3.read_bytes().decode("ascii")
    lines = text.split("\r")
    f = tmp_path / "cut.#M3.CSV"
    f.write_bytes("\r".join(lines[:100]).encode("ascii"))  # no closing top-edge row
    _exit2(f, capsys, "top-edge row")


def test_wrong_encoding(tmp_path, capsys):
    # a UTF-8 BOM in front of cp1252 bytes that are not UTF-8
    f = tmp_path / "enc.csv"
    f.write_bytes(b"\xef\xbb\xbf" + "size_um,volume_pct\n1,0\n2,50\n4,50\n8,0\n\xb5m\xe9\n".encode("cp1252"))
    _exit2(f, capsys, "utf-8", "wrong encoding")


def test_binary_garbage(tmp_path, capsys):
    f = tmp_path / "noise.csv"
    f.write_bytes(bytes(np.random.default_rng(0).integers(0, 256, 3000, dtype=np.uint8)))
    rc = main(["psd", "stats", str(f)])
    assert rc == 2 and "expected" in capsys.readouterr().err


def test_shifted_header(tmp_path, capsys):
    _, cells, _ = _malvern_rows()
    shifted = cells[:29] + cells[30:130] + ["", cells[130]]  # the % values moved one column left
    f = _write_malvern(tmp_path, shifted)
    _exit2(f, capsys, "under the first size edge", "shifted")


def test_empty_distribution(tmp_path, capsys):
    _, cells, _ = _malvern_rows()
    c = list(cells)
    c[_class_slice()] = ["0"] * 100
    _exit2(_write_malvern(tmp_path, c), capsys, "sum to 0", "100 %")
    g = tmp_path / "tidy.csv"
    g.write_text("size_lo_um,size_hi_um,fraction\n")
    _exit2(g, capsys, "empty distribution")
    h = tmp_path / "sieve.csv"
    h.write_text("sieve_um,retained_g\n500,0\n250,0\npan,0\n")
    _exit2(h, capsys, "empty distribution")


def test_fractions_far_from_100(tmp_path, capsys):
    _, cells, _ = _malvern_rows()
    c = list(cells)
    c[_class_slice()] = [f"{0.5 * float(v):g}" for v in cells[_class_slice()]]
    _exit2(_write_malvern(tmp_path, c), capsys, "sum to 50", "expected a sum of 100 %")


def test_fractions_slightly_off_are_accepted_and_flagged(tmp_path):
    _, cells, _ = _malvern_rows()
    c = list(cells)
    c[_class_slice()] = [f"{0.99 * float(v):.8g}" for v in cells[_class_slice()]]
    d = read_psd(_write_malvern(tmp_path, c))
    assert any(fl.kind == "renormalised" for fl in d.flags)
    ref = read_psd(MALVERN).distributions()[0]
    assert np.allclose(d.distributions()[0].fractions, ref.fractions, rtol=1e-6)


def test_negative_fraction(tmp_path, capsys):
    _, cells, _ = _malvern_rows()
    c = list(cells)
    j = next(j for j in range(30, 130) if float(c[j]) > 1)
    c[j] = f"-{c[j]}"
    c[j + 1] = f"{float(c[j + 1]) + 2 * float(c[j][1:]):g}"  # keep the sum at 100 so only the sign is wrong
    _exit2(_write_malvern(tmp_path, c), capsys, "negative fraction", "fractions >= 0")


def test_non_numeric_cell_is_located(tmp_path, capsys):
    _, cells, _ = _malvern_rows()
    c = list(cells)
    c[80] = "n.d.x"
    err = _exit2(_write_malvern(tmp_path, c), capsys, "row 3", "not a number")
    assert "n.d.x" in err


def test_unknown_layout_says_what_was_looked_for(tmp_path, capsys):
    f = tmp_path / "other.csv"
    f.write_text("a,b,c\n1,2,3\n")
    _exit2(f, capsys, "unknown file layout", "Result Between User Sizes", "Multisizer")


def test_statistics_only_file_cannot_be_fitted(capsys):
    rc = main(["psd", "fit", str(PSD_DIR / "acebulsk__cariboo-lake__GS_ekmantest_Oct10.csv")])
    assert rc == 2 and "statistics only" in capsys.readouterr().err


def test_missing_file(capsys):
    rc = main(["psd", "stats", "/nonexistent/file.csv"])
    assert rc == 2 and "file not found" in capsys.readouterr().err


def test_multisizer_shifted_rows(tmp_path, capsys):
    lines = M3.read_bytes().decode("ascii").split("\r")
    i = next(k for k, ln in enumerate(lines) if ln.startswith("10,"))
    lines.pop(i)  # one bin row lost: the next lower edge no longer matches this centre
    f = tmp_path / "shift.#M3.CSV"
    f.write_bytes("\r".join(lines).encode("ascii"))
    _exit2(f, capsys, "geometric mean", "Diameter (Center)")


def _all_real_files():
    if not PSD_DIR.is_dir():
        return []
    return sorted([p for p in PSD_DIR.iterdir() if p.name != "SOURCES.md"] + list((SHARED_DATA / "sieve").glob("*.csv")))


@pytest.mark.parametrize("src", _all_real_files(), ids=lambda p: p.name[:40])
def test_damaged_copies_never_crash(tmp_path, src):
    """Every real file cut short or with one corrupted byte either reads or raises InputError (never another
    exception, which the CLI would report as an internal error)."""
    raw = src.read_bytes()
    rng = np.random.default_rng(len(raw))
    n = 3 if src.suffix == ".xlsx" else 8
    for k, frac in enumerate(np.linspace(0.05, 0.95, n)):
        i = int(len(raw) * frac)
        flipped = bytearray(raw)
        flipped[i] = (flipped[i] + int(rng.integers(1, 255))) % 256
        for data in (raw[:i], bytes(flipped)):
            f = tmp_path / f"x{k}{src.suffix}"
            f.write_bytes(data)
            try:
                for p in read_psd(f).distributions():
                    assert np.isclose(p.fractions.sum(), 1.0)
            except InputError:
                pass


def test_fit_with_too_few_classes(capsys):
    # three sieve classes leave two cumulative points inside 0.5-99.5 %: no model can be fitted
    rc = main(["psd", "fit", str(SHARED_DATA / "sieve" / "HannahBuckland__SwanseaCoulterLPS__sieve_data.csv")])
    err = capsys.readouterr().err
    assert rc == 2 and "no model could be fitted" in err and ">= 3 class edges" in err
