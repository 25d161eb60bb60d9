"""Collect the kernels of reduced experiments into one kernel set with provenance (``labreduce run`` and
``labreduce kernels export``).

Each kernel gets the raw files (with SHA-256) and the settings of the reduction that produced it; the file gets the
campaign, every raw file, the settings per experiment type, the labreduce version and the creation time. An entry
that a reduction returns but that fails the kernel checks is not written; it is listed under
``provenance.skipped`` with the reason (a reduction bug should not stop the campaign from exporting the rest).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable

from labreduce import __version__, kinds
from labreduce.core.errors import InputError
from labreduce.core.io import dumps_json, sha256
from labreduce.kernels.check import default_name
from labreduce.kernels.model import Kernel, KernelSet, utc_now
from labreduce.kinds.materials import materials_from_results


def _plain(obj) -> object:
    """JSON-safe copy (Paths, numpy numbers, NaN -> null)."""
    return json.loads(dumps_json(obj))


def _raw_files(files: Iterable) -> list[dict]:
    out = []
    for p in files or []:
        p = Path(p)
        out.append({"path": str(p), "sha256": sha256(p) if p.is_file() else None})
    return out


def kernels_from_results(results, campaign: str | Path | None = None) -> KernelSet:
    """A :class:`KernelSet` from ``[(kind, result), ...]`` (every ``result.kernels()`` entry, with provenance)."""
    kernels: list[Kernel] = []
    skipped: list[dict] = []
    all_files: list[dict] = []
    settings: dict = {}
    seen: dict[str, int] = {}
    for kind, res in results:
        kname = getattr(kind, "name", str(kind))
        files = _raw_files(getattr(res, "files", []))
        all_files += files
        settings[kname] = _plain(getattr(res, "settings", {}) or {})
        try:
            entries = res.kernels() or []
        except NotImplementedError:
            entries = []
        except InputError as err:
            skipped.append({"experiment": kname, "entry": None, "name": None, "error": str(err)})
            entries = []
        for j, e in enumerate(entries):
            e = _plain(dict(e))
            cov = e.get("covariance")
            if isinstance(cov, dict) and isinstance(cov.get("matrix"), list) and any(
                    x is None for r in cov["matrix"] if isinstance(r, list) for x in r):
                # an undefined covariance (too few points) is dropped, not the kernel
                e["covariance"] = None
                e["notes"] = ((e.get("notes") or "") + "; covariance not finite (too few points?), omitted").lstrip("; ")
            base = e.get("name") or default_name(e)
            seen[base] = seen.get(base, 0) + 1
            e["name"] = base if seen[base] == 1 else f"{base}#{seen[base]}"
            e["provenance"] = {"experiment": kname, "raw_files": files, "settings": settings[kname],
                               "labreduce_version": __version__, **(e.get("provenance") or {})}
            try:
                kernels.append(Kernel.from_dict(e, where=f"{kname}.kernels()[{j}]"))
            except InputError as err:
                skipped.append({"experiment": kname, "entry": j, "name": e["name"], "error": str(err)})
    prov = {"source": "campaign", "campaign": None if campaign is None else str(campaign),
            "raw_files": all_files, "settings": settings}
    mats = materials_from_results(results)  # properties measured in the same campaign travel with the kernels
    if mats:
        prov["materials"] = {n: _plain(m.to_dict()) for n, m in mats.items()}
    if skipped:
        prov["skipped"] = skipped
    return KernelSet(kernels=kernels, provenance=prov, created=utc_now(), labreduce_version=__version__)


def export_campaign(campaign: str | Path, settings_for=lambda kind: {}, progress=None) -> KernelSet:
    """Reduce every recognised experiment folder of ``campaign`` and collect its kernels (nothing is written)."""
    campaign = Path(campaign)
    if not campaign.is_dir():
        raise InputError("campaign folder not found", file=campaign, expected="a folder with impact/, cyclone/, "
                         "jet/ ... sub-folders")
    found = kinds.find_in_campaign(campaign)
    it = progress(found, desc="reducing", unit="kind") if progress else found
    results = [(kind, kind.reduce(folder, **settings_for(kind))) for kind, folder in it]
    return kernels_from_results(results, campaign=campaign)
