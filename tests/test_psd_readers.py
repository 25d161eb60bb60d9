"""Readers of the real exports in ../shared/data/psd_exports and ../shared/data/sieve (see their SOURCES.md)."""
from pathlib import Path

import numpy as np
import pytest

from labreduce.readers.psd import READERS, read_psd, sniff
from labreduce.psd import stats as S
from conftest import SHARED_DATA, need_shared

PSD_DIR = SHARED_DATA / "psd_exports"
SIEVE_DIR = SHARED_DATA / "sieve"

EXPECTED_FORMAT = {
    "paddy-r__PSD-Analyser__example1.csv": "mastersizer_csv",
    "paddy-r__PSD-Analyser__HO16.csv": "mastersizer_csv",
    "paddy-r__PSD-Analyser__example2.xlsx": "mastersizer_xlsx",
    "paddy-r__PSD-Analyser__mixed_honite_from_sorby_column.xlsx": "mastersizer_xlsx",
    "acebulsk__cariboo-lake__GS_ekmantest_Oct10.csv": "mastersizer_result_table",
    "SKLEC-LAOLee__GS-Package__1_xc_min.xle": "camsizer_xle",
    "SKLEC-LAOLee__GS-Package__test_AllData_20240729195152.csv": "gs_package_results",
    "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV": "multisizer",
    "masseygeo__GrainPy__FS21_001.xlsx": "ls_xlsx",
    "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls": "ls_run",
    "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.txt": "ls_report",
    "meerestier__laserdiffraktometrie_korngroessen__all_quillow_samples.txt": "horiba_la950",
    "DarioMiroli__Multisizer_Analyser__BEADS_1.54um_Diameter_PBS_05.#m4.XLS": "multisizer4",
}
SIEVE_FORMAT = {
    "Gavin987__grainsizeR__grain.long.csv": "sieve_long",
    "HannahBuckland__SwanseaCoulterLPS__sieve_data.csv": "sieve",
    "lornearnold__minimal_discrete_match__sieve_data.csv": "sieve",
    "reallyTG__typeR__geotech_grainSize_example.csv": "sieve",
    "sthanhe__ParticleDispersion__particleSize_GRANUSIL7020.csv": "sieve",
}

pytestmark = need_shared


def test_every_export_is_known_and_sniffed_by_content():
    files = sorted(p.name for p in PSD_DIR.iterdir() if p.name != "SOURCES.md")
    assert files == sorted(EXPECTED_FORMAT)
    for name, fmt in EXPECTED_FORMAT.items():
        assert sniff(PSD_DIR / name) == fmt, name
        assert fmt in READERS


def test_sniffing_ignores_the_extension(tmp_path):
    # the UTF-16 result table has a .csv name; the .xle is sniffed from the size table, not the suffix
    for name in ("SKLEC-LAOLee__GS-Package__1_xc_min.xle", "acebulsk__cariboo-lake__GS_ekmantest_Oct10.csv",
                 "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls"):
        dest = tmp_path / "renamed.dat"
        dest.write_bytes((PSD_DIR / name).read_bytes())
        assert sniff(dest) == EXPECTED_FORMAT[name]


@pytest.mark.parametrize("name", sorted(EXPECTED_FORMAT))
def test_tidy_table_and_fractions(name):
    d = read_psd(PSD_DIR / name)
    assert list(d.table.columns) == ["size_lo_um", "size_hi_um", "fraction", "basis", "record"]
    assert d.records, "every file yields at least one record"
    for (rec, basis), g in d.table.groupby(["record", "basis"]):
        assert basis in ("q0", "q1", "q2", "q3")
        assert np.isclose(g["fraction"].sum(), 1.0)
        assert (g["fraction"] >= 0).all()
        assert np.all(g["size_hi_um"].to_numpy() > g["size_lo_um"].to_numpy())


def test_mastersizer_csv_two_encodings_give_the_same_result():
    a = read_psd(PSD_DIR / "paddy-r__PSD-Analyser__example1.csv")
    b = read_psd(PSD_DIR / "paddy-r__PSD-Analyser__HO16.csv")
    pa, pb = a.distributions()[0], b.distributions()[0]
    assert pa.n_classes == 100
    assert np.allclose(pa.edges_um, pb.edges_um, rtol=1e-6)
    assert np.allclose(pa.fractions, pb.fractions)
    assert pa.edges_um[0] == pytest.approx(0.01) and pa.edges_um[-1] == pytest.approx(10000)
    ra, rb = a.records[0], b.records[0]
    assert ra["operator"] == "Dave" and rb["operator"] == "prese"
    assert ra["date"] == "2011-08-22T09:49:00" and rb["date"] == "2011-08-22T09:49:26"
    assert rb["obscuration_pct"] == pytest.approx(12.26) and rb["residual_pct"] == pytest.approx(0.828)
    assert rb["reported"]["d43_um"] == pytest.approx(77.278)
    assert rb["optical_model"] == "General purpose (spherical)" and rb["dispersant"] == "Water"


