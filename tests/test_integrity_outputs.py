"""Issue 18, raw data and outputs: no write under an input folder whatever the path or link, a run swapped in
whole under a lock, unique output names, paths recorded relative to the campaign."""
from __future__ import annotations

import errno
import json
import os
import shutil
import socket
import subprocess
import sys

import pytest

from conftest import RAW, run_cli
from labreduce.core.errors import InputError
from labreduce.core.io import (LOCK_SUFFIX, STAGING_TAG, campaign_path, check_outside_inputs, folder_lock,
                               staged_folder, unique_safe_names)


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_an_output_inside_or_holding_an_input_is_refused(tmp_path):
    raw = tmp_path / "raw"
    (raw / "impact").mkdir(parents=True)
    f = raw / "impact" / "a.xlsx"
    f.write_bytes(b"x")
    for bad in (raw, raw / "impact", raw / "impact" / "out", tmp_path):
        with pytest.raises(InputError, match="raw data is never written"):
            check_outside_inputs([bad], [f])
    check_outside_inputs([tmp_path / "out"], [f])  # beside: fine


def test_a_symlink_into_the_inputs_is_seen_through(tmp_path):
    raw = tmp_path / "raw"
    raw.mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "impact").symlink_to(raw, target_is_directory=True)
    (tmp_path / "link_out").symlink_to(raw, target_is_directory=True)
    for bad in (tmp_path / "out" / "impact", tmp_path / "link_out", tmp_path / "link_out" / "x"):
        with pytest.raises(InputError, match="inside an input folder"):
            check_outside_inputs([bad], [raw])


def test_reduce_out_inside_the_campaign_is_refused_and_writes_nothing(tmp_path, capsys):
    campaign = tmp_path / "c"
    (campaign / "porosimetry").mkdir(parents=True)
    for p in (RAW / "characterisation" / "porosimetry").iterdir():  # a small kind, copied
        if p.is_file():
            (campaign / "porosimetry" / p.name).write_bytes(p.read_bytes())
    before = sorted(campaign.rglob("*"))
    code, _, err = run_cli("reduce", "porosimetry", campaign / "porosimetry", "--out", campaign, capsys=capsys)
    assert code == 2 and "raw data is never written" in err, err
    assert sorted(campaign.rglob("*")) == before


def test_a_locked_out_is_refused_naming_the_holder(tmp_path, capsys):
    out = tmp_path / "out"
    lock = tmp_path / f".out{LOCK_SUFFIX}"
    lock.write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "time": "2026-01-01T00:00:00Z"}))
    code, _, err = run_cli("run", RAW, "--out", out, capsys=capsys)
    assert code == 2 and f"pid {os.getpid()}" in err and socket.gethostname() in err and "2026-01-01" in err, err
    assert not out.exists() and lock.exists()


