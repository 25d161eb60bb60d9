"""The result of a mercury porosimetry reduction: densities and porosity per run and per material (thesis
Table 2-4), with its tables, figures, report sections, JSON and material properties (ρ_p of the kernels)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.io import sha256
from labreduce.core.result import ReductionResult, flag_lines
from labreduce.core.stats import mean_cv
from labreduce.kinds.materials import property_record
from labreduce.kinds.porosimetry.figures import densities_figure

METHOD = "mercury intrusion porosimetry"


@dataclass
class PorosimetryResult(ReductionResult):
    """Mercury porosimetry reduction: one row per run (``runs``) and per material the mean and CV of the
    envelope, skeletal and bulk density and the porosity (Table 2-4)."""

    runs: pd.DataFrame = field(default_factory=pd.DataFrame)

    def material_values(self) -> dict[str, dict]:
        """Per material: n runs and :func:`~labreduce.core.stats.mean_cv` of each density [kg/m³] and ε_p [-]."""
        out = {}
        for mat, g in self.runs.groupby("material", sort=True):
            out[mat] = {"n": len(g), **{q: mean_cv(g[q]) for q in ("envelope_density_kg_m3", "skeletal_density_kg_m3",
                                                                   "bulk_density_kg_m3", "porosity")}}
        return out

    def table_2_4(self) -> pd.DataFrame:
        mv = self.material_values()

        def fmt(d, unit="kg/m³", scale=1.0, dec=0):
            if not np.isfinite(d["mean"]):
                return "n/a"
            cv = f" (CV={d['cv'] * 100:.1f}%)" if np.isfinite(d["cv"]) else ""
            return f"{d['mean'] * scale:.{dec}f} {unit}{cv}"

        return pd.DataFrame({"": ["envelope density", "skeletal density", "bulk density", "porosity", "runs"],
                             **{m: [fmt(v["envelope_density_kg_m3"]), fmt(v["skeletal_density_kg_m3"]),
                                    fmt(v["bulk_density_kg_m3"]), fmt(v["porosity"], "%", 100, 1), str(v["n"])]
                                for m, v in mv.items()}})

    def to_json(self) -> dict:
        return {"kind": self.kind, "settings": self.settings,
                "materials": self.material_values(),
                "table_2_4": {m: f"{v['envelope_density_kg_m3']['mean']:.0f} kg/m³"
                              for m, v in self.material_values().items()},
                "runs": self.runs.to_dict(orient="records"),
                "files": [str(f) for f in self.files], "flags": [f.to_dict() for f in self.flags]}

    def tables(self) -> dict[str, pd.DataFrame]:
        return {"porosimetry_runs": self.runs, "porosimetry_summary": self.table_2_4()}

    def figures(self) -> dict:
        if self.runs.empty:
            return {}
        return {"porosimetry_densities": densities_figure(self.material_values())}

    def report_sections(self) -> list:
        blocks = [Paragraph("Envelope (particle) density is the ρ_p of the attrition kernels. Where the report does "
                            "not state it, it follows from the bulk density and the interparticle intrusion volume."),
                  Equation("1/ρ_env = 1/ρ_bulk − V_inter", ""),
                  Equation("ε_p = 1 − ρ_env / ρ_skel", ""),
                  Table("Particle densities and porosity (format of Table 2-4)", self.table_2_4()),
                  Table("Runs", self.runs.drop(columns=["file", "row"], errors="ignore").round(4))]
        for name, fig in self.figures().items():
            blocks.append(Figure(name.replace("_", " "), fig))
        return [Section("Mercury porosimetry", blocks)]

    def report(self) -> str:
        lines = ["[[porosimetry reduction]]", f"    files: {len(self.files)}   runs: {len(self.runs)}",
                 "[[Table 2-4: per material, mean (CV) over runs]]"]
        for m, v in self.material_values().items():
            e, k, b, p = (v[q] for q in ("envelope_density_kg_m3", "skeletal_density_kg_m3", "bulk_density_kg_m3",
                                         "porosity"))
            cv = lambda d: f" (CV={d['cv'] * 100:.1f}%)" if np.isfinite(d["cv"]) else ""  # noqa: E731
            lines.append(f"    {m:<10} envelope {e['mean']:.0f} kg/m³{cv(e)}   skeletal {k['mean']:.0f} kg/m³{cv(k)}"
                         f"   bulk {b['mean']:.0f} kg/m³   porosity {p['mean'] * 100:.1f} %   n = {v['n']}")
        return "\n".join(lines + flag_lines(self.flags))

    def summary_rows(self) -> list[dict]:
        return [{"material": m, "n": v["n"],
                 "envelope_density_kg_m3": v["envelope_density_kg_m3"]["mean"],
                 "envelope_density_cv": v["envelope_density_kg_m3"]["cv"], "porosity": v["porosity"]["mean"]}
                for m, v in self.material_values().items()]

    def material_properties(self) -> dict[str, dict[str, dict]]:
        """Envelope density (the ρ_p of the kernels), skeletal and bulk density [kg/m³] and porosity [-] of each
        material, with the raw files' SHA-256."""
        out = {}
        for mat, v in self.material_values().items():
            files = {str(f): sha256(f) for f in sorted(set(self.runs.loc[self.runs.material == mat, "file"]))}
            p = {"density": property_record(v["envelope_density_kg_m3"], 1.0, "kg/m^3", "porosimetry",
                                            METHOD + ", envelope density", files),
                 "skeletal_density": property_record(v["skeletal_density_kg_m3"], 1.0, "kg/m^3", "porosimetry",
                                                     METHOD, files)}
            if pd.notna(v["bulk_density_kg_m3"]["mean"]):
                p["bulk_density"] = property_record(v["bulk_density_kg_m3"], 1.0, "kg/m^3", "porosimetry", METHOD,
                                                    files)
            p["porosity"] = property_record(v["porosity"], 1.0, "", "porosimetry", METHOD, files)
            out[mat] = p
        return out
