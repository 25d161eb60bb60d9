"""Single-particle impact tests (SPIT and Scirocco SIT), pure reductions on validated DataFrames: extents of
breakage, the breakability fit, transition velocities, angle and fatigue analyses, Schumann plots (thesis Chapter 3).

Inside this module every quantity is a plain SI float (m, kg m⁻³, m s⁻¹, rad, J m⁻²), except masses, which stay
in grams as weighed (the extents are ratios of masses). The equations are those of
:mod:`labreduce.physics.impact` and :mod:`labreduce.physics.breakage`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.linear import LineFit, fgls_relative_scatter, fit_line
from labreduce.fits.modelselect import (SELECTION_DEFAULTS, NestedComparison, select_line_through_origin,
                                        selection_policy)
from labreduce.kinds.impact.result import BreakabilityFit, ImpactResult
from labreduce.physics.breakage import (DEFAULT_SIEVE_SERIES_UM, cutoff_sieve, extent_of_breakage,
                                        fragmentation_threshold, representative_size)
from labreduce.physics.impact import impact_group

R_DEFINITIONS = ("R", "R_minus", "R_plus", "R_star")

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




def _is_blank(x) -> bool:
    return x is None or (isinstance(x, float) and np.isnan(x))


def _run_error(runs: pd.DataFrame, i: int, col: str, msg: str, **kw) -> InputError:
    """An InputError located at row ``i`` of the pooled runs (its workbook file, sheet 'runs', row, column)."""
    r = runs.iloc[i]
    return InputError(msg, file=r.get("_file"), sheet="runs", row=int(r["_row"]), column=col, **kw)


def _check_unique_runs(runs: pd.DataFrame) -> None:
    """Refuse a run_id used twice (across workbooks too), naming both rows."""
    dup = runs[runs.duplicated("run_id", keep="first")]
    if len(dup):
        i = int(dup.index[0])
        first = runs[runs["run_id"] == runs.loc[i, "run_id"]].iloc[0]
        raise _run_error(runs, i, "run_id", "duplicated run_id", expected="each run_id once",
                         got=f"{runs.loc[i, 'run_id']} (also in {first.get('_file')} row {int(first['_row'])})")


def _density(runs, i, r, dens: dict, materials: pd.DataFrame) -> float:
    mat = str(r["material"]).strip().lower()
    if mat not in dens:
        known = ", ".join(sorted(materials["material"].astype(str)))
        raise _run_error(runs, i, "material", "unknown material", got=r["material"],
                         expected=(f"a material listed in sheet 'materials' ({known})" if known else
                                   "a sheet 'materials' with its density, or a characterisation/ folder beside "
                                   "impact/ in the campaign (porosimetry)"))
    return dens[mat]


def _cutoff(runs, i, r, st: dict) -> float:
    """The run's cut-off sieve: given, or ``cutoff_steps`` sieves below the feed's lower size."""
    if r["feed_hi_um"] <= r["feed_lo_um"]:
        raise _run_error(runs, i, "feed_hi_um", "feed cut upper size not above lower size",
                         expected=f"feed_hi_um > feed_lo_um = {r['feed_lo_um']:g}", got=r["feed_hi_um"])
    c = r["cutoff_um"]
    if _is_blank(c):
        try:
            return cutoff_sieve(r["feed_lo_um"], st["sieve_series_um"], int(st["cutoff_steps"]))
        except ValueError as e:
            raise _run_error(runs, i, "feed_lo_um", f"cannot derive the cut-off sieve: {e}",
                             expected="a feed lower size in the sieve series, or an explicit cutoff_um") from None
    if c >= r["feed_lo_um"]:
        raise _run_error(runs, i, "cutoff_um", "cut-off sieve not below the feed's lower size",
                         expected=f"cutoff_um < feed_lo_um = {r['feed_lo_um']:g}", got=c)
    return c


def _velocity(runs, i, r, calibration: pd.DataFrame | None) -> float:
    """The run's impact velocity: given (SPIT), or interpolated in the SIT calibration at its nozzle pressure."""
    v = r["velocity_m_s"]
    if r["tester"] == "SPIT":
        if _is_blank(v):
            raise _run_error(runs, i, "velocity_m_s", "SPIT row without impact velocity",
                             expected="a velocity in m/s")
        return v
    p = r["pressure_barg"]
    if _is_blank(p):
        if _is_blank(v):
            raise _run_error(runs, i, "pressure_barg", "SIT row without nozzle pressure",
                             expected="a pressure in barg (velocity from sheet sit_calibration)")
        return v
    if calibration is None:
        raise _run_error(runs, i, "pressure_barg", "SIT row needs sheet 'sit_calibration'",
                         expected="a sit_calibration sheet with feed_lo_um, feed_hi_um, pressure_barg, velocity_m_s")
    vi = interpolate_sit_velocity(calibration, r["feed_lo_um"], r["feed_hi_um"], p)
    if vi is None:
        c2 = calibration[np.isclose(calibration["feed_lo_um"], r["feed_lo_um"])
                         & np.isclose(calibration["feed_hi_um"], r["feed_hi_um"])]
        rng = (f"{c2['pressure_barg'].min():g} to {c2['pressure_barg'].max():g} barg" if len(c2)
               else f"a calibration for the cut {r['feed_lo_um']:g}-{r['feed_hi_um']:g} µm")
        raise _run_error(runs, i, "pressure_barg", "SIT pressure outside the calibration",
                         expected=f"a pressure within {rng}", got=p)
    return vi


