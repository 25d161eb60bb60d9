"""Report sections of an impact reduction (the PDF report's Methods, fits and per-run tables)."""
from __future__ import annotations

import pandas as pd

from labreduce.core.format import fmt_number as fn
from labreduce.fits.modelselect import selection_policy
from labreduce.core.document import Equation, Figure, Paragraph, Section, Table


def no_transition_text(f) -> str:
    """What a breakability fit without a transition velocity reports instead of v_p0."""
    return ("none (line through the origin: no transition velocity)" if f.through_origin
            else "undefined (b_sp ≤ 0)")


def impact_report_sections(self, figures: dict) -> list:
    """The report sections of an impact result: Methods, Breakability fits (with ``figures``), per-run extents."""
    st = self.settings
    methods = Section("Methods", [
        Paragraph("Each test's feed was impacted and sieved on a cut-off sieve: the mass retained is the mother "
                  "mass m_mp, the mass passing is the debris m_de. The extents of breakage attribute the "
                  "unaccounted loss m_f − m_mp − m_de in the three possible ways (Ghadiri and Zhang 2002; thesis "
                  "Chapter 3):"),
        Equation("R⁻ = m_de / m_f", "3-6"), Equation("R⁺ = (m_f − m_mp) / m_f", "3-7"),
        Equation("R* = m_de / (m_de + m_mp)", "3-8"), Equation("R = (R⁺ + R⁻) / 2,   error band = (R⁺ − R⁻)/R⁺"),
        Equation("X = ρ_p d_p v_p² sin θ  [J m⁻²],   R = (αH/K_c²)·X − b_sp", "3-13"),
        Equation("v_p0 = √( b_sp / (αH/K_c² · ρ_p d_p sin θ) )", "3-14, 4-46"),
        Equation("R′ = 1 − (d_so / d_f)³  (fragmentation threshold)", "3-11"),
        Paragraph(f"Settings: fitted extent {st['r_definition']}; representative size of a cut: "
                  f"{st['representative_size']} mean of its sieves; balance resolution {st['balance_resolution_g']:g} g; "
                  f"cut-off sieve when blank: {st['cutoff_steps']} sieves below the feed's lower size in the ISO 565 "
                  f"R20 ∪ R40/3 series; inclined impacts pooled in the fit: {'yes' if st['fit_inclined'] else 'no'}. "
                  f"The line is fitted with an intercept (statsmodels; {st['fit_errors']} standard errors; weighting: "
                  f"{st['fit_weighting']}, i.e. "
                  + ("ordinary least squares" if st["fit_weighting"] == "ols" else "feasible weighted least squares "
                     "for var(R) = s₀² + c²·R̂², a constant relative scatter on top of the weighing noise")
                  + "); first impacts only; runs above R′ are excluded. Intervals are 95 % (Student t)."),
        Paragraph(_selection_sentence(st)),
    ])
    fit_rows = []
    for f in self.fits:
        fit_rows.append({"material": f.material, "washed": "yes" if f.washed else "no", "n": f.line.n,
                         "αH/K_c² [m² J⁻¹]": f"{fn(f.slope)} ± {fn(f.line.slope_se)}",
                         "95 % interval [m² J⁻¹]": f"{fn(f.line.slope_ci[0])} … {fn(f.line.slope_ci[1])}",
                         "b_sp [-]": "0 (model selection)" if f.through_origin
                         else f"{fn(f.b_sp)} ± {fn(f.line.intercept_se)}",
                         "b_sp 95 % [-]": "–" if f.through_origin else f"{fn(f.b_sp_ci[0])} … {fn(f.b_sp_ci[1])}",
                         "R² [-]": fn(f.line.r2)})
    vrows = []
    for f in self.fits:
        for cut, v in f.v_p0(90).items():
            vrows.append({"material": f.material, "washed": "yes" if f.washed else "no", "cut [µm]": cut,
                          "v_p0 [m s⁻¹]": no_transition_text(f) if v is None else fn(v)})
    results = Section("Breakability fits", [
        Table("Straight-line fits of R against X (± standard error)", pd.DataFrame(fit_rows)),
        Table("Transition velocity per feed cut, normal impact (Eq 3-14)", pd.DataFrame(vrows)),
    ])
    sel = _selection_table(self)
    if sel is not None:
        results.blocks.append(Table("Is the intercept b_sp needed? Line through the origin against the line with "
                                    "intercept, on the fit's weights", sel))
    for name, fig in figures.items():
        cap = {"angles": "Angle analysis: R sin θ against v_p sin θ, and R(1 − sin θ) against v_p cos θ "
                         "(thesis Fig 3-14)",
               "fatigue": "Extent of breakage against the number of impacts (thesis Figs 3-22, 3-27)",
               "schumann": "Schumann plot of post-test sievings (cumulative undersize against d/d_f; sieves with "
                           "zero undersize left out); stars: the fragmentation threshold R′ (Eq 3-11) of each run, "
                           "drawn at its cut-off sieve"}.get(name)
        if cap is None and name.startswith("residuals_"):
            cap = (f"Residuals of the breakability line ({name[len('residuals_'):].replace('_', ', ')}): R minus the "
                   "fitted R against X, for the runs in the fit")
        elif cap is None:
            cap = name.replace("_", " ") + ": R with the R⁻…R⁺ band, the fitted line (over the fitted runs) and its " \
                "95 % band; triangles: runs excluded from the fit"
        results.blocks.append(Figure(cap, fig))
    r = self.runs
    run_tab = pd.DataFrame({"run": r["run_id"], "tester": r["tester"], "cut [µm]": r["feed_lo_um"].map("{:g}".format)
                            + "-" + r["feed_hi_um"].map("{:g}".format), "v [m s⁻¹]": r["velocity_m_s"].round(2),
                            "θ [°]": r["angle_deg"], "n_imp": r["impact_no"], "R⁻ [-]": r["R_minus"],
                            "R⁺ [-]": r["R_plus"], "R* [-]": r["R_star"], "R [-]": r["R"],
                            "band [-]": r["error_band"], "X [J m⁻²]": r["X_J_m2"]})
    runs_sec = Section("Per-run extents of breakage", [Table("Every run (masses in the tables/runs.csv output)",
                                                             run_tab)])
    return [methods, results, runs_sec]


