"""``labreduce bench fits|steady|selection|cyclone-line``: --json, --out, --repeats and --help pass through.

The four Monte Carlo scripts of benchmarks/ run in-process (runpy) with one or a few repeats: what is tested is
the command's contract (one JSON document on stdout with the summary records, their column meanings, the settings
and the paths written; the chart in --out and nothing in benchmarks/results; exit 2 for a bad --out), not the
benchmarks' numbers.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from labreduce.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
SCRIPTS = {"fits": "fit_estimators_jet_cyclone.py", "steady": "steady_state_detection.py",
           "selection": "model_selection.py", "cyclone-line": "cyclone_unification.py"}
CHARTS = {"fits": "fit_estimators_jet_cyclone.png", "steady": "steady_state_detection.png",
          "selection": "model_selection.png", "cyclone-line": "cyclone_unification.png"}

pytestmark = pytest.mark.skipif(not (ROOT / "benchmarks" / "model_selection.py").is_file(),
                                reason="repository benchmarks not present (installed package)")


def _snapshot(folder: Path) -> dict:
    return {p.name: (p.stat().st_mtime_ns, p.stat().st_size) for p in folder.glob("*")} if folder.is_dir() else {}


def test_selection_json_and_out(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")
    before = _snapshot(RESULTS)
    out = tmp_path / "sel"
    assert main(["bench", "selection", "--quick", "--repeats", "5", "--json", "--out", str(out)]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)  # the whole of stdout is one JSON document
    assert doc["benchmark"] == "selection"
    assert doc["settings"]["repeats"] == 5 and doc["settings"]["seed"] == 11 and doc["settings"]["quick"] is True
    recs, cols = doc["summary"]["records"], doc["summary"]["columns"]
    assert [r["b_multiple"] for r in recs] == [0.0, 0.5, 1.0, 2.0, 3.0]
    assert all(r["n"] == 5 for r in recs)
    assert set(cols) == set(recs[0]) >= {"keep_hc3", "keep_classical", "keep_aicc", "rms_rel_err_simplest"}
    assert all(0.0 <= r[k] <= 1.0 for r in recs for k in ("keep_hc3", "keep_classical", "keep_aicc"))
    assert all("[" in meaning for meaning in cols.values() if meaning.startswith(("fraction", "RMS")))
    chart = out / "model_selection.png"
    assert doc["written"] == [str(chart)] and chart.stat().st_size > 0
    assert "selection time / fit time" in cap.err  # the table for people went to stderr
    assert _snapshot(RESULTS) == before  # nothing written into the source tree


@pytest.mark.parametrize("name", ["fits", "steady", "cyclone-line"])
def test_other_benchmarks_print_only_json(name, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("LABREDUCE_NO_PROGRESS", "1")
    before = _snapshot(RESULTS)
    out = tmp_path / name
    assert main(["bench", name, "--repeats", "1" if name == "cyclone-line" else "2", "--json", "--out",
                 str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["benchmark"] == name and doc["settings"]["seed"] is not None
    assert doc["settings"]["repeats"] == (1 if name == "cyclone-line" else 2)
    recs = doc["summary"]["records"]
    assert recs and set(recs[0]) == set(doc["summary"]["columns"])
    assert str(out / CHARTS[name]) in doc["written"]
    assert all(Path(p).parent == out and Path(p).stat().st_size > 0 for p in doc["written"])
    assert _snapshot(RESULTS) == before


def test_bad_out_exits_2(tmp_path, capsys):
    f = tmp_path / "a_file"
    f.write_text("x")
    assert main(["bench", "selection", "--repeats", "1", "--json", "--out", str(f)]) == 2
    assert "not a folder" in capsys.readouterr().err
    # a folder that cannot be created: the script's own usage error, exit 2 passed through
    assert main(["bench", "steady", "--repeats", "1", "--out", str(f / "sub")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["bench", "fits", "--repeats", "0"]) == 2


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_help(name, capsys):
    with pytest.raises(SystemExit) as e:
        main(["bench", name, "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--quick", "--repeats", "--out", "--json"):
        assert opt in text
    assert "JSON document" in text and SCRIPTS[name] in text.replace("\n", " ").replace("  ", " ")


def test_scripts_own_help():
    for script in SCRIPTS.values():
        r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), "--help"], capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        assert "--json" in r.stdout and "--out" in r.stdout