def _check_mass_balance(runs, i, r, res_g: float, flags: list) -> None:
    """Recovered mass may exceed the feed only within the balance resolution (an info flag when it does)."""
    gain = r["m_mother_g"] + r["m_debris_g"] - r["m_feed_g"]
    if gain > res_g:
        raise _run_error(runs, i, "m_debris_g", "recovered mass exceeds the feed beyond the balance resolution",
                         expected=f"m_mother_g + m_debris_g <= m_feed_g + {res_g:g} g", got=f"gain of {gain:.6g} g")
    if gain > 0:
        flags.append(Flag("mass_gain", f"run {r['run_id']}", f"recovered mass exceeds feed by {gain:.3g} g "
                          f"(within the {res_g:g} g resolution); kept", level="info"))


def _run_conditions(runs: pd.DataFrame, materials: pd.DataFrame, calibration: pd.DataFrame | None, st: dict,
                    flags: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Density, cut-off sieve and impact velocity of every run, each row checked (InputError naming it)."""
    dens = {}
    for _, m in materials.iterrows():
        dens[str(m["material"]).strip().lower()] = float(m["density_kg_m3"])
    res_g = float(st["balance_resolution_g"])
    rho = np.empty(len(runs))
    cut = np.empty(len(runs))
    vel = np.empty(len(runs))
    for i, r in runs.iterrows():
        rho[i] = _density(runs, i, r, dens, materials)
        cut[i] = _cutoff(runs, i, r, st)
        vel[i] = _velocity(runs, i, r, calibration)
        _check_mass_balance(runs, i, r, res_g, flags)
    return rho, cut, vel


def _add_extents(runs: pd.DataFrame, rho, cut, vel, st: dict, flags: list) -> None:
    """Columns of the extents (Eqs 3-6 to 3-8), the impact group X (Eq 3-13), R′ (Eq 3-11) and ``in_fit``."""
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


def _breakability_fit(runs: pd.DataFrame, mat, washed, g: pd.DataFrame, st: dict, policy,
                      flags: list) -> BreakabilityFit | None:
    """The breakability line of one material and washed state (None, with an error flag, when not identified)."""
    label = f"{mat}, {'washed' if washed else 'non-washed'}"
    rdef = st["r_definition"]
    try:
        line = breakability_line(g["X_J_m2"], g[rdef], float(st["balance_resolution_g"]) / g["m_feed_g"],
                                 st["fit_weighting"], what=f"breakability fit ({label})", cov_type=st["fit_errors"])
    except InputError as e:
        flags.append(Flag("fit_not_identified", label, e.message + (f"; {e.expected}" if e.expected else ""),
                          level="error"))
        return None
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
    return f


def _schumann_table(sieve: pd.DataFrame | None, runs: pd.DataFrame) -> pd.DataFrame | None:
    """Schumann curves of every run with a full post-test sieving, with its R′ and d_so/d_f."""
    if sieve is None or not len(sieve):
        return None
    parts = []
    for rid, g in sieve.groupby("run_id", sort=True):
        m = runs[runs["run_id"] == rid]
        if m.empty:
            raise InputError("sieve analysis for an unknown run", file=g["_file"].iloc[0] if "_file" in g else None,
                             sheet="sieve_analysis", row=int(g["_row"].iloc[0]), column="run_id",
                             expected="a run_id of sheet 'runs'", got=rid)
        c = schumann_curve(g["sieve_um"], g["retained_g"], float(m["feed_lo_um"].iloc[0]))
        c.insert(0, "run_id", rid)
        c["R_prime"] = float(m["R_prime"].iloc[0])
        c["cutoff_over_df"] = float(m["cutoff_um"].iloc[0] / m["feed_lo_um"].iloc[0])
        parts.append(c)
    return pd.concat(parts, ignore_index=True)


def reduce_impact_tables(runs: pd.DataFrame, materials: pd.DataFrame, calibration: pd.DataFrame | None,
                         sieve: pd.DataFrame | None, settings: dict | None = None,
                         files: list | None = None, flags: list | None = None) -> ImpactResult:
    """Reduce validated impact sheets (see :data:`labreduce.kinds.impact.schema.SCHEMA`).

    ``runs`` may hold rows of several workbooks; ``_row`` and ``attrs``/``_file``/``_sheet`` columns locate them
    in error messages.
    """
    st = {**DEFAULT_SETTINGS, **(settings or {})}
    policy = selection_policy(st)
    if st["r_definition"] not in R_DEFINITIONS:
        raise InputError("unknown R definition", field="r_definition", expected="one of " + ", ".join(R_DEFINITIONS),
                         got=st["r_definition"])
    flags = list(flags or [])
    runs = runs.copy().reset_index(drop=True)
    _check_unique_runs(runs)
    rho, cut, vel = _run_conditions(runs, materials, calibration, st, flags)
    _add_extents(runs, rho, cut, vel, st, flags)
    fits = []
    for (mat, washed), g in runs[runs["in_fit"]].groupby(["material", "washed"], sort=True):
        f = _breakability_fit(runs, mat, washed, g, st, policy, flags)
        if f is not None:
            fits.append(f)
    return ImpactResult(kind="impact", files=list(files or []), flags=flags, settings=st, runs=runs, fits=fits,
                        angle_table=_angle_table(runs), fatigue_table=_fatigue_table(runs),
                        schumann=_schumann_table(sieve, runs))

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
