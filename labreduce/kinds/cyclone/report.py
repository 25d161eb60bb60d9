"""Report sections of a cyclone reduction (the PDF report's Methods, per-test, power-law, kernel and Schumann
sections). Each function takes the result (duck-typed) and its figures."""
from __future__ import annotations

import numpy as np
import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.format import fmt_number as fn
from labreduce.physics.cyclone import LUMP_EXPONENTS, THESIS_EXPONENTS


_CAPTIONS = {
    "R_vs_pass": "Extent of attrition per pass against pass number, one panel per gas velocity; lines: the linear "
                 "trend per test over its fitted passes; open markers: passes excluded (debris at or below the balance resolution).",
    "mean_R_vs_variables": "Mean R over the passes against gas velocity, solids loading and particle size at fixed "
                           "levels of the other two, with the per-level log-log lines (thesis Table 4-2 method).",
    "unification": "Mean R against the lumped group X with the unification line the kernel uses and its 95 % "
                   "confidence band (thesis Fig 4-13); when the model selection kept the line through the origin, "
                   "the dashed line is the line with intercept R = c_cyc X − b_cyc it was compared with.",
    "schumann": "Schumann plot: cumulative undersize against size normalised by the feed's lower sieve; solid: "
                "cyclone debris, dashed: single-particle debris; sieves with zero undersize left out.",
}


def _estimator_sentence(st: dict, cov_type: str) -> str:
    """The estimator of the unification line (settings fit_weighting, fit_errors; ``cov_type`` its errors) in words,
    for the Methods."""
    cov = cov_type
    errs = ("heteroscedasticity-robust HC3 errors, the intercept tested by the HC3 Wald F-test" if cov == "HC3"
            else "textbook errors, the intercept tested by the nested F-test on the same weights")
    what = {"ols": "ordinary least squares, as the thesis (every test weighted alike)",
            "passes": "weighted least squares with weights 1/SE² of each test's mean over its passes (the SE from "
                      "the scatter about the test's trend; the scatter of the means grows with R, so unweighted "
                      "least squares lets the largest R dominate)",
            "relative": "feasible weighted least squares for a relative scatter, var(R) = s₀² + c²R̂² (as the "
                        "impact breakability line)"}[st["fit_weighting"]]
    return (f"The unification line is fitted by {what}, with {errs} (settings fit_weighting = "
            f"{st['fit_weighting']}, fit_errors = {st['fit_errors']}; benchmarks/cyclone_unification.py compares "
            "the estimators).")


def _selection_sentence(ks: dict) -> str:
    """The nested comparison of the unification line in words: which line the kernel uses and why."""
    ms = ks.get("model_selection")
    if not ms:
        return ""
    n = f"n = {ms['n']}"
    aic = f"AICc {fn(ms['aicc_simple'])} without, {fn(ms['aicc_full'])} with the intercept"
    if not np.isfinite(ms["F"]):
        stat = f"{ms['reason']}; {n}"
    elif ms["criterion"] == "F":
        rel = "≥" if ms["p_value"] >= ms["alpha"] else "<"
        stat = f"F = {fn(ms['F'])}, p = {fn(ms['p_value'])} {rel} {fn(ms['alpha'])}; {aic}; {n}"
    else:
        stat = f"{aic}: {ms['reason']}; F = {fn(ms['F'])}, p = {fn(ms['p_value'])}; {n}"
    head = "Is the intercept needed? Line with intercept against the line through the origin. "
    if ks["through_origin"]:
        return (head + f"b_cyc = 0: the data do not support an intercept ({stat}), so the kernel uses the line "
                "through the origin R = c_cyc X and there is no transition velocity (attrition at any gas "
                "velocity). Setting model_selection = full gives the line with intercept (thesis Fig 4-13).")
    if ms["kept"] == ms["simple"]:  # model_selection = full overrode the comparison
        return (head + f"The data do not support an intercept ({stat}), but model_selection = full: the kernel "
                "uses the line with intercept, as the thesis does.")
    return (head + f"The data reject the line through the origin ({stat}): the kernel uses the line with intercept "
            "and its transition velocity.")


