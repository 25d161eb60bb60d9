"""Result objects: what every reduction, fit and model run returns.

Like lmfit's ``ModelResult``, a result carries its numbers, their uncertainties and statistics, the flags raised on
the way, and can report itself (``report()``), serialise itself (``to_json()``), and give the report sections,
tables and figures that describe it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from labreduce.core.errors import Flag


def merge_settings(settings: dict, defaults: dict, kind: str, known=None) -> tuple[dict, list[Flag]]:
    """The defaults updated by the settings a reduction knows (``known``, default the defaults' keys), and an
    info flag for each setting it ignores (a typo in ``--set`` should be visible, not silently dropped)."""
    known = set(defaults) if known is None else set(known)
    merged = {**defaults, **{k: v for k, v in settings.items() if k in known}}
    flags = [Flag("unknown_setting", kind, f"setting '{k}' ignored", level="info") for k in sorted(set(settings) - known)]
    return merged, flags


@dataclass
class ReductionResult:
    """Base class of experiment reductions (impact, cyclone, jet, ...).

    Subclasses fill ``files`` (raw inputs), ``flags``, and override :meth:`to_json`, :meth:`tables`,
    :meth:`figures`, :meth:`report_sections`; optionally :meth:`summary_rows` (campaign summary table) and
    :meth:`kernels` (entries for the kernel file).
    """

    kind: str
    files: list[Path] = field(default_factory=list)
    flags: list[Flag] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict:
        raise NotImplementedError

    def tables(self) -> dict[str, pd.DataFrame]:
        return {}

    def figures(self) -> dict:
        """Map of figure name to a matplotlib Figure (built on call)."""
        return {}

    def report_sections(self) -> list:
        return []

    def summary_rows(self) -> list[dict]:
        return []

    def kernels(self) -> list[dict]:
        return []

    def report(self) -> str:
        """A plain-text report of the result (like lmfit's ``fit_report``)."""
        import json

        from labreduce.core.io import dumps_json

        lines = [f"[[{self.kind} reduction]]", f"    files: {len(self.files)}"]
        doc = json.loads(dumps_json(self.to_json()))
        for k, v in doc.items():
            if isinstance(v, list):
                lines.append(f"    {k}: {len(v)} entries")
            else:
                lines.append(f"    {k}: {v}")
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)