def test_mastersizer_xlsx_column_sets_located_by_header():
    a = read_psd(PSD_DIR / "paddy-r__PSD-Analyser__example2.xlsx")
    r0 = a.records[0]
    assert r0["name"] == "Honite 12" and r0["date"].startswith("2012-01-06T13:13")
    assert r0["reported"]["dv10_um"] == pytest.approx(153.126)
    # every result row with a distribution is read, across the repeated header blocks
    assert len(a.records) == 165
    b = read_psd(PSD_DIR / "paddy-r__PSD-Analyser__mixed_honite_from_sorby_column.xlsx")
    names = [r["name"] for r in b.records]
    assert names[0] == "S1 - Average" and "s16" not in names  # 'Not enough sample' rows are skipped ...
    assert any(f.kind == "skipped" and "s16" in f.message for f in b.flags)  # ... and flagged
    assert b.records[0]["result_range_max_um"] == 2000
    assert b.records[0]["particle_name"] == "Glass-soda lime"


def test_ms3000_result_table_statistics_only():
    d = read_psd(PSD_DIR / "acebulsk__cariboo-lake__GS_ekmantest_Oct10.csv")
    assert d.meta["encoding"].startswith("utf-16")
    assert d.table.empty and d.distributions() == []
    r1 = d.records[0]
    assert r1["record"] == 1 and r1["name"] == "Cariboo_2017_SOP"
    assert (r1["obscuration_pct"], r1["residual_pct"], r1["weighted_residual_pct"]) == (9.84, 0.52, 0.49)
    assert [r1["reported"][f"dx{n}_um"] for n in (10, 25, 50, 75, 90)] == [3.27, 5.96, 12.0, 26.1, 78.9]
    assert r1["reported"]["modes_um"] == [11.1, 0.715]
    avg = d.records[5]
    assert avg["average"] and avg["name"] == "Average of 'Cariboo_2017_SOP'"
    # the software averages distributions, not Dx values: the mean of records 1-5 is close, not equal
    for n in (10, 25, 50):
        mean = np.mean([r["reported"][f"dx{n}_um"] for r in d.records[:5]])
        assert mean == pytest.approx(avg["reported"][f"dx{n}_um"], rel=0.05)


def test_camsizer_reader_and_metadata():
    d = read_psd(PSD_DIR / "SKLEC-LAOLee__GS-Package__1_xc_min.xle")
    assert d.meta["encoding"].startswith("utf-16")
    p3 = d.distributions("q3")[0]
    assert p3.n_classes == 202 and p3.edges_um[0] == 0 and p3.edges_um[-1] == 1e6
    r = d.records[0]["reported"]
    assert r["x50_um"] == 367.27 and r["span"] == 1.470 and r["rrsb_n"] == 2.063 and r["x95_um"] == 1159.06
    assert len(d.distributions("q0")) == 1


def test_multisizer_counts_and_volume_consistency():
    d = read_psd(PSD_DIR / "JessCG__MS3__Silikers_test_30_2012-06-14.#M3.CSV")
    rec = d.records[0]
    assert rec["total_count"] == 403464 and rec["aperture_um"] == 30 and rec["kd"] == pytest.approx(43.596)
    assert rec["control_mode"].startswith("Time,")  # a quoted field holding a comma
    p0, p3 = d.distributions("q0")[0], d.distributions("q3")[0]
    assert p0.n_classes == 256 and p0.edges_um[-1] == pytest.approx(27.1)
    # volume % ∝ count · d_centre³ (geometric centre), within 0.1 %
    conv = S.convert_basis(p0, "q3")
    big = p3.fractions > 1e-4
    assert np.allclose(conv.fractions[big], p3.fractions[big], rtol=1e-3)


def test_ls13320_xlsx():
    d = read_psd(PSD_DIR / "masseygeo__GrainPy__FS21_001.xlsx")
    p = d.distributions()[0]
    assert p.n_classes == 92
    assert p.edges_um[0] == pytest.approx(0.375198) and p.edges_um[-2] == pytest.approx(1821.89)
    assert p.edges_um[-1] == 2000
    r = d.records[0]
    assert r["optical_model"] == "Fraunhofer.rf780z" and r["obscuration_pct"] == 12 and r["name"] == "FS21_001"


def test_ls230_run_file_and_its_text_report():
    run = read_psd(PSD_DIR / "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.$ls")
    rep = read_psd(PSD_DIR / "HannahBuckland__SwanseaCoulterLPS__MZTEST02_MZPB_03.txt")
    p = run.distributions()[0]
    assert p.n_classes == 116 and p.edges_um[0] == pytest.approx(0.03999) and p.edges_um[-1] == 2000
    assert run.records[0]["raw_sum"] == pytest.approx(3234.55, abs=0.01)
    a, b = run.records[0]["reported"], rep.records[0]["reported"]
    for k in ("mean_um", "median_um", "sd_um", "skewness", "kurtosis", "d10_um", "d90_um"):
        assert a[k] == pytest.approx(b[k], rel=2e-3), k  # the report prints 4 significant figures
    # % finer printed at 1, 10, 100 µm follows from the run file's distribution (printed to 3 s.f.)
    from labreduce.psd.distribution import cumulative_at

    Q = cumulative_at(p, [1.0, 10.0, 100.0], "linear") * 100
    assert Q == pytest.approx([1.87, 14.4, 70.8], rel=5e-3)
    # Specific Surf. Area 6550 cm²/ml = 6 / D[3,2]
    from labreduce.core.units import convert

    assert convert(S.specific_surface_area(p), "m^2/m^3", "cm^2/ml") == pytest.approx(b["ssa_cm2_ml"], rel=1e-3)


