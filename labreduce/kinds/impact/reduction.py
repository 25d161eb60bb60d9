"""Single-particle impact tests (SPIT and Scirocco SIT): extents of breakage, the breakability fit, transition
velocities, angle and fatigue analyses, Schumann plots (thesis Chapter 3).

Inside this module every quantity is a plain SI float (m, kg m⁻³, m s⁻¹, rad, J m⁻²), except masses, which stay
in grams as weighed (the extents are ratios of masses).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.linear import LineFit, fgls_relative_scatter, fit_line
from labreduce.core.io import clean_json
from labreduce.fits.modelselect import (SELECTION_DEFAULTS, NestedComparison, select_line_through_origin,
                                   selection_policy)
from labreduce.physics.breakage import (DEFAULT_SIEVE_SERIES_UM, cutoff_sieve, extent_of_breakage,
                                           fragmentation_threshold, representative_size)
from labreduce.core.result import ReductionResult

R_DEFINITIONS = ("R", "R_minus", "R_plus", "R_star")


def impact_group(rho_p, d_p, v_p, theta=np.pi / 2):
    """Impact group X = ρ_p d_p v_p² sin θ (J m⁻²), the abscissa of the chipping line (Eqs 3-5, 3-13).

    Parameters
    ----------
    rho_p : particle (envelope) density, kg m⁻³
    d_p : representative particle size, m
    v_p : impact velocity, m s⁻¹
    theta : impact angle to the target plane, rad (π/2 = normal impact)
    """
    return np.asarray(rho_p, float) * np.asarray(d_p, float) * np.asarray(v_p, float) ** 2 * np.sin(theta)


def transition_velocity(slope, b_sp, rho_p, d_p, theta=np.pi / 2):
    """Transition velocity from no/little breakage to breakage, v_p0 (m s⁻¹).

    v_p0 = sqrt(b_sp / (αH/K_c² · ρ_p · d_p · sin θ))   (Eq 3-14; Eq 4-46 for inclined impacts)

    Parameters
    ----------
    slope : breakability index αH/K_c², m² J⁻¹
    b_sp : magnitude of the negative R-axis intercept of the line R = slope·X − b_sp, dimensionless
    rho_p : kg m⁻³; d_p : m; theta : rad

    Returns NaN where b_sp ≤ 0 or slope ≤ 0 (no transition: the line gives breakage at zero impact energy).
    """
    slope = np.asarray(slope, float)
    b_sp = np.asarray(b_sp, float)
    denom = slope * np.asarray(rho_p, float) * np.asarray(d_p, float) * np.sin(theta)
    with np.errstate(invalid="ignore", divide="ignore"):
        v = np.sqrt(b_sp / denom)
    return np.where((b_sp > 0) & (slope > 0), v, np.nan)


def chipping_extent(slope, b_sp, rho_p, d_p, v_p, theta=np.pi / 2):
    """Predicted extent of breakage R = αH/K_c² ρ_p d_p v_p² sin θ − b_sp for v_p > v_p0, else 0 (Eqs 3-13/3-14)."""
    r = np.asarray(slope, float) * impact_group(rho_p, d_p, v_p, theta) - np.asarray(b_sp, float)
    return np.maximum(r, 0.0)


def interpolate_sit_velocity(calibration: pd.DataFrame, lo_um: float, hi_um: float, pressure_barg: float):
    """Scirocco particle velocity at ``pressure_barg`` for the cut lo-hi, linear in the lab's calibration table.

    Returns None when the pressure lies outside the calibrated range of that cut, or no calibration exists.
    """
    c = calibration[np.isclose(calibration["feed_lo_um"], lo_um) & np.isclose(calibration["feed_hi_um"], hi_um)]
    if c.empty:
        return None
    c = c.sort_values("pressure_barg")
    p = c["pressure_barg"].to_numpy(float)
    v = c["velocity_m_s"].to_numpy(float)
    if pressure_barg < p[0] - 1e-12 or pressure_barg > p[-1] + 1e-12:
        return None
    return float(np.interp(pressure_barg, p, v))


def schumann_curve(sieves_um, retained_g, d_feed_lo_um: float) -> pd.DataFrame:
    """Cumulative % undersize against d/d_f from a post-test sieving (Schumann plot, thesis Figs 3-20/3-26).

    ``sieves_um`` are the openings, with 0 for the pan; undersize at opening s is the mass retained on all finer
    sieves and the pan, over the total.
    """
    s = np.asarray(sieves_um, float)
    m = np.asarray(retained_g, float)
    order = np.argsort(s)
    s, m = s[order], m[order]
    total = m.sum()
    passing = np.cumsum(m) - m  # mass finer than each opening
    keep = s > 0
    return pd.DataFrame({"sieve_um": s[keep], "d_over_df": s[keep] / d_feed_lo_um,
                         "undersize_percent": 100.0 * passing[keep] / total})


@dataclass
class BreakabilityFit:
    """Fit of R against X = ρ_p d_p v_p² sin θ for one material and washed state: R = slope·X − b_sp."""

    material: str
    washed: bool
    r_definition: str
    line: LineFit
    density: float  # kg m⁻³
    cuts: list[tuple[float, float]]  # (lo, hi) µm
    angles_deg: list[float]
    size_method: str
    notes: list[str] = field(default_factory=list)
    #: the line with an intercept, fitted first; ``line`` is it, or the line through the origin the data do not reject
    full_line: LineFit | None = None
    selection: NestedComparison | None = None  # intercept b_sp against none (F-test on the FGLS weights)
    policy: str = "full"

    @property
    def through_origin(self) -> bool:
        """True when the data did not support the intercept and the line through the origin is used."""
        return self.line.through_origin

    def selection_dict(self) -> dict | None:
        if self.selection is None:
            return None
        return self.selection.record(self.through_origin, self.policy)

    @property
    def slope(self) -> float:
        return self.line.slope

    @property
    def b_sp(self) -> float:
        return -self.line.intercept + 0.0  # + 0.0: a fixed zero intercept reads 0, not -0

    @property
    def b_sp_ci(self) -> tuple[float, float]:
        lo, hi = self.line.intercept_ci
        return (-hi + 0.0, -lo + 0.0)

    @property
    def transition_defined(self) -> bool:
        return self.b_sp > 0 and self.slope > 0

    def v_p0(self, theta_deg: float = 90.0) -> dict[str, float | None]:
        out = {}
        for lo, hi in self.cuts:
            d = float(representative_size(lo, hi, self.size_method)) * 1e-6
            v = float(transition_velocity(self.slope, self.b_sp, self.density, d, np.deg2rad(theta_deg)))
            out[f"{lo:g}-{hi:g}"] = v if np.isfinite(v) else None
        return out

    def to_dict(self) -> dict:
        d = {"material": self.material, "washed": self.washed, "r_definition": self.r_definition,
             "slope_m2_J": self.slope, "slope_se": self.line.slope_se, "slope_ci95": list(self.line.slope_ci),
             "b_sp": self.b_sp,  # a dropped intercept has no error or interval (null), not 0 ± 0
             "b_sp_se": None if self.through_origin else self.line.intercept_se,
             "b_sp_ci95": None if self.through_origin else list(self.b_sp_ci),
             "r2": self.line.r2, "n": self.line.n, "density_kg_m3": self.density,
             "X0_J_m2": self.b_sp / self.slope if self.slope else None,
             "v_p0_m_s": self.v_p0(90.0),
             "v_p0_inclined_m_s": {f"{k}|{a:g}": v for a in self.angles_deg if a != 90
                                   for k, v in self.v_p0(a).items()},
             "transition_velocity_defined": self.transition_defined, "notes": self.notes,
             "model_selection": self.selection_dict()}
        if self.through_origin and self.full_line is not None:
            fl = self.full_line
            d["full_model"] = {"slope_m2_J": fl.slope, "slope_se": fl.slope_se, "slope_ci95": list(fl.slope_ci),
                               "b_sp": -fl.intercept, "b_sp_se": fl.intercept_se,
                               "b_sp_ci95": [-fl.intercept_ci[1], -fl.intercept_ci[0]], "r2": fl.r2}
        return d

    def report(self) -> str:
        return (f"[[Breakability fit: {self.material}, {'washed' if self.washed else 'non-washed'}, "
                f"{self.r_definition}]]\n" + self.line.report())


@dataclass
class ImpactResult(ReductionResult):
    runs: pd.DataFrame = None
    fits: list[BreakabilityFit] = field(default_factory=list)
    angle_table: pd.DataFrame = None
    fatigue_table: pd.DataFrame = None
    schumann: pd.DataFrame = None

    def to_json(self) -> dict:
        cols = ["run_id", "material", "washed", "tester", "feed_lo_um", "feed_hi_um", "cutoff_um", "velocity_m_s",
                "angle_deg", "impact_no", "R_minus", "R_plus", "R_star", "R", "loss_g", "loss_fraction",
                "error_band", "X_J_m2", "R_prime", "fragmentation", "in_fit"]
        runs = clean_json(self.runs[cols].to_dict("records"))
        return {"runs": runs, "fits": [f.to_dict() for f in self.fits],
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def report(self) -> str:
        """The fits with units and intervals, the transition velocities, and the flags (lmfit-style)."""
        r = self.runs
        lines = [f"[[impact reduction]] {len(r)} runs from {len(self.files)} file(s); {int(r['in_fit'].sum())} in "
                 f"the fits; {int(r['fragmentation'].sum())} above R′; fitted extent {self.settings['r_definition']}"]
        for f in self.fits:
            lo, hi = f.line.slope_ci
            blo, bhi = f.b_sp_ci
            lines += [f"[[{f.material}, {'washed' if f.washed else 'non-washed'}]] {f.line.method}, n = {f.line.n}, "
                      f"R² = {f.line.r2:.4f}",
                      f"    αH/K_c² = {f.slope:.4g} ± {f.line.slope_se:.2g} m² J⁻¹   (95 %: {lo:.4g} … {hi:.4g})",
                      ("    b_sp    = 0 [-]  not fitted: the data do not support an intercept (model selection)"
                       if f.through_origin else
                       f"    b_sp    = {f.b_sp:.4g} ± {f.line.intercept_se:.2g} [-]      (95 %: {blo:.4g} … {bhi:.4g})")]
            if f.selection is not None:
                c = f.selection
                lines.append(f"    intercept test: F = {c.F:.3g}, p = {c.p_value:.3g}; used: "
                             + (f"line through the origin (b_sp = 0; {c.reason})" if f.through_origin
                                else f"line with intercept ({c.reason})"))
            for cut, v in f.v_p0(90).items():
                lines.append(f"    v_p0({cut} µm) = " + (_no_transition_text(f) if v is None else f"{v:.3f} m s⁻¹"))
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {fl}" for fl in self.flags]
        return "\n".join(lines)

    def tables(self) -> dict[str, pd.DataFrame]:
        t = {"runs": self.runs.drop(columns=["_row"], errors="ignore"),
             "fits": pd.DataFrame([{k: v for k, v in f.to_dict().items() if not isinstance(v, (dict, list))}
                                   for f in self.fits])}
        if self.angle_table is not None and len(self.angle_table):
            t["angles"] = self.angle_table
        if self.fatigue_table is not None and len(self.fatigue_table):
            t["fatigue"] = self.fatigue_table
        if self.schumann is not None and len(self.schumann):
            t["schumann"] = self.schumann
        for f in self.fits:
            key = f"residuals_{f.material}_{'washed' if f.washed else 'nonwashed'}"
            t[key] = pd.DataFrame({"X_J_m2": f.line.x, "R": f.line.y, "fitted": f.line.predict(f.line.x),
                                   "residual": f.line.residuals})
        return t


def _no_transition_text(f: BreakabilityFit) -> str:
    return ("none (line through the origin: no transition velocity)" if f.through_origin
            else "undefined (b_sp ≤ 0)")


DEFAULT_SETTINGS = {
    "balance_resolution_g": 1e-4,
    "representative_size": "geometric",
    "r_definition": "R",
    "sieve_series_um": list(DEFAULT_SIEVE_SERIES_UM),
    "cutoff_steps": 2,
    "fit_inclined": True,  # pool inclined impacts in the fit through X = ρ d v² sin θ (thesis Figs 3-15, 3-23)
    "fit_weighting": "relative",  # FGLS for a relative scatter of R (see docs/decisions.md); or "ols"
    "fit_errors": "HC3",  # heteroscedasticity-robust standard errors; "nonrobust" for the textbook ones
    **SELECTION_DEFAULTS,  # keep the line through the origin unless the data reject it (issue 8)
}


def breakability_line(X, R, r_floor, weighting: str = "relative", what: str = "breakability fit",
                      cov_type: str = "HC3") -> LineFit:
    """Straight line R = slope·X − b_sp through the first-impact extents.

    ``weighting="ols"``: ordinary least squares. ``"relative"`` (default): feasible weighted least squares for the
    variance model var(R) = s₀² + c²·R̂² — a constant relative scatter of the breakage (c) on top of an absolute
    weighing noise (s₀) — which is what impact data show (the residuals grow with X). s₀² and c² are estimated by
    a non-negative regression of the squared OLS residuals on R̂², iterated twice; s₀ is floored at the balance
    resolution over the feed mass. Both are statsmodels fits with an intercept. ``cov_type="HC3"`` (default) makes
    the standard errors robust to what the variance model misses; ``benchmarks/fit_estimators.py`` shows that this
    pair gives 95 % intervals that cover the generating values about 95 % of the time, where plain OLS covers the
    slope in about 60 % of synthetic campaigns.
    """
    X = np.asarray(X, float)
    R = np.asarray(R, float)
    if weighting == "ols":
        return fit_line(X, R, what=what, cov_type=cov_type)
    if weighting != "relative":
        raise InputError("unknown fit weighting", field="fit_weighting", expected="ols or relative", got=weighting)
    return fgls_relative_scatter(X, R, r_floor, cov_type=cov_type, what=what)


def select_breakability_line(line: LineFit, policy, cov_type: str = "HC3", what: str = "breakability fit"
                             ) -> tuple[LineFit, LineFit, NestedComparison | None]:
    """The breakability line the data support: R = slope·X − b_sp, or R = slope·X when b_sp is not needed
    (:func:`labreduce.fits.modelselect.select_line_through_origin` on the FGLS weights of :func:`breakability_line`,
    held fixed, and its HC3 errors: the intercept is dropped exactly when its 95 % interval contains zero).
    Returns ``(used, full, comparison)``."""
    used, cmp = select_line_through_origin(line, policy, cov_type, what)
    return used, line, cmp


def reduce_impact_tables(runs: pd.DataFrame, materials: pd.DataFrame, calibration: pd.DataFrame | None,
                         sieve: pd.DataFrame | None, settings: dict | None = None,
                         files: list | None = None, flags: list | None = None) -> ImpactResult:
    """Reduce validated impact sheets (see :data:`labreduce.kinds.impact.kind.SCHEMA`).

    ``runs`` may hold rows of several workbooks; ``_row`` and ``attrs``/``_file``/``_sheet`` columns locate them
    in error messages.
    """
    st = {**DEFAULT_SETTINGS, **(settings or {})}
    policy = selection_policy(st)
    if st["r_definition"] not in R_DEFINITIONS:
        raise InputError("unknown R definition", field="r_definition", expected="one of " + ", ".join(R_DEFINITIONS),
                         got=st["r_definition"])
    flags = list(flags or [])
    res_g = float(st["balance_resolution_g"])
    runs = runs.copy().reset_index(drop=True)

    def err(i, col, msg, **kw):
        r = runs.iloc[i]
        return InputError(msg, file=r.get("_file"), sheet="runs", row=int(r["_row"]), column=col, **kw)

    # duplicated run ids across workbooks
    dup = runs[runs.duplicated("run_id", keep="first")]
    if len(dup):
        i = int(dup.index[0])
        first = runs[runs["run_id"] == runs.loc[i, "run_id"]].iloc[0]
        raise err(i, "run_id", "duplicated run_id", expected="each run_id once",
                  got=f"{runs.loc[i, 'run_id']} (also in {first.get('_file')} row {int(first['_row'])})")

    dens = {}
    for _, m in materials.iterrows():
        dens[str(m["material"]).strip().lower()] = float(m["density_kg_m3"])
    rho = np.empty(len(runs))
    cut = np.empty(len(runs))
    vel = np.empty(len(runs))
    for i, r in runs.iterrows():
        mat = str(r["material"]).strip().lower()
        if mat not in dens:
            known = ", ".join(sorted(materials["material"].astype(str)))
            raise err(i, "material", "unknown material", got=r["material"],
                      expected=(f"a material listed in sheet 'materials' ({known})" if known else
                                "a sheet 'materials' with its density, or a characterisation/ folder beside "
                                "impact/ in the campaign (porosimetry)"))
        rho[i] = dens[mat]
        if r["feed_hi_um"] <= r["feed_lo_um"]:
            raise err(i, "feed_hi_um", "feed cut upper size not above lower size",
                      expected=f"feed_hi_um > feed_lo_um = {r['feed_lo_um']:g}", got=r["feed_hi_um"])
        c = r["cutoff_um"]
        if c is None or (isinstance(c, float) and np.isnan(c)):
            try:
                c = cutoff_sieve(r["feed_lo_um"], st["sieve_series_um"], int(st["cutoff_steps"]))
            except ValueError as e:
                raise err(i, "feed_lo_um", f"cannot derive the cut-off sieve: {e}",
                          expected="a feed lower size in the sieve series, or an explicit cutoff_um") from None
        elif c >= r["feed_lo_um"]:
            raise err(i, "cutoff_um", "cut-off sieve not below the feed's lower size",
                      expected=f"cutoff_um < feed_lo_um = {r['feed_lo_um']:g}", got=c)
        cut[i] = c
        if r["tester"] == "SPIT":
            v = r["velocity_m_s"]
            if v is None or (isinstance(v, float) and np.isnan(v)):
                raise err(i, "velocity_m_s", "SPIT row without impact velocity", expected="a velocity in m/s")
        else:
            v = r["velocity_m_s"]
            p = r["pressure_barg"]
            if p is None or (isinstance(p, float) and np.isnan(p)):
                if v is None or (isinstance(v, float) and np.isnan(v)):
                    raise err(i, "pressure_barg", "SIT row without nozzle pressure",
                              expected="a pressure in barg (velocity from sheet sit_calibration)")
            else:
                if calibration is None:
                    raise err(i, "pressure_barg", "SIT row needs sheet 'sit_calibration'",
                              expected="a sit_calibration sheet with feed_lo_um, feed_hi_um, pressure_barg, "
                                       "velocity_m_s")
                vi = interpolate_sit_velocity(calibration, r["feed_lo_um"], r["feed_hi_um"], p)
                if vi is None:
                    c2 = calibration[np.isclose(calibration["feed_lo_um"], r["feed_lo_um"])
                                     & np.isclose(calibration["feed_hi_um"], r["feed_hi_um"])]
                    rng = (f"{c2['pressure_barg'].min():g} to {c2['pressure_barg'].max():g} barg" if len(c2)
                           else f"a calibration for the cut {r['feed_lo_um']:g}-{r['feed_hi_um']:g} µm")
                    raise err(i, "pressure_barg", "SIT pressure outside the calibration",
                              expected=f"a pressure within {rng}", got=p)
                v = vi
        vel[i] = v
        # mass balance: recovered mass may exceed the feed only within the balance resolution
        gain = r["m_mother_g"] + r["m_debris_g"] - r["m_feed_g"]
        if gain > res_g:
            raise err(i, "m_debris_g", "recovered mass exceeds the feed beyond the balance resolution",
                      expected=f"m_mother_g + m_debris_g <= m_feed_g + {res_g:g} g",
                      got=f"gain of {gain:.6g} g")
        if gain > 0:
            flags.append(Flag("mass_gain", f"run {r['run_id']}", f"recovered mass exceeds feed by {gain:.3g} g "
                              f"(within the {res_g:g} g resolution); kept", level="info"))

    runs["cutoff_um"] = cut
    runs["velocity_m_s"] = vel
    runs["density_kg_m3"] = rho
    ext = extent_of_breakage(runs["m_feed_g"], runs["m_mother_g"], runs["m_debris_g"])
    for k in ("R_minus", "R_plus", "R_star", "R", "error_band", "loss_fraction"):
        runs[k] = ext[k]
    runs["loss_g"] = ext["loss"]
    d_p = representative_size(runs["feed_lo_um"], runs["feed_hi_um"], st["representative_size"]) * 1e-6
    runs["d_p_um"] = d_p * 1e6
    theta = np.deg2rad(runs["angle_deg"].astype(float))
    runs["X_J_m2"] = impact_group(rho, d_p, vel, theta)
    runs["R_prime"] = fragmentation_threshold(runs["cutoff_um"], runs["feed_lo_um"])
    rdef = st["r_definition"]
    runs["fragmentation"] = runs[rdef] > runs["R_prime"]
    for _, r in runs[runs["fragmentation"]].iterrows():
        flags.append(Flag("fragmentation", f"run {r['run_id']}",
                          f"{rdef} = {r[rdef]:.4g} exceeds the fragmentation threshold R′ = {r['R_prime']:.4g} "
                          "(Eq 3-11): the mother/debris split is invalid; excluded from the fit", level="error"))
    in_fit = (~runs["fragmentation"]) & (runs["impact_no"] == 1)
    if not st["fit_inclined"]:
        in_fit &= np.isclose(runs["angle_deg"], 90.0)
    runs["in_fit"] = in_fit

    fits = []
    for (mat, washed), g in runs[in_fit].groupby(["material", "washed"], sort=True):
        label = f"{mat}, {'washed' if washed else 'non-washed'}"
        try:
            line = breakability_line(g["X_J_m2"], g[rdef], res_g / g["m_feed_g"], st["fit_weighting"],
                                     what=f"breakability fit ({label})", cov_type=st["fit_errors"])
        except InputError as e:
            flags.append(Flag("fit_not_identified", label, e.message + (f"; {e.expected}" if e.expected else ""),
                              level="error"))
            continue
        line, full, cmp = select_breakability_line(line, policy, st["fit_errors"], label)
        cuts = sorted({(float(a), float(b)) for a, b in zip(runs.loc[runs["material"] == mat, "feed_lo_um"],
                                                              runs.loc[runs["material"] == mat, "feed_hi_um"])},
                      reverse=True)
        f = BreakabilityFit(material=mat, washed=bool(washed), r_definition=rdef, line=line,
                            density=float(g["density_kg_m3"].iloc[0]), cuts=cuts,
                            angles_deg=sorted(set(g["angle_deg"].astype(float))), size_method=st["representative_size"],
                            full_line=full, selection=cmp, policy=policy.mode)
        if f.through_origin:
            why = (f"the data do not support an intercept b_sp ({cmp.reason}): the line through the origin is used, "
                   "b_sp = 0 and there is no transition velocity (any impact energy breaks particles); "
                   "model_selection=full gives the line with intercept")
            f.notes.append(why)
            flags.append(Flag("model_selection", label, why, level="info"))
        elif not f.transition_defined:
            why = (f"b_sp = {f.b_sp:.3g} ≤ 0: the line gives breakage at zero impact energy (R > 0 at X = 0, "
                   "typically dust adhering to non-washed particles); the transition velocity is undefined")
            f.notes.append(why)
            flags.append(Flag("transition_undefined", label, why, level="warning"))
        fits.append(f)

    angle = _angle_table(runs)
    fatigue = _fatigue_table(runs)
    sch = None
    if sieve is not None and len(sieve):
        parts = []
        for rid, g in sieve.groupby("run_id", sort=True):
            m = runs[runs["run_id"] == rid]
            if m.empty:
                i = g.index[0]
                raise InputError("sieve analysis for an unknown run", file=g["_file"].iloc[0] if "_file" in g else None,
                                 sheet="sieve_analysis", row=int(g["_row"].iloc[0]), column="run_id",
                                 expected="a run_id of sheet 'runs'", got=rid)
            c = schumann_curve(g["sieve_um"], g["retained_g"], float(m["feed_lo_um"].iloc[0]))
            c.insert(0, "run_id", rid)
            c["R_prime"] = float(m["R_prime"].iloc[0])
            c["cutoff_over_df"] = float(m["cutoff_um"].iloc[0] / m["feed_lo_um"].iloc[0])
            parts.append(c)
        sch = pd.concat(parts, ignore_index=True)
    return ImpactResult(kind="impact", files=list(files or []), flags=flags, settings=st, runs=runs, fits=fits,
                        angle_table=angle, fatigue_table=fatigue, schumann=sch)


def _angle_table(runs: pd.DataFrame) -> pd.DataFrame:
    """R sin θ against v sin θ and R(1 − sin θ) against v cos θ (thesis Section 3.4.1, Fig 3-14)."""
    a = runs[(runs["impact_no"] == 1)].copy()
    mats = a.groupby(["material", "washed", "feed_lo_um", "feed_hi_um"])["angle_deg"].nunique()
    keep = mats[mats > 1].index
    if len(keep) == 0:
        return pd.DataFrame()
    a = a.set_index(["material", "washed", "feed_lo_um", "feed_hi_um"]).loc[keep].reset_index()
    th = np.deg2rad(a["angle_deg"].astype(float))
    return pd.DataFrame({
        "material": a["material"], "washed": a["washed"], "cut_um": a["feed_lo_um"].map("{:g}".format) + "-"
        + a["feed_hi_um"].map("{:g}".format), "angle_deg": a["angle_deg"], "velocity_m_s": a["velocity_m_s"],
        "R": a["R"], "v_sin_m_s": a["velocity_m_s"] * np.sin(th), "R_sin": a["R"] * np.sin(th),
        "v_cos_m_s": a["velocity_m_s"] * np.cos(th), "R_1_minus_sin": a["R"] * (1 - np.sin(th))})


def _fatigue_table(runs: pd.DataFrame) -> pd.DataFrame:
    """R per impact number at each velocity (thesis Figs 3-22, 3-27): mean over repeats."""
    f = runs[runs["impact_no"] > 1]
    if f.empty:
        return pd.DataFrame()
    keys = ["material", "washed", "feed_lo_um", "feed_hi_um", "velocity_m_s"]
    series = runs.merge(f[keys].drop_duplicates(), on=keys)
    series = series[np.isclose(series["angle_deg"], 90.0)]
    t = series.groupby(keys + ["impact_no"], as_index=False).agg(R=("R", "mean"), R_minus=("R_minus", "mean"),
                                                                  R_plus=("R_plus", "mean"), n=("R", "size"))
    return t
