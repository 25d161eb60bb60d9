"""Report sections of the jet kind (the ``labreduce.core.document`` blocks the PDF renderer draws) and the
plain-text summary: methods with the thesis equations, loss rates and steady values, the power laws, kernel and
sensitivity, the design checks, and the PBM validation section.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.format import fmt_number
from labreduce.fits.modelselect import selection_policy
from labreduce.kinds.jet import figures
from labreduce.kinds.jet.figures import seg_label
from labreduce.kinds.jet.fits import exponents_fitted
from labreduce.kinds.jet.steady import air_jet_index_5h, percent_loss_per_hour

CAPTIONS = {"loss_rate": "Normalised loss rate against time (log axis); segments labelled [u_jet; d_or] as in "
                         "Figure 5-14, steady windows shaded, steady values as black lines",
            "jet_power_law": "Ṙ_jet against u_jet and against d_or with the fitted power laws (bars: 95 %)",
            "unification": "Unification line Ṙ_jet = c_jet X − b_jet with its 95 % band (Figure 5-15)",
            "fluidisation_curve": "Fluidisation curve with the fixed-bed and fluidised-bed lines and u_mf"}


def _policy_text(st: dict) -> str:
    """The model-selection criterion in words."""
    pol = selection_policy(st)
    return (f"a nested F-test at α = {pol.alpha:g}" if pol.criterion == "F"
            else "AICc (the fuller form is kept when it lowers AICc by more than 2)")


def methods_section(r, pre: str = "") -> Section:
    """Loss rates, steady state, the jet kernel, model selection and design checks, with their equations."""
    st = r.settings
    return Section(pre + "Methods: loss rates, steady state and the jet kernel", [
        Paragraph("The sleeve filter is weighed about twice a day. Each interval between weighings gives a normalised "
                  "loss rate; the bed mass decreases by the fines collected (thesis §5.3):"),
        Equation("Ṙ_FB = Δm_filter / (m_bed Δt)", "5-12"),
        Equation("m_bed = m_bed,0 − Σ Δm_filter", "5-13"),
        Paragraph(f"Bed-mass basis: '{st['bed_mass_basis']}' ("
                  + {"measurement": "bed mass at the weighing that closes the interval",
                     "interval_start": "bed mass at the start of the interval",
                     "initial": "m_bed,0 throughout"}[st["bed_mass_basis"]] + "). An interval belongs to the condition "
                  "recorded on its closing weighing; a filter replacement starts a new tare, the interval ending at it "
                  "has no rate and the cumulative loss carries over."),
        Equation("e = |Ṙ(t+Δt) − Ṙ(t)| / mean(Ṙ(t+Δt), Ṙ(t)) × 100", "5-14"),
        Paragraph(f"Steady state: e < {fmt_number(st['steady_threshold_percent'])} % for {st['steady_count']} "
                  f"consecutive values; the window starts at the "
                  + ("rate that confirms the criterion" if st["window_from"] == "run_end" else
                     "first rate of the qualifying run")
                  + " and ends with the segment; a start is skipped when the rates after it drift by more than "
                  + (f"{fmt_number(st['drift_limit_percent'])} %" if st["drift_limit_percent"] is not None else
                     "(no drift check)")
                  + f". Steady value: {st['steady_value'].replace('_', ' ')} of the window (time-weighted), standard "
                  "error s/√n. A segment that never meets the criterion is reported as not steady with its last rates "
                  f"and enters no fit. Ṙ_bb: steady porous-base windows ({st['bb_source']})."),
        Equation("Ṙ_jet = Ṙ_tot − Ṙ_bb", "5-15"),
        Equation("Ṙ_jet = A (u_jet/u_ref)^x (d_or/d_ref)^y − b_jet   (lmfit; and the pure power law, b = 0)"),
        Equation("Ṙ_jet = c_jet · X − b_jet,   X = αH/K_c² · n_or · ρ_p · u_jet^x · d_or^y", "5-25"),
        Equation("u_jet,0(d_or) = (b_jet / (c_jet αH/K_c² n_or ρ_p d_or^y))^(1/x)"),
        Paragraph("Model selection (" + ("model_selection = full: the thesis's form is used; the comparisons are "
                                         "reported only" if st["model_selection"] == "full" else
                                         "model_selection = simplest") + "): first the power law without the "
                  "threshold term (b_jet = 0) is tested against the one with it, then one common exponent (x = y) "
                  "against separate ones within the family kept; both by nonlinear least squares on Ṙ_jet with "
                  f"residuals weighted by 1/SE, {_policy_text(st)}. The "
                  "simpler form is used unless the data reject it; without b_jet the unification line goes "
                  "through the origin (Ṙ_jet = c_jet X) and there is no transition velocity."),
        Paragraph("Fit weighting: " + ("generalised least squares with the rates' known covariance (each Ṙ_tot's "
                                       "standard error, plus the shared Ṙ_bb error in every pair); intervals ±1.96 SE"
                                       if st["fit_weighting"] == "gls" else
                                       "ordinary least squares; intervals from the residual scatter (Student t)")
                  + ". Exponents of the unification line: " + (
                      f"from the power law kept by the model selection, rounded to {st['exponent_decimals']} "
                      "decimal(s)"
                      if exponents_fitted(st) else f"given ({st['exponents']})") + "."),
        Paragraph("Design checks (§5.3.1): terminal velocity by iterating Eqs 5-16 to 5-18; TDH by Sciazko et al. "
                  "(Eq 5-19, 5-20); jet height by Merry (1975) in its standard form (the printed Eq 5-21 is garbled); "
                  "u_mf by Baeyens and Geldart (Eq 5-22 with ρ_f^0.066; the printed 0.006 is a typo) and from the "
                  "fluidisation curve; slugging h_bed < 2 d_bed; Q_pb ≥ Q_mf."),
        Equation("v_p,∞ = √(4 g d_p,∞ (ρ_p − ρ_f) / (3 ρ_f C_D)), C_D(Re) piecewise, Re = ρ_f d_p u / μ_f",
                 "5-16 to 5-18"),
        Equation("TDH = 1500 h_bed Re_p / Ar,   Ar = g d_p³ ρ_f (ρ_p − ρ_f) / μ_f²", "5-19, 5-20"),
        Equation("h_jet / d_or = 5.2 (ρ_f d_or / (ρ_p d_p))^0.3 [1.3 (u_jet² / (g d_or))^0.2 − 1]", "5-21 (Merry)"),
        Equation("u_mf = (ρ_p − ρ_f)^0.934 g^0.934 d_p^1.8 / (1110 μ_f^0.87 ρ_f^0.066)", "5-22"),
        Equation("A = Ṙ · 3600 · 100 [% h⁻¹];   AJI(5 h) = 100 (1 − exp(−Ṙ · 5 h))", "5-10, 5-9"),
    ])


def results_section(r, pre: str = "") -> Section:
    """Segments with their steady windows and rates, Ṙ_bb and the steady Ṙ_tot, Ṙ_jet per condition."""
    st = r.settings
    seg = r.segments
    seg_tab = pd.DataFrame({
        "seg": seg["segment"], "condition": [seg_label(s) for s in seg.to_dict("records")],
        "from": pd.to_datetime(seg["t_start"]).dt.strftime("%Y-%m-%d %H:%M"), "rates": seg["n_rates"],
        "steady": seg["steady"].map(lambda b: "yes" if b else "NOT STEADY"),
        "steady from": [pd.Timestamp(t).strftime("%Y-%m-%d %H:%M") if s else "–"
                        for t, s in zip(seg["steady_from"], seg["steady"])],
        "n": seg["n_window"], "Ṙ [s⁻¹]": [fmt_number(v) if v is not None else "–" for v in seg["rate_per_s"]],
        "SE": [fmt_number(v) if v is not None else "–" for v in seg["rate_se_per_s"]],
        "last rates [s⁻¹]": [", ".join(fmt_number(x, 3) for x in v) for v in seg["last_rates_per_s"]]})
    jt = r.jet_table
    jet_tab = pd.DataFrame({"u_jet [m/s]": jt["u_jet_m_s"], "d_or [mm]": jt["d_or_mm"],
                            "steady": jt["steady"].map(lambda b: "yes" if b else "no"), "n": jt["n"],
                            "Ṙ_tot [s⁻¹]": jt["R_tot_per_s"], "SE": jt["R_tot_se"],
                            "Ṙ_jet [s⁻¹]": jt["R_jet_per_s"], "SE(Ṙ_jet)": jt["R_jet_se"]})
    sec = Section(pre + "Loss rates and steady values", [
        Paragraph(f"Material {r.setup.material}, m_bed,0 = {fmt_number(r.setup.m_bed0)} kg, "
                  f"{int(r.intervals['measured'].sum())} measured intervals in {len(seg)} condition segments. "
                  f"Bubbling-bed baseline Ṙ_bb = {fmt_number(r.R_bb)} ± {fmt_number(r.R_bb_se)} s⁻¹ "
                  f"(n = {r.R_bb_n}; bed-mass basis '{st['bed_mass_basis']}'), i.e. "
                  f"{fmt_number(float(percent_loss_per_hour(r.R_bb)))} % h⁻¹ (Eq 5-10) and an air-jet-index "
                  f"equivalent of {fmt_number(float(air_jet_index_5h(r.R_bb)))} % in 5 h; fines = filter catch "
                  f"(cut ≈ d_p,∞ = {fmt_number(r.setup.d_p_inf * 1e6)} µm, not the < 45 µm of Eq 5-10)."),
        Table("Condition segments, steady windows (Eq 5-14) and steady rates", seg_tab),
        Table("Steady total and jet-induced rates per condition (Eq 5-15)", jet_tab),
    ])
    sec.blocks.append(Figure(CAPTIONS["loss_rate"], figures.figure_rates(r)))
    return sec


def _fit_row(label: str, x, x_ci, y, y_ci, b: str, r2) -> dict:
    """One row of the power-law table: exponents with their 95 % intervals, the threshold term and R²."""
    return {"fit": label, "x": fmt_number(x), "x 95 %": f"{fmt_number(x_ci[0])} … {fmt_number(x_ci[1])}",
            "y": fmt_number(y), "y 95 %": f"{fmt_number(y_ci[0])} … {fmt_number(y_ci[1])}", "b [s⁻¹]": b,
            "R²": fmt_number(r2)}


def power_law_table(r) -> Table:
    """The pure power laws (log-linear, NLS), the offset power law and the form kept by the model selection."""
    rows = []
    for key, label in (("loglinear", "pure power law, log-linear OLS (thesis)"),
                       ("nls", "pure power law, NLS (lmfit)")):
        f = r.fits.get(key)
        if f is not None:
            rows.append(_fit_row(label, f.exponents["u_jet"], f.exponents_ci["u_jet"], f.exponents["d_or"],
                                 f.exponents_ci["d_or"], "0 (none)", f.r2))
    f = r.fits.get("offset_nls")
    if f is not None:
        rows.append(_fit_row("with intercept, NLS (lmfit)", f.x, f.ci["x"], f.y, f.ci["y"], fmt_number(f.b), f.r2))
    k = r.fits.get("kept")
    if k is not None and k is not f:
        rows.append(_fit_row(f"kept: {k.model} (lmfit)", k.x, k.ci["x"], k.y, k.ci["y"],
                             fmt_number(k.b) if k.with_threshold else "0 (model selection)", k.r2))
    return Table("Jet power law Ṙ_jet ∝ u_jet^x d_or^y", pd.DataFrame(rows))


def kernel_table(r) -> Table:
    """c_jet, b_jet, the exponents and u_jet,0 per orifice from the unification line."""
    u = r.unification
    krows = [{"quantity": "c_jet", "value": fmt_number(u.c_jet), "unit": u.c_jet_unit(),
              "95 %": f"{fmt_number(u.line.slope_ci[0])} … {fmt_number(u.line.slope_ci[1])}"},
             {"quantity": "b_jet", "value": fmt_number(u.b_jet), "unit": "s^-1",
              "95 %": f"{fmt_number(-u.line.intercept_ci[1])} … {fmt_number(-u.line.intercept_ci[0])}"}
             if not u.through_origin else {"quantity": "b_jet", "value": "0 (model selection)", "unit": "s^-1",
                                           "95 %": "–"},
             {"quantity": "x, y", "value": f"{fmt_number(u.x)}, {fmt_number(u.y)}", "unit": "-", "95 %": "–"}]
    if u.through_origin:
        krows.append({"quantity": "u_jet,0", "value": "none: no transition velocity (b_jet = 0)", "unit": "m/s",
                      "95 %": "–"})
    else:
        for k, v in r.u_jet0_table().items():
            krows.append({"quantity": f"u_jet,0 at {k} mm", "value": fmt_number(v["value"]), "unit": "m/s",
                          "95 %": f"± {fmt_number(1.96 * v['se'])}" if v["se"] == v["se"] else "–"})
    return Table(f"Jet kernel from the unification line (αH/K_c² = {fmt_number(u.alpha_H_Kc2)} m² J⁻¹, "
                 f"ρ_p = {fmt_number(u.rho_p)} kg m⁻³)", pd.DataFrame(krows))


def sensitivity_table(r) -> Table:
    """The steady-state sensitivity table (:func:`~labreduce.kinds.jet.reduction.steady_state_sensitivity`)."""
    sv = r.sensitivity
    return Table("Sensitivity to the reading of the steady-state rule (Eq 5-14): threshold, number of "
                 "consecutive e values, and where the window starts; c_jet and b_jet at the exponents "
                 "and line form (with or without b_jet) of the main result; p: each reading's own "
                 "test of b_jet = 0; all else as set",
                 pd.DataFrame({"e < [%]": sv["threshold_percent"], "count": sv["count"],
                               "window from": sv["window_from"],
                               "steady segments": [f"{a}/{b}" for a, b in zip(sv["steady_segments"], sv["segments"])],
                               "Ṙ_bb [s⁻¹]": sv["R_bb_per_s"], "c_jet": sv["c_jet"],
                               "b_jet [s⁻¹]": sv["b_jet_per_s"], "x (fit)": sv["x_fit"], "y (fit)": sv["y_fit"],
                               "u_jet,0 [m/s]": sv["u_jet0_m_s"],
                               "p (b = 0)": sv["threshold_p"] if "threshold_p" in sv else np.nan}))


def selection_blocks(sel) -> list:
    """The model-selection paragraph and the table of the nested comparisons."""
    rows = []
    for label, c in (("threshold term b_jet", sel.threshold), ("common exponent x = y", sel.common_exponent)):
        if hasattr(c, "kept"):
            rows.append({"question": label, "simpler": c.simple, "fuller": c.full, "n": c.n,
                         "F": fmt_number(c.F), "p": fmt_number(c.p_value),
                         "AICc simpler": fmt_number(c.aicc_simple), "AICc fuller": fmt_number(c.aicc_full),
                         "kept by the data": c.kept})
        else:
            rows.append({"question": label, "simpler": "–", "fuller": "–", "n": "–", "F": "–", "p": "–",
                         "AICc simpler": "–", "AICc fuller": "–", "kept by the data": f"not decided: {c}"})
    return [Paragraph("Model selection (the simplest nested power law the data do not reject, asked in "
                      "turn with one residual definition, NLS weighted by 1/SE): "
                      + "; ".join(sel.sentences()) + "."),
            Table(f"Nested jet power laws ({sel.policy.criterion}, α = {sel.policy.alpha:g}); the "
                  f"kernel uses the {sel.used} (model_selection = {sel.policy.mode})", pd.DataFrame(rows))]


def fits_section(r, pre: str = "") -> Section:
    """Power laws, the jet kernel, the sensitivity table and the model selection, with their figures."""
    blocks = []
    if r.fits.get("offset_nls") is not None or r.fits.get("loglinear") is not None:
        blocks.append(power_law_table(r))
    if r.unification is not None:
        blocks.append(kernel_table(r))
    if r.sensitivity is not None:
        blocks.append(sensitivity_table(r))
    if r.fits.get("selection") is not None:
        blocks += selection_blocks(r.fits["selection"])
    sec = Section(pre + "Jet power law, unification line and transition velocity", blocks or [
        Paragraph("Not enough steady jet conditions for the fits (see the flags).")])
    if r.fits.get("offset_nls") is not None or r.fits.get("loglinear") is not None:
        sec.blocks.append(Figure(CAPTIONS["jet_power_law"], figures.figure_power_law(r)))
    if r.unification is not None:
        sec.blocks.append(Figure(CAPTIONS["unification"], figures.figure_unification(r)))
    return sec


def design_section(r, pre: str = "") -> Section:
    """Criteria a-e with pass/fail and the operating conditions (Tables 5-3/5-4), with the fluidisation curve."""
    ck = r.checks
    sec = Section(pre + "Design checks (thesis §5.3.1)", [
        Table("Criteria a-e with pass/fail", pd.DataFrame({"criterion": ck["criterion"], "value": ck["value"],
                                                           "limit": ck["limit"], "unit": ck["unit"],
                                                           "status": ck["status"], "note": ck["note"]}),
              col_widths=[48, 16, 16, 12, 14, 74]),
        Table("Operating conditions (as Tables 5-3/5-4)", pd.DataFrame({
            "u_jet [m/s]": r.conditions["u_jet_m_s"], "d_or [mm]": r.conditions["d_or_mm"],
            "h_jet [m]": r.conditions["h_jet_m"], "Q_jet [m³/s]": r.conditions["Q_jet_m3_s"],
            "Q_pb [m³/s]": r.conditions["Q_pb_m3_s"], "Q_tot [m³/s]": r.conditions["Q_tot_m3_s"],
            "u_sup [m/s]": r.conditions["u_sup_m_s"], "X_jet = h_jet/h_bed": r.conditions["X_jet"]})),
    ])
    if r.curve is not None:
        sec.blocks.append(Figure(CAPTIONS["fluidisation_curve"], figures.figure_curve(r)))
    return sec


def experiment_sections(r, named: bool = False) -> list:
    """The four sections of one experiment; titles start with its name when ``named``."""
    pre = f"{r.name}: " if named else ""
    return [methods_section(r, pre), results_section(r, pre), fits_section(r, pre), design_section(r, pre)]


def _fit_text(e) -> list[str]:
    """Text lines of the power-law fits and the model selection."""
    n = fmt_number
    lines = []
    for key in ("loglinear", "nls"):
        f = e.fits.get(key)
        if f is not None:
            lines.append(f"    power law ({f.method}): x = {n(f.exponents['u_jet'])}, y = {n(f.exponents['d_or'])}")
    f = e.fits.get("offset_nls")
    if f is not None:
        lines.append(f"    power law with intercept (lmfit): x = {n(f.x)} [{n(f.ci['x'][0])}, "
                     f"{n(f.ci['x'][1])}], y = {n(f.y)} [{n(f.ci['y'][0])}, {n(f.ci['y'][1])}]")
    k = e.fits.get("kept")
    if k is not None and k is not f:
        lines.append(f"    kept: {k.model} (lmfit): x = {n(k.x)} [{n(k.ci['x'][0])}, {n(k.ci['x'][1])}], "
                     f"y = {n(k.y)}, b = {n(k.b)} 1/s")
    sel = e.fits.get("selection")
    if sel is not None:
        lines += [f"    model selection: {t}" for t in sel.sentences()]
    return lines


def _kernel_text(e) -> list[str]:
    """Text lines of the jet kernel and u_jet,0."""
    n = fmt_number
    u = e.unification
    if u is None:
        return []
    if u.through_origin:
        return [f"    kernel (x = {n(u.x)}, y = {n(u.y)}): c_jet = {n(u.c_jet)} {u.c_jet_unit()} "
                f"[{n(u.line.slope_ci[0])}, {n(u.line.slope_ci[1])}], b_jet = 0 (model selection; "
                "line through the origin)", "    u_jet,0: none (no transition velocity: b_jet = 0)"]
    return [f"    kernel (x = {n(u.x)}, y = {n(u.y)}): c_jet = {n(u.c_jet)} {u.c_jet_unit()} "
            f"[{n(u.line.slope_ci[0])}, {n(u.line.slope_ci[1])}], b_jet = {n(u.b_jet)} 1/s "
            f"[{n(-u.line.intercept_ci[1])}, {n(-u.line.intercept_ci[0])}]",
            "    u_jet,0: " + ", ".join(f"{k} mm {n(v['value'])} ± {n(v['se'])} m/s"
                                   for k, v in e.u_jet0_table().items())]


def experiment_text(e) -> list[str]:
    """Plain-text summary of one experiment: segments, R_bb, R_jet per condition, fits, kernel, design checks."""
    n = fmt_number
    st = e.settings
    lines = [f"[[{e.name}: {e.setup.material}, m_bed,0 = {n(e.setup.m_bed0)} kg]]",
             f"    bed-mass basis '{st['bed_mass_basis']}'; steady when e < "
             f"{n(st['steady_threshold_percent'])} % for {st['steady_count']} consecutive values"]
    for s in e.segments.to_dict("records"):
        cond = seg_label(s)
        if s["steady"]:
            lines.append(f"    segment {s['segment']:>2} {cond:<14} steady from "
                         f"{pd.Timestamp(s['steady_from']):%Y-%m-%d %H:%M}: Ṙ = {n(s['rate_per_s'])} ± "
                         f"{n(s['rate_se_per_s'])} 1/s (n = {s['n_window']})")
        else:
            lines.append(f"    segment {s['segment']:>2} {cond:<14} NOT STEADY ({s['reason']}); last rates "
                         + ", ".join(n(x) for x in s["last_rates_per_s"]) + " 1/s")
    lines.append(f"    R_bb = {n(e.R_bb)} ± {n(e.R_bb_se)} 1/s (n = {e.R_bb_n}, {st['bb_source']})")
    for j in e.jet_table.to_dict("records"):
        lines.append(f"    R_jet[{j['u_jet_m_s']:g} m/s, {j['d_or_mm']:g} mm] = {n(j['R_jet_per_s'])} ± "
                     f"{n(j['R_jet_se'])} 1/s" + ("" if j["steady"] else " (not steady)"))
    lines += _fit_text(e) + _kernel_text(e)
    for c in e.checks.to_dict("records"):
        lines.append(f"    check {c['status']:<8} {c['criterion']}: {c['note']}")
    return lines


def validation_section(v) -> Section:
    """The PBM validation against the measured final bed PSD (thesis §6.3.1), a :class:`ValidationResult`."""
    e = v.errors
    df = pd.DataFrame([{"quantity": "d_av [um]", "measured": e["d_av_exp_um"], "PBM": e["d_av_sim_um"],
                        "e [%]": e["e_d_av_percent"]},
                       {"quantity": "d_Saut [um]", "measured": e["d_saut_exp_um"], "PBM": e["d_saut_sim_um"],
                        "e [%]": e["e_d_saut_percent"]},
                       {"quantity": "max |dQ3| [pp]", "measured": float("nan"), "PBM": float("nan"),
                        "e [%]": e["max_abs_dQ3_percent"]}])
    synth = getattr(v, "synthetic", False)
    if synth:
        df = df.rename(columns={"measured": "synthetic"})
    note = (" The final PSD is SYNTHETIC (the model's own output plus noise): this is a check of the pipeline, "
            "not a validation, and the errors say nothing about the model." if synth else "")
    return Section("PBM pipeline check against a SYNTHETIC final PSD (not a validation)" if synth else
                   "PBM validation of the kernels (thesis 6.3.1)", [
        Paragraph(f"The FB population balance model was run over the campaign's operating history "
                  f"({len(v.history)} segments, {v.run.t_end_s / 86400:.4g} days) from the measured "
                  f"initial bed PSD on its {len(v.edges_um) - 1} laser-diffraction classes, with the "
                  f"kernels {v.run.model.kernel_source}.{note}"),
        Equation("e = |d_exp - d_sim| / d_exp x 100", "6-77"),
        Table("Predicted against SYNTHETIC final bed PSD" if synth else "Predicted against measured final bed PSD",
              df),
        Figure("Cumulative bed PSD: initial, SYNTHETIC final and PBM final" if synth else
               "Cumulative bed PSD: initial, measured final and PBM final", figures.figure_validation_psd(v))])
