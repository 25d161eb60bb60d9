"""Experiment kind ``impact``: single-particle impact tests (SPIT and Scirocco), thesis Chapter 3."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.kinds import ExperimentKind, register
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, find_workbooks
from labreduce.fits.modelselect import POLICIES, SELECTION_DEFAULTS, SELECTION_MEANINGS, selection_policy
from labreduce.kinds.impact.reduction import ImpactResult, _no_transition_text, reduce_impact_tables

INSTRUCTIONS = """
One row per test in sheet 'runs'. Masses in grams as weighed: m_feed_g fed, m_mother_g retained on the cut-off
sieve, m_debris_g passing it. A header may carry another unit of the same kind (m_feed_mg): it is converted.
tester: SPIT (give velocity_m_s) or SIT (Scirocco: give pressure_barg; the velocity is interpolated in sheet
sit_calibration, per feed cut). angle_deg is the angle to the target plane (90 = normal, the default).
impact_no is the repeat count of fatigue series (default 1; only first impacts enter the breakability fit).
cutoff_um may be blank: it is then two sieves below feed_lo_um in the sieve series (ISO 565 R20 and R40/3).
Sheet 'materials' gives each material's envelope density. Optional sheet 'sieve_analysis' holds full post-test
sievings (sieve_um = 0 for the pan) for Schumann plots. Optional sheet 'settings' (setting, value) overrides
balance_resolution_g (default 1e-4), representative_size (geometric|arithmetic), r_definition (R|R_minus|R_plus|
R_star), fit_inclined (true|false).
Each sheet may also be given as <sheet>.csv in a folder. Reduce with: labreduce reduce impact PATH
"""

SCHEMA = WorkbookSchema(
    kind="impact",
    instructions=INSTRUCTIONS,
    sheets=(
        Sheet("runs", (
            Column("run_id", kind="str", description="unique test identifier"),
            Column("material", kind="str", description="material name, as in sheet 'materials'"),
            Column("washed", kind="bool", description="true if washed by wet sieving before the test"),
            Column("tester", kind="str", choices=("SPIT", "SIT"), description="SPIT or SIT (Scirocco)"),
            Column("feed_lo", "um", min=0, min_exclusive=True, description="lower sieve of the feed cut"),
            Column("feed_hi", "um", min=0, min_exclusive=True, description="upper sieve of the feed cut"),
            Column("cutoff", "um", min=0, min_exclusive=True, blank_ok=True, required=False,
                   default=np.nan, description="cut-off sieve; blank = two sieves below feed_lo"),
            Column("velocity", "m_s", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="impact velocity (SPIT)"),
            Column("pressure", "barg", min=0, blank_ok=True, required=False, default=np.nan,
                   description="nozzle pressure (SIT)"),
            Column("angle", "deg", min=0, min_exclusive=True, max=90, default=90.0, required=False,
                   description="impact angle to the target plane, 90 = normal"),
            Column("impact_no", kind="int", min=1, default=1, required=False,
                   description="repeat count in a fatigue series"),
            Column("m_feed", "g", min=0, min_exclusive=True, description="feed mass"),
            Column("m_mother", "g", min=0, description="mass retained on the cut-off sieve"),
            Column("m_debris", "g", min=0, description="mass passing the cut-off sieve"),
        ), unique=("run_id",), description="one row per test",
            example_rows=({"run_id": "F-W-355-v08", "material": "F-CLC", "washed": True, "tester": "SPIT",
                           "feed_lo_um": 355, "feed_hi_um": 400, "velocity_m_s": 8, "angle_deg": 90, "impact_no": 1,
                           "m_feed_g": 6.0, "m_mother_g": 5.95, "m_debris_g": 0.045},)),
        Sheet("materials", (
            Column("material", kind="str"),
            Column("density", "kg_m3", min=0, min_exclusive=True, description="particle envelope density"),
        ), unique=("material",), required=False, example_rows=({"material": "F-CLC", "density_kg_m3": 3300},),
            description="envelope density per material; a material missing here takes the density measured in "
                        "the campaign's characterisation/ folder (porosimetry), with provenance"),
        Sheet("sit_calibration", (
            Column("feed_lo", "um", min=0, min_exclusive=True),
            Column("feed_hi", "um", min=0, min_exclusive=True),
            Column("pressure", "barg", min=0),
            Column("velocity", "m_s", min=0, min_exclusive=True),
        ), required=False, unique=("feed_lo_um", "feed_hi_um", "pressure_barg"),
            description="Scirocco particle velocity against nozzle pressure per feed cut (from the lab's "
                        "calibration, e.g. Ali et al. 2015)"),
        Sheet("sieve_analysis", (
            Column("run_id", kind="str"),
            Column("sieve", "um", min=0, description="sieve opening, 0 for the pan"),
            Column("retained", "g", min=0),
        ), required=False, unique=("run_id", "sieve_um"), description="full post-test sieving per run"),
        Sheet("settings", (
            Column("setting", kind="str"),
            Column("value", kind="str"),
        ), required=False, unique=("setting",)),
    ),
)

_SETTING_TYPES = {"fit_weighting": str, "fit_errors": str, "balance_resolution_g": float, "representative_size": str, "r_definition": str,
                  "fit_inclined": lambda s: str(s).strip().lower() in ("1", "true", "yes"), "cutoff_steps": int,
                  "model_selection": str, "selection_criterion": str, "selection_alpha": float}


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame | None:
    frames = [f for f in frames if f is not None and len(f)]
    if not frames:
        return None
    return pd.concat(frames, ignore_index=True)


def _tag(df: pd.DataFrame | None) -> pd.DataFrame | None:
    if df is None:
        return None
    df = df.copy()
    df["_file"] = df.attrs.get("file")
    return df


def _with_registry_densities(materials: pd.DataFrame, path: Path, missing: set, flags: list) -> pd.DataFrame:
    """Add the envelope densities of ``missing`` materials from the campaign's characterisation/ folder."""
    from labreduce.core.errors import Flag
    from labreduce.kinds.materials import load_materials

    folder = path if path.is_dir() else path.parent
    campaign = folder.parent
    if not (campaign / "characterisation").is_dir():
        return materials
    rows = []
    for name, rec in load_materials(campaign, {"indentation": {}, "edx": {}}).items():
        rho = rec.value("density")
        if name.strip().lower() in missing and rho is not None:
            rows.append({"material": name, "density_kg_m3": float(rho)})
            flags.append(Flag("density_from_registry", f"material {name}",
                              f"density {rho:.6g} kg/m³ taken from {campaign / 'characterisation'} (not in sheet "
                              "'materials')", level="info"))
    return pd.concat([materials, pd.DataFrame(rows)], ignore_index=True) if rows else materials


