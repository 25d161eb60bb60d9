"""The porosimetry data-entry workbook: one row per mercury porosimetry run (the instrument's summary report).

Densities in g/ml (other units are converted when the header says so); the envelope density is given directly or
follows from the bulk density and the interparticle intrusion, or from the intraparticle porosity
(:mod:`labreduce.kinds.porosimetry.reduction`).
"""
from __future__ import annotations

from labreduce.readers.workbook import Column, Sheet, WorkbookSchema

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
