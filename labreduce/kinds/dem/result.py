"""Results of the dem kind: :class:`DEMSimulation` (one CFD-DEM run) and :class:`DEMResult` (one or several
runs with the power law across them), which owns its tables, figures, report sections, kernels and JSON."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag
from labreduce.core.result import ReductionResult
from labreduce.kernels.thesis import thesis_kernels
from labreduce.kinds.dem.figures import (figure_collision_parameters, figure_distributions, figure_power_law,
                                         figure_regional_extent)
from labreduce.kinds.dem.report import method_section, overall_section, power_law_section, simulation_section
from labreduce.physics.cyclone import cyclone_extent
from labreduce.readers import dem as P

#: c_cyc of the experimental cyclone correlation (Table 6-4), for the comparison of Fig 4-47
THESIS_C_CYC = thesis_kernels()["cyclone"].params_si["c_cyc"]


@dataclass
class DEMSimulation:
    """Regional attrition of one CFD-DEM run (one cyclone pass)."""

    meta: P.SimulationMeta
    region_names: list[str]
    window: tuple[float, float]
    window_method: str
    feed_rate: float
    feed_rate_source: str
    regional: pd.DataFrame
    R: float
    R_sum: float
    R_chip: float
    R_wear: float
    contributions: dict
    histograms: pd.DataFrame
    series: pd.DataFrame
    counts: dict
    material: dict
    files: list[Path] = field(default_factory=list)
    flags: list[Flag] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.meta.name

    def to_json(self) -> dict:
        m = self.meta
        return {"name": m.name, "gas_velocity_m_s": m.gas_velocity, "solids_loading": m.solids_loading,
                "particle_diameter_m": m.particle_diameter, "particle_density_kg_m3": m.particle_density,
                "feed_rate_1_s": self.feed_rate, "feed_rate_source": self.feed_rate_source,
                "window_s": list(self.window), "window_method": self.window_method,
                "R": self.R, "R_sum": self.R_sum, "R_chip": self.R_chip, "R_wear": self.R_wear,
                "contributions": self.contributions, "counts": self.counts, "material": self.material,
                "regions": self.regional.to_dict(orient="records"),
                "files": [str(f) for f in self.files]}


@dataclass
class DEMResult(ReductionResult):
    """Regional CFD-DEM attrition of one or several simulations, with the power law across them."""

    simulations: list = field(default_factory=list)  # list[DEMSimulation]
    fits: dict = field(default_factory=dict)  # quantity -> PowerLawFit | None
    fit_notes: dict = field(default_factory=dict)
    regions_file: str | None = None

    # -------------------------------------------------------------- numbers
    def overall_table(self) -> pd.DataFrame:
        rows = []
        for s in self.simulations:
            m = s.meta
            rows.append({"simulation": s.name, "u_gas_m_s": m.gas_velocity, "solids_loading": m.solids_loading,
                         "d_p_um": m.particle_diameter * 1e6 if m.particle_diameter else np.nan,
                         "feed_rate_1_s": s.feed_rate, "window_start_s": s.window[0], "window_end_s": s.window[1],
                         "R": s.R, "R_sum": s.R_sum, "R_chip": s.R_chip, "R_wear": s.R_wear,
                         "R_eq_4_3": _experimental_R(s),
                         "share_pw": s.contributions["pw_share"], "share_pp": s.contributions["pp_share"],
                         "share_wear": s.contributions["wear_share"]})
        return pd.DataFrame(rows)

    def fit_table(self) -> pd.DataFrame:
        rows = []
        labels = {"R": "CFD-DEM+[Chipping, Surface Abrasion]", "R_chip": "CFD-DEM+[Chipping]",
                  "R_wear": "CFD-DEM+[Surface Abrasion]"}
        for q, f in self.fits.items():
            row = {"model": labels.get(q, q), "quantity": q}
            if f is None:
                row["note"] = self.fit_notes.get(q, "")
            else:
                for k in ("d_p", "u_gas", "mu"):
                    row[f"exp_{k}"] = f.exponents.get(k, np.nan)
                    row[f"exp_{k}_se"] = f.exponents_se.get(k, np.nan)
                row.update({"prefactor": f.prefactor, "r2": f.r2, "n": f.n, "note": "; ".join(f.notes)})
            rows.append(row)
        return pd.DataFrame(rows)

    def to_json(self) -> dict:
        return {"kind": "dem", "regions_file": self.regions_file,
                "simulations": [s.to_json() for s in self.simulations],
                "power_law": {q: (f.to_dict() if f is not None else {"note": self.fit_notes.get(q)})
                              for q, f in self.fits.items()},
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def tables(self) -> dict[str, pd.DataFrame]:
        t = {"dem_overall": self.overall_table()}
        t["dem_regions"] = pd.concat([s.regional.assign(simulation=s.name) for s in self.simulations],
                                     ignore_index=True)
        t["dem_distributions"] = pd.concat([s.histograms.assign(simulation=s.name) for s in self.simulations],
                                           ignore_index=True)
        if self.fits:
            t["dem_power_law"] = self.fit_table()
        return t

    def summary_rows(self) -> list[dict]:
        return [{"kind": "dem", "experiment": s.name, "R": s.R, "R_chip": s.R_chip, "R_wear": s.R_wear,
                 "u_gas_m_s": s.meta.gas_velocity, "solids_loading": s.meta.solids_loading,
                 "d_p_m": s.meta.particle_diameter} for s in self.simulations]

    def kernels(self) -> list[dict]:
        """A ``cyclone`` kernel from the power law of R across simulations (marked ``source: simulation``).

        R = α_H_Kc2 · c_cyc · u^exp_u · d_p^exp_d · μ^exp_mu with b_cyc = 0: the prefactor A of the fit is
        α_H_Kc2 · c_cyc. Needs all three variables varied across the simulations.
        """
        f = self.fits.get("R")
        if f is None or set(f.exponents) != {"u_gas", "mu", "d_p"}:
            return []
        alpha = float(self.simulations[0].material["breakability"])
        c_cyc = f.prefactor / alpha
        e = f.exponents
        unit_c = f"kg*s^{e['u_gas'] - 2:.6g}*m^{-e['u_gas'] - e['d_p']:.6g}"
        # covariance of (ln A, e_u, e_mu, e_d) -> (c_cyc, exp_u, exp_mu, exp_d): d c / d ln A = c
        order = ["u_gas", "mu", "d_p"]
        idx = [0] + [1 + f.names.index(k) for k in order]
        C = np.asarray(f.covariance, float)[np.ix_(idx, idx)]
        J = np.diag([c_cyc, 1.0, 1.0, 1.0])
        cov = J @ C @ J
        sims = self.simulations
        u = [s.meta.gas_velocity for s in sims]
        d = [s.meta.particle_diameter for s in sims]
        mu = [s.meta.solids_loading for s in sims]
        return [{
            "type": "cyclone", "name": "cyclone_cfd_dem", "material": "F-CLC",
            "equation": "Eq 4-44 (Table 4-4 power law)",
            "parameters": {
                "alpha_H_Kc2": {"value": alpha, "unit": "m^2/J", "source": "Table 3-3 (DEM post-processing input)"},
                "c_cyc": {"value": c_cyc, "unit": unit_c, "stderr": float(np.sqrt(cov[0, 0])), "source": "fit"},
                "b_cyc": {"value": 0.0, "unit": "dimensionless", "source": "none (power law through the origin)"},
                "exp_u": {"value": e["u_gas"], "unit": "dimensionless", "stderr": f.exponents_se["u_gas"],
                          "source": "fit"},
                "exp_d": {"value": e["d_p"], "unit": "dimensionless", "stderr": f.exponents_se["d_p"],
                          "source": "fit"},
                "exp_mu": {"value": e["mu"], "unit": "dimensionless", "stderr": f.exponents_se["mu"],
                           "source": "fit"}},
            "covariance": {"names": ["c_cyc", "exp_u", "exp_mu", "exp_d"], "matrix": cov.tolist()},
            "validity": {"u_cyc_in": {"min": float(min(u)), "max": float(max(u)), "unit": "m/s"},
                         "d_p": {"min": float(min(d)), "max": float(max(d)), "unit": "m"},
                         "mu": {"min": float(min(mu)), "max": float(max(mu)), "unit": "dimensionless"}},
            "source": "simulation",
            "notes": (f"Per-pass extent R = 1 - prod(1 - R_k) (Eq 4-44) of {len(sims)} CFD-DEM simulation(s), "
                      "chipping Eqs 4-45..4-51 and Archard wear Eqs 4-52..4-55 per region, fitted as a joint "
                      f"log-linear power law (R² = {f.r2:.4f}); c_cyc = prefactor / alpha_H_Kc2.")}]

    # -------------------------------------------------------------- figures
    def figures(self) -> dict:
        figs = {"dem_regional_extent": figure_regional_extent(self),
                "dem_collision_parameters": figure_collision_parameters(self),
                "dem_impact_distributions": figure_distributions(self)}
        if self.fits.get("R") is not None:
            figs["dem_power_law"] = figure_power_law(self)
        return figs

    def report_sections(self) -> list:
        figs = self.figures()
        sections = [method_section(self.simulations[0].material, self.settings.get("averaging", "region")),
                    overall_section(self.overall_table(), figs)]
        sections += [simulation_section(s) for s in self.simulations]
        if self.fits:
            sections.append(power_law_section(self.fit_table(), figs))
        return sections

    def report(self) -> str:
        lines = [f"[[dem reduction]]  {len(self.simulations)} simulation(s), {len(self.files)} file(s)"]
        with pd.option_context("display.width", 180, "display.max_columns", 30):
            lines.append(self.overall_table().to_string(index=False, float_format=lambda v: f"{v:.4g}"))
            for s in self.simulations:
                lines.append(f"[[{s.name}: window {s.window[0]:g}-{s.window[1]:g} s, {s.window_method}]]")
                lines.append(s.regional[["region", "n_col_pw", "n_col_pp", "eta_pw", "eta_pp", "R_chip_pw",
                                         "R_chip_pp", "R_wear", "R_k"]].to_string(
                    index=False, float_format=lambda v: f"{v:.4g}"))
        for q, f in self.fits.items():
            lines.append(f"[[power law of {q} across simulations]]")
            lines.append(f.report() if f is not None else f"    not fitted ({self.fit_notes.get(q)})")
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)


def _experimental_R(s) -> float:
    """The experimental cyclone correlation at the simulation's conditions, for comparison (Fig 4-47): Eq 4-3
    as printed (no intercept) with c_cyc = 1.67e-6 kg s/m² (Table 6-4) and the run's αH/K_c²."""
    m = s.meta
    if None in (m.gas_velocity, m.particle_diameter, m.solids_loading) or not m.solids_loading:
        return float("nan")
    return float(cyclone_extent(m.gas_velocity, m.particle_diameter, m.solids_loading,
                                s.material["breakability"], THESIS_C_CYC))
