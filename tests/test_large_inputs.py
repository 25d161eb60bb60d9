"""Large inputs are read in bounded memory (tracemalloc peak; loose, honest bounds, no timing asserts: the seconds
are printed by benchmarks/large_inputs.py).

* a 10-year twice-daily jet weighing log (7305 rows, CSV sheets): the workbook reader and the weighing checks
  stay under 60 MB for a 0.4 MB log;
* a Mastersizer wide CSV: memory grows linearly with the record count (1000 records use less than 2.5 times the
  peak of 500) and stays under 40 times the file size (the benchmark reads 10 000 records);
* a ~50 MB file of random bytes given to the PSD reader is refused (exit 2 message) holding at most ~2 copies of
  the file; ~50 MB of random bytes named .xlsx is refused before openpyxl sees it.

A ~50 MB data-entry CSV sheet (400 000 impact runs) is in the benchmark only: it takes minutes.
"""
from __future__ import annotations

import importlib.util
import tracemalloc

import pytest

from conftest import ROOT, need_shared
from labreduce.core.errors import InputError

_spec = importlib.util.spec_from_file_location("large_inputs", ROOT / "benchmarks" / "large_inputs.py")
L = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(L)


def _peak_mb(fn):
    tracemalloc.start()
    try:
        out = fn()
        peak = tracemalloc.get_traced_memory()[1] / 1e6
    finally:
        tracemalloc.stop()
    return out, peak


@pytest.fixture(scope="module")
def weighing_log(tmp_path_factory):
    return L.write_weighing_log(tmp_path_factory.mktemp("log") / "book", years=10.0, fmt="csv")


def test_ten_year_weighing_log_is_read_in_bounded_memory(weighing_log):
    from labreduce.kinds.jet.schema import SCHEMA, validate_weighings
    from labreduce.readers.workbook import read_workbook

    size_mb = sum(p.stat().st_size for p in weighing_log.iterdir()) / 1e6
    w, peak = _peak_mb(lambda: validate_weighings(read_workbook(weighing_log, SCHEMA)["weighings"]))
    assert len(w) == 7305   # 10 x 365.25 days, twice a day
    assert size_mb < 1.0
    assert peak < 60.0, peak


def test_ten_year_weighing_log_reduces_or_is_refused(weighing_log):
    """Many jet segments over ten years: reduced, or refused as bad input (it once raised ValueError from an empty
    power-law fit inside the steady-state sensitivity table)."""
    from labreduce import kinds

    try:
        kinds.get("jet").reduce(weighing_log)
    except InputError:
        pass


@need_shared  # the large file is built from a real Mastersizer export's layout in ../shared/data
def test_mastersizer_records_memory_is_linear(tmp_path):
    from labreduce.readers.psd import read_psd

    peaks = {}
    for n in (500, 1000):
        p = L.write_mastersizer_csv(tmp_path / f"ms_{n}.csv", n)
        data, peaks[n] = _peak_mb(lambda p=p: read_psd(p))
        assert len(data.records) == n
        assert len(data.distributions()) == n
        assert peaks[n] < 40 * p.stat().st_size / 1e6, (n, peaks[n])
    assert peaks[1000] < 2.5 * peaks[500], peaks


def test_huge_binary_file_is_refused_in_bounded_memory(tmp_path, capsys):
    from labreduce.readers.psd import read_psd

    p = L.write_random_bytes(tmp_path / "huge.csv", mb=50)
    with pytest.raises(InputError) as e:
        _peak_mb(lambda: read_psd(p))
    assert "huge.csv" in str(e.value)
    tracemalloc.start()
    try:
        read_psd(p)
    except InputError:
        pass
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    assert peak < 2.2 * 52.5, peak


def test_huge_xlsx_that_is_random_bytes_is_refused(tmp_path, capsys):
    from conftest import run_cli

    p = L.write_random_bytes(tmp_path / "huge.xlsx", mb=50)
    code, _, err = run_cli("reduce", "impact", p, capsys=capsys)
    assert code == 2, err
    assert "huge.xlsx" in err and "not a valid .xlsx" in err
