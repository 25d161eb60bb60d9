"""Cyclone multi-pass attrition tests (thesis Chapter 4), pure reductions on checked DataFrames: per-pass extents,
trends over passes, power indices and the unification line that gives the cyclone kernel (Eqs 4-2 to 4-4).

Plain SI floats / DataFrames in and out. Reading the workbooks is :mod:`labreduce.kinds.cyclone.schema`, the
result with its tables, figures and report :mod:`labreduce.kinds.cyclone.result`; the correlations are those of
:mod:`labreduce.physics.cyclone`.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.linear import LineFit, fgls_relative_scatter, fit_line
from labreduce.fits.modelselect import (SELECTION_DEFAULTS, SelectionPolicy, select_line_through_origin,
                                        selection_policy)
from labreduce.fits.powerlaw import PowerLawFit, fit_power_law_loglinear, set_point_levels
from labreduce.kinds.cyclone.result import (FIT_ERRORS, FIT_WEIGHTINGS, CycloneResult,  # noqa: F401
                                            CycloneUnificationFit, unification_errors)
from labreduce.physics.breakage import extent_of_breakage
from labreduce.physics.cyclone import LUMP_EXPONENTS, THESIS_EXPONENTS, lumped_group  # noqa: F401

#: Molar mass of dry air [kg/mol] and the gas constant [J/(mol K)], for the gas density of Eq 4-2.
M_AIR = 0.0289647
R_GAS = 8.314462618

#: Cyclone geometry of thesis Table 6-4 ("Cyclone (Figure 4-4)"), metres. The inlet pipe is 0.33 m in the Ch.4
#: text and 0.35 m in Table 6-4; the template keeps the table's value.
TABLE_6_4_GEOMETRY = {"a_cyc_m": 0.02, "b_cyc_m": 0.01, "d_cyc_m": 0.04, "d_rec_m": 0.01, "d_VF_m": 0.02,
                      "h_body_m": 0.08, "h_VF_m": 0.03, "h_tot_m": 0.16, "L_inlet_m": 0.35}

DEFAULT_SETTINGS = {
    "balance_resolution_g": 1e-4,  # thesis §4.2.3
    "chain_tolerance_g": None,  # feed of pass n above mother of pass n-1 by more than this: an error (None: 10
    # balance resolution steps, 1e-3 g for the thesis's balance)
    "breakability_m2_J": 2.69e-5,  # αH/K_c² of washed F-CLC, Table 3-3
    "representative_size": "arithmetic",  # Table 4-1: "arithmetic mean of above"
    "power_law_method": "joint",  # which exponents `power_law` reports: joint | one_variable
    "min_passes": 3,  # passes left after exclusions for a test to enter the fits
    "velocity_rtol": 0.05,  # given and computed velocity / loading may differ by this before a warning
    "fit_weighting": "passes",  # estimator of the unification line: passes (WLS on the SE of each mean, see
    # benchmarks/cyclone_unification.py) | ols (the thesis) | relative (FGLS)
    "fit_errors": "auto",  # its errors: auto (textbook for ols and passes, HC3 for relative) | nonrobust | HC3
    **SELECTION_DEFAULTS,  # issue 8: the unification line through the origin unless the data reject it
}

# ------------------------------------------------------------------------------------------- flow conditions

def gas_density(T_K, P_Pa, molar_mass=M_AIR):
    """Ideal-gas density ρ_f = P M / (R T) [kg/m³] (air by default).

    The thesis does not say how the gas mass flow of Eq 4-2 was obtained from the rotameter; the ideal gas at
    the recorded temperature and pressure is the plain choice (Table 4-3 uses 1.225 kg/m³, air at 15 °C).
    """
    return np.asarray(P_Pa, float) * molar_mass / (R_GAS * np.asarray(T_K, float))


def inlet_velocity(Q_m3_s, a_m, b_m):
    """Gas inlet velocity u_cyc,in = Q / (a_cyc b_cyc) through the slotted inlet [m/s] (inlet area of Table 6-4)."""
    return np.asarray(Q_m3_s, float) / (np.asarray(a_m, float) * np.asarray(b_m, float))


def solids_loading(m_dot_solids_kg_s, Q_m3_s, rho_gas):
    """Solids loading μ = ṁ_solids / ṁ_fluid with ṁ_fluid = ρ_f Q (Eq 4-2) [kg solids / kg gas]."""
    return np.asarray(m_dot_solids_kg_s, float) / (np.asarray(rho_gas, float) * np.asarray(Q_m3_s, float))


# --------------------------------------------------------------------------------------------------- passes

def pass_extents(m_feed, m_mother, m_debris, filter_gain, resolution):
    """Extents of one or more cyclone passes (Eqs 3-6 to 3-8; thesis line 980).

    Parameters
    ----------
    m_feed, m_mother, m_debris, filter_gain : array_like
        Mass fed, retained on the cut-off sieve, passing it (catch-pot) and the filter's mass gain, one unit.
    resolution : float
        Balance resolution in the same unit (thesis: 1e-4 g).

    Returns
    -------
    dict of ndarray
        The keys of :func:`~labreduce.physics.breakage.extent_of_breakage` (the filter gain counts as debris,
        thesis §4.2.3) plus ``m_debris_total`` and ``at_resolution`` (debris ≤ resolution: the pass cannot be
        told from zero attrition, as the thesis found at 12 m/s, and is left out of fits).
    """
    mde = np.asarray(m_debris, float) + np.asarray(filter_gain, float)
    out = extent_of_breakage(m_feed, m_mother, mde)
    out["m_debris_total"] = mde
    # half a resolution step of slack: the balance prints multiples of it
    out["at_resolution"] = mde <= resolution * (1 + 1e-6)
    return out


def chaining_differences(m_feed, m_mother):
    """Feed of pass n minus mother mass of pass n−1 (NaN for the first pass): "only the mother particles of the
    previous pass are fed to the cyclone" (thesis §4.2.3), so this should be zero within the balance resolution."""
    mf = np.asarray(m_feed, float)
    mm = np.asarray(m_mother, float)
    d = np.full(mf.shape, np.nan)
    d[1:] = mf[1:] - mm[:-1]
    return d


