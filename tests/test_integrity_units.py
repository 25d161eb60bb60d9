"""Issue 18, denial of service: every unit string from an input passes the unit grammar
(:func:`labreduce.core.units.check_unit_string`) before pint, which would evaluate ``(9**9**9)`` for ever."""
from __future__ import annotations

import signal
from contextlib import contextmanager

import pytest

from labreduce.core.errors import InputError
from labreduce.core.units import check_quantity_string, check_unit_string, ureg
from labreduce.kernels.units import parse_dimension, unit_factor
from labreduce.readers.dem.columns import FIELD_SI, _unit_factor
from labreduce.readers.dem.regions import _length
from labreduce.readers.dem.simulation import quantity
from labreduce.readers.indentation import _unit_or_none

HOSTILE = ["(9**9**9)", "9**9**9 m", "m**999999", "((((((m))))))", "m+1", "1e308 m", "m" * 100, "__import__",
           "m; s", "2*m", "m**(1/2)", "s^9^9"]
GOOD = ["m/s", "kg/m^3", "m^2/J", "1/s", "kg m/s^2", "kg*m**-1", "(kg m)/(s^2)", "um", "µm", "degC", "J/m²",
        "kg/m³", "m⁻¹", "kg/(m*s)", "%", "mN", "nm", "kg*s^0.825806*m^-1.88709"]


@contextmanager
def time_limit(seconds: int = 5):
    def boom(*a):
        raise TimeoutError("hung")
    old = signal.signal(signal.SIGALRM, boom)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize("text", GOOD)
def test_ordinary_units_pass_the_grammar_and_pint_agrees(text):
    assert check_unit_string(text) == text.strip()
    ureg.Unit(text)  # every unit the grammar lets through is one pint reads


@pytest.mark.parametrize("text", HOSTILE)
def test_arithmetic_in_a_unit_is_refused_before_pint(text):
    with time_limit():
        with pytest.raises(InputError, match="unit"):
            check_unit_string(text)
        with pytest.raises(Exception):
            unit_factor(text)
        with pytest.raises(Exception):
            parse_dimension(text)
        assert _unit_or_none(text) is None
        with pytest.raises(InputError):
            quantity(f"3 {text}", "m", "sim.toml", "particle_diameter")
        with pytest.raises(InputError):
            _length(f"3 {text}", "m", "regions.toml", "r")


def test_quantities_are_split_without_evaluation():
    assert check_quantity_string("300 um") == (300.0, "um")
    assert check_quantity_string("-2.5e-3 m") == (-2.5e-3, "m")
    assert check_quantity_string("5") == (5.0, "")
    for bad in ("9**9**9", "3 + 4 m", "1e99999 m", "nan m", "", "3 (9**9**9)"):
        with time_limit(), pytest.raises(InputError):
            check_quantity_string(bad)


def test_a_dem_column_unit_with_arithmetic_is_an_input_error():
    with time_limit(), pytest.raises(InputError):
        _unit_factor("(9**9**9)", next(iter(FIELD_SI)), "c.csv", "v [(9**9**9)]")


def test_a_large_csv_is_streamed_and_stopped_at_the_row_limit(tmp_path, monkeypatch):
    from labreduce.readers import workbook as W

    p = tmp_path / "runs.csv"
    body = "run_id;m_feed_g\n" + "".join(f"r{i};{i},5\n" for i in range(50))
    p.write_text(body, encoding="utf-8")
    whole = W._csv_rows(p)
    monkeypatch.setattr(W, "STREAM_CSV_BYTES", 0)
    assert W._csv_rows(p) == whole  # the streamed read gives the same rows
    monkeypatch.setattr(W, "MAX_ROWS", 20)
    with open(p, "ab") as f:  # past the limit: bytes a whole read would trip over first
        f.write(b"\x00\x00" * 1000)
    with pytest.raises(InputError, match="more than 20 rows"):
        W._csv_rows(p)


def test_deep_nesting_and_huge_integers_in_kernel_and_toml_files_are_input_errors(tmp_path):
    from labreduce.kernels.format import load
    from labreduce.readers.dem.regions import load_regions

    for name, text in (("deep.json", "[" * 200_000), ("digits.json", '{"kernels": [' + "9" * 400 + "]}")):
        (tmp_path / name).write_text(text)
        with time_limit(), pytest.raises(InputError) as e:
            load(tmp_path / name)
        assert name in str(e.value)
    for name, text in (("deep.toml", "a = " + "[" * 5000), ("digits.toml", "a = " + "9" * 400)):
        (tmp_path / name).write_text(text)
        with time_limit(), pytest.raises(InputError) as e:
            load_regions(tmp_path / name)
        assert name in str(e.value)


def test_every_kernel_file_read_is_validated_against_the_schema_naming_the_field(tmp_path):
    """``created`` of the wrong type passes the hand-written checks; only the JSON schema (jsonschema, a runtime
    dependency) sees it, and reading the file refuses it naming the field."""
    import json

    from labreduce.kernels.format import dump, load
    from labreduce.kernels.thesis import thesis_kernels

    p = tmp_path / "k.json"
    dump(thesis_kernels(), p)
    load(p)  # the file as written is valid
    doc = json.loads(p.read_text())
    doc["created"] = 5
    p.write_text(json.dumps(doc))
    with pytest.raises(InputError) as e:
        load(p)
    assert "field 'created'" in str(e.value) and "schema" in str(e.value)