def reduce(path: Path, **settings) -> ImpactResult:
    """Read every impact workbook at ``path`` (a workbook, a CSV folder or a folder of them) and reduce them."""
    path = Path(path)
    books = [read_workbook(f, SCHEMA) for f in find_workbooks(path, SCHEMA)]
    file_settings = {}
    for b in books:
        s = b.get("settings")
        if s is None:
            continue
        for i, r in s.iterrows():
            key = r["setting"].strip()
            if key not in _SETTING_TYPES:
                raise InputError("unknown setting", file=b.source("settings"), sheet="settings", row=int(r["_row"]),
                                 column="setting", expected="one of " + ", ".join(_SETTING_TYPES), got=key)
            try:
                file_settings[key] = _SETTING_TYPES[key](r["value"])
                if key in SELECTION_DEFAULTS:  # checked here, where the row can still be named
                    selection_policy({key: file_settings[key]})
            except InputError as e:
                raise InputError(e.message, file=b.source("settings"), sheet="settings", row=int(r["_row"]),
                                 column="value", expected=e.expected, got=r["value"]) from None
            except ValueError:
                raise InputError("bad setting value", file=b.source("settings"), sheet="settings",
                                 row=int(r["_row"]), column="value", got=r["value"]) from None
    runs = _concat([_tag(b["runs"]) for b in books])
    if runs is None:
        raise InputError("no runs", file=path, sheet="runs", expected="at least one test row")
    materials = _concat([b.get("materials") for b in books])
    materials = (pd.DataFrame(columns=["material", "density_kg_m3"]) if materials is None
                 else materials.drop_duplicates("material", keep="first"))
    flags = [f for b in books for f in b.flags]
    missing = set(runs["material"].astype(str).str.strip().str.lower()) - set(
        materials["material"].astype(str).str.strip().str.lower())
    if missing:  # not typed twice: densities measured in the same campaign (thesis Table 2-4 route)
        materials = _with_registry_densities(materials, path, missing, flags)
    calib = _concat([_tag(b.get("sit_calibration")) for b in books])
    sieve = _concat([_tag(b.get("sieve_analysis")) for b in books])
    st = {**file_settings, **settings}
    raw_files = sorted({Path(p) for b in books for p in (b.files if b.path.is_dir() else [b.path])}
                       | {Path(f) for b in books for f in b.files})
    return reduce_impact_tables(runs, materials, calib, sieve, st, files=raw_files, flags=flags)


