"""The hypothesis settings profile of tests/conftest.py (issue 22): derandomised under CI."""
from __future__ import annotations

import os

import pytest


def test_hypothesis_profile_is_derandomised_under_ci():
    """conftest loads the ``ci`` profile when CI=true: derandomize=True, so CI runs the same examples each time
    (a failure reproduces, a pass is not the luck of one draw)."""
    hypothesis = pytest.importorskip("hypothesis")
    assert hypothesis.settings.get_profile("ci").derandomize is True
    if os.environ.get("CI", "").lower() == "true":
        assert hypothesis.settings.default.derandomize is True