def _kernel_blocks(ks: dict) -> list:
    """Report blocks of the unification line: the constants used, the model comparison, u_cyc,0 or its absence,
    and the full line when it is not the one used."""
    blocks = []
    thesis = "Thesis Table 6-4: c_cyc = 1.67×10⁻⁶ kg s m⁻², b_cyc = 4.95×10⁻⁵."
    cpart = (f"c_cyc = {fn(ks['c_cyc'])} ± {fn(ks['c_cyc_se'])} kg s m⁻² (95 %: {fn(ks['c_cyc_ci95'][0])} … "
             f"{fn(ks['c_cyc_ci95'][1])})")
    if ks["through_origin"]:
        blocks.append(Paragraph(f"Kernel: R = c_cyc X through the origin, {cpart}; b_cyc = 0 (model selection); "
                                f"R² = {fn(ks['r2'])}, n = {ks['n']}; fitted by {ks['method']}. {thesis}"))
    else:
        blocks.append(Paragraph(
            f"Kernel: R = c_cyc X − b_cyc, {cpart}; b_cyc = {fn(ks['b_cyc'])} ± {fn(ks['b_cyc_se'])} (95 %: "
            f"{fn(ks['b_cyc_ci95'][0])} … {fn(ks['b_cyc_ci95'][1])}); R² = {fn(ks['r2'])}, n = {ks['n']}; fitted by "
            f"{ks['method']}. {thesis}"))
    sentence = _selection_sentence(ks)
    if sentence:
        blocks.append(Paragraph(sentence))
    fm = ks["full_model"]
    if ks["through_origin"]:
        blocks.append(Table("The two nested unification lines: the one the kernel uses (through the origin) and the "
                            "line with intercept it was compared with", pd.DataFrame([
                                {"line": "through the origin (used)", "c_cyc [kg s m⁻²]": ks["c_cyc"],
                                 "± SE": ks["c_cyc_se"], "b_cyc [-]": 0.0, "± SE ": None, "b_cyc 95 % low": None,
                                 "b_cyc 95 % high": None, "R² [-]": ks["r2"]},
                                {"line": "with intercept (model_selection=full)", "c_cyc [kg s m⁻²]": fm["c_cyc"],
                                 "± SE": fm["c_cyc_se"], "b_cyc [-]": fm["b_cyc"], "± SE ": fm["b_cyc_se"],
                                 "b_cyc 95 % low": fm["b_cyc_ci95"][0], "b_cyc 95 % high": fm["b_cyc_ci95"][1],
                                 "R² [-]": fm["r2"]}])))
        blocks.append(Paragraph("No transition velocity u_cyc,0: the line through the origin predicts attrition at "
                                "any gas velocity (Eq 4-4 needs b_cyc > 0)."))
    elif ks["u_cyc0_m_s"]:
        u0 = pd.DataFrame([{"d_p [µm]": float(k.split("|")[0]), "μ [-]": float(k.split("|")[1]),
                            "u_cyc,0 [m s⁻¹]": v, "95 % low": ks["u_cyc0_ci95_m_s"][k][0],
                            "95 % high": ks["u_cyc0_ci95_m_s"][k][1]} for k, v in ks["u_cyc0_m_s"].items()])
        blocks.append(Table("Transition velocity u_cyc,0 (Eq 4-4, exponent +1/3) per size and loading, with "
                            "its 95 % interval from Fieller's theorem for the abscissa intercept b_cyc/c_cyc "
                            "(a lower bound of 0: a line through the origin is not excluded)", u0))
    return blocks


def kernel_section_blocks(result) -> list:
    """The blocks of the report section "Unification line and cyclone kernel" before its figure: the constants the
    kernel uses, the model comparison in words, u_cyc,0 or its absence, the full line when it is not the one used
    (no figures drawn: many-campaign tests read it)."""
    ks = result.kernel_summary()
    if not ks:
        return [Paragraph("The unification line could not be fitted (see the flags).")]
    return _kernel_blocks(ks)


