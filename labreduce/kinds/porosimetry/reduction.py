"""Mercury intrusion porosimetry summaries: bulk, envelope (particle) and skeletal density, porosity (Table 2-4).

The porosimeter's summary report gives, per run, the bulk density of the sample at the filling pressure, the
apparent (skeletal) density at the highest pressure and, for a powder, the mercury volume intruded between the
particles before the particles' own pores fill. From them (Webb and Orr 1997, Ch 4; ISO 15901-1):

- envelope density 1/ρ_env = 1/ρ_bulk − V_inter (V_inter: interparticle intrusion per gram), or a value the
  report states directly;
- intraparticle porosity ε_p = 1 − ρ_env / ρ_skel;
- bed porosity at filling ε_bed = 1 − ρ_bulk / ρ_env;
- consistency: the total intrusion per gram must equal 1/ρ_bulk − 1/ρ_skel.

ρ_env is the particle density ρ_p that enters every attrition kernel (thesis Table 2-4: F-CLC 3300 kg/m³,
E-CLC 3000 kg/m³).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, row_error, find_workbooks
from labreduce.kinds.indentation.reduction import mean_cv
from labreduce.core.result import ReductionResult, merge_settings

SCHEMA = WorkbookSchema(
    kind="porosimetry",
    instructions="""One row per mercury porosimetry run (the instrument's summary report).
Densities in g/ml (other units are converted when the header says so, e.g. 'envelope_density_kg_m3').
Give the envelope (particle) density directly, or the interparticle intrusion volume (ml/g) so that
1/rho_env = 1/rho_bulk - V_inter, or the intraparticle porosity (%).""",
    sheets=(
        Sheet("porosimetry", description="mercury intrusion summary, one row per run", unique=("sample",), columns=(
            Column("sample", kind="str", description="run / sample id"),
            Column("material", kind="str", description="material name, e.g. F-CLC"),
            Column("bulk_density", "g_ml", min=0, min_exclusive=True, max=25, blank_ok=True, required=False,
                   description="bulk density at the filling pressure"),
            Column("skeletal_density", "g_ml", min=0, min_exclusive=True, max=25,
                   description="apparent (skeletal) density at the highest pressure"),
            Column("envelope_density", "g_ml", min=0, min_exclusive=True, max=25, blank_ok=True, required=False,
                   description="envelope (particle) density, if the report states it"),
            Column("interparticle_intrusion_ml_g", min=0, blank_ok=True, required=False,
                   description="mercury intruded between particles (before intraparticle filling), ml/g"),
            Column("total_intrusion_ml_g", min=0, blank_ok=True, required=False,
                   description="total intrusion volume, ml/g (consistency check)"),
            Column("porosity_pct", min=0, max=100, max_exclusive=True, blank_ok=True, required=False,
                   description="intraparticle porosity, % (if stated)"),
        ), example_rows=({"sample": "F-CLC-1", "material": "F-CLC", "bulk_density_g_ml": 2.05,
                          "skeletal_density_g_ml": 3.62, "interparticle_intrusion_ml_g": 0.185},)),
    ),
)

DEFAULT_SETTINGS = {"porosity_tolerance": 0.01, "intrusion_tolerance": 0.05}


def envelope_from_bulk(rho_bulk: float, v_inter: float) -> float:
    """Envelope density from bulk density and interparticle intrusion: 1/ρ_env = 1/ρ_bulk − V_inter (consistent
    units, e.g. g/ml and ml/g)."""
    inv = 1.0 / rho_bulk - v_inter
    return 1.0 / inv if inv > 0 else float("nan")


def intraparticle_porosity(rho_env: float, rho_skel: float) -> float:
    """ε_p = 1 − ρ_env / ρ_skel [-]."""
    return 1.0 - rho_env / rho_skel


@dataclass
class PorosimetryResult(ReductionResult):
    runs: pd.DataFrame = field(default_factory=pd.DataFrame)

    def material_values(self) -> dict[str, dict]:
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
        import matplotlib.pyplot as plt

        if self.runs.empty:
            return {}
        fig, ax = plt.subplots(figsize=(6, 3.6))
        mats = sorted(self.runs["material"].unique())
        w = 0.25
        for k, (q, lab) in enumerate((("bulk_density_kg_m3", "bulk"), ("envelope_density_kg_m3", "envelope"),
                                      ("skeletal_density_kg_m3", "skeletal"))):
            mv = self.material_values()
            means = [mv[m][q]["mean"] for m in mats]
            sds = [np.nan_to_num(mv[m][q]["sd"]) for m in mats]
            ax.bar(np.arange(len(mats)) + (k - 1) * w, means, w, yerr=sds, capsize=3, label=lab)
        ax.set_xticks(range(len(mats)), mats)
        ax.set_ylabel("density [kg/m³]")
        ax.set_xlabel("material [-]")
        ax.legend(fontsize=8)
        ax.set_title("Mercury porosimetry densities (mean ± SD over runs)")
        return {"porosimetry_densities": fig}

    def report_sections(self) -> list:
        from labreduce.reports import Equation, Figure, Paragraph, Section, Table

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
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)

    def summary_rows(self) -> list[dict]:
        return [{"material": m, "n": v["n"],
                 "envelope_density_kg_m3": v["envelope_density_kg_m3"]["mean"],
                 "envelope_density_cv": v["envelope_density_kg_m3"]["cv"], "porosity": v["porosity"]["mean"]}
                for m, v in self.material_values().items()]


def reduce_porosimetry(path: str | Path, **settings) -> PorosimetryResult:
    """Reduce porosimetry summary workbooks (an .xlsx, a folder of ``porosimetry.csv``, or a folder of them)."""
    s, unknown = merge_settings(settings, DEFAULT_SETTINGS, "porosimetry")
    result = PorosimetryResult(kind="porosimetry", settings=s, flags=unknown)
    rows = []
    for f in find_workbooks(path, SCHEMA):
        wb = read_workbook(f, SCHEMA)
        result.files.extend(wb.files)
        result.flags.extend(wb.flags)
        df = wb["porosimetry"]
        for i in range(len(df)):
            r = df.iloc[i]
            rs, rb = r["skeletal_density_g_ml"], r["bulk_density_g_ml"]
            rb = float(rb) if rb is not None and np.isfinite(rb) else float("nan")
            re_ = r.get("envelope_density_g_ml")
            vi, vt, por = (r.get(c) for c in ("interparticle_intrusion_ml_g", "total_intrusion_ml_g", "porosity_pct"))
            have = lambda v: v is not None and np.isfinite(v)  # noqa: E731
            if have(re_):
                rho_env, how = float(re_), "stated"
            elif have(rb) and have(vi):
                rho_env, how = envelope_from_bulk(rb, vi), "bulk and interparticle intrusion"
                if not np.isfinite(rho_env):
                    raise row_error(df, i, "interparticle_intrusion_ml_g", "interparticle intrusion exceeds the bulk "
                                    "specific volume", expected=f"less than 1/bulk density = {1 / rb:.4g} ml/g", got=vi)
            elif have(por):
                rho_env, how = rs * (1 - por / 100), "skeletal density and porosity"
            else:
                raise row_error(df, i, "envelope_density_g_ml", "envelope density cannot be determined",
                                expected="envelope_density_g_ml, or bulk density with interparticle_intrusion_ml_g, "
                                         "or porosity_pct")
            if rho_env > rs * (1 + 1e-9):
                raise row_error(df, i, "skeletal_density_g_ml", "skeletal density below the envelope density",
                                expected=f"at least {rho_env:.4g} g/ml", got=rs)
            if have(rb) and rb > rho_env * (1 + 1e-9):
                raise row_error(df, i, "bulk_density_g_ml", "bulk density above the envelope density",
                                expected=f"at most {rho_env:.4g} g/ml", got=rb)
            eps = intraparticle_porosity(rho_env, rs)
            where = f"{Path(df.attrs['file']).name} row {int(df['_row'].iloc[i])} ({r['sample']})"
            if have(por) and how != "skeletal density and porosity" and abs(eps - por / 100) > s["porosity_tolerance"]:
                result.flags.append(Flag("porosity_mismatch", where, f"stated porosity {por:.1f} % differs from "
                                         f"1 − ρ_env/ρ_skel = {eps * 100:.1f} %"))
            if have(vt) and have(rb):
                vt_calc = 1 / rb - 1 / rs
                if abs(vt - vt_calc) > s["intrusion_tolerance"] * max(vt_calc, 1e-12):
                    result.flags.append(Flag("intrusion_mismatch", where, f"total intrusion {vt:.4g} ml/g differs "
                                             f"from 1/ρ_bulk − 1/ρ_skel = {vt_calc:.4g} ml/g"))
            rows.append({"material": r["material"], "sample": r["sample"],
                         "bulk_density_kg_m3": rb * 1000, "envelope_density_kg_m3": rho_env * 1000,
                         "skeletal_density_kg_m3": float(rs) * 1000, "porosity": eps,
                         "bed_porosity": 1 - rb / rho_env if have(rb) else float("nan"),
                         "envelope_from": how, "file": df.attrs["file"], "row": int(df["_row"].iloc[i])})
    result.runs = pd.DataFrame(rows)
    return result
