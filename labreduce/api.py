"""The Python interface for notebooks and scripts, beside the command line (issue 19).

>>> import labreduce
>>> res = labreduce.reduce("porosimetry", "raw_data/characterisation/porosimetry")
>>> sorted(res.tables())                        # pandas DataFrames, the CSV files of `labreduce run`
['porosimetry_runs', 'porosimetry_summary']
>>> res.summary()["kind"]
'porosimetry'

``reduce(kind, path, **settings)`` returns the kind's own result object (a
:class:`~labreduce.core.result.ReductionResult`: ``tables()``, ``figures()``, ``kernels()``, ``to_json()``,
``summary()``, ``report()``, and an HTML view in Jupyter); ``read_psd(path)`` reads any supported PSD export;
``labreduce.kernels.load(path)`` reads a kernel file; ``labreduce.pbm`` runs the population balance model. Bad input
raises :class:`~labreduce.core.errors.InputError` naming file, sheet, row and column, as the CLI prints it.
"""
from __future__ import annotations

from pathlib import Path

from labreduce import kinds
from labreduce.core.errors import InputError
from labreduce.core.names import did_you_mean
from labreduce.readers.psd import read_psd as _read_psd

__all__ = ["reduce", "read_psd", "kinds_available"]


def kinds_available() -> dict[str, str]:
    """The experiment kinds ``reduce`` knows: name -> title, in report order."""
    return {name: k.title for name, k in kinds.discover().items()}


def _kind(name: str):
    known = kinds.discover()
    if name not in known:
        hint = did_you_mean(name, known)
        raise InputError(f"unknown experiment kind '{name}'", field="kind",
                         expected=(hint + " " if hint else "") + "one of " + ", ".join(known))
    return known[name]


def reduce(kind: str, path: str | Path, **settings):
    """Reduce one experiment type from a workbook, a folder of sheet CSVs or a folder of workbooks.

    Parameters
    ----------
    kind : str
        An experiment kind (``"impact"``, ``"cyclone"``, ``"jet"``, ``"psd"``, ``"dem"``, ``"indentation"``,
        ``"porosimetry"``, ``"edx"``; see :func:`kinds_available`).
    path : str or Path
        What ``labreduce reduce KIND PATH`` reads.
    **settings
        Reduction settings, as ``--set KEY=VALUE`` (e.g. ``model_selection="full"``); a kind refuses or flags
        names it does not know.

    Returns
    -------
    ReductionResult
        The kind's result: ``tables()`` (DataFrames), ``figures()`` (matplotlib figures), ``kernels()``,
        ``to_json()``, ``summary()``, ``report()``; Jupyter shows it as an HTML summary.
    """
    k = _kind(kind)
    p = Path(path)
    if not p.exists():
        raise InputError("path does not exist", file=p, expected=f"a {k.name} workbook, folder of sheet CSVs or "
                         f"folder of workbooks (relative paths start at {Path.cwd()})")
    return k.reduce(p, **settings)


def read_psd(path: str | Path, format: str | None = None):
    """Read a PSD export of any supported instrument (format sniffed from the content; ``format`` forces one).

    Returns a :class:`~labreduce.psd.distribution.PSDData`: its records' size classes and fractions, and what
    the file itself reported.
    """
    p = Path(path)
    if not p.exists():
        raise InputError("path does not exist", file=p, expected="a PSD export")
    return _read_psd(p, format=format)