def cyclone_report_sections(result, figs: dict) -> list:
    """The report sections of a cyclone result: Methods, per-test extents, power indices, the unification line and
    kernel, the Schumann plot; ``figs`` (:func:`~labreduce.kinds.cyclone.figures.cyclone_figures`) are placed in
    them."""
    st = result.settings
    methods = Section("Methods", [
        Paragraph("Each test passes a narrow size cut (15 g in the thesis) through the cyclone repeatedly; after "
                  "each pass the catch-pot is sieved on the cut-off sieve and only the mother particles are fed to "
                  "the next pass (thesis §4.2.3). The filter's mass gain counts as debris. Per pass:"),
        Equation("R⁻ = m_de / m_f,  R⁺ = (m_f − m_mp) / m_f,  R* = m_de / (m_de + m_mp)", "3-6 to 3-8"),
        Equation("R = (R⁻ + R⁺) / 2,   m_de = catch-pot undersize + filter gain"),
        Equation("μ = ṁ_solids / ṁ_fluid,  ṁ_fluid = ρ_f Q,  u_cyc,in = Q / (a_cyc b_cyc)", "4-2"),
        Equation("X = αH/K_c² · u_cyc,in³ / (d_p μ^0.2),   R = c_cyc · X − b_cyc  (u > u_cyc,0)", "4-3"),
        Equation("u_cyc,0 = ( b_cyc d_p μ^0.2 / (αH/K_c² c_cyc) )^(+1/3)", "4-4"),
        Paragraph("Eq 4-4 is printed with the exponent −1/3; only +1/3 is the zero of the fitted line (it gives "
                  "about 6.4 m/s for 355-400 µm at μ = 0.1, consistent with attrition vanishing near 12 m/s), so "
                  "+1/3 is used (docs/decisions.md). Eq 4-3 is printed without the constant term; the fitted line "
                  "of Fig 4-13 has it. This reduction fits both and keeps the simpler line through the origin "
                  "(b_cyc = 0, no transition velocity) unless the data reject it "
                  + (f"(nested F-test at α = {fn(st['selection_alpha'])}" if st["selection_criterion"] == "F"
                     else "(AICc lower by more than 2 for the line with intercept")
                  + f"; setting model_selection = {st['model_selection']}"
                  + (", the line with intercept always used)." if st["model_selection"] == "full" else ").")
                  + " " + _estimator_sentence(st, result.unification_cov_type)),
        Paragraph(f"The chaining check compares each pass's feed with the previous pass's mother mass: a difference "
                  f"above the balance resolution ({fn(st['balance_resolution_g'])} g) is a warning, a feed larger "
                  f"than the previous mother mass by more than {fn(st['chain_tolerance_g'])} g an error. Passes whose "
                  "debris is at or below the balance resolution cannot be told from no attrition and are left out "
                  "of every fit, as the thesis did with its 12 m/s data. The mean R per test is the arithmetic mean "
                  "over the remaining passes; the trend is an OLS line of R against pass number. Power indices: "
                  "the thesis's one-variable log-log fits at fixed levels of the other two variables (reported as "
                  "one common slope over the levels, with the per-level spread as CV) and a joint log-linear fit "
                  "of ln R on ln u, ln μ, ln d_p; the "
                  + ("joint" if result.power_law_method == "joint" else "one-variable")
                  + " exponents are reported as the result (setting power_law_method). The representative size "
                  f"of a cut is the {st['representative_size']} mean of its sieves; αH/K_c² = "
                  f"{fn(st['breakability_m2_J'])} m² J⁻¹. Intervals are 95 % (Student t)."),
    ])
    c = result.conditions
    ctab = pd.DataFrame({"test": c["test_id"], "cut [µm]": c["feed_lo_um"].map("{:g}".format) + "-"
                         + c["feed_hi_um"].map("{:g}".format), "d_p [µm]": c["d_um"],
                         "u [m s⁻¹]": c["gas_velocity_m_s"], "μ [-]": c["solids_loading"],
                         "passes": c["n_passes"], "excluded": c["excluded_passes"].map(len),
                         "mean R [-]": c["R_mean"], "trend [pass⁻¹]": c["R_trend_per_pass"],
                         "trend SE": c["R_trend_se"], "in fits": c["in_fits"]})
    excl = c[c["excluded_passes"].map(len) > 0]
    if len(excl):
        pp = result.passes
        n_res = int((pp["exclusion"] == "debris at or below the balance resolution").sum())
        n_frag = int((pp["exclusion"] == "above the fragmentation threshold R′").sum())
        etext = (f"{n_res + n_frag} pass(es) of {len(excl)} test(s) are excluded from the fits: "
                 + (f"{n_res} had debris at or below the balance resolution ({fn(st['balance_resolution_g'])} g), as "
                    "the thesis excluded its 12 m/s data" if n_res else "")
                 + ("; " if n_res and n_frag else "")
                 + (f"{n_frag} had R above the fragmentation threshold R′ (Eq 3-11)" if n_frag else "")
                 + ". Per test: " + "; ".join(f"{r.test_id} ({len(r.excluded_passes)} of {r.n_passes})"
                                              for r in excl.itertuples()) + ".")
        out = c[~c["in_fits"]]
        if len(out):
            etext += (" Tests left out of the power laws and the unification line altogether: "
                      + ", ".join(out["test_id"]) + ".")
    else:
        etext = "No pass had debris at or below the balance resolution; no pass was excluded."
    per = Section("Per-test extents and trends over passes", [
        Paragraph(etext),
        Table("Mean extent per pass and its linear trend against pass number, per test", ctab),
        Figure(_CAPTIONS["R_vs_pass"], figs.pop("R_vs_pass")),
    ])
    pl = result.power_law()
    rows = []
    for k in ("u", "mu", "d"):
        v = result.one_variable.get(k)
        rows.append({"variable": k, "one-variable (pooled)": v.pooled if v else None,
                     "± SE": v.pooled_se if v else None, "CV of levels": v.cv if v else None,
                     "joint": result.joint.exponents[k] if result.joint else None,
                     "± SE ": result.joint.exponents_se[k] if result.joint else None,
                     "thesis Table 4-2": THESIS_EXPONENTS[k], "lumped group": LUMP_EXPONENTS[k]})
    pw = Section("Power indices of mean R on gas velocity, loading and size", [
        Paragraph(f"Result: {pl['method']}. " + " ".join(
            f"exp_{k} = {fn(pl[f'exp_{k}'])} (95 %: {fn(pl[f'exp_{k}_ci95'][0])} … {fn(pl[f'exp_{k}_ci95'][1])})."
            for k in ("u", "mu", "d") if pl.get(f"exp_{k}") is not None)),
        Table("Power indices: one-variable fits (thesis method), joint log-linear fit, thesis values and the "
              "rounded exponents of the lumped group", pd.DataFrame(rows)),
    ])
    if "mean_R_vs_variables" in figs:
        pw.blocks.append(Figure(_CAPTIONS["mean_R_vs_variables"], figs.pop("mean_R_vs_variables")))
    ip = result.inlet_pipe_table()
    pw.blocks += [
        Paragraph("The size index may be \"an artefact of the experimental set up allowing smaller particles to "
                  "accelerate faster than larger ones\" (thesis §4.2.4.4). The CFD-DEM correlation of the particle "
                  "velocity along the inlet pipe (d_p in µm, L_max = 1 m; fitted for F-CLC, 196-377.5 µm) gives the "
                  "velocity ratio each cut reaches:"),
        Equation("v_p,cyc,in = u_cyc,in · A_p L/L_max / (B_p + L/L_max),  A_p = 1.134 d_p^−0.136,  "
                 "B_p = 1.186×10⁻⁴ d_p^1.181", "4-59 to 4-61"),
        Table(f"Particle to gas velocity ratio at the end of the {fn(float(ip['L_inlet_m'].iloc[0]))} m inlet pipe "
              "and at L_max", pd.DataFrame({"d_p [µm]": ip["d_um"], "A_p [-]": ip["A_p"], "B_p [-]": ip["B_p"],
                                            "v_p/u at L [-]": ip["v_p_over_u_at_L"],
                                            "v_p/u at L_max [-]": ip["v_p_over_u_at_Lmax"]}))]
    kern = Section("Unification line and cyclone kernel", kernel_section_blocks(result))
    kern.blocks.append(Figure(_CAPTIONS["unification"], figs.pop("unification")))
    sections = [methods, per, pw, kern]
    if "schumann" in figs:
        sm = pd.DataFrame([{"series": r["series"], "source": r["source"], "n": r["n"], "slope m": r["slope_m"],
                            "± SE": r["slope_se"]} for r in result.schumann_fits])
        sections.append(Section("Breakage pattern (Schumann plot)", [
            Paragraph("Cumulative undersize against size normalised by the lower sieve of the feed, on log-log axes. "
                      "Parallel lines of cyclone and single-particle debris point to the same mechanism (surface "
                      "abrasion and chipping below the fragmentation limit, thesis §4.2.4.2). The slope m is fitted "
                      "over 0 < F < 80 %."),
            Table("Schumann slopes", sm), Figure(_CAPTIONS["schumann"], figs.pop("schumann"))]))
    per.blocks.insert(1, Paragraph(f"Every pass's masses, R⁻, R⁺, R*, R, loss, error band and chaining difference "
                                   f"({len(result.passes)} passes) are in the passes.csv output table."))
    return sections

