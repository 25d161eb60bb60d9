"""Property-based tests of the data-entry reader: corruptions give InputError only, never another exception."""
import io
import string

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from labreduce.core.errors import InputError
from labreduce.kinds.impact import SCHEMA, reduce
from labreduce.readers.workbook import read_workbook
from test_impact_bad_input import BASE_RUNS, make_book

FAST = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _try(fn):
    try:
        fn()
    except InputError as e:
        assert str(e)  # a message, located
        return "error"
    return "ok"


@FAST
@given(data=st.binary(max_size=400))
def test_random_bytes_as_csv_sheet(tmp_path_factory, data):
    d = make_book(tmp_path_factory.mktemp("b"))
    (d / "runs.csv").write_bytes(data)
    _try(lambda: reduce(d))


@FAST
@given(data=st.binary(max_size=400))
def test_random_bytes_as_xlsx(tmp_path_factory, data):
    f = tmp_path_factory.mktemp("x") / "book.xlsx"
    f.write_bytes(b"PK\x03\x04" + data if data[:1] == b"\x00" else data)
    assert _try(lambda: reduce(f)) == "error"


cells = st.one_of(st.text(alphabet=string.printable, max_size=8), st.floats(allow_nan=True, allow_infinity=True),
                  st.integers(-10**6, 10**6), st.just(""))


@FAST
@given(row=st.integers(0, len(BASE_RUNS) - 1), col=st.sampled_from(list(BASE_RUNS.columns)), value=cells)
def test_random_cell_corruption(tmp_path_factory, row, col, value):
    r = BASE_RUNS.copy().astype(object)
    r.loc[row, col] = value
    d = make_book(tmp_path_factory.mktemp("c"), runs=r)
    _try(lambda: reduce(d))


@FAST
@given(drop=st.lists(st.sampled_from(list(BASE_RUNS.columns)), max_size=3, unique=True),
       perm=st.permutations(list(range(len(BASE_RUNS.columns)))))
def test_swapped_and_missing_columns(tmp_path_factory, drop, perm):
    r = BASE_RUNS.iloc[:, perm].drop(columns=drop)
    d = make_book(tmp_path_factory.mktemp("s"), runs=r)
    outcome = _try(lambda: reduce(d))
    required = {c.header for c in SCHEMA.sheet("runs").columns if c.required}
    if set(drop) & required:
        assert outcome == "error"


@FAST
@given(scale=st.sampled_from([("g", 1.0), ("mg", 1e3), ("kg", 1e-3)]))
def test_mass_unit_in_headers_does_not_change_extents(tmp_path_factory, scale):
    unit, f = scale
    r = BASE_RUNS.copy()
    for c in ("m_feed", "m_mother", "m_debris"):
        r[f"{c}_{unit}"] = r.pop(f"{c}_g") * f
    a = reduce(make_book(tmp_path_factory.mktemp("u")))
    b = reduce(make_book(tmp_path_factory.mktemp("v"), runs=r))
    assert list(b.runs["R"]) == pytest.approx(list(a.runs["R"]), rel=1e-9)