def cumulative_extent(R):
    """Cumulative extent over successive passes 1 − Π(1 − R_n) (analogue of Eq 4-44; the thesis gives none)."""
    return 1.0 - np.cumprod(1.0 - np.asarray(R, float))


# ---------------------------------------------------------------------------------------------- conditions

@dataclass
class SegmentedTrend:
    """Parallel straight lines of R against pass number, one intercept per segment between wall cleanings.

    The thesis cleaned the cyclone walls between passes 20 and 21 of its extension test and found "almost two
    parallel straight lines" (§4.2.4.1, Fig 4-8): a common slope with an intercept per segment (OLS).
    """

    slope: float
    slope_se: float
    slope_ci: tuple[float, float]
    intercepts: dict  # segment -> intercept
    segments: np.ndarray  # segment of each point
    x: np.ndarray
    n: int

    def predict(self, x, segment=None):
        seg = self.segments[0] if segment is None else segment
        return self.slope * np.asarray(x, float) + self.intercepts[seg]


def pass_trend(pass_no, R, segment=None) -> LineFit | SegmentedTrend | None:
    """Straight line of R against pass number (thesis §4.2.4.1: "R seems to linearly decrease"); with
    ``segment`` (wall-cleaning segments), parallel lines with one intercept per segment. None below three passes.
    """
    import statsmodels.api as sm  # heavy optional dependencies: loaded when a fit is made
    from scipy import stats

    x = np.asarray(pass_no, float)
    y = np.asarray(R, float)
    if len(x) < 3 or np.ptp(x) == 0:
        return None
    seg = np.zeros(len(x), int) if segment is None else np.asarray(segment, int)
    levels = list(dict.fromkeys(seg.tolist()))
    if len(levels) == 1:
        return fit_line(x, y, what="trend of R over passes")
    D = np.column_stack([x] + [(seg == lv).astype(float) for lv in levels])
    res = sm.OLS(y, D).fit()
    if res.df_resid < 1:
        return None
    t = stats.t.ppf(0.975, res.df_resid)
    b, se = float(res.params[0]), float(res.bse[0])
    return SegmentedTrend(slope=b, slope_se=se, slope_ci=(b - t * se, b + t * se),
                          intercepts={lv: float(res.params[i + 1]) for i, lv in enumerate(levels)}, segments=seg,
                          x=x, n=len(x))


