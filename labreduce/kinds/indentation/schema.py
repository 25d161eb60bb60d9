"""What the indentation kind reads: load-displacement exports (no data-entry workbook) and its settings.

The curves are read by :mod:`labreduce.readers.indentation` (one CSV/TXT per indent or one XLSX sheet per indent,
grouped by material in sub-folders or by a ``material:`` line). The settings are the Oliver-Pharr constants and
curve-analysis options of :data:`~labreduce.kinds.indentation.reduction.DEFAULT_SETTINGS`, plus the instrument's
load range ``instrument_max_load_mN``.
"""
from __future__ import annotations

from pathlib import Path

from labreduce.core.errors import Flag, InputError
from labreduce.core.result import merge_settings
from labreduce.kinds.indentation.reduction import DEFAULT_SETTINGS
from labreduce.readers.indentation import DEFAULT_INSTRUMENT_MAX_LOAD_N, IndentCurve, read_indentation

SCHEMA = None  # instrument exports, not a data-entry workbook: `labreduce template indentation` has nothing to write
KNOWN_SETTINGS = set(DEFAULT_SETTINGS) | {"instrument_max_load_mN"}
POSITIVE_SETTINGS = ("k_ind", "epsilon", "beta", "E_ind_GPa")
POISSON_SETTINGS = ("nu", "nu_ind")


def check_settings(settings: dict) -> tuple[dict, list[Flag], float]:
    """The analysis settings (defaults updated), an info flag per unknown setting, and the instrument's maximum
    load [N]. Raises InputError for a constant that is not positive or a Poisson ratio outside (−1, 0.5)."""
    # `labreduce run --set` passes one settings dict to every kind: note, do not refuse, the others' settings
    s, unknown = merge_settings(settings, DEFAULT_SETTINGS, "indentation", known=KNOWN_SETTINGS)
    for k in POSITIVE_SETTINGS:
        if not (isinstance(s[k], (int, float)) and s[k] > 0):
            raise InputError("indentation setting must be a positive number", field=k, got=s[k])
    for k in POISSON_SETTINGS:
        if not (isinstance(s[k], (int, float)) and -1 < s[k] < 0.5):
            raise InputError("Poisson ratio out of range", field=k, expected="-1 < nu < 0.5", got=s[k])
    max_load_N = float(s.pop("instrument_max_load_mN", DEFAULT_INSTRUMENT_MAX_LOAD_N * 1e3)) / 1e3
    return s, unknown, max_load_N


def read_curves(path: str | Path, max_load_N: float) -> list[IndentCurve]:
    """Every load-displacement curve under ``path`` (a file or a folder, material sub-folders allowed)."""
    return read_indentation(path, instrument_max_load_N=max_load_N)
