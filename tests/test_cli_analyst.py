"""Issue 19, an analyst's day at the command line: the end of `labreduce run` (reports, flags by level, the
warnings), `run --strict` exiting 3 on method-validity flags, `run .` inside a campaign, missing paths, and the
kernel file on standard output."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import openpyxl
import pytest

from conftest import ROOT, run_cli

RAW = ROOT / "raw_data"


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_run_dot_writes_reports_beside_the_experiment_folders(tmp_path, monkeypatch, capsys):
    camp = tmp_path / "my_campaign"
    shutil.copytree(RAW / "characterisation" / "porosimetry", camp / "characterisation" / "porosimetry")
    before = _files(camp / "characterisation")
    monkeypatch.chdir(camp)
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")
    code, out, err = run_cli("run", ".", "--strict", capsys=capsys)
    assert code == 0, err  # --strict: no method-validity flag here, so 0
    assert (camp / "reports" / "summary.json").is_file()
    assert (camp / "reports" / "porosimetry_report.pdf").is_file()
    assert _files(camp / "characterisation") == before  # the input folder is untouched
    lines = out.splitlines()
    i = lines.index(next(s for s in lines if s.startswith("reports written")))
    listed = [s.strip() for s in lines[i + 1:] if s.startswith("  ")]
    assert "reports/porosimetry_report.pdf" in listed and "reports/campaign_summary.pdf" in listed
    assert all(Path(p).is_file() for p in listed[:2])
    assert "flags: none" in out
    # a rerun reads the same campaign (the reports folder is not an experiment folder) and gives the same PDF
    pdf = (camp / "reports" / "porosimetry_report.pdf").read_bytes()
    code, out, _ = run_cli("run", ".", "--no-report", capsys=capsys)
    assert code == 0 and "reports: none (--no-report)" in out
    # the rerun replaces the earlier run's outputs whole: no PDF of the earlier numbers is left beside the new ones
    assert (camp / "reports" / "summary.json").is_file() and not (camp / "reports" / "porosimetry_report.pdf").exists()
    code, out, _ = run_cli("run", ".", capsys=capsys)
    assert code == 0 and (camp / "reports" / "porosimetry_report.pdf").read_bytes() == pdf  # reruns: same bytes


def _impact_with_fragmented_run(tmp_path: Path) -> tuple[Path, str]:
    camp = tmp_path / "campaign"
    (camp / "impact").mkdir(parents=True)
    wb = openpyxl.load_workbook(RAW / "impact" / "impact_F-CLC_washed.xlsx")
    ws = wb["runs"]
    head = [c.value for c in ws[1]]
    row = ws[2]
    feed = row[head.index("m_feed_g")].value
    row[head.index("m_mother_g")].value = 0.5 * feed  # half the feed below the cut-off: R far above R'
    row[head.index("m_debris_g")].value = 0.5 * feed
    wb.save(camp / "impact" / "impact_F-CLC_washed.xlsx")
    return camp, row[head.index("run_id")].value


def test_run_strict_exits_3_and_prints_the_validity_flags(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")
    camp, run_id = _impact_with_fragmented_run(tmp_path)
    code, out, err = run_cli("run", camp, "--out", tmp_path / "out", "--no-report", "--strict", "--json",
                             capsys=capsys)
    assert code == 3, err
    assert "method-validity flag(s) raised (--strict)" in err
    doc = json.loads(out)
    errors = [f for f in doc["flags"] if f["level"] == "error"]
    assert doc["flags_by_level"]["error"] == len(errors) >= 1
    assert any(f["where"] == f"run {run_id}" and f["kind"] == "fragmentation" for f in errors)
    assert doc["reports"] == []
    # the text form: the count by level and each warning, the validity flags first
    from labreduce.cli.main import run_report

    _, lines = run_report(doc, tmp_path / "out", str(camp))
    counts = next(s for s in lines if s.startswith("flags: "))
    assert f"{len(errors)} error" in counts
    flagged = [s for s in lines if s.startswith("  error: ") or s.startswith("  warning: ")]
    assert flagged[0].startswith("  error: impact: [fragmentation] run ") and run_id in "".join(flagged)
    assert len(flagged) == sum(f["level"] in ("error", "warning") for f in doc["flags"])


@pytest.mark.parametrize("argv", [("run", "no/such/campaign"), ("reduce", "impact", "no/such.xlsx"),
                                  ("report", "no/such/campaign"), ("kernels", "show", "no/such.json"),
                                  ("kernels", "export", "no/such/campaign")])
def test_a_wrong_path_says_it_does_not_exist(argv, capsys):
    code, _, err = run_cli(*argv, capsys=capsys)
    assert code == 2
    assert "does not exist" in err and "no/such" in err and "Traceback" not in err


def test_a_file_given_as_campaign_is_not_a_folder(capsys):
    code, _, err = run_cli("run", RAW / "characterisation" / "porosimetry" / "porosimetry.csv", capsys=capsys)
    assert code == 2 and "not a folder" in err and "labreduce reduce KIND PATH" in err


def test_kernels_export_to_stdout_is_the_file_it_writes(tmp_path, capsys):
    from labreduce import kernels as K

    code, out, err = run_cli("kernels", "export", "--thesis", capsys=capsys)
    assert code == 0 and "standard output" in err
    assert run_cli("kernels", "export", "--thesis", "-o", tmp_path / "k.json", capsys=capsys)[0] == 0
    assert out == (tmp_path / "k.json").read_text(encoding="utf-8")
    (tmp_path / "stdout.json").write_text(out, encoding="utf-8")
    assert K.load(tmp_path / "stdout.json").names == K.thesis_kernels().names


def test_kernels_show_thesis(capsys):
    code, out, _ = run_cli("kernels", "show", "--thesis", capsys=capsys)
    assert code == 0
    assert "provenance: thesis" in out and "alpha_H_Kc2" in out and "2.69e-05" in out  # Table 3-3 / 6-4
    code, out, _ = run_cli("kernels", "show", "--thesis", "--case", "validation", "--json", capsys=capsys)
    assert code == 0 and json.loads(out)["file"] == "thesis"
    assert run_cli("kernels", "show", "--thesis", "x.json", capsys=capsys)[0] == 2
    assert run_cli("kernels", "show", capsys=capsys)[0] == 2