# ------------------------------------------------------------------------------------------------ sieves

def test_all_sieve_files_read():
    files = sorted(f.name for f in SIEVE_DIR.glob("*.csv"))
    assert files == sorted(SIEVE_FORMAT)
    for name, fmt in SIEVE_FORMAT.items():
        assert sniff(SIEVE_DIR / name) == fmt, name
        d = read_psd(SIEVE_DIR / name)
        assert d.meta["format"] == fmt
        assert d.distributions()


def test_sieve_granusil_reference_mean():
    d = read_psd(SIEVE_DIR / "sthanhe__ParticleDispersion__particleSize_GRANUSIL7020.csv")
    p = d.distributions()[0]
    assert p.edges_um[0] == 0 and list(p.edges_um[1:-1]) == [53, 75, 106, 150, 212, 300, 425]
    # the source's formula: Σ resid · (mean of this mesh and the next coarser) = D[4,3] with arithmetic centres
    assert S.d43(p, centre="arithmetic") == pytest.approx(174.494, abs=5e-4)
    # harmonic (Sauter-type) mean on the same class sizes, from SOURCES.md
    assert S.d32(p, centre="arithmetic") == pytest.approx(159.26, abs=0.01)


def test_sieve_wide_phi_with_pan():
    d = read_psd(SIEVE_DIR / "HannahBuckland__SwanseaCoulterLPS__sieve_data.csv")
    assert len(d.records) == 16 and d.records[0]["name"] == "STV0002"
    p = d.distributions()[0]
    assert p.edges_um[0] == 0
    assert p.edges_um[1] == pytest.approx(125.0) and p.edges_um[2] == pytest.approx(1000 * 2 ** -2.5)
    assert d.records[0]["total_retained"] == pytest.approx(0.67 + 0.11 + 0.74)
    assert p.fractions[0] == pytest.approx(0.74 / 1.52)  # the pan


def test_sieve_percent_passing_round_trip():
    d = read_psd(SIEVE_DIR / "lornearnold__minimal_discrete_match__sieve_data.csv")
    p = d.distributions()[0]
    from labreduce.psd.distribution import cumulative_at

    sizes = np.array([0.076, 0.11, 0.15, 0.25, 0.43, 0.85, 2.40]) * 1000
    assert cumulative_at(p, sizes) * 100 == pytest.approx([3.86, 5.14, 15.27, 60.13, 81.35, 93.40, 100.0])


def test_sieve_astm_designations():
    d = read_psd(SIEVE_DIR / "reallyTG__typeR__geotech_grainSize_example.csv")
    p = d.distributions()[0]
    assert list(np.round(p.edges_um[1:-1])) == [75, 106, 425, 850, 2000, 4750, 9500]
    assert p.fractions[-1] == pytest.approx(1 - 0.9572)  # retained above 3/8 in


def test_cu_cc_definition(tmp_path):
    # SOURCES.md (sieve §4): D60 = 0.10, D30 = 0.03, D10 = 0.002 mm -> Cu = 50, Cc = 4.5
    f = tmp_path / "g.csv"
    f.write_text("sieve_size_mm,percent_passing\n0.001,5\n0.002,10\n0.03,30\n0.10,60\n1.0,100\n")
    p = read_psd(f).distributions()[0]
    cu, cc = S.coefficient_of_uniformity(p)
    assert cu == pytest.approx(50) and cc == pytest.approx(4.5)


def test_excel_serial_and_text_dates():
    from labreduce.readers.psd.malvern import parse_date

    assert parse_date(40914.55097) == "2012-01-06T13:13:23"  # SOURCES.md §2: 40914.55097 = 2012-01-06 13:13
    assert parse_date("22 August 2011 09:49:26") == "2011-08-22T09:49:26"
    assert parse_date("22/08/2011 09:49") == "2011-08-22T09:49:00"


def test_generated_examples_are_reproducible(tmp_path):
    import importlib.util

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("generate_psd", root / "scripts" / "generate_psd.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(tmp_path)
    for f in sorted(tmp_path.iterdir()):
        committed = root / "raw_data" / "psd" / f.name
        assert committed.read_bytes() == f.read_bytes(), f.name
        p = read_psd(f).distributions()[0]
        assert p.edges_um[-1] == pytest.approx(3500) and p.cumulative()[np.searchsorted(p.hi, 80.0)] == \
            pytest.approx(1.0)
