"""Result objects: what every reduction, fit and model run returns.

Like lmfit's ``ModelResult``, a result carries its numbers, their uncertainties and statistics, the flags raised on
the way, and can report itself (``report()``), serialise itself (``to_json()``), and give the report sections,
tables and figures that describe it.
"""
from __future__ import annotations

import html
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from labreduce.core.errors import Flag
from labreduce.core.io import dumps_json


def merge_settings(settings: dict, defaults: dict, kind: str, known=None) -> tuple[dict, list[Flag]]:
    """The defaults updated by the settings a reduction knows (``known``, default the defaults' keys), and an
    info flag for each setting it ignores (a typo in ``--set`` should be visible, not silently dropped)."""
    known = set(defaults) if known is None else set(known)
    merged = {**defaults, **{k: v for k, v in settings.items() if k in known}}
    flags = [Flag("unknown_setting", kind, f"setting '{k}' ignored", level="info") for k in sorted(set(settings) - known)]
    return merged, flags


def flag_lines(flags) -> list[str]:
    """The ``[[flags]]`` block of a plain-text report (nothing when there are no flags)."""
    if not flags:
        return []
    return ["[[flags]]", *(f"    {f}" for f in flags)]


@dataclass
class ReductionResult:
    """Base class of every experiment reduction (impact, cyclone, jet, psd, dem, indentation, porosimetry, edx).

    Subclasses are dataclasses that add their own fields (all with defaults) after ``kind``, ``files`` (raw
    inputs), ``flags`` and ``settings`` (the settings used), and override :meth:`to_json`, :meth:`tables`,
    :meth:`figures`, :meth:`report_sections`; optionally :meth:`summary_rows` (campaign summary table),
    :meth:`kernels` (entries for the kernel file), :meth:`parameters`, :meth:`material_properties` (entries for
    the materials registry, :mod:`labreduce.kinds.materials`) and :meth:`report` (plain text).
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

    def parameters(self) -> dict[str, dict]:
        """The fitted or derived numbers (lmfit's ``params``): ``{name: {"value", "stderr", "unit", ...}}``;
        empty unless a kind gives them."""
        return {}

    def material_properties(self) -> dict[str, dict[str, dict]]:
        """Measured material properties, ``{material: {property: record}}`` (see
        :func:`labreduce.kinds.materials.property_record`); empty for kinds that measure none."""
        return {}

    def summary(self) -> dict:
        """Counts for a one-line summary: kind, number of raw files and of flags (by level)."""
        levels: dict[str, int] = {}
        for f in self.flags:
            levels[f.level] = levels.get(f.level, 0) + 1
        return {"kind": self.kind, "n_files": len(self.files), "n_flags": len(self.flags), "flags_by_level": levels}

    def _repr_html_(self) -> str:
        """Jupyter's view: the counts of :meth:`summary`, the tables (first rows) and every flag (issue 19)."""
        s = self.summary()
        levels = ", ".join(f"{n} {lv}" for lv, n in sorted(s["flags_by_level"].items())) or "none"
        parts = [f"<h4>{html.escape(type(self).__name__)}: {html.escape(self.kind)}</h4>",
                 f"<p>{s['n_files']} raw file(s); flags: {html.escape(levels)}</p>"]
        for name, df in self.tables().items():
            parts.append(f"<details><summary>{html.escape(name)} ({len(df)} rows)</summary>"
                         f"{df.head(20).to_html(index=False, max_cols=20)}</details>")
        if self.flags:
            items = "".join(f"<li>{html.escape(f.level)}: {html.escape(str(f))}</li>" for f in self.flags)
            parts.append(f"<details><summary>flags</summary><ul>{items}</ul></details>")
        return "\n".join(parts)

    def report(self) -> str:
        """A plain-text report of the result (like lmfit's ``fit_report``)."""
        lines = [f"[[{self.kind} reduction]]", f"    files: {len(self.files)}"]
        doc = json.loads(dumps_json(self.to_json()))
        for k, v in doc.items():
            if isinstance(v, list):
                lines.append(f"    {k}: {len(v)} entries")
            else:
                lines.append(f"    {k}: {v}")
        return "\n".join(lines + flag_lines(self.flags))
