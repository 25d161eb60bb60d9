"""The reader registry (labreduce.readers.registry): filled by the reader modules themselves, asked by priority,
its signatures are the error message, its percentile conventions are the instruments' own."""
from pathlib import Path

import pytest

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSDData, tidy_table
from labreduce.readers import registry
from labreduce.readers.dem import iter_stream
from labreduce.readers.psd import READERS, native_interpolation, read_psd, sniff


def test_every_family_is_filled_by_its_modules():
    fams = {r.family for r in registry.members()}
    assert {"psd", "dem", "indentation"} <= fams
    psd = registry.members("psd")
    assert list(READERS) == [r.name for r in psd]
    for r in psd:
        assert r.read.__module__.startswith("labreduce.readers.psd."), r.name
        assert r.sniff is not None and r.signature and r.percentiles in registry.PERCENTILE_CONVENTIONS
    for fam in fams:
        prio = [r.priority for r in registry.members(fam)]
        assert len(prio) == len(set(prio)), f"two {fam} readers share a priority: the order would be by name"


def test_unknown_layout_lists_every_signature(tmp_path):
    f = tmp_path / "x.csv"
    f.write_text("colour,taste,smell\nred,sweet,none\n")
    with pytest.raises(InputError, match="unknown file layout") as e:
        sniff(f)
    for sig in registry.signatures("psd"):
        assert sig in str(e.value)


def test_native_percentiles_are_declared_by_the_readers():
    # the conventions the agreement tests established (docs/psd.md): Mastersizer 2000 smooth, LS/Multisizer/CAMSIZER
    # linear, Horiba log; each is declared once, by its reader, and read_psd stamps it into the data
    expected = {"mastersizer_csv": "pchip", "mastersizer_xlsx": "pchip", "mastersizer_size_classes": "pchip",
                "ls_run": "linear", "ls_report": "linear", "ls_xlsx": "linear", "multisizer": "linear",
                "camsizer_xle": "linear"}
    for fmt, interp in expected.items():
        assert registry.native_percentiles(fmt) == interp, fmt
    assert registry.native_percentiles("horiba_la950") == "log"
    assert registry.native_percentiles("no such format") == "linear"


def test_a_new_member_registers_itself_and_is_sniffed_first(tmp_path, monkeypatch):
    monkeypatch.setattr(registry, "_READERS", dict(registry._READERS))

    @registry.register("toy_export", family="psd", priority=1, percentiles="log",
                       signature="first line 'TOY'", sniff=lambda s: s.first == "TOY")
    def read_toy(path):
        return PSDData(tidy_table([1.0, 2.0, 4.0], [1.0, 1.0]), {"format": "toy_export", "records": []})

    f = tmp_path / "a.csv"
    f.write_text("TOY\n1,2\n")
    assert sniff(f) == "toy_export" and "toy_export" in READERS
    d = read_psd(f)
    assert d.distributions()[0].n_classes == 2 and native_interpolation(d) == "log"
    # the convention travels with the data: percentiles "auto" take the reader's, not a table kept elsewhere
    from labreduce.psd.samples import resolve_interpolation
    assert d.meta["percentiles"] == "log" and resolve_interpolation(d, "auto") == "log"
    with pytest.raises(ValueError, match="twice"):
        registry.register("toy_export", family="psd", priority=2, signature="", sniff=None)(lambda p: None)


def test_forced_unknown_format_names_the_known_ones(tmp_path):
    f = tmp_path / "a.csv"
    f.write_text("size_um,volume_percent\n10,100\n")
    with pytest.raises(InputError) as e:
        read_psd(f, format="nonsense")
    assert "bed_psd_csv" in str(e.value) and "horiba_la950" in str(e.value)


def test_dem_reader_is_chosen_by_content(tmp_path):
    from labreduce.readers.dem import SimulationMeta

    csv = tmp_path / "collisions.dump"  # a CSV whatever the name says
    csv.write_text("time,type,vn,vt\n0.1,pw,1.0,0.5\n0.2,pp,2.0,0.1\n")
    assert registry.match(registry.sample_of(csv, head_bytes=64), "dem").name == "dem_csv"
    meta = SimulationMeta(name="s", folder=tmp_path)
    assert [list(c["vn"]) for c in iter_stream(csv, "collisions", meta)] == [[1.0], [2.0]]  # one chunk per time
    dump = tmp_path / "collisions.csv"
    dump.write_text("ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n0\nITEM: ENTRIES c_1[1]\n")
    assert registry.match(registry.sample_of(dump, head_bytes=16), "dem").name == "liggghts_dump"


def test_indentation_export_is_recognised():
    root = Path(__file__).resolve().parents[1] / "raw_data" / "characterisation"
    curve = next((root / "indentation").rglob("*.csv"))
    assert registry.match(registry.sample_of(curve), "indentation").name == "indentation_text"
    assert registry.match(registry.sample_of(root / "edx" / "edx.csv"), "indentation") is None
