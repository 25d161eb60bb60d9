"""Issue 18, must hold: a property test mutating each workbook kind cell by cell. Whatever one cell holds (text,
huge, tiny, negative or non-finite numbers, formulas, dates, blanks, math text, long names), ``labreduce reduce``
ends in exit 0 or exit 2, never 1 (a traceback), never a hang (a per-input time limit). Derandomised: the same
few examples every run (settings profile ``integrity18``)."""
from __future__ import annotations

import copy
import signal
from datetime import datetime

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import RAW, run_cli
from integrity_helpers import save_rows, sheet_rows

settings.register_profile("integrity18", derandomize=True, max_examples=5, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                 HealthCheck.differing_executors])
PROFILE = settings.get_profile("integrity18")
TIME_LIMIT_S = 60  # per input, generous for a loaded machine; a hang (pint evaluating 9**9**9) never ends


def _trim_impact(rows):
    rows["runs"] = rows["runs"][:13]
    return rows


def _trim_cyclone(rows):
    keep = {r[0] for r in rows["conditions"][1:3]}
    rows["conditions"] = rows["conditions"][:3]
    rows["passes"] = rows["passes"][:1] + [r for r in rows["passes"][1:] if r[0] in keep]
    rows["schumann"] = rows["schumann"][:1]
    return rows


KINDS = {
    "impact": (RAW / "impact" / "impact_F-CLC_nonwashed.xlsx", _trim_impact),
    "cyclone": (RAW / "cyclone" / "velocity_loading_355-400.xlsx", _trim_cyclone),
    "jet": (RAW / "jet" / "EXP1_F-CLC.xlsx", lambda rows: rows),
}
_BASE: dict = {}


def _base(kind):
    if kind not in _BASE:
        src, trim = KINDS[kind]
        _BASE[kind] = trim(sheet_rows(src))
    return _BASE[kind]


CELLS = st.one_of(
    st.none(),
    st.sampled_from(["", " ", "abc", "$x^{2$", "=1/0", '=HYPERLINK("http://x","y")', "@SUM(1)", "nan", "inf",
                     "-inf", "1e308", "-1e308", "1,5", "TRUE", "#DIV/0!", "(9**9**9)", "M" * 5000, "2019-02-04+05:00",
                     "0", "-0", "1e-300", "\x00", "\u202e"]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10 ** 20), max_value=10 ** 20),
    st.booleans(),
    st.just(datetime(1900, 1, 1)),
)


def _mutations(kind):
    base = _base(kind)
    sheets = sorted(base)
    return st.tuples(st.sampled_from(sheets), st.integers(0, 10 ** 6), st.integers(0, 10 ** 6), CELLS)


def _timeout(*_):
    raise TimeoutError(f"an input took more than {TIME_LIMIT_S} s")


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_one_mutated_cell_ends_in_exit_0_or_2(kind, tmp_path_factory, capsys):
    @settings(PROFILE)
    @given(_mutations(kind))
    def check(mutation):
        sheet, i, j, value = mutation
        rows = copy.deepcopy(_base(kind))
        table = rows[sheet]
        r = i % len(table)
        c = j % max(1, len(table[r]))
        if not table[r]:
            table[r] = [None]
        table[r][c] = value
        p = save_rows(rows, tmp_path_factory.mktemp(kind) / f"{kind}.xlsx")
        old = signal.signal(signal.SIGALRM, _timeout)
        signal.alarm(TIME_LIMIT_S)
        try:
            code, _, err = run_cli("reduce", kind, p, capsys=capsys)
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old)
        assert code in (0, 2), (sheet, r, c, value, err[-2000:])
        assert "Traceback" not in err

    check()