def mean_extent_se(pass_no, R, trend=None) -> float:
    """Standard error of a test's mean extent over its passes, from the scatter of R about the test's trend line.

    SE² = s² / n with s² = Σ(R_n − R̂_n)² / (n − p), R̂_n the linear trend over passes (one line, or parallel lines
    per wall-cleaning segment; p its parameters): the decline over passes (thesis §4.2.4.1) is not noise, so the
    variance of the mean over n passes is that of the scatter about the trend. Without a trend (fewer than three
    passes) the plain sample variance; NaN below two passes. Used as the known variance of each test's mean by
    the ``fit_weighting=passes`` unification line.
    """
    x = np.asarray(pass_no, float)
    y = np.asarray(R, float)
    n = len(y)
    if trend is None:
        return float(np.std(y, ddof=1) / np.sqrt(n)) if n >= 2 else float("nan")
    if isinstance(trend, SegmentedTrend):
        resid = y - trend.slope * x - np.array([trend.intercepts[s] for s in trend.segments])
        dof = n - 1 - len(trend.intercepts)
    else:
        resid, dof = trend.residuals, trend.dof
    if dof < 1:
        return float(np.std(y, ddof=1) / np.sqrt(n)) if n >= 2 else float("nan")
    return float(np.sqrt(np.sum(resid ** 2) / dof / n))



@dataclass
class OneVariableIndex:
    """Power index of mean R on one variable with the other two held fixed (the thesis's Table 4-2 method).

    ``per_level`` holds one log-log fit per fixed combination of the other variables; ``mean`` and ``cv`` are
    their average and coefficient of variation (what Table 4-2's "CV" is taken to be); ``pooled`` is one common
    slope with a separate intercept per level (OLS on logs), with its SE and 95 % interval.
    """

    variable: str
    per_level: list[dict]
    mean: float
    cv: float
    pooled: float
    pooled_se: float
    pooled_ci: tuple[float, float]
    n: int

    def to_dict(self) -> dict:
        return {"variable": self.variable, "exponent": self.pooled, "se": self.pooled_se,
                "ci95": list(self.pooled_ci), "mean_of_levels": self.mean, "cv_of_levels": self.cv, "n": self.n,
                "levels": self.per_level}


def one_variable_index(R, variables: dict, name: str, min_points: int = 3) -> OneVariableIndex | None:
    """Power index of R on ``variables[name]`` at fixed levels of the other variables (Table 4-2 method).

    Parameters
    ----------
    R : array_like
        Mean extent per condition (only the conditions to use).
    variables : dict
        ``{"u": ..., "mu": ..., "d": ...}`` per condition (any consistent units; the index is unit-free).
    name : str
        The variable whose index is wanted.
    min_points : int
        Levels with fewer distinct values of the variable are skipped (a line through two points has no
        uncertainty).

    Returns
    -------
    OneVariableIndex or None
        None when no level has enough points.
    """
    import statsmodels.api as sm  # heavy optional dependencies: loaded when a fit is made
    from scipy import stats

    R = np.asarray(R, float)
    x = np.asarray(variables[name], float)
    others = [k for k in variables if k != name]
    keys = np.column_stack([set_point_levels(variables[k]) for k in others]) if others else np.zeros((len(R), 1), int)
    groups: dict[tuple, list[int]] = {}
    for i, k in enumerate(map(tuple, keys)):
        groups.setdefault(k, []).append(i)
    per_level, used = [], []
    for k, idx in sorted(groups.items()):
        idx = np.array(idx)
        if len(np.unique(set_point_levels(x[idx]))) < min_points or np.any(R[idx] <= 0):
            continue
        fit = fit_power_law_loglinear(R[idx], {name: x[idx]}, what=f"index of R on {name}")
        fixed = {o: float(np.mean(np.asarray(variables[o], float)[idx])) for o in others}
        per_level.append({"fixed": fixed, "exponent": fit.exponents[name], "se": fit.exponents_se[name],
                          "ci95": list(fit.exponents_ci[name]), "n": fit.n})
        used.append(idx)
    if not per_level:
        return None
    ex = np.array([p["exponent"] for p in per_level])
    # pooled: ln R = a_level + e ln x (a common slope, one intercept per fixed level)
    cols = []
    allidx = np.concatenate(used)
    for j, idx in enumerate(used):
        d = np.zeros(len(allidx))
        d[np.isin(allidx, idx)] = 1.0
        cols.append(d)
    X = np.column_stack([np.log(x[allidx])] + cols)
    res = sm.OLS(np.log(R[allidx]), X).fit()
    if res.df_resid > 0:
        se = float(res.bse[0])
        t = stats.t.ppf(0.975, res.df_resid)
    else:
        se, t = float("nan"), float("nan")
    e = float(res.params[0])
    cv = float(np.std(ex, ddof=1) / abs(np.mean(ex))) if len(ex) > 1 else float("nan")
    return OneVariableIndex(variable=name, per_level=per_level, mean=float(np.mean(ex)), cv=cv, pooled=e,
                            pooled_se=se, pooled_ci=(e - t * se, e + t * se), n=len(allidx))


