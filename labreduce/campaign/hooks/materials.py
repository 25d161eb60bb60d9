"""Campaign hook: ``labreduce run`` writes ``<out>/materials.json`` and ``materials.csv``, the materials registry
built from this run's characterisation results (density, hardness, E with provenance), for the kernel files and
other tools. Runs first, so the summary lists it before the kernels."""
from __future__ import annotations

from pathlib import Path

from labreduce.campaign.hooks import register
from labreduce.core.io import write_csv, write_json
from labreduce.kinds.materials import materials_from_results, materials_table


@register(order=10)
def write_materials(campaign, out, results, report: bool = True) -> dict | None:
    """Write the registry of the measured materials; None (nothing written) when no result measures one."""
    mats = materials_from_results(results)
    if not mats:
        return None
    out = Path(out)
    write_json(out / "materials.json", {name: m.to_dict() for name, m in mats.items()})
    write_csv(out / "materials.csv", materials_table(mats))
    return {"materials": {"path": "materials.json", "names": list(mats)}}  # relative: reruns elsewhere compare equal
