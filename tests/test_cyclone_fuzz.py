"""Damaged cyclone workbooks never crash: every single-cell corruption either reduces (exit 0) or is reported as
bad input (exit 2, one located line), never an internal error (exit 1)."""
import shutil

import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from labreduce.cli.main import main
from cyclone_helpers import write_synthetic_campaign

VALUES = st.one_of(st.just(""), st.just("abc"), st.just("-0.5"), st.just("1e30"), st.just("0"), st.just("nan"),
                   st.just("15,0"), st.floats(-1e3, 1e3, allow_nan=False).map(lambda v: f"{v:.6g}"),
                   st.integers(-3, 60).map(str))


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    d = tmp_path_factory.mktemp("cyc_fuzz")
    write_synthetic_campaign(d, fmt="csv", seed=4)
    return d / "size_series_20ms"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(sheet=st.sampled_from(["passes", "conditions"]), row=st.integers(0, 79), col=st.integers(0, 10),
       value=VALUES)
def test_single_cell_corruption_is_handled(base, tmp_path_factory, capsys, sheet, row, col, value):
    d = tmp_path_factory.mktemp("case") / "wb"
    shutil.copytree(base, d)
    f = d / f"{sheet}.csv"
    df = pd.read_csv(f, dtype=str, keep_default_na=False)
    df.iloc[row % len(df), col % len(df.columns)] = value
    df.to_csv(f, index=False)
    rc = main(["reduce", "cyclone", str(d), "--json"])
    err = capsys.readouterr().err
    assert rc in (0, 2), err
    if rc == 2:
        assert len(err.strip().splitlines()) == 1 and "file " in err