def joint_power_law(R, u, mu, d) -> PowerLawFit:
    """Joint log-linear fit ln R = ln A + e_u ln u + e_μ ln μ + e_d ln d over all conditions at once."""
    return fit_power_law_loglinear(R, {"u": u, "mu": mu, "d": d}, what="joint power law of mean R")


def _unification_from_line(line: LineFit, breakability: float, exponents: dict) -> CycloneUnificationFit:
    """The unification line of a straight-line fit (c_cyc = slope, b_cyc = −intercept)."""
    return CycloneUnificationFit(line=line, breakability=breakability, exponents=dict(exponents))




def unification_line(X, R, weighting: str = "ols", cov_type: str = "nonrobust", R_se=None, r_floor=0.0,
                     through_origin: bool = False) -> LineFit:
    """The straight line R = c X + intercept through the tests' mean extents, by the estimator ``weighting``.

    ``"ols"``: ordinary least squares (the thesis, Fig 4-13). ``"passes"``: WLS with weights 1/SE² of each test's
    mean over its passes (``R_se``, :func:`mean_extent_se`, floored at ``r_floor``): the measured part of the
    variance, which grows with R; the residual scale is re-estimated, so only the shape of the variance is taken
    from the passes.
    ``"relative"``: FGLS for var(R) = s₀² + c²·R̂², s₀ floored at ``r_floor``
    (:func:`labreduce.fits.linear.fgls_relative_scatter`, the impact kind's estimator). ``through_origin``: the
    nested line R = c X with the same weights (for FGLS, the variance model of the line with intercept).
    """
    what = "cyclone unification line (R against the lumped group)"
    X = np.asarray(X, float)
    R = np.asarray(R, float)
    if weighting == "ols":
        line = fit_line(X, R, what=what, cov_type=cov_type, through_origin=through_origin)
        if cov_type != "nonrobust":
            line.method = f"OLS, {cov_type} errors" + (", through the origin" if through_origin else "")
        return line
    if weighting == "passes":
        se = np.asarray(R_se, float) if R_se is not None else np.full(len(R), np.nan)
        # the floor first: a test with few passes (or passes on its trend exactly, SE 0) cannot claim a mean finer
        # than the balance reads, and is weighted at the resolution instead of refusing the whole line
        se = np.where(np.isfinite(se), np.maximum(se, r_floor), se) if se.shape == R.shape else se
        if se.shape != R.shape or not np.all(np.isfinite(se) & (se > 0)):
            raise InputError(f"{what}: fit_weighting=passes needs a standard error of every test's mean R (at "
                             "least two passes each) that is positive or floored by the resolution r_floor > 0",
                             field="fit_weighting", expected="finite SE > 0 per test (or r_floor > 0), or "
                             "fit_weighting=ols/relative")
        line = fit_line(X, R, weights=1.0 / se ** 2, what=what, cov_type=cov_type, through_origin=through_origin)
        line.method = (f"WLS, weights 1/SE² of each test's mean over its passes, {cov_type} errors"
                       + (", through the origin" if through_origin else ""))
        return line
    if weighting == "relative":
        line = fgls_relative_scatter(X, R, r_floor, cov_type=cov_type, what=what)
        if not through_origin:
            return line
        line0 = fit_line(X, R, weights=line.weights, what=what, cov_type=cov_type, through_origin=True)
        line0.method, line0.notes = f"{line.method}, through the origin", list(line.notes)
        return line0
    raise InputError("unknown fit weighting of the unification line", field="fit_weighting",
                     expected=" or ".join(FIT_WEIGHTINGS), got=weighting)


