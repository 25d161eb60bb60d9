"""Suggestions for a mistyped name: the closest expected names (difflib), one way for every message (issue 19).

>>> did_you_mean("m_fed_g", ["m_feed_g", "m_mother_g", "m_debris_g"])
"did you mean 'm_feed_g'?"
"""
from __future__ import annotations

import difflib
from typing import Iterable


def closest(word: str, candidates: Iterable[str], n: int = 3, cutoff: float = 0.6) -> list[str]:
    """The candidates closest to ``word`` (case-insensitive, best first; at most ``n``)."""
    cands = list(dict.fromkeys(str(c) for c in candidates))
    by_lower = {c.lower(): c for c in cands}
    return [by_lower[m] for m in difflib.get_close_matches(str(word).lower(), list(by_lower), n=n, cutoff=cutoff)]


def did_you_mean(word: str, candidates: Iterable[str], n: int = 3) -> str:
    """``"did you mean 'a' or 'b'?"`` for the closest candidates, or ``""`` when none is close."""
    found = closest(word, candidates, n=n)
    return f"did you mean {' or '.join(repr(c) for c in found)}?" if found else ""