# ------------------------------------------------------------------------------------------------ figures

def _label(f):
    return f"{f.material}, {'washed' if f.washed else 'non-washed'}"


def figure_breakability(result: ImpactResult, fit):
    import matplotlib.pyplot as plt

    runs = result.runs
    g = runs[(runs["material"] == fit.material) & (runs["washed"] == fit.washed) & (runs["impact_no"] == 1)]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    used = g[g["in_fit"]]
    x = used["X_J_m2"].to_numpy()
    ax.vlines(x, used["R_minus"], used["R_plus"], color="0.7", lw=1.2, label="R⁻ … R⁺")
    ax.plot(x, used["R_star"], "x", color="0.45", ms=4, label="R*")
    for tester, mk in (("SPIT", "o"), ("SIT", "s")):
        s = used[used["tester"] == tester]
        if len(s):
            ax.plot(s["X_J_m2"], s["R"], mk, ms=4, mfc="none", label=f"R ({tester})")
    ex = g[~g["in_fit"]]
    if len(ex):
        ax.plot(ex["X_J_m2"], ex["R"], "r^", ms=5, label="excluded (fragmentation)")
    xs = np.linspace(0, max(x.max(), 1e-9) * 1.05, 200)
    lo, hi = fit.line.predict_band(xs)
    ax.fill_between(xs, lo, hi, color="C0", alpha=0.2, label="95 % band of the line")
    ax.plot(xs, fit.line.predict(xs), "C0-", lw=1.2,
            label=f"R = {fit.slope:.3g}·X {'−' if fit.b_sp >= 0 else '+'} {abs(fit.b_sp):.3g}")
    ax.set_xlabel("X = ρ_p d_p v_p² sin θ [J m⁻²]")
    ax.set_ylabel(f"extent of breakage {fit.r_definition} [-]")
    ax.set_title(f"Breakability: {_label(fit)}")
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def figure_residuals(fit):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 2.8))
    ax.axhline(0, color="0.5", lw=0.8)
    ax.plot(fit.line.x, fit.line.residuals, "o", ms=3.5, mfc="none")
    ax.set_xlabel("X = ρ_p d_p v_p² sin θ [J m⁻²]")
    ax.set_ylabel("residual of R [-]")
    ax.set_title(f"Residuals: {_label(fit)}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def figure_angles(table: pd.DataFrame):
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8.6, 3.6))
    for (mat, washed, cut, ang), g in table.groupby(["material", "washed", "cut_um", "angle_deg"]):
        lab = f"{mat} {cut} µm, {ang:g}°"
        a1.plot(g["v_sin_m_s"], g["R_sin"], "o-", ms=3.5, label=lab)
        if ang < 90:
            a2.plot(g["v_cos_m_s"], g["R_1_minus_sin"], "o-", ms=3.5, label=lab)
    a1.set_xlabel("v_p sin θ [m s⁻¹]")
    a1.set_ylabel("R sin θ [-]")
    a2.set_xlabel("v_p cos θ [m s⁻¹]")
    a2.set_ylabel("R (1 − sin θ) [-]")
    a1.set_title("normal component")
    a2.set_title("tangential component")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.legend(fontsize=6)
    fig.tight_layout()
    return fig


def figure_fatigue(table: pd.DataFrame):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    for (mat, washed, lo, hi, v), g in table.groupby(["material", "washed", "feed_lo_um", "feed_hi_um",
                                                     "velocity_m_s"]):
        ax.plot(g["impact_no"], g["R"], "o-", ms=3.5,
                label=f"{mat} {'w' if washed else 'nw'} {lo:g}-{hi:g} µm, {v:g} m/s")
    ax.set_xlabel("number of impacts [-]")
    ax.set_ylabel("extent of breakage R per impact [-]")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    return fig


