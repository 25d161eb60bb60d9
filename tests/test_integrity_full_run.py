"""Integrity of the raw data: a full ``labreduce run raw_data --out TMP`` leaves every file of ``raw_data/`` as it
was: same set of files and folders, same bytes (SHA-256), same modification times (nothing re-written, even with
identical content), and nothing new (no lock, cache or partial file) inside it. One run: it is the slow test.

The same run is the regression test of the whole pipeline's numbers: its ``kernels.json``, every ``summary.json`` and
every CSV table are byte-identical to the manifest ``tests/golden/campaign_outputs.sha256`` (written from the
outputs before the package was re-layered, issue 16), and every PDF is byte-identical to ``reports/examples/``.
These are golden values taken from the program itself (a regression check, not an independent oracle): a change
that moves a number on purpose regenerates them (``python scripts/render_examples.py`` and the manifest) in the
same commit, and says why."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys

import pytest

from conftest import RAW, ROOT


def _snapshot(root):
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        for name in sorted(filenames) + [d + "/" for d in dirnames]:
            p = os.path.join(dirpath, name.rstrip("/"))
            st = os.lstat(p)
            rel = os.path.relpath(p, root) + ("/" if name.endswith("/") else "")
            digest = None
            if not name.endswith("/"):
                with open(p, "rb") as f:
                    digest = hashlib.file_digest(f, "sha256").hexdigest()
            out[rel] = (digest, st.st_size if digest else None, st.st_mtime_ns if digest else None)
    return out


@pytest.mark.regression
def test_full_run_does_not_touch_raw_data(tmp_path):
    before = _snapshot(RAW)
    assert len(before) > 20, "raw_data looks empty"
    env = {**os.environ, "LABREDUCE_NO_PROGRESS": "1", "MPLBACKEND": "Agg"}
    # the campaign as a relative path, as the README runs it: summary.json records the path it was given
    r = subprocess.run([sys.executable, "-m", "labreduce", "run", os.path.relpath(RAW, ROOT), "--out",
                        str(tmp_path / "out")],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode in (0, 3), r.stderr[-3000:]
    after = _snapshot(RAW)
    added = sorted(set(after) - set(before))
    removed = sorted(set(before) - set(after))
    changed = sorted(k for k in set(before) & set(after) if before[k] != after[k])
    assert not added and not removed and not changed, (added, removed, changed)
    assert any((tmp_path / "out").rglob("*.pdf")), "the run wrote no report"


    out = tmp_path / "out"
    golden = {}
    for line in (ROOT / "tests" / "golden" / "campaign_outputs.sha256").read_text().splitlines():
        digest, rel = line.split(maxsplit=1)
        golden[rel] = digest
    written = {p.relative_to(out).as_posix(): _sha256(p) for p in out.rglob("*")
               if p.is_file() and p.suffix in (".json", ".csv")}
    assert sorted(written) == sorted(golden), "the set of JSON/CSV outputs changed"
    moved = sorted(rel for rel in golden if written[rel] != golden[rel])
    assert not moved, f"outputs no longer byte-identical to the golden manifest: {moved}"
    examples = ROOT / "reports" / "examples"
    pdfs = sorted(p.name for p in out.glob("*.pdf"))
    assert pdfs == sorted(p.name for p in examples.glob("*.pdf"))
    stale = [n for n in pdfs if (out / n).read_bytes() != (examples / n).read_bytes()]
    assert not stale, f"reports differ from reports/examples/: {stale}"


def _sha256(path):
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()
