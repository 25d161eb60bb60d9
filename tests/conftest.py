"""Shared test fixtures. Tests may read the real-data corpus in ../shared/data beside the checkout."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
os.environ.setdefault("LABREDUCE_NO_PROGRESS", "1")

# hypothesis: derandomised under CI (the same examples every run, so a failure reproduces and a pass is not luck of
# the draw); locally the default random search keeps looking for new counterexamples. Loaded before the test
# modules, so their @settings(...) inherit it (issue 22).
try:
    from hypothesis import settings as _hypothesis_settings
except ImportError:  # hypothesis is a dev extra; the suite without it skips nothing here
    _hypothesis_settings = None
if _hypothesis_settings is not None:
    _hypothesis_settings.register_profile("ci", derandomize=True, print_blob=True)
    _hypothesis_settings.register_profile("dev")
    _hypothesis_settings.load_profile("ci" if os.environ.get("CI", "").lower() == "true" else
                                      os.environ.get("HYPOTHESIS_PROFILE", "dev"))

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
SHARED_DATA = SHARED / "data"
RAW = ROOT / "raw_data"

#: the one reason a real-data test skips: a clone from a public host has no ../shared beside it
SHARED_MISSING = f"the real-data corpus {SHARED_DATA} is not beside this checkout (a public clone has none)"
#: marker for tests that read ../shared/data; under CI a missing corpus stops the run (pytest_configure)
need_shared = pytest.mark.skipif(not SHARED_DATA.is_dir(), reason=SHARED_MISSING)


def pytest_configure(config):
    # CI places ../shared beside the clone: there its absence is a failure, never a silent skip
    if os.environ.get("CI", "").lower() == "true" and not SHARED_DATA.is_dir():
        raise pytest.UsageError(f"CI=true, but {SHARED_MISSING}: the corpus tests would be skipped")


@pytest.fixture
def shared_data() -> Path:
    if not SHARED_DATA.is_dir():
        pytest.skip(SHARED_MISSING)
    return SHARED_DATA


@pytest.fixture
def raw_data() -> Path:
    return RAW


def run_cli(*args: str, capsys=None):
    """Run the labreduce CLI in-process; returns (exit code, stdout, stderr)."""
    from labreduce.cli.main import main

    code = main([str(a) for a in args])
    if capsys is not None:
        out = capsys.readouterr()
        return code, out.out, out.err
    return code, "", ""