def figure_schumann(sch: pd.DataFrame):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for rid, g in sch.groupby("run_id"):
        ax.plot(g["d_over_df"], g["undersize_percent"].clip(lower=1e-4), "o-", ms=3, label=str(rid))
    c = sch.drop_duplicates("run_id")
    ax.plot(c["cutoff_over_df"], 100 * c["R_prime"], "k*", ms=9, label="fragmentation threshold R′ (Eq 3-11)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d / d_f [-]")
    ax.set_ylabel("cumulative undersize [%]")
    ax.set_title("Schumann plot")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6)
    fig.tight_layout()
    return fig


def _figures(self: ImpactResult) -> dict:
    # built once per result: the PNG outputs and the PDF report draw the same Figure objects
    cached = getattr(self, "_figure_cache", None)
    if cached is not None:
        return dict(cached)
    figs = {}
    for f in self.fits:
        key = f"{f.material}_{'washed' if f.washed else 'nonwashed'}"
        figs[f"breakability_{key}"] = figure_breakability(self, f)
        figs[f"residuals_{key}"] = figure_residuals(f)
    if self.angle_table is not None and len(self.angle_table):
        figs["angles"] = figure_angles(self.angle_table)
    if self.fatigue_table is not None and len(self.fatigue_table):
        figs["fatigue"] = figure_fatigue(self.fatigue_table)
    if self.schumann is not None and len(self.schumann):
        figs["schumann"] = figure_schumann(self.schumann)
    self._figure_cache = figs
    return dict(figs)


def _report_sections(self: ImpactResult) -> list:
    from labreduce.reports import Equation, Figure, Paragraph, Section, Table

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
    from labreduce.core.format import fmt_number as fn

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
                          "v_p0 [m s⁻¹]": _no_transition_text(f) if v is None else fn(v)})
    results = Section("Breakability fits", [
        Table("Straight-line fits of R against X (± standard error)", pd.DataFrame(fit_rows)),
        Table("Transition velocity per feed cut, normal impact (Eq 3-14)", pd.DataFrame(vrows)),
    ])
    sel = _selection_table(self)
    if sel is not None:
        results.blocks.append(Table("Is the intercept b_sp needed? Line through the origin against the line with "
                                    "intercept, on the fit's weights", sel))
    for name, fig in _figures(self).items():
        cap = {"angles": "Angle analysis: R sin θ against v_p sin θ, and R(1 − sin θ) against v_p cos θ "
                         "(thesis Fig 3-14)",
               "fatigue": "Extent of breakage against the number of impacts (thesis Figs 3-22, 3-27)",
               "schumann": "Schumann plot of post-test sievings with the fragmentation threshold"}.get(
            name, name.replace("_", " ") + ": R with the R⁻…R⁺ band, the fitted line and its 95 % band")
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


def _selection_table(self: ImpactResult) -> pd.DataFrame | None:
    from labreduce.core.format import fmt_number as fn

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


def _summary_rows(self: ImpactResult) -> list[dict]:
    out = []
    for f in self.fits:
        out.append({"experiment": "impact", "material": f.material, "condition": "washed" if f.washed else
                    "non-washed", "n": f.line.n, "quantity": "αH/K_c²", "value": f.slope, "unit": "m^2/J",
                    "ci95_lo": f.line.slope_ci[0], "ci95_hi": f.line.slope_ci[1]})
        out.append({"experiment": "impact", "material": f.material, "condition": "washed" if f.washed else
                    "non-washed", "n": f.line.n,
                    "quantity": "b_sp (0: model selection)" if f.through_origin else "b_sp", "value": f.b_sp,
                    "unit": "", "ci95_lo": None if f.through_origin else f.b_sp_ci[0],
                    "ci95_hi": None if f.through_origin else f.b_sp_ci[1]})
    return out


