"""Nothing lost: atomic outputs, a killed run leaves no partial file, only --out is written, safe file names."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import RAW
from labreduce.core.io import PARTIAL_TAG, STAGING_TAG, atomic_path, remove_partials, safe_name, write_text


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    dest = tmp_path / "a.txt"
    write_text(dest, "old")
    with pytest.raises(RuntimeError):
        with atomic_path(dest) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert dest.read_text() == "old"
    assert list(tmp_path.iterdir()) == [dest]


@pytest.mark.parametrize("name,expected", [("../../etc/passwd", "etc_passwd"), ("a/b\\c", "a_b_c"),
                                           ("..", "item"), ("", "item"), ("Sample 1 (dry)", "Sample_1_dry")])
def test_safe_name_blocks_path_traversal(name, expected):
    s = safe_name(name)
    assert s == expected
    assert "/" not in s and "\\" not in s and not s.startswith(".")


def _impact_campaign(tmp_path: Path) -> Path:
    c = tmp_path / "campaign"
    c.mkdir()
    (c / "impact").symlink_to(RAW / "impact", target_is_directory=True)
    return c


def _check_complete(out: Path) -> int:
    from pypdf import PdfReader

    n = 0
    for p in out.rglob("*"):
        if not p.is_file() or PARTIAL_TAG in p.name:
            continue
        n += 1
        if p.suffix == ".pdf":
            assert p.read_bytes().rstrip().endswith(b"%%EOF"), p
            PdfReader(p)
        elif p.suffix == ".json":
            json.loads(p.read_text())
        elif p.suffix == ".csv":
            pd.read_csv(p)
        elif p.suffix == ".png":
            assert p.read_bytes().endswith(b"IEND\xaeB`\x82"), p  # the PNG end chunk
    return n


def test_killed_run_leaves_no_partial_output_and_rerun_cleans_up(tmp_path):
    campaign = _impact_campaign(tmp_path)
    out = tmp_path / "out"
    env = {**os.environ, "LABREDUCE_NO_PROGRESS": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.Popen([sys.executable, "-m", "labreduce", "run", str(campaign), "--out", str(out)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if any(tmp_path.glob(f".out{STAGING_TAG}*/impact/*.png")):  # the run writes into a staging folder
            break
        time.sleep(0.05)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "impact_report.pdf").exists() or _check_complete(out)
    _check_complete(out)  # every file under its final name is whole
    r = subprocess.run([sys.executable, "-m", "labreduce", "run", str(campaign), "--out", str(out)], env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert not [p for p in out.rglob("*") if PARTIAL_TAG in p.name]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["campaign", "out"]  # no staging folder, no lock left
    assert _check_complete(out) > 5
    assert (out / "impact_report.pdf").is_file()


def test_remove_partials_only_removes_partials(tmp_path):
    (tmp_path / "keep.pdf").write_text("x")
    (tmp_path / f".keep.pdf.{PARTIAL_TAG}abc.pdf").write_text("x")
    gone = remove_partials(tmp_path)
    assert [p.name for p in gone] == [f".keep.pdf.{PARTIAL_TAG}abc.pdf"]
    assert (tmp_path / "keep.pdf").exists()


def test_out_is_the_only_place_written(tmp_path):
    campaign = _impact_campaign(tmp_path)
    work = tmp_path / "cwd"
    work.mkdir()
    env = {**os.environ, "LABREDUCE_NO_PROGRESS": "1", "MPLBACKEND": "Agg"}
    before = sorted(p.name for p in tmp_path.iterdir())
    r = subprocess.run([sys.executable, "-m", "labreduce", "run", str(campaign), "--out", str(tmp_path / "out")],
                       cwd=work, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert list(work.iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(before + ["out"])


def test_output_inside_an_experiment_folder_is_refused(tmp_path, capsys):
    # issue 19: `labreduce run .` in a campaign writes ./reports beside the experiment folders; an output in or
    # on an experiment folder is refused
    from conftest import run_cli

    campaign = _impact_campaign(tmp_path)
    for out in (campaign / "impact" / "reports", campaign / "impact", campaign):
        code, _, err = run_cli("run", campaign, "--out", out, capsys=capsys)
        assert code == 2 and "would write into an experiment folder" in err, out


def test_empty_campaign_is_an_input_error(tmp_path, capsys):
    from conftest import run_cli

    (tmp_path / "empty").mkdir()
    code, _, err = run_cli("run", tmp_path / "empty", "--out", tmp_path / "out", capsys=capsys)
    assert code == 2 and "no experiment folder recognised" in err and "impact/" in err
    assert not (tmp_path / "out").exists()
