"""Materials registry: per-material properties measured by the characterisation kinds, with provenance.

Other reductions and the kernel files look the particle density ρ_p, hardness H and Young's modulus E up here instead
of having them typed a second time into a ``materials`` sheet::

    from labreduce.kinds.materials import load_materials
    mats = load_materials("raw_data")          # reduces raw_data/characterisation/{porosimetry,indentation,edx}
    rho_p = mats["F-CLC"].value("density")     # kg/m³ (envelope density, mercury porosimetry)
    mats["F-CLC"].properties["hardness"]       # {"value": ..., "unit": "Pa", "cv": ..., "n": ..., "source": ...}

Every property carries where it came from: the reduction, the method, the raw files and their SHA-256, n and CV.
Values are SI (kg/m³, Pa, dimensionless).

A shared module of the kinds layer, not a kind: it imports no kind package. The kinds that measure material
properties say so in the registry (``ExperimentKind.extra["measures_materials"]``) and their results give them
(``result.material_properties()``, duck-typed), each built with :func:`property_record`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from labreduce.kinds.registry import ExperimentKind, discover

#: property name -> (unit, description)
PROPERTIES = {
    "density": ("kg/m^3", "particle envelope density ρ_p (mercury porosimetry)"),
    "skeletal_density": ("kg/m^3", "skeletal (apparent) density (mercury porosimetry)"),
    "bulk_density": ("kg/m^3", "bulk density at the filling pressure (mercury porosimetry)"),
    "porosity": ("", "intraparticle porosity 1 − ρ_env/ρ_skel"),
    "hardness": ("Pa", "hardness H = F_max/A (nano-indentation, Eq 2-4)"),
    "youngs_modulus": ("Pa", "Young's modulus E (nano-indentation, Eq 2-3)"),
    "reduced_modulus": ("Pa", "reduced modulus E_r (nano-indentation, Eq 2-1)"),
    "mn_o_ratio": ("", "Mn/O mass ratio (EDX)"),
}


@dataclass
class MaterialRecord:
    """One material's measured properties. ``properties[name]`` is a dict with ``value`` (SI), ``unit``, ``cv``,
    ``sd``, ``n``, ``source`` (the reduction kind), ``method``, ``files`` {path: sha256} and ``notes``."""

    name: str
    properties: dict[str, dict[str, Any]] = field(default_factory=dict)

    def value(self, prop: str, default: float | None = None) -> float | None:
        p = self.properties.get(prop)
        return p["value"] if p is not None else default

    def has(self, prop: str) -> bool:
        return prop in self.properties

    def to_dict(self) -> dict:
        return {"name": self.name, "properties": self.properties}

    def materials_row(self) -> dict:
        """A row for a ``materials`` sheet (``material``, ``density_kg_m3``, ...) with provenance columns."""
        row: dict[str, Any] = {"material": self.name}
        if self.has("density"):
            row["density_kg_m3"] = self.value("density")
        if self.has("hardness"):
            row["hardness_GPa"] = self.value("hardness") / 1e9
        if self.has("youngs_modulus"):
            row["youngs_modulus_GPa"] = self.value("youngs_modulus") / 1e9
        row["source"] = "; ".join(f"{k}: {p['source']}" for k, p in self.properties.items()
                                  if k in ("density", "hardness", "youngs_modulus"))
        return row


def property_record(stat: dict, scale: float, unit: str, source: str, method: str, files: dict,
                    notes: str = "") -> dict:
    """One measured property: the mean of ``stat`` (:func:`labreduce.core.stats.mean_cv`) and its SD times
    ``scale`` (to SI ``unit``), CV and n, with the reduction kind (``source``), ``method``, ``files``
    {path: sha256} and ``notes``."""
    return {"value": stat["mean"] * scale, "unit": unit, "sd": stat["sd"] * scale, "cv": stat["cv"], "n": stat["n"],
            "source": source, "method": method, "files": files, "notes": notes}


def material_kinds() -> list[ExperimentKind]:
    """The registered kinds whose results measure material properties, in report order."""
    return [k for k in discover().values() if k.extra.get("measures_materials")]


def materials_from_results(results) -> dict[str, MaterialRecord]:
    """Build the registry from already-reduced results (``[(kind, result)]`` as ``run_campaign`` holds them, or a
    list of results): every result's ``material_properties()``, in the order given; sorted by material."""
    out: dict[str, MaterialRecord] = {}
    for item in results:
        res = item[1] if isinstance(item, tuple) else item
        props = getattr(res, "material_properties", None)
        for mat, found in (props() if callable(props) else {}).items():
            out.setdefault(mat, MaterialRecord(mat)).properties.update(found)
    return dict(sorted(out.items()))


def load_materials(campaign_dir: str | Path, settings: dict | None = None) -> dict[str, MaterialRecord]:
    """Reduce the characterisation folders of ``campaign_dir`` (``characterisation/{porosimetry,indentation,edx}``,
    those present) into the registry.

    ``campaign_dir`` may also be the ``characterisation`` folder itself. ``settings`` maps a kind name to its
    reduction settings. Returns ``{material: MaterialRecord}`` (empty when nothing is there).
    """
    base = Path(campaign_dir)
    settings = settings or {}
    results = []
    for kind in material_kinds():
        # the kind's folder in the campaign, or its last part when given the characterisation folder itself
        d = next((c for c in (base / kind.dirname, base / Path(kind.dirname).name) if c.is_dir()), None)
        if d is not None:
            results.append(kind.reduce(d, **settings.get(kind.name, {})))
    return materials_from_results(results)


def materials_table(materials: dict[str, MaterialRecord]) -> pd.DataFrame:
    """The registry as a ``materials`` sheet (one row per material)."""
    return pd.DataFrame([m.materials_row() for m in materials.values()])