def _kernels(self: ImpactResult) -> list[dict]:
    out = []
    for f in self.fits:
        if not f.washed:
            continue  # dusty material: the line is not the particle's breakability
        g = self.runs[(self.runs["material"] == f.material) & self.runs["in_fit"] & (self.runs["washed"] == f.washed)]
        cov = f.line.covariance  # (intercept, slope); b_sp = −intercept
        if f.through_origin:  # b_sp fixed at 0 by the model selection: not a fitted parameter
            b_sp = {"value": 0.0, "unit": "dimensionless", "source": f"model selection ({f.selection.reason})"}
            covariance = {"names": ["alpha_H_Kc2"], "matrix": [[float(cov[1, 1])]]}
        else:
            b_sp = {"value": f.b_sp, "unit": "dimensionless", "source": "fit"}
            covariance = {"names": ["alpha_H_Kc2", "b_sp"],
                          "matrix": [[float(cov[1, 1]), float(-cov[0, 1])], [float(-cov[0, 1]), float(cov[0, 0])]]}
        entry = {
            "type": "single_particle", "material": f.material, "equation": "Eq 3-13/3-14 (4-45/4-46 inclined)"
            + (", line through the origin" if f.through_origin else ""),
            "parameters": {"alpha_H_Kc2": {"value": f.slope, "unit": "m^2/J", "source": "fit"}, "b_sp": b_sp,
                           "rho_p": {"value": f.density, "unit": "kg/m^3"}},
            "covariance": covariance,
            "validity": {"v_p": {"min": float(g["velocity_m_s"].min()), "max": float(g["velocity_m_s"].max()),
                                 "unit": "m/s"},
                         "d_p": {"min": float(g["feed_lo_um"].min()), "max": float(g["feed_hi_um"].max()),
                                 "unit": "um"},
                         "theta": {"min": float(g["angle_deg"].min()), "max": float(g["angle_deg"].max()),
                                   "unit": "deg"}},
            "source": "fit", "notes": f"{f.line.method} of {f.r_definition} against X, n = {f.line.n}, "
                                      f"R² = {f.line.r2:.4f}"}
        if f.selection is not None:
            entry["provenance"] = {"model_selection": f.selection_dict()}
        out.append(entry)
    return out


ImpactResult.figures = _figures
ImpactResult.report_sections = _report_sections
ImpactResult.summary_rows = _summary_rows
ImpactResult.kernels = _kernels


SETTING_MEANINGS = {
    "balance_resolution_g": "balance resolution [g]: the smallest debris mass counted, and the floor of the "
                            "weighing noise in the fit's variance model",
    "representative_size": "size of a sieve cut in X = ρ_p d_p v_p² sin θ: geometric or arithmetic mean of its sieves",
    "r_definition": "extent of breakage fitted: R (mean of R⁻ and R⁺, default), R_minus, R_plus or R_star",
    "sieve_series_um": "sieve series [µm] the cut-off sieve is chosen from when the runs leave it blank",
    "cutoff_steps": "sieves below the feed's lower size that make the cut-off sieve (thesis: two)",
    "fit_inclined": "pool inclined impacts in the breakability fit through X ∝ sin θ",
    "fit_weighting": "relative: FGLS for var(R) = s₀² + c²R̂² (default); ols: the textbook line",
    "fit_errors": "HC3 (robust, default) or nonrobust standard errors of the breakability line",
    **SELECTION_MEANINGS,
}


def _add_arguments(p):
    p.add_argument("--r-definition", choices=("R", "R_minus", "R_plus", "R_star"), help="extent fitted (default R)")
    p.add_argument("--size", choices=("geometric", "arithmetic"), help="representative size of a cut")
    p.add_argument("--resolution-g", type=float, help="balance resolution in g (default 1e-4)")
    p.add_argument("--normal-only", action="store_true", help="fit normal impacts only")
    p.add_argument("--weighting", "--fit-weighting", dest="weighting", choices=("relative", "ols"),
                   help="relative (default: WLS for constant relative scatter) or ols")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): drop the intercept b_sp when the data do not reject the line through "
                        "the origin; full: always fit the thesis's line with intercept")


def _settings_from_args(args) -> dict:
    s = {}
    if getattr(args, "r_definition", None):
        s["r_definition"] = args.r_definition
    if getattr(args, "size", None):
        s["representative_size"] = args.size
    if getattr(args, "resolution_g", None) is not None:
        s["balance_resolution_g"] = args.resolution_g
    if getattr(args, "weighting", None):
        s["fit_weighting"] = args.weighting
    if getattr(args, "normal_only", False):
        s["fit_inclined"] = False
    if getattr(args, "model_selection", None):
        s["model_selection"] = args.model_selection
    return s


register(ExperimentKind(
    name="impact", title="Single-particle impact tests (SPIT and Scirocco)", reduce=reduce, schema=SCHEMA,
    order=10, add_arguments=_add_arguments, settings_from_args=_settings_from_args,
    extra={"setting_meanings": SETTING_MEANINGS},
    help="Reduce single-particle impact tests: extents of breakage R⁻, R⁺, R*, R per run, the breakability fit "
         "R = αH/K_c²·ρ_p d_p v_p² sin θ − b_sp per material and washed state, transition velocities, angle and "
         "fatigue tables and Schumann plots."))
