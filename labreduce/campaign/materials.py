"""Materials registry: per-material properties measured by the characterisation reductions, with provenance.

Other reductions and the kernel files look the particle density ρ_p, hardness H and Young's modulus E up here instead
of having them typed a second time into a ``materials`` sheet::

    from labreduce.campaign.materials import load_materials
    mats = load_materials("raw_data")          # reduces raw_data/characterisation/{porosimetry,indentation,edx}
    rho_p = mats["F-CLC"].value("density")     # kg/m³ (envelope density, mercury porosimetry)
    mats["F-CLC"].properties["hardness"]       # {"value": ..., "unit": "Pa", "cv": ..., "n": ..., "source": ...}

Every property carries where it came from: the reduction, the method, the raw files and their SHA-256, n and CV.
Values are SI (kg/m³, Pa, dimensionless).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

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


def _prop(stat: dict, scale: float, unit: str, source: str, method: str, files: dict, notes: str = "") -> dict:
    return {"value": stat["mean"] * scale, "unit": unit, "sd": stat["sd"] * scale, "cv": stat["cv"], "n": stat["n"],
            "source": source, "method": method, "files": files, "notes": notes}


def materials_from_results(results) -> dict[str, MaterialRecord]:
    """Build the registry from already-reduced results (``[(kind, result)]`` as ``run_campaign`` holds them, or a
    list of results)."""
    from labreduce.core.io import sha256
    from labreduce.kinds.edx.reduction import EdxResult
    from labreduce.kinds.indentation.reduction import IndentationResult
    from labreduce.kinds.porosimetry.reduction import PorosimetryResult

    out: dict[str, MaterialRecord] = {}

    def rec(name: str) -> MaterialRecord:
        return out.setdefault(name, MaterialRecord(name))

    for item in results:
        res = item[1] if isinstance(item, tuple) else item
        if isinstance(res, PorosimetryResult):
            for mat, v in res.material_values().items():
                files = {str(f): sha256(f) for f in sorted(set(res.runs.loc[res.runs.material == mat, "file"]))}
                method = "mercury intrusion porosimetry"
                r = rec(mat)
                r.properties["density"] = _prop(v["envelope_density_kg_m3"], 1.0, "kg/m^3", "porosimetry",
                                                method + ", envelope density", files)
                r.properties["skeletal_density"] = _prop(v["skeletal_density_kg_m3"], 1.0, "kg/m^3", "porosimetry",
                                                         method, files)
                if pd.notna(v["bulk_density_kg_m3"]["mean"]):
                    r.properties["bulk_density"] = _prop(v["bulk_density_kg_m3"], 1.0, "kg/m^3", "porosimetry",
                                                         method, files)
                r.properties["porosity"] = _prop(v["porosity"], 1.0, "", "porosimetry", method, files)
        elif isinstance(res, IndentationResult):
            s = res.settings
            for mat, g in res.material_values().items():
                used = [i for i in res.indents if i.material == mat and i.name in g["indents"]
                        and abs(i.nominal_load_N * 1e3 - g["nominal_load_mN"]) < 1e-6]
                files = {f: sha256(f) for f in sorted({i.file for i in used})}
                method = (f"nano-indentation, Oliver-Pharr, {g['nominal_load_mN']:g} mN, k_ind={s.get('k_ind')}, "
                          f"E_ind={s.get('E_ind_GPa')} GPa, nu_ind={s.get('nu_ind')}, nu={s.get('nu')}")
                r = rec(mat)
                note = f"{g['n_valid']} valid of {g['n_indents']} indents"
                r.properties["hardness"] = _prop(g["H_GPa"], 1e9, "Pa", "indentation", method, files, note)
                r.properties["youngs_modulus"] = _prop(g["E_GPa"], 1e9, "Pa", "indentation", method, files, note)
                r.properties["reduced_modulus"] = _prop(g["E_r_GPa"], 1e9, "Pa", "indentation", method, files, note)
        elif isinstance(res, EdxResult):
            for mat, v in res.material_values().items():
                files = {str(f): sha256(f) for f in sorted(set(res.spectra.loc[res.spectra.material == mat, "file"]))}
                st = v["mn_o_mean_of_ratios"] if v["mn_o_definition"] == "mean_of_ratios" else \
                    {"mean": v["mn_o_ratio_of_means"], "sd": float("nan"), "cv": float("nan"), "n": v["n_spectra"]}
                rec(mat).properties["mn_o_ratio"] = _prop(st, 1.0, "", "edx", f"EDX, {v['mn_o_definition']}", files,
                                                          f"nearest oxide {v['nearest_oxide']}")
    return dict(sorted(out.items()))


def load_materials(campaign_dir: str | Path, settings: dict | None = None) -> dict[str, MaterialRecord]:
    """Reduce ``campaign_dir/characterisation/{porosimetry,indentation,edx}`` (those present) into the registry.

    ``campaign_dir`` may also be the ``characterisation`` folder itself. ``settings`` maps a kind name to its
    reduction settings. Returns ``{material: MaterialRecord}`` (empty when nothing is there).
    """
    from labreduce.kinds.edx.reduction import reduce_edx
    from labreduce.kinds.indentation.reduction import reduce_indentation
    from labreduce.kinds.porosimetry.reduction import reduce_porosimetry

    base = Path(campaign_dir)
    if (base / "characterisation").is_dir():
        base = base / "characterisation"
    settings = settings or {}
    results = []
    for name, fn in (("porosimetry", reduce_porosimetry), ("indentation", reduce_indentation), ("edx", reduce_edx)):
        d = base / name
        if d.is_dir():
            results.append(fn(d, **settings.get(name, {})))
    return materials_from_results(results)


def materials_table(materials: dict[str, MaterialRecord]) -> pd.DataFrame:
    """The registry as a ``materials`` sheet (one row per material)."""
    return pd.DataFrame([m.materials_row() for m in materials.values()])