def unification_fit(R, u, d_p, mu, breakability, exponents=LUMP_EXPONENTS,
                    through_origin: bool = False, weighting: str = "ols", cov_type: str = "nonrobust",
                    R_se=None, r_floor=0.0) -> CycloneUnificationFit:
    """Fit R = c_cyc X − b_cyc with X = αH/K_c² u^e_u d_p^e_d μ^e_μ (Fig 4-13, Eq 4-3; SI inputs, d_p in m).

    ``weighting`` / ``cov_type`` choose the estimator and its errors (:func:`unification_line`; default OLS with
    textbook errors, the thesis's fit); ``R_se`` are the SEs of the means (for ``"passes"``), ``r_floor`` the
    resolution of R (for ``"relative"``). ``through_origin=True`` fits the nested line R = c_cyc X (b_cyc = 0, no
    transition velocity). This function fits what it is asked; :func:`select_unification` decides between the two.
    """
    X = lumped_group(u, d_p, mu, breakability, None if dict(exponents) == LUMP_EXPONENTS else exponents)
    line = unification_line(X, R, weighting, cov_type, R_se=R_se, r_floor=r_floor, through_origin=through_origin)
    fit = _unification_from_line(line, breakability, exponents)
    fit.weighting, fit.cov_type = weighting, cov_type
    return fit


def select_unification(full: CycloneUnificationFit, policy: SelectionPolicy) -> CycloneUnificationFit:
    """Keep the simplest unification line the data do not reject (issue 8): the line with intercept (Eq 4-3
    with −b_cyc, Fig 4-13) against the line through the origin, R = c_cyc X.

    The comparison (:func:`labreduce.fits.modelselect.compare_intercept`, nested F-test or AICc) uses the residuals,
    weights and errors of ``full`` (its estimator, ``full.weighting``): with robust errors (HC3) the F statistic
    is the robust Wald one, (b_cyc / se_HC3)², so the test agrees with the interval of b_cyc the fit reports.
    Returns the line through the origin (refitted with the same weights and errors), carrying ``full``, when
    ``policy.choose`` says so, else ``full``; both carry the comparison. A line through the origin means no
    transition velocity: attrition at any gas velocity.
    """
    line0, cmp = select_line_through_origin(full.line, policy, full.cov_type, what="cyclone unification line")
    if cmp is None:
        return full  # fit_line refused the same data first; nothing to compare
    full.selection, full.policy = cmp, policy.mode
    if line0 is full.line:
        return full
    kept = _unification_from_line(line0, full.breakability, full.exponents)
    kept.full, kept.selection, kept.policy = full, cmp, policy.mode
    kept.weighting, kept.cov_type = full.weighting, full.cov_type
    return kept




def summarise_conditions(passes: pd.DataFrame, conditions: pd.DataFrame, min_passes: int = 3
                         ) -> tuple[pd.DataFrame, dict]:
    """Mean R and trend per test from the reduced passes.

    R_mean is the arithmetic mean of R over the passes not excluded (thesis §4.2.4.4: "the average extents of
    attrition, out of 20 passes"), R_mean_se its standard error from the scatter about the trend
    (:func:`mean_extent_se`); a test takes part in the fits when at least ``min_passes`` passes remain.
    """
    rows, trends = [], {}
    for c in conditions.to_dict("records"):
        p = passes[passes["test_id"] == c["test_id"]]
        keep = p[~p["excluded"]]
        excl = [int(x) for x in p.loc[p["excluded"], "pass_no"]]
        use = keep if len(keep) else p
        seg = use["segment"] if "segment" in use.columns else None
        tr = pass_trend(use["pass_no"], use["R"], seg) if len(use) >= 3 else None
        trends[c["test_id"]] = tr
        rows.append({**c, "n_passes": int(len(p)), "R_mean": float(use["R"].mean()),
                     "R_mean_se": mean_extent_se(use["pass_no"], use["R"], tr),
                     "R_minus_mean": float(use["R_minus"].mean()), "R_plus_mean": float(use["R_plus"].mean()),
                     "R_trend_per_pass": tr.slope if tr else np.nan, "R_trend_se": tr.slope_se if tr else np.nan,
                     "R_trend_ci95": list(tr.slope_ci) if tr else [np.nan, np.nan],
                     "excluded_passes": excl, "in_fits": bool(len(keep) >= min_passes and keep["R"].mean() > 0)})
    return pd.DataFrame(rows), trends