def test_a_stale_lock_and_staging_of_a_dead_run_are_taken_over(tmp_path):
    out = tmp_path / "out"
    dead = _dead_pid()
    (tmp_path / f".out{LOCK_SUFFIX}").write_text(json.dumps({"pid": dead, "host": socket.gethostname()}))
    (tmp_path / f".out{STAGING_TAG}{dead}").mkdir()
    with folder_lock(out) as lock, staged_folder(out) as st:
        assert json.loads(lock.read_text())["pid"] == os.getpid()
        (st / "summary.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_run_leaves_the_previous_outputs_intact(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("old")
    with pytest.raises(RuntimeError):
        with folder_lock(out), staged_folder(out) as st:
            (st / "summary.json").write_text("new")
            raise RuntimeError("crash")
    assert (out / "summary.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    with staged_folder(out) as st:
        (st / "summary.json").write_text("new")
    assert sorted(p.name for p in out.iterdir()) == ["labreduce_outputs.json", "summary.json"]
    assert (out / "summary.json").read_text() == "new"


def test_a_link_inside_the_old_outputs_is_removed_not_followed(tmp_path):
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "raw.xlsx").write_text("raw")
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    (out / "labreduce_outputs.json").write_text('["impact", "summary.json"]')  # the earlier run wrote impact/
    (out / "impact").symlink_to(victim, target_is_directory=True)
    with staged_folder(out) as st:
        (st / "impact").mkdir()
        (st / "impact" / "runs.csv").write_text("new")
    assert (victim / "raw.xlsx").read_text() == "raw"
    assert not (out / "impact").is_symlink() and (out / "impact" / "runs.csv").read_text() == "new"


def test_run_refuses_an_out_that_is_a_file_and_keeps_what_a_folder_holds(tmp_path, capsys):
    camp = tmp_path / "camp"
    shutil.copytree(RAW / "characterisation" / "porosimetry", camp / "characterisation" / "porosimetry")
    f = tmp_path / "f"
    f.write_text("x")
    code, _, err = run_cli("run", camp, "--out", f, capsys=capsys)
    assert code == 2 and "existing file" in err
    # a folder of the user's (the README's `--out reports` holds reports/examples/): its files stay, the run's
    # outputs join them; a second run replaces its own outputs whole and still keeps the user's file
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.docx").write_text("precious")
    code, _, err = run_cli("run", camp, "--out", home, "--no-report", capsys=capsys)
    assert code == 0, err
    assert (home / "thesis.docx").read_text() == "precious" and (home / "summary.json").is_file()
    (home / "materials.csv").rename(home / "stale_output")  # pretend an earlier run wrote a folder no longer made
    listed = json.loads((home / "labreduce_outputs.json").read_text())
    (home / "labreduce_outputs.json").write_text(json.dumps(listed + ["stale_output"]))
    code, _, err = run_cli("run", camp, "--out", home, "--no-report", capsys=capsys)
    assert code == 0, err
    assert (home / "thesis.docx").read_text() == "precious" and not (home / "stale_output").exists()
    # a file of the user's where the run writes one of its own is refused, and kept
    other = tmp_path / "other"
    other.mkdir()
    (other / "summary.json").write_text("mine")
    (other / "labreduce_outputs.json").write_text("[]")
    code, _, err = run_cli("run", camp, "--out", other, "--no-report", capsys=capsys)
    assert code == 2 and "not labreduce outputs" in err and (other / "summary.json").read_text() == "mine"


def test_output_names_from_sample_names_are_unique():
    names = unique_safe_names(["a/b", "a_b", "A_B", "ok", "x y", "../etc"])
    assert len(set(v.lower() for v in names.values())) == 6
    assert names["ok"] == "ok" and names["x y"] == "x_y" and names["../etc"] == "etc"
    assert [names[k] for k in ("a/b", "a_b", "A_B")].count("a_b") + [names["A_B"]].count("A_B") == 1
    assert names["a/b"].startswith("a_b-") and "/" not in names["a/b"]
    assert unique_safe_names(list(reversed(names))) == names  # order-independent: reruns repeat
    assert unique_safe_names(["a_b", "a/b"])["a_b"] == "a_b"


def test_paths_are_recorded_relative_to_the_campaign(tmp_path, monkeypatch):
    c = tmp_path / "raw_data"
    (c / "impact").mkdir(parents=True)
    f = c / "impact" / "a.xlsx"
    f.write_text("x")
    assert campaign_path(f, c) == "raw_data/impact/a.xlsx"
    monkeypatch.chdir(tmp_path)
    assert campaign_path("raw_data/impact/a.xlsx", "raw_data") == "raw_data/impact/a.xlsx"
    assert campaign_path(f, "raw_data") == "raw_data/impact/a.xlsx"
    assert campaign_path("/elsewhere/b.csv", c) == "/elsewhere/b.csv"


def test_sigterm_mid_run_leaves_the_previous_outputs_and_no_lock(tmp_path):
    import signal

    from labreduce.campaign.run import run_campaign

    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("previous")
    seen = []

    def settings_for(kind):  # called inside the staging folder, before the first reduction
        seen.append(sorted(p.name for p in tmp_path.iterdir()))
        os.kill(os.getpid(), signal.SIGTERM)
        return {}

    with pytest.raises(SystemExit) as e:
        run_campaign(RAW, out, settings_for=settings_for, report=False)
    assert e.value.code == 128 + signal.SIGTERM
    assert seen == [sorted([".out" + LOCK_SUFFIX, f".out{STAGING_TAG}{os.getpid()}", "out"])]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
    assert (out / "summary.json").read_text() == "previous"
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL or callable(signal.getsignal(signal.SIGTERM))


ATTACKS = ['=HYPERLINK("http://x","y")', "+cmd|' /C calc'!A0", "@SUM(1)", "-2+3+cmd|' /C calc'!A0", "\tx", "\rx"]


def test_csv_cells_that_a_spreadsheet_would_run_are_neutralised_and_numbers_stay_numbers(tmp_path):
    import pandas as pd

    from labreduce.core.io import write_csv

    df = pd.DataFrame({"material": ["F-CLC", "-0.5", "-"] + ATTACKS, "value": [2.0, -3.0, 0.0] + [-1.5] * 6})
    p = write_csv(tmp_path / "t.csv", df)
    text = p.read_bytes().decode()
    back = pd.read_csv(p, keep_default_na=False, dtype={"material": str})
    assert list(back["material"][:3]) == ["F-CLC", "-0.5", "-"]  # plain numbers and a lone sign stay
    assert list(back["material"][3:8]) == ["'" + a for a in ATTACKS[:5]]
    assert "'\rx" in text  # (the csv module leaves a bare CR inside a field unquoted: checked in the text)
    assert [float(v) for v in back["value"][:8]] == [2.0, -3.0, 0.0] + [-1.5] * 5  # negative numbers stay
    assert ",-1.5\n" in text and ",'-1.5" not in text
    assert "\n=" not in text and ",=" not in text and ",@" not in text and "\n+" not in text


def test_xlsx_cells_are_written_as_text_never_as_formulas(tmp_path):
    import openpyxl
    import pandas as pd

    from labreduce.readers.workbook import write_workbook

    p = write_workbook(tmp_path / "w.xlsx", {"runs": pd.DataFrame({"run_id": ATTACKS, "v": [-1.0] * 6})})
    ws = openpyxl.load_workbook(p)["runs"]
    cells = [ws.cell(row=r, column=1) for r in range(2, 8)]
    assert [c.data_type for c in cells] == ["s"] * 6  # no formula cell
    assert [c.value for c in cells[:5]] == ["'" + a for a in ATTACKS[:5]] and cells[5].value.startswith("'")
    assert [ws.cell(row=r, column=2).value for r in range(2, 8)] == [-1.0] * 6


def test_campaign_paths_in_written_json_and_csv_are_relative(tmp_path):
    import pandas as pd

    from labreduce.core.io import paths_relative_to, write_csv, write_json

    c = tmp_path / "raw_data"
    f = c / "impact" / "a.xlsx"
    with paths_relative_to(c):
        write_json(tmp_path / "s.json", {"files": [str(f), f], str(f): 1, "other": "/etc/x"})
        write_csv(tmp_path / "t.csv", pd.DataFrame({"_file": [str(f)], "n": [1]}))
    doc = json.loads((tmp_path / "s.json").read_text())
    assert doc == {"files": ["raw_data/impact/a.xlsx"] * 2, "raw_data/impact/a.xlsx": 1, "other": "/etc/x"}
    assert "raw_data/impact/a.xlsx" in (tmp_path / "t.csv").read_text() and str(tmp_path) not in (
        tmp_path / "t.csv").read_text()
    write_json(tmp_path / "s2.json", {"f": str(f)})  # outside the context: unchanged
    assert json.loads((tmp_path / "s2.json").read_text()) == {"f": str(f)}


def test_a_name_that_breaks_math_text_is_drawn_as_typed(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from labreduce.core.io import save_figure

    fig, ax = plt.subplots()
    ax.set_title("$x^{2$")
    ax.plot([1, 2], [1, 100])
    ax.set_yscale("log")  # its tick labels are math text: they still work when no name breaks
    with pytest.raises(ValueError):
        fig.savefig(tmp_path / "plain.png")  # what matplotlib does with it
    p = save_figure(fig, tmp_path / "safe.png")
    assert p.read_bytes().startswith(b"\x89PNG")
    plt.close(fig)


def test_math_text_in_a_material_name_gives_figures_and_a_report(tmp_path, capsys):
    from integrity_helpers import save_rows, sheet_rows

    rows = sheet_rows()
    rows["runs"] = rows["runs"][:13]
    for sheet in ("runs", "materials"):
        j = rows[sheet][0].index("material")
        for r in rows[sheet][1:]:
            r[j] = "$x^{2$"
    p = save_rows(rows, tmp_path / "in" / "math.xlsx")
    code, _, err = run_cli("reduce", "impact", p, "--out", tmp_path / "out", capsys=capsys)
    assert code == 0, err
    assert (tmp_path / "out" / "impact_report.pdf").is_file() and any((tmp_path / "out").rglob("*.png"))


def test_reduce_records_input_paths_relative_to_the_folder_given(tmp_path, capsys):
    outs = []
    for where in ("first", "second/deeper"):
        src = tmp_path / where / "porosimetry"
        shutil.copytree(RAW / "characterisation" / "porosimetry", src)
        out = tmp_path / f"out{len(outs)}"
        code, _, err = run_cli("reduce", "porosimetry", src, "--out", out, "--no-report", capsys=capsys)
        assert code == 0, err
        outs.append(out)
    docs = [(o / "characterisation" / "porosimetry" / "summary.json").read_text() for o in outs]
    assert str(tmp_path) not in docs[0] and "porosimetry/porosimetry.csv" in docs[0]
    assert docs[0] == docs[1]  # the same data give the same file from another folder


def test_a_full_disk_is_exit_2_naming_the_file_and_the_previous_outputs_stay(tmp_path, monkeypatch, capsys):
    # the tests run as root, so a read-only folder does not fail: the full disk is simulated where every output
    # file lands (the atomic rename of its temporary file)
    camp = tmp_path / "camp"
    shutil.copytree(RAW / "characterisation" / "porosimetry", camp / "characterisation" / "porosimetry")
    out = tmp_path / "out"
    code, _, err = run_cli("run", camp, "--out", out, "--no-report", capsys=capsys)
    assert code == 0, err
    before = (out / "summary.json").read_bytes()
    real_replace = os.replace

    def full(src, dst, *a, **k):
        if str(dst).endswith(".csv"):
            raise OSError(errno.ENOSPC, "No space left on device", str(src))
        return real_replace(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", full)
    code, _, err = run_cli("run", camp, "--out", out, "--no-report", capsys=capsys)
    assert code == 2 and "No space left on device" in err and ".csv" in err and "Traceback" not in err
    monkeypatch.setattr(os, "replace", real_replace)
    assert (out / "summary.json").read_bytes() == before  # the earlier run's outputs are intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camp", "out"]  # no staging, lock or partial left
    code, _, err = run_cli("reduce", "porosimetry", camp / "characterisation" / "porosimetry", "--out",
                           tmp_path / "single", "--no-report", capsys=capsys)
    assert code == 0, err