def _selection_sentence(st: dict) -> str:
    """The model selection of the breakability line in words, for the Methods."""
    pol = selection_policy(st)
    robust = str(st.get("fit_errors", "HC3")) != "nonrobust"
    crit = ((f"the {st['fit_errors']} Wald F-test at α = {pol.alpha:g} (the square of b_sp's t statistic, so the "
             "intercept is dropped exactly when its 95 % interval contains zero)" if robust
             else f"a nested F-test at α = {pol.alpha:g}") if pol.criterion == "F"
            else "AICc (the intercept is kept when it lowers AICc by more than 2)")
    if pol.mode == "full":
        return ("Model selection: the line with intercept is used as the thesis fits it (model_selection = full); "
                f"the line through the origin is still compared by {crit} and the result tabulated.")
    return ("Model selection: the line through the origin (b_sp = 0, no transition velocity) is the simpler nested "
            f"model; it is used unless {crit} on the fit's own weights rejects it (model_selection = simplest; "
            "full always uses the intercept).")


def _selection_table(self) -> pd.DataFrame | None:
    rows = []
    for f in self.fits:
        c = f.selection
        if c is None:
            continue
        rows.append({"material": f.material, "washed": "yes" if f.washed else "no", "n": c.n, "F [-]": fn(c.F),
                     "p [-]": fn(c.p_value), "AICc, no intercept": fn(c.aicc_simple),
                     "AICc, intercept": fn(c.aicc_full),
                     "used": "through the origin (b_sp = 0)" if f.through_origin else "with intercept"})
    return pd.DataFrame(rows) if rows else None