def fit_across_conditions(conds: pd.DataFrame, breakability: float, flags: list[Flag],
                          policy: SelectionPolicy | None = None, weighting: str = "ols",
                          cov_type: str = "nonrobust", r_floor: float = 0.0):
    """One-variable indices, joint power law and unification line over the tests in fits.

    The unification line is fitted by ``weighting`` with ``cov_type`` errors (:func:`unification_line`; the
    column ``R_mean_se`` gives the SEs for ``"passes"``, ``r_floor`` the resolution of R for ``"relative"``) and
    is the simplest one the data do not reject under ``policy`` (default: the package default,
    ``model_selection=simplest``, F-test at 0.05; see :func:`select_unification`)."""
    c = conds[conds["in_fits"]]
    if len(c) < 3:
        flags.append(Flag("fit", "power laws and unification line", f"{len(c)} test(s) in the fits; at least 3 "
                          "are needed, nothing fitted across tests", level="warning"))
        return {"u": None, "mu": None, "d": None}, None, None
    R = c["R_mean"].to_numpy(float)
    u = c["gas_velocity_m_s"].to_numpy(float)
    mu = c["solids_loading"].to_numpy(float)
    d = c["d_um"].to_numpy(float) * 1e-6
    variables = {"u": u, "mu": mu, "d": d}
    one = {}
    for k in ("u", "mu", "d"):
        try:
            one[k] = one_variable_index(R, variables, k)
        except InputError as e:
            one[k] = None
            flags.append(Flag("fit", f"index of R on {k}", f"not fitted: {e.message}", level="info"))
        if one[k] is None:
            flags.append(Flag("fit", f"index of R on {k}", "no fixed level with three or more values of "
                              f"{k}; one-variable index not available", level="info"))
    joint = None
    try:
        joint = joint_power_law(R, u, mu, d)
    except InputError as e:
        flags.append(Flag("fit", "joint power law", f"not fitted: {e.message}", level="info"))
    uni = None
    try:
        uni = unification_fit(R, u, d, mu, breakability, weighting=weighting, cov_type=cov_type,
                              R_se=c["R_mean_se"].to_numpy(float) if "R_mean_se" in c else None, r_floor=r_floor)
    except InputError as e:
        flags.append(Flag("fit_not_identified", "unification line", f"not fitted: {e.message}", level="error"))
    if uni is not None:
        uni = select_unification(uni, policy if policy is not None else SelectionPolicy())
    if uni is not None and uni.through_origin:
        flags.append(Flag("model_selection", "unification line", f"the data do not support an intercept b_cyc "
                          f"({uni.selection.reason}): the line through the origin is used, b_cyc = 0 and there is "
                          "no transition velocity (attrition at any gas velocity); model_selection=full gives the "
                          "line with intercept", level="info"))
    elif uni is not None and uni.b_cyc <= 0:
        flags.append(Flag("fit", "unification line", f"the fitted intercept is not negative (b_cyc = "
                          f"{uni.b_cyc:.3g}); no transition velocity", level="warning"))
    return one, joint, uni


