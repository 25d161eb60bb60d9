"""The issue-18 part of the bad-input corpus (tests/bad_inputs/integrity/, written by make_integrity_corpus.py and
listed in integrity_manifest.json), checked by the same rule as the main corpus: exit 2 with one line naming the
file (and sheet, row, column where the case says so), or accepted (with the named flag); never exit 1."""
import json
from pathlib import Path

import pytest

from test_bad_inputs import _param
from test_bad_inputs import test_bad_input as check_case  # the main corpus's rule, under a name not collected

HERE = Path(__file__).resolve().parent / "bad_inputs"
MANIFEST = json.loads((HERE / "integrity_manifest.json").read_text())["cases"]


def test_integrity_corpus_covers_issue_18():
    notes = " ".join(c["path"] for c in MANIFEST)
    for word in ("stale_dimension", "hidden_twin_sheet", "hidden_rows", "grams_under_kg", "grazing_angle",
                 "1e308", "5000", "mathtext", "formula", "utc_offset", "nested", "digits", "unit_bomb"):
        assert word in notes, word
    total = sum(p.stat().st_size for p in (HERE / "integrity").rglob("*") if p.is_file())
    assert total < 1024 * 1024, total


@pytest.mark.parametrize("c", [_param(c) for c in MANIFEST])
def test_integrity_bad_input(c, capsys, tmp_path):
    check_case(c, capsys, tmp_path)
