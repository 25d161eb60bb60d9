"""docs/architecture.md stays true: its layer map is the one the import graph draws today."""
from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_layer_map_in_docs_is_current():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "architecture_map.py"), "--check"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr


def test_layer_map_shows_no_upward_import():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "architecture_map.py")], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "UPWARD IMPORTS" not in r.stdout, r.stdout
    # every layer of the contract is drawn, top to bottom
    assert r.stdout.index(" 1. cli") < r.stdout.index("core:")
