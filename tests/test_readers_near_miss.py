"""A file that is almost a known layout gets an error naming the layout it resembled and what is missing or
malformed (with the row), never a bare "unknown file layout" with the whole signature list."""
import pytest

from labreduce.cli.main import main
from labreduce.core.errors import InputError
from labreduce.readers import registry
from labreduce.readers.psd import read_psd
from tests.conftest import need_shared
from tests import psd_layouts as L

HORIBA = "meerestier__laserdiffraktometrie_korngroessen__all_quillow_samples.txt"
MS2000 = "paddy-r__PSD-Analyser__example1.csv"


def _err(path, capsys) -> str:
    rc = main(["psd", "stats", str(path)])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    with pytest.raises(InputError):
        read_psd(path)
    return err


def _no_signature_list(err):
    # the message names one layout, not every reader's signature
    sigs = [s for s in registry.signatures("psd") if s in err]
    assert len(sigs) <= 1, sigs
    assert "unknown file layout" not in err


@need_shared
def test_truncated_horiba_names_the_layout_and_the_row(shared_data, tmp_path, capsys):
    lines = (shared_data / "psd_exports" / HORIBA).read_bytes().split(b"\n")
    f = tmp_path / "cut.txt"
    f.write_bytes(b"\n".join(lines[:3]) + b"\n" + lines[3][: len(lines[3]) // 2])
    err = _err(f, capsys)
    assert "horiba_la950" in err and "row 4" in err and "of 92 classes" in err and "truncated" in err
    _no_signature_list(err)


@need_shared
def test_horiba_header_cut_before_its_table_resembles_horiba(shared_data, tmp_path, capsys):
    head = (shared_data / "psd_exports" / HORIBA).read_bytes().split(b"\n")[0]
    f = tmp_path / "head.txt"
    f.write_bytes(head[: len(head) // 2])
    err = _err(f, capsys)
    assert "resembles the horiba_la950" in err and "'UnderSize(%)'" in err and "Diameter(µm)" in err
    _no_signature_list(err)


@need_shared
def test_mastersizer_without_its_table_or_its_result_header(shared_data, tmp_path, capsys):
    rows = (shared_data / "psd_exports" / MS2000).read_bytes().split(b"\n")
    f = tmp_path / "notable.csv"
    f.write_bytes(rows[0] + b"\n")
    err = _err(f, capsys)
    assert "mastersizer_csv" in err and "row 2" in err and "size-edge row" in err
    g = tmp_path / "noresult.csv"
    g.write_bytes(rows[0].replace(b"Result Between User Sizes", b"") + b"\n" + rows[2])
    err = _err(g, capsys)
    assert "resembles the mastersizer_csv" in err and "missing 'Result Between User Sizes'" in err
    _no_signature_list(err)


def test_generated_layouts_cut_short_name_their_layout(tmp_path, capsys):
    # every generated layout, cut at 60 % of its bytes, is named (resembled or read as) in the error
    for name, write in L.WRITERS.items():
        f = write(tmp_path / f"{name}.txt")
        raw = f.read_bytes()
        cut = tmp_path / f"{name}_cut.txt"
        cut.write_bytes(raw[: (len(raw) * 3 // 5) // 2 * 2])  # even: UTF-16 stays decodable
        rc = main(["psd", "stats", str(cut)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1, (name, err)
        assert L.FORMAT[name] in err, (name, err)


def test_a_file_like_nothing_still_lists_the_signatures(tmp_path):
    f = tmp_path / "x.csv"
    f.write_text("colour,taste,smell\nred,sweet,none\n")
    with pytest.raises(InputError, match="unknown file layout"):
        read_psd(f)
    assert registry.resemblance(registry.sample_of(f), "psd") == []


def test_resemblance_ranks_by_share_of_marks(tmp_path):
    f = tmp_path / "r.txt"
    f.write_text("Record Number\tSample Name\tDx (10)\tDx (90)\n")
    best = registry.resemblance(registry.sample_of(f), "psd")[0]
    assert best[1].name == "mastersizer_result_table" and "Dx (50)" in best[3]


@pytest.mark.parametrize("name", sorted(L.WRITERS))
def test_hostile_variants_of_every_generated_layout_exit_2(tmp_path, capsys, name):
    raw = L.WRITERS[name](tmp_path / f"{name}.txt").read_bytes()
    mid = len(raw) // 2 // 2 * 2
    variants = {
        "empty": b"",
        "nul_inside": raw[:mid] + b"\x00\x00\x00" + raw[mid:],
        "odd_cut": raw[: mid + 1],  # UTF-16 cut inside a character, others cut inside a line
        "binary_tail": raw[:mid] + bytes(range(256)),
        "utf16_of_latin1": raw.decode("latin-1").encode("utf-16"),  # wrong encoding round trip
    }
    for kind, data in variants.items():
        f = tmp_path / f"{name}_{kind}.txt"
        f.write_bytes(data)
        rc = main(["psd", "stats", str(f)])
        err = capsys.readouterr().err
        if kind == "utf16_of_latin1" and rc == 0:
            continue  # a text layout re-encoded as UTF-16 with a BOM is still that layout, read by content
        assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, (name, kind, rc, err)
