"""Report sections of the dem kind: method (Eqs 4-44 to 4-55), overall extent, one section per simulation and
the power law across simulations (cf. thesis Table 4-4)."""
from __future__ import annotations

import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table

METHOD = ("Every collision of the observation window is assigned to a region; the single-particle chipping model "
          "of washed F-CLC (Chapter 3) applies to collisions above the transition velocity, the Archard model to "
          "particles sliding on the wall. Regions act in series on a particle's pass. Constants: αH/K_c² = "
          "{breakability:.3g} m²/J, b_sp = {b_sp:.3g}, H = {hardness:.3g} Pa, α_wear = {alpha_wear:.3g} 1/m³.")

#: (equation as text, thesis number) in the order the method states them
EQUATIONS = (
    ("R_chip = αH/K_c² ρ_p d_p ⟨v_p²⟩ sin⟨θ⟩,  v_p > v_p0", "4-45"),
    ("v_p0 = √(b_sp / (αH/K_c² ρ_p d_p sin θ))", "4-46"),
    ("R_chip,k = R_pw N_col/p,pw η_pw + 2 R_pp N_col/p,pp η_pp", "4-47"),
    ("θ = arcsin(v_pⁿ / v_p)", "4-48"),
    ("N_col/p = Ṅ_col / Ṅ_p,in,  Ṅ_col = N_col / Δt", "4-49, 4-50"),
    ("η_col = N_col(v_p > v_p0) / N_col", "4-51"),
    ("R_wear,k = α_wear Fⁿ_k Δs_k y_k / H,  y_k = N_p,w,k / N_p,k,  Δs_k = τ_k v_p,k,  τ_k = N_p,k / Ṅ_p,in",
     "4-52 to 4-55"),
    ("R = 1 − Π_k (1 − R_k) ≈ Σ_k R_k", "4-44"),
)

OVERALL_COLUMNS = ["simulation", "u_gas_m_s", "solids_loading", "d_p_um", "window_start_s", "window_end_s", "R",
                   "R_chip", "R_wear", "share_pw", "share_pp", "share_wear", "R_eq_4_3"]
REGION_COLUMNS = ["region", "mechanisms", "n_col_pw", "n_col_pp", "N_col_p_pw", "N_col_p_pp", "eta_pw", "eta_pp",
                  "v2sin_pw_m2_s2", "v2sin_pp_m2_s2", "R_chip", "y", "F_n_N", "delta_s_m", "R_wear", "R_k"]


def method_section(material: dict, averaging: str) -> Section:
    return Section("CFD-DEM attrition: method", [
        Paragraph(METHOD.format(**material)),
        *[Equation(text, number) for text, number in EQUATIONS],
        Paragraph(f"Averaging: {averaging}; the regional extent counts only the mechanisms the regions file assigns "
                  "to a region. Choices the thesis leaves open are listed in docs/decisions.md (CFD-DEM section)."),
    ])


def overall_section(overall: pd.DataFrame, figs: dict) -> Section:
    return Section("CFD-DEM attrition: overall extent per pass", [
        Table("Overall extent per simulation (Eq 4-44) and the shares of P-W, P-P collisions and wear",
              overall[OVERALL_COLUMNS]),
        Paragraph("R_eq_4_3 is the experimental correlation (Eq 4-3 as printed, c_cyc = 1.67×10⁻⁶ kg s/m² of "
                  "Table 6-4) at the simulation's gas velocity, size and loading, for comparison as in the "
                  "thesis's Figure 4-47."),
        Figure("Regional extent of attrition R_k per simulation (cf. thesis Figures 4-41, 4-42)",
               figs["dem_regional_extent"]),
        Figure("Collisional parameters per region, P-W and P-P (cf. thesis Figures 4-32, 4-35)",
               figs["dem_collision_parameters"]),
        Figure("Impact velocity and angle distributions in the observation window", figs["dem_impact_distributions"]),
    ])


def simulation_section(s) -> Section:
    """Window, feed rate and the regional breakdown of one :class:`~labreduce.kinds.dem.result.DEMSimulation`."""
    return Section(f"Simulation {s.name}", [
        Paragraph(f"Window {s.window[0]:g}–{s.window[1]:g} s ({s.window_method}); Ṅ_p,in = "
                  f"{s.feed_rate:.5g} 1/s ({s.feed_rate_source}); R = {s.R:.4g} (Σ R_k = {s.R_sum:.4g})."),
        Table(f"Regional breakdown, {s.name}", s.regional[REGION_COLUMNS])])


def power_law_section(fit_table: pd.DataFrame, figs: dict) -> Section:
    blocks = [Table("Power dependency on particle size, gas inlet velocity and solids loading (cf. Table 4-4)",
                    fit_table)]
    if "dem_power_law" in figs:
        blocks.append(Figure("Overall extent against the fitted power law", figs["dem_power_law"]))
    return Section("CFD-DEM attrition: power law across simulations", blocks)