def schumann_slopes(sch: pd.DataFrame, max_undersize_pct: float = 80.0) -> list[dict]:
    """Schumann (Gates-Gaudin-Schuhmann) slope m of each series: log F against log(d/d_f) over 0 < F < 80 %.

    Parallel lines (equal m) for cyclone and single-particle debris suggest the same breakage mechanism (thesis
    §4.2.4.2, Fig 4-10; the fitting of m is labreduce's addition, the thesis compares the curves by eye).
    """
    out = []
    for name, g in sch.groupby("series", sort=False):
        g = g[(g["cum_undersize_pct"] > 0) & (g["cum_undersize_pct"] < max_undersize_pct)]
        row = {"series": name, "source": g["source"].iloc[0] if len(g) else None, "n": int(len(g)),
               "slope_m": None, "slope_se": None, "slope_ci95": None}
        if len(g) >= 3:
            fit = fit_line(np.log(g["d_over_df"]), np.log(g["cum_undersize_pct"]), what=f"Schumann slope of {name}")
            row.update(slope_m=fit.slope, slope_se=fit.slope_se, slope_ci95=list(fit.slope_ci))
        out.append(row)
    return out



def mean_extent_resolution(passes: pd.DataFrame, summary: pd.DataFrame, resolution_g: float) -> float:
    """Resolution of a test's mean extent: the balance resolution over the charge (the median first-pass feed),
    over √(median number of passes used) [-]: the floor of each mean's SE (fit_weighting=passes) and of s₀ in the
    FGLS variance model (fit_weighting=relative)."""
    first = passes.sort_values("pass_no").groupby("test_id")["m_feed_g"].first()
    n_used = (summary["n_passes"] - summary["excluded_passes"].map(len)).clip(lower=1)
    return float(resolution_g / np.median(first.to_numpy(float)) / np.sqrt(np.median(n_used)))



def _pooled_settings(settings: list[dict], flags: list[Flag]) -> dict:
    """The first workbook's settings, with a flag for each pooled-fit setting another workbook gives otherwise."""
    st = settings[0]
    for other in settings[1:]:
        for k in ("breakability_m2_J", "representative_size", "power_law_method", "model_selection",
                  "selection_criterion", "selection_alpha", "fit_weighting", "fit_errors"):
            if other[k] != st[k]:
                flags.append(Flag("settings", k, f"workbooks disagree on {k} ({st[k]} and {other[k]}); the first "
                                  "workbook's value is used for the pooled fits"))
    return st


def reduce_cyclone_tables(conditions: pd.DataFrame, passes_df: pd.DataFrame, schumann: pd.DataFrame | None,
                          settings: list[dict], geometries: list[dict], flags: list[Flag],
                          files: list) -> CycloneResult:
    """Reduce the checked tests and passes of one or more workbooks (:func:`labreduce.kinds.cyclone.schema.
    read_cyclone`): all tests are pooled for the power laws and the unification line; ``settings`` and
    ``geometries`` are per workbook (the first one's are used for the pooled fits)."""
    flags = list(flags)
    st = _pooled_settings(settings, flags)
    mats = conditions["material"].unique()
    if len(mats) > 1:
        flags.append(Flag("materials", "conditions", f"{len(mats)} materials ({', '.join(map(str, mats))}) are "
                          "pooled in one unification line"))
    summary, trends = summarise_conditions(passes_df, conditions.drop(columns=["_row"]), st["min_passes"])
    summary = summary.sort_values(["d_um", "gas_velocity_m_s", "solids_loading"], ascending=[False, True, True],
                                  kind="stable").reset_index(drop=True)
    for r in summary.itertuples():
        if not r.in_fits and len(r.excluded_passes) < r.n_passes:
            flags.append(Flag("excluded", f"test {r.test_id}", f"left out of the power laws and the unification "
                              f"line: fewer than {st['min_passes']} passes above the balance resolution",
                              level="info"))
    one, joint, uni = fit_across_conditions(summary, st["breakability_m2_J"], flags, selection_policy(st),
                                            weighting=st["fit_weighting"],
                                            cov_type=unification_errors(st["fit_weighting"], st["fit_errors"]),
                                            r_floor=mean_extent_resolution(passes_df, summary,
                                                                            st["balance_resolution_g"]))
    return CycloneResult(kind="cyclone", files=sorted(set(Path(x) for x in files)), flags=flags,
                         settings={k: st[k] for k in DEFAULT_SETTINGS}, passes=passes_df, conditions=summary,
                         trends=trends, one_variable=one, joint=joint, power_law_method=st["power_law_method"],
                         unification=uni, schumann=schumann,
                         schumann_fits=schumann_slopes(schumann) if schumann is not None else [],
                         geometry=geometries[0], material=str(pd.Series(conditions["material"]).mode().iloc[0]))
