"""Cyclone kind through the command line: JSON shape, bad input (exit 2, located, nothing written), template,
and `labreduce run` picking up cyclone/."""
import json
from pathlib import Path

import pandas as pd
import pytest

from labreduce.cli.main import main
from cyclone_helpers import synthetic_campaign, write_synthetic_campaign
from labreduce.kinds.cyclone.reduction import TABLE_6_4_GEOMETRY
from labreduce.readers.workbook import write_workbook


@pytest.fixture()
def camp(tmp_path):
    d = tmp_path / "campaign" / "cyclone"
    write_synthetic_campaign(d, fmt="csv", seed=4)
    return d


def _edit(path: Path, fn):
    df = pd.read_csv(path)
    df = fn(df)
    df.to_csv(path, index=False)


def _run_bad(args, capsys, out: Path):
    rc = main(args + ["--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2
    assert not out.exists()  # nothing written
    assert len(err.strip().splitlines()) == 1  # one line, no traceback
    return err


def test_json_has_the_documented_shape(camp, capsys):
    assert main(["reduce", "cyclone", str(camp), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["passes"]) == 420  # 20 tests x 20 passes, the extension test to 40
    c = doc["conditions"][0]
    for k in ("test_id", "d_um", "gas_velocity_m_s", "solids_loading", "R_mean", "R_trend_per_pass", "R_trend_se",
              "excluded_passes"):
        assert k in c
    for k in ("method", "exp_u", "exp_mu", "exp_d", "exp_u_ci95", "exp_mu_ci95", "exp_d_ci95"):
        assert k in doc["power_law"]
    k = doc["kernel"]
    for key in ("c_cyc", "b_cyc", "c_cyc_se"):
        assert isinstance(k[key], float)
    assert k["b_cyc_se"] is None and k["b_cyc_ci95"] is None  # dropped by the selection: not 0 ± 0
    # the example's data do not support the intercept: the line through the origin, no transition velocity
    assert k["through_origin"] and k["b_cyc"] == 0.0 and k["u_cyc0_m_s"] is None
    assert k["transition_velocity"].startswith("none")
    # the intercept comparison has one place, kernel.model_selection (with the line used and the policy)
    assert k["model_selection"]["used"] == "line through the origin" and k["model_selection"]["policy"] == "simplest"
    assert "model_selection" not in doc and "intercept_test" not in k
    for key in ("c_cyc", "b_cyc", "c_cyc_se", "b_cyc_se", "c_cyc_ci95", "b_cyc_ci95"):
        assert key in k["full_model"]
    fm = k["full_model"]
    assert "377.5|0.1" in fm["u_cyc0_m_s"] and "196|0.1" in fm["u_cyc0_m_s"]
    # u_cyc0 is the zero of the fitted line (Eq 4-4 with +1/3)
    u0 = fm["u_cyc0_m_s"]["377.5|0.1"]
    X0 = 2.69e-5 * u0 ** 3 / (377.5e-6 * 0.1 ** 0.2)
    assert fm["c_cyc"] * X0 - fm["b_cyc"] == pytest.approx(0, abs=1e-12)


def test_model_selection_full_flag_gives_the_line_with_intercept(camp, capsys):
    assert main(["reduce", "cyclone", str(camp), "--json"]) == 0
    fm = json.loads(capsys.readouterr().out)["kernel"]["full_model"]
    assert main(["reduce", "cyclone", str(camp), "--json", "--model-selection", "full"]) == 0
    k = json.loads(capsys.readouterr().out)["kernel"]
    assert not k["through_origin"] and k["model_selection"]["policy"] == "full"
    assert (k["c_cyc"], k["b_cyc"], k["b_cyc_ci95"]) == (fm["c_cyc"], fm["b_cyc"], fm["b_cyc_ci95"])
    assert k["u_cyc0_m_s"] == fm["u_cyc0_m_s"]
    u0 = k["u_cyc0_m_s"]["377.5|0.1"]
    X0 = 2.69e-5 * u0 ** 3 / (377.5e-6 * 0.1 ** 0.2)
    assert k["c_cyc"] * X0 - k["b_cyc"] == pytest.approx(0, abs=1e-12)


def test_missing_pass(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "passes.csv"
    _edit(f, lambda df: df.drop(index=4))  # pass 5 of the first test
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "passes.csv" in err and "row 6" in err and "'pass_no'" in err and "pass 5" in err


def test_repeated_pass(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "passes.csv"

    def rep(df):
        df.loc[6, "pass_no"] = 6  # row 8 now repeats pass 6 of row 7
        return df
    _edit(f, rep)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "passes.csv" in err and "row 8" in err and "duplicated" in err and "column" in err


def test_feed_larger_than_previous_mother(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "passes.csv"

    def bump(df):
        df.loc[9, "m_feed_g"] += 0.01  # pass 10, 10 mg above the tolerance of 1 mg
        return df
    _edit(f, bump)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "passes.csv" in err and "row 11" in err and "'m_feed_g'" in err and "exceeds the mother mass" in err


def test_feed_difference_within_tolerance_is_a_warning(camp, capsys):
    f = camp / "size_series_20ms" / "passes.csv"

    def bump(df):
        df.loc[9, "m_feed_g"] += 0.0005
        return df
    _edit(f, bump)
    assert main(["reduce", "cyclone", str(camp), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    ch = [x for x in doc["flags"] if x["kind"] == "chaining"]
    assert len(ch) == 1 and "+0.0005" in ch[0]["message"] and "pass 10" in ch[0]["where"]


def test_loading_neither_given_nor_computable(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "conditions.csv"

    def blank(df):
        df.loc[2, "solids_rate_g_s"] = None
        return df
    _edit(f, blank)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "conditions.csv" in err and "row 4" in err and "'solids_loading'" in err and "neither given" in err


def test_velocity_neither_given_nor_computable(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "conditions.csv"

    def blank(df):
        df.loc[1, "gas_flow_m3_s"] = None
        return df
    _edit(f, blank)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "conditions.csv" in err and "row 3" in err and "'gas_velocity_m_s'" in err


@pytest.mark.parametrize("column", ["m_debris_g", "m_mother_g", "filter_gain_g"])
def test_negative_mass(camp, capsys, tmp_path, column):
    f = camp / "velocity_loading_355-400" / "passes.csv"

    def neg(df):
        df.loc[30, column] = -0.001
        return df
    _edit(f, neg)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "passes.csv" in err and "row 32" in err and f"'{column}'" in err and "negative" in err


def test_bad_xlsx_names_sheet_row_column(tmp_path, capsys):
    sheets = synthetic_campaign(seed=4)["workbooks"]["size_series_20ms"]
    sheets["passes"].loc[3, "pass_no"] = 99
    write_workbook(tmp_path / "bad.xlsx", sheets)
    err = _run_bad(["reduce", "cyclone", str(tmp_path / "bad.xlsx")], capsys, tmp_path / "out")
    # pass 4 is gone (now 99): the error points at the row where the sequence breaks (pass 5, row 6)
    assert "bad.xlsx" in err and "sheet 'passes'" in err and "row 6" in err and "'pass_no'" in err
    assert "pass 4" in err


def test_mother_above_feed(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "passes.csv"

    def up(df):
        df.loc[0, "m_mother_g"] = df.loc[0, "m_feed_g"] + 0.01
        return df
    _edit(f, up)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "row 2" in err and "'m_mother_g'" in err


def test_pass_of_unknown_test(camp, capsys, tmp_path):
    f = camp / "size_series_20ms" / "passes.csv"

    def rename(df):
        df.loc[12, "test_id"] = "nope"
        return df
    _edit(f, rename)
    err = _run_bad(["reduce", "cyclone", str(camp)], capsys, tmp_path / "out")
    assert "row 14" in err and "'test_id'" in err and "nope" in err


def test_template_has_table_6_4_geometry_and_reduces(tmp_path, capsys):
    import openpyxl

    from labreduce import kinds
    from template_helpers import fill_from_examples

    t = tmp_path / "cyc.xlsx"
    assert main(["template", "cyclone", "-o", str(t)]) == 0
    fill_from_examples(t, kinds.get("cyclone").schema)  # the example rows are on the 'example' sheet (issue 19)
    wb = openpyxl.load_workbook(t)
    ws = wb["cyclone"]
    hdr = [c.value for c in ws[1]]
    vals = dict(zip(hdr, [c.value for c in ws[2]]))
    assert vals == TABLE_6_4_GEOMETRY
    capsys.readouterr()
    assert main(["reduce", "cyclone", str(t), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    p = doc["passes"][0]
    assert p["R_minus"] == pytest.approx((0.0192 + 0.0041) / 15.0)
    assert doc["kernel"] is None  # one test of two passes: nothing to fit, and it says so
    assert any(f["kind"] == "fit" for f in doc["flags"])


def test_run_picks_up_cyclone_folder(camp, tmp_path, capsys):
    from labreduce.reports.checks import pdf_text
    from labreduce.core.format import fmt_number

    out = tmp_path / "reports"
    assert main(["run", str(camp.parent), "--out", str(out)]) == 0
    d = out / "cyclone"
    for name in ("passes.csv", "conditions.csv", "power_law.csv", "kernel.csv", "summary.json", "R_vs_pass.png",
                 "unification.png", "mean_R_vs_variables.png", "schumann.png"):
        assert (d / name).is_file(), name
    pdf = out / "cyclone_report.pdf"
    assert pdf.is_file()
    text = pdf_text(pdf)
    doc = json.loads((d / "summary.json").read_text())
    assert fmt_number(doc["kernel"]["c_cyc"]) in text
    assert "12 m/s" in text and "excluded" in text
    ks = json.loads((out / "kernels.json").read_text())["kernels"]
    assert any(k["type"] == "cyclone" for k in ks)


def test_settings_from_the_command_line(camp, capsys):
    assert main(["reduce", "cyclone", str(camp), "--json", "--power-law", "one_variable", "--set", "foo=1"]) == 0
    doc = json.loads(capsys.readouterr().out)
    pl = doc["power_law"]
    assert pl["method"].startswith("one-variable")
    assert pl["exp_u"] == pytest.approx(pl["one_variable"]["u"]["exponent"])
    assert any(f["kind"] == "setting_ignored" and f["where"] == "foo" for f in doc["flags"])
    # a coarser balance excludes more passes
    assert main(["reduce", "cyclone", str(camp), "--json", "--resolution-g", "0.006"]) == 0
    doc2 = json.loads(capsys.readouterr().out)
    n1 = sum(len(c["excluded_passes"]) for c in doc["conditions"])
    n2 = sum(len(c["excluded_passes"]) for c in doc2["conditions"])
    assert n2 > n1


def test_fragmentation_pass_is_excluded_and_strict_exits_3(camp, capsys):
    f = camp / "size_series_20ms" / "passes.csv"

    def frag(df):
        i = 19  # pass 20 of the first test (no later pass is fed from it)
        df.loc[i, "m_mother_g"] = round(df.loc[i, "m_feed_g"] * 0.4, 4)
        df.loc[i, "m_debris_g"] = round(df.loc[i, "m_feed_g"] * 0.55, 4)
        return df
    _edit(f, frag)
    assert main(["reduce", "cyclone", str(camp), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    fl = [x for x in doc["flags"] if x["kind"] == "fragmentation"]
    assert len(fl) == 1 and fl[0]["level"] == "error" and "20" in fl[0]["message"]
    c = next(x for x in doc["conditions"] if x["test_id"] == "F-300-355-u20-mu0.1")
    assert c["excluded_passes"] == [20]
    assert main(["reduce", "cyclone", str(camp), "--strict"]) == 3
