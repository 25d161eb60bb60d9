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

from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag
from labreduce.readers.workbook import row_error

DEFAULT_SETTINGS = {"porosity_tolerance": 0.01, "intrusion_tolerance": 0.05}
ENVELOPE_FROM = ("stated", "bulk and interparticle intrusion", "skeletal density and porosity")


def envelope_from_bulk(rho_bulk: float, v_inter: float) -> float:
    """Envelope density from bulk density and interparticle intrusion: 1/ρ_env = 1/ρ_bulk − V_inter (consistent
    units, e.g. g/ml and ml/g)."""
    inv = 1.0 / rho_bulk - v_inter
    return 1.0 / inv if inv > 0 else float("nan")


def intraparticle_porosity(rho_env: float, rho_skel: float) -> float:
    """ε_p = 1 − ρ_env / ρ_skel [-]."""
    return 1.0 - rho_env / rho_skel


def envelope_from_porosity(rho_skel: float, porosity_pct: float) -> float:
    """Envelope density from the skeletal density and the intraparticle porosity: ρ_env = ρ_skel (1 − ε_p)
    (ε_p in %, densities in consistent units)."""
    return rho_skel * (1 - porosity_pct / 100)


def bed_porosity(rho_bulk: float, rho_env: float) -> float:
    """Bed porosity at the filling pressure: ε_bed = 1 − ρ_bulk / ρ_env [-]."""
    return 1 - rho_bulk / rho_env


def total_intrusion(rho_bulk: float, rho_skel: float) -> float:
    """Total mercury intrusion per gram expected from the densities: 1/ρ_bulk − 1/ρ_skel (ml/g for g/ml)."""
    return 1 / rho_bulk - 1 / rho_skel


def _have(v) -> bool:
    return v is not None and np.isfinite(v)


def _envelope_density(df: pd.DataFrame, i: int, rho_bulk: float) -> tuple[float, str]:
    """ρ_env [g/ml] of row ``i`` and how it was found: stated, else from the bulk density and the interparticle
    intrusion, else from the skeletal density and the porosity (InputError naming the cell when none is there)."""
    r = df.iloc[i]
    stated, v_inter, por = (r.get(c) for c in ("envelope_density_g_ml", "interparticle_intrusion_ml_g",
                                               "porosity_pct"))
    if _have(stated):
        return float(stated), ENVELOPE_FROM[0]
    if _have(rho_bulk) and _have(v_inter):
        rho_env = envelope_from_bulk(rho_bulk, v_inter)
        if not np.isfinite(rho_env):
            raise row_error(df, i, "interparticle_intrusion_ml_g", "interparticle intrusion exceeds the bulk "
                            "specific volume", expected=f"less than 1/bulk density = {1 / rho_bulk:.4g} ml/g",
                            got=v_inter)
        return rho_env, ENVELOPE_FROM[1]
    if _have(por):
        return envelope_from_porosity(r["skeletal_density_g_ml"], por), ENVELOPE_FROM[2]
    raise row_error(df, i, "envelope_density_g_ml", "envelope density cannot be determined",
                    expected="envelope_density_g_ml, or bulk density with interparticle_intrusion_ml_g, "
                             "or porosity_pct")


def reduce_run(df: pd.DataFrame, i: int, settings: dict) -> tuple[dict, list[Flag]]:
    """One run (row ``i`` of the ``porosimetry`` sheet): the densities in kg/m³, ε_p and ε_bed, and flags where
    a stated porosity or total intrusion disagrees with the densities beyond the settings' tolerances."""
    r = df.iloc[i]
    rs, rb = r["skeletal_density_g_ml"], r["bulk_density_g_ml"]
    rb = float(rb) if rb is not None and np.isfinite(rb) else float("nan")
    rho_env, how = _envelope_density(df, i, rb)
    if rho_env > rs * (1 + 1e-9):
        raise row_error(df, i, "skeletal_density_g_ml", "skeletal density below the envelope density",
                        expected=f"at least {rho_env:.4g} g/ml", got=rs)
    if _have(rb) and rb > rho_env * (1 + 1e-9):
        raise row_error(df, i, "bulk_density_g_ml", "bulk density above the envelope density",
                        expected=f"at most {rho_env:.4g} g/ml", got=rb)
    eps = intraparticle_porosity(rho_env, rs)
    where = f"{Path(df.attrs['file']).name} row {int(df['_row'].iloc[i])} ({r['sample']})"
    flags = []
    vt, por = r.get("total_intrusion_ml_g"), r.get("porosity_pct")
    if _have(por) and how != ENVELOPE_FROM[2] and abs(eps - por / 100) > settings["porosity_tolerance"]:
        flags.append(Flag("porosity_mismatch", where, f"stated porosity {por:.1f} % differs from "
                          f"1 − ρ_env/ρ_skel = {eps * 100:.1f} %"))
    if _have(vt) and _have(rb):
        vt_calc = total_intrusion(rb, rs)
        if abs(vt - vt_calc) > settings["intrusion_tolerance"] * max(vt_calc, 1e-12):
            flags.append(Flag("intrusion_mismatch", where, f"total intrusion {vt:.4g} ml/g differs "
                              f"from 1/ρ_bulk − 1/ρ_skel = {vt_calc:.4g} ml/g"))
    row = {"material": r["material"], "sample": r["sample"],
           "bulk_density_kg_m3": rb * 1000, "envelope_density_kg_m3": rho_env * 1000,
           "skeletal_density_kg_m3": float(rs) * 1000, "porosity": eps,
           "bed_porosity": bed_porosity(rb, rho_env) if _have(rb) else float("nan"),
           "envelope_from": how, "file": df.attrs["file"], "row": int(df["_row"].iloc[i])}
    return row, flags


def reduce_runs(df: pd.DataFrame, settings: dict) -> tuple[list[dict], list[Flag]]:
    """Every run of one ``porosimetry`` sheet (:func:`reduce_run`), rows and flags in sheet order."""
    rows, flags = [], []
    for i in range(len(df)):
        row, fl = reduce_run(df, i, settings)
        rows.append(row)
        flags.extend(fl)
    return rows, flags
