"""Cyclone multi-pass attrition tests (thesis Chapter 4): per-pass extents, trends over passes, power indices and
the unification line that gives the cyclone kernel (Eqs 4-2 to 4-4).

Pure functions on plain SI floats / DataFrames, and :class:`CycloneResult`. Reading workbooks, validation with
file/sheet/row/column, figures and the report live in :mod:`labreduce.kinds.cyclone.kind`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.linear import LineFit, fgls_relative_scatter, fit_line
from labreduce.fits.powerlaw import PowerLawFit, fit_power_law_loglinear
from labreduce.fits.modelselect import NestedComparison, SelectionPolicy, select_line_through_origin
from labreduce.physics.cyclone import lumped_group, transition_velocity
from labreduce.physics.breakage import extent_of_breakage
from labreduce.core.result import ReductionResult

#: Molar mass of dry air [kg/mol] and the gas constant [J/(mol K)], for the gas density of Eq 4-2.
M_AIR = 0.0289647
R_GAS = 8.314462618

#: Exponents of the lumped group of Fig 4-13 / Eq 4-3: u³, d_p⁻¹, μ^−0.2 (the rounded Table 4-2 indices).
LUMP_EXPONENTS = {"u": 3.0, "d": -1.0, "mu": -0.2}

#: Estimators of the unification line (setting ``fit_weighting``): the thesis's OLS; WLS with the variance of each
#: test's mean over its passes; FGLS for a relative scatter of R (as the impact breakability line).
FIT_WEIGHTINGS = ("ols", "passes", "relative")
#: Standard errors of the unification line (setting ``fit_errors``); "auto": the estimator's own (see
#: :func:`unification_errors`).
FIT_ERRORS = ("auto", "nonrobust", "HC3")

#: Table 4-2 (this work, washed F-CLC): one-variable power indices.
THESIS_EXPONENTS = {"u": 2.75, "mu": -0.21, "d": -0.87}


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
    import statsmodels.api as sm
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


def _levels(values, rtol=0.03) -> np.ndarray:
    """Group nearly equal values (a set point read off instruments) into integer level labels."""
    v = np.asarray(values, float)
    order = np.argsort(v)
    labels = np.empty(len(v), int)
    lab, ref = -1, None
    for i in order:
        if ref is None or abs(v[i] - ref) > rtol * abs(ref):
            lab += 1
            ref = v[i]
        labels[i] = lab
    return labels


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
    import statsmodels.api as sm
    from scipy import stats

    R = np.asarray(R, float)
    x = np.asarray(variables[name], float)
    others = [k for k in variables if k != name]
    keys = np.column_stack([_levels(variables[k]) for k in others]) if others else np.zeros((len(R), 1), int)
    groups: dict[tuple, list[int]] = {}
    for i, k in enumerate(map(tuple, keys)):
        groups.setdefault(k, []).append(i)
    per_level, used = [], []
    for k, idx in sorted(groups.items()):
        idx = np.array(idx)
        if len(np.unique(_levels(x[idx]))) < min_points or np.any(R[idx] <= 0):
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


@dataclass
class UnificationFit:
    """The straight line R = c_cyc X − b_cyc of Fig 4-13, X = αH/K_c² u^3 d_p^−1 μ^−0.2 [m²/(kg s)].

    ``c_cyc`` [kg s/m²] is the slope, ``b_cyc`` [-] the magnitude of the negative intercept (Table 6-4 prints its
    unit as s⁻¹; see docs/decisions.md). ``line`` is the underlying :class:`~labreduce.fits.linear.LineFit`.

    When the model selection (issue 8) dropped the intercept, the line runs through the origin (``b_cyc = 0``,
    ``line.through_origin``), ``full`` holds the line with intercept it was compared with, and ``selection`` the
    :class:`~labreduce.fits.modelselect.NestedComparison`; ``policy`` is the ``model_selection`` mode.

    ``weighting`` and ``cov_type`` name the estimator and its errors (settings ``fit_weighting``, ``fit_errors``;
    :func:`unification_line`), :attr:`method` says it in words; the intercept test used the same weights and errors.
    ``policy`` is None (and ``selection`` None) for a fit no selection has looked at, e.g. straight from
    :func:`unification_fit`.
    """

    c_cyc: float
    b_cyc: float
    c_cyc_se: float
    b_cyc_se: float
    c_cyc_ci: tuple[float, float]
    b_cyc_ci: tuple[float, float]
    covariance: np.ndarray  # order (c_cyc, b_cyc); the b_cyc row and column are 0 for a line through the origin
    breakability: float
    exponents: dict
    line: LineFit
    full: "UnificationFit | None" = None  # the line with intercept, when this one is the simpler one kept
    selection: NestedComparison | None = None
    policy: str | None = None  # the model_selection mode that chose this line; None: not selected (a bare fit)
    weighting: str = "ols"  # setting fit_weighting: ols | passes | relative
    cov_type: str = "nonrobust"  # the errors of the line and of the intercept test (HC3: robust Wald F)

    @property
    def method(self) -> str:
        """The estimator that fitted the line, in words (e.g. "OLS", "FGLS, var(R) = s0² + c²·R̂² ..., HC3 errors")."""
        return self.line.method

    @property
    def through_origin(self) -> bool:
        """True when b_cyc is fixed at 0 (the line through the origin of the model selection)."""
        return self.line.through_origin

    @property
    def unification_full(self) -> "UnificationFit":
        """The line with intercept (the thesis's form): ``full`` when the selection dropped b_cyc, else self."""
        return self.full if self.full is not None else self

    @property
    def has_transition(self) -> bool:
        """A transition velocity exists only for a fitted positive b_cyc with a positive slope (Eq 4-4)."""
        return not self.through_origin and self.b_cyc > 0 and self.c_cyc > 0

    @property
    def fitted_names(self) -> list[str]:
        """The fitted parameters, in the order of :attr:`fitted_covariance` (b_cyc only when fitted)."""
        return ["c_cyc"] if self.through_origin else ["c_cyc", "b_cyc"]

    @property
    def fitted_covariance(self) -> np.ndarray:
        """Covariance of the fitted parameters only (1×1 for a line through the origin)."""
        return self.covariance[:1, :1].copy() if self.through_origin else self.covariance

    def selection_dict(self) -> dict | None:
        """The comparison of the line with the line through the origin, with the model used and the policy."""
        if self.selection is None:
            return None
        return self.selection.record(self.through_origin, self.policy)

    def u0(self, d_p, mu):
        """Transition velocity u_cyc,0 (Eq 4-4 with exponent +1/3) [m/s]; d_p in m.

        A line through the origin crosses R = 0 at X = 0: u_cyc,0 = 0, attrition at any velocity (the convention
        of :func:`labreduce.kernels.evaluate.cyclone_u0`); reports say "no transition velocity" instead.
        """
        if self.through_origin:
            z = np.zeros(np.broadcast(np.asarray(d_p, float), np.asarray(mu, float)).shape)
            return float(z) if z.ndim == 0 else z
        return transition_velocity(d_p, mu, self.breakability, self.c_cyc, self.b_cyc)

    def u0_interval(self, d_p, mu, level: float = 0.95) -> tuple[float, float]:
        """Confidence interval of u_cyc,0 from Fieller's theorem for the ratio X_0 = b_cyc / c_cyc (the abscissa
        intercept of the line), mapped through u_cyc,0³ = X_0 d_p μ^0.2 / (αH/K_c²).

        A lower bound of 0 means the data do not exclude a line through the origin (b_cyc ≤ 0); an upper bound
        of inf means the slope is not significantly positive. Fieller (1954) J. R. Stat. Soc. B 16, 175-185.
        """
        from scipy import stats

        t2 = stats.t.ppf(0.5 + level / 2, max(self.line.dof, 1)) ** 2
        c, b = self.c_cyc, self.b_cyc
        vc, vb, cbc = self.covariance[0, 0], self.covariance[1, 1], self.covariance[0, 1]
        A = c * c - t2 * vc
        B = b * c - t2 * cbc
        C = b * b - t2 * vb
        scale = np.asarray(d_p, float) * np.asarray(mu, float) ** 0.2 / self.breakability
        if A <= 0:
            return 0.0, float("inf")
        disc = max(B * B - A * C, 0.0)
        lo, hi = (B - np.sqrt(disc)) / A, (B + np.sqrt(disc)) / A
        return (float(np.cbrt(max(lo, 0.0) * scale)), float(np.cbrt(max(hi, 0.0) * scale)))

    def report(self) -> str:
        if self.through_origin:
            head = [
                "[[Cyclone unification line R = c_cyc X (through the origin: b_cyc = 0, no transition velocity)]]",
                f"    {self.method}; n = {self.line.n}, R² = {self.line.r2:.4f}",
                f"    c_cyc = {self.c_cyc:.4g} ± {self.c_cyc_se:.2g} kg s/m²  (95 %: {self.c_cyc_ci[0]:.4g} .. "
                f"{self.c_cyc_ci[1]:.4g})",
                f"    b_cyc = 0 (model selection: {self.selection.reason if self.selection else 'fixed'})"]
        else:
            head = [
                "[[Cyclone unification line R = c_cyc X - b_cyc]]",
                f"    {self.method}; n = {self.line.n}, R² = {self.line.r2:.4f}",
                f"    c_cyc = {self.c_cyc:.4g} ± {self.c_cyc_se:.2g} kg s/m²  (95 %: {self.c_cyc_ci[0]:.4g} .. "
                f"{self.c_cyc_ci[1]:.4g})",
                f"    b_cyc = {self.b_cyc:.4g} ± {self.b_cyc_se:.2g}  (95 %: {self.b_cyc_ci[0]:.4g} .. "
                f"{self.b_cyc_ci[1]:.4g})"]
        if self.selection is not None:
            head.append(self.selection.report())
            head.append(f"    the kernel uses: {self.selection_dict()['used']} (policy model_selection="
                        f"{self.policy})")
        if self.full is not None:
            f = self.full
            head.append(f"    full model (model_selection=full): c_cyc = {f.c_cyc:.4g} ± {f.c_cyc_se:.2g}, "
                        f"b_cyc = {f.b_cyc:.4g} ± {f.b_cyc_se:.2g} (95 %: {f.b_cyc_ci[0]:.4g} .. "
                        f"{f.b_cyc_ci[1]:.4g})")
        return "\n".join(head)


def lumped_abscissa(u, d_p, mu, breakability, exponents=LUMP_EXPONENTS):
    """The abscissa of Fig 4-13, X = αH/K_c² u^e_u d_p^e_d μ^e_μ [m²/(kg s) for the Eq 4-3 exponents]; SI, d_p in m."""
    e = dict(exponents)
    if e == LUMP_EXPONENTS:
        return lumped_group(u, d_p, mu, breakability)
    return (breakability * np.asarray(u, float) ** e["u"] * np.asarray(d_p, float) ** e["d"]
            * np.asarray(mu, float) ** e["mu"])


def _unification_from_line(line: LineFit, breakability: float, exponents: dict) -> UnificationFit:
    """c_cyc = slope, b_cyc = −intercept, covariance reordered to (c_cyc, b_cyc) with the sign of b flipped."""
    cov = np.array([[line.covariance[1, 1], -line.covariance[0, 1]],
                    [-line.covariance[1, 0], line.covariance[0, 0]]]) + 0.0  # + 0.0: a fixed zero reads 0, not -0
    return UnificationFit(c_cyc=line.slope, b_cyc=-line.intercept + 0.0, c_cyc_se=line.slope_se,
                          b_cyc_se=line.intercept_se, c_cyc_ci=line.slope_ci,
                          b_cyc_ci=(-line.intercept_ci[1] + 0.0, -line.intercept_ci[0] + 0.0), covariance=cov,
                          breakability=breakability, exponents=dict(exponents), line=line)


def unification_errors(weighting: str, errors: str = "auto") -> str:
    """The covariance type of the unification line's errors for setting ``fit_errors`` (statsmodels name).

    ``"auto"`` gives each estimator its own: OLS the textbook errors (the thesis's numbers); WLS on the passes'
    SEs the textbook errors too (its weights come from replicate scatter and the residual scale is re-estimated:
    95 % intervals cover c_cyc and b_cyc in 96 % of synthetic campaigns, benchmarks/cyclone_unification.py);
    FGLS the heteroscedasticity-robust HC3 errors (MacKinnon & White 1985), as the impact kind pairs them.
    Raises InputError naming the setting for unknown values.
    """
    if weighting not in FIT_WEIGHTINGS:
        raise InputError("unknown fit weighting of the unification line", field="fit_weighting",
                         expected=" or ".join(FIT_WEIGHTINGS), got=weighting)
    if errors not in FIT_ERRORS:
        raise InputError("unknown error type of the unification line", field="fit_errors",
                         expected=" or ".join(FIT_ERRORS), got=errors)
    if errors == "auto":
        return "HC3" if weighting == "relative" else "nonrobust"
    return errors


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
                    R_se=None, r_floor=0.0) -> UnificationFit:
    """Fit R = c_cyc X − b_cyc with X = αH/K_c² u^e_u d_p^e_d μ^e_μ (Fig 4-13, Eq 4-3; SI inputs, d_p in m).

    ``weighting`` / ``cov_type`` choose the estimator and its errors (:func:`unification_line`; default OLS with
    textbook errors, the thesis's fit); ``R_se`` are the SEs of the means (for ``"passes"``), ``r_floor`` the
    resolution of R (for ``"relative"``). ``through_origin=True`` fits the nested line R = c_cyc X (b_cyc = 0, no
    transition velocity). This function fits what it is asked; :func:`select_unification` decides between the two.
    """
    X = lumped_abscissa(u, d_p, mu, breakability, exponents)
    line = unification_line(X, R, weighting, cov_type, R_se=R_se, r_floor=r_floor, through_origin=through_origin)
    fit = _unification_from_line(line, breakability, exponents)
    fit.weighting, fit.cov_type = weighting, cov_type
    return fit


def select_unification(full: UnificationFit, policy: SelectionPolicy) -> UnificationFit:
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


def kernel_table_rows(u: UnificationFit, u0: dict | None) -> list[dict]:
    """Rows of the kernel table (kernel.csv): the constants the kernel uses, with SE and 95 % interval, the
    transition velocities (none for a line through the origin), and, when the selection dropped b_cyc, the full
    line with intercept for comparison (``used`` False)."""
    unit_c = "kg s/m^2"
    rows = [{"parameter": "c_cyc", "value": u.c_cyc, "se": u.c_cyc_se, "ci95_lo": u.c_cyc_ci[0],
             "ci95_hi": u.c_cyc_ci[1], "unit": unit_c, "source": "fit", "used": True}]
    if u.through_origin:
        rows.append({"parameter": "b_cyc", "value": 0.0, "se": np.nan, "ci95_lo": np.nan, "ci95_hi": np.nan,
                     "unit": "1", "source": f"model selection ({u.selection.reason if u.selection else 'fixed'})",
                     "used": True})
        rows.append({"parameter": "u_cyc0", "value": np.nan, "se": np.nan, "ci95_lo": np.nan, "ci95_hi": np.nan,
                     "unit": "m/s", "source": "none: line through the origin, attrition at any velocity",
                     "used": True})
    else:
        rows.append({"parameter": "b_cyc", "value": u.b_cyc, "se": u.b_cyc_se, "ci95_lo": u.b_cyc_ci[0],
                     "ci95_hi": u.b_cyc_ci[1], "unit": "1", "source": "fit", "used": True})
        rows += [{"parameter": f"u_cyc0[{k}]", "value": v, "se": np.nan, "ci95_lo": np.nan, "ci95_hi": np.nan,
                  "unit": "m/s", "source": "Eq 4-4", "used": True} for k, v in (u0 or {}).items()]
    if u.full is not None:
        f = u.full
        rows += [{"parameter": "c_cyc (full model, not used)", "value": f.c_cyc, "se": f.c_cyc_se,
                  "ci95_lo": f.c_cyc_ci[0], "ci95_hi": f.c_cyc_ci[1], "unit": unit_c, "source": "fit", "used": False},
                 {"parameter": "b_cyc (full model, not used)", "value": f.b_cyc, "se": f.b_cyc_se,
                  "ci95_lo": f.b_cyc_ci[0], "ci95_hi": f.b_cyc_ci[1], "unit": "1", "source": "fit", "used": False}]
    return rows


# ---------------------------------------------------------------------------------------------- the result

@dataclass
class CycloneResult(ReductionResult):
    """Reduction of a set of cyclone multi-pass tests.

    Attributes
    ----------
    passes : DataFrame
        One row per pass: masses, R⁻, R⁺, R*, R, loss, chaining difference, ``excluded`` and why.
    conditions : DataFrame
        One row per test: d_um, gas velocity, loading, R_mean, trend per pass with SE, excluded passes, in_fits.
    trends : dict
        test_id → :class:`LineFit` of R against pass number (or None).
    one_variable : dict
        "u", "mu", "d" → :class:`OneVariableIndex` (or None).
    joint : PowerLawFit or None
        Joint log-linear fit of mean R on u, μ, d.
    power_law_method : str
        "joint" or "one_variable": which set the ``power_law`` exponents report.
    unification : UnificationFit or None
        The line the kernel uses: the line through the origin when the model selection dropped b_cyc (then
        ``unification.full`` / :attr:`unification_full` is the line with intercept), else the line with intercept.
    schumann : DataFrame or None
        Optional size-distribution data for the Schumann plot.
    """

    passes: pd.DataFrame = field(default_factory=pd.DataFrame)
    conditions: pd.DataFrame = field(default_factory=pd.DataFrame)
    trends: dict = field(default_factory=dict)
    one_variable: dict = field(default_factory=dict)
    joint: PowerLawFit | None = None
    power_law_method: str = "joint"
    unification: UnificationFit | None = None
    schumann: pd.DataFrame | None = None
    schumann_fits: list = field(default_factory=list)
    material: str = ""
    geometry: dict = field(default_factory=dict)

    def inlet_pipe_table(self) -> pd.DataFrame:
        """Particle to gas velocity ratio at the end of the inlet pipe per size cut (Eqs 4-59 to 4-61), at the
        geometry's pipe length and at L_max = 1 m: the entrance effect the thesis suspects behind the size index."""
        from labreduce.physics.cyclone import inlet_pipe_A, inlet_pipe_B, inlet_pipe_particle_velocity

        L = float(self.geometry.get("L_inlet_m", 0.35))
        d = np.sort(self.conditions["d_um"].unique())[::-1]
        return pd.DataFrame({"d_um": d, "A_p": inlet_pipe_A(d), "B_p": inlet_pipe_B(d), "L_inlet_m": L,
                             "v_p_over_u_at_L": inlet_pipe_particle_velocity(1.0, d, L),
                             "v_p_over_u_at_Lmax": inlet_pipe_particle_velocity(1.0, d, 1.0)})

    # ---- numbers
    def power_law(self) -> dict:
        doc: dict[str, Any] = {"method": None}
        ov = {k: (v.to_dict() if v is not None else None) for k, v in self.one_variable.items()}
        jt = self.joint.to_dict() if self.joint is not None else None
        if self.power_law_method == "joint" and self.joint is not None:
            doc["method"] = "joint log-linear OLS of mean R on u, mu, d (all conditions in fits)"
            for k in ("u", "mu", "d"):
                doc[f"exp_{k}"] = self.joint.exponents[k]
                doc[f"exp_{k}_se"] = self.joint.exponents_se[k]
                doc[f"exp_{k}_ci95"] = list(self.joint.exponents_ci[k])
        else:
            doc["method"] = ("one-variable log-log fits at fixed levels of the other two (thesis Table 4-2), "
                             "common slope over the levels")
            for k in ("u", "mu", "d"):
                v = self.one_variable.get(k)
                doc[f"exp_{k}"] = v.pooled if v else None
                doc[f"exp_{k}_se"] = v.pooled_se if v else None
                doc[f"exp_{k}_ci95"] = list(v.pooled_ci) if v else None
        doc["thesis_table_4_2"] = dict(THESIS_EXPONENTS)
        doc["one_variable"] = ov
        doc["joint"] = jt
        return doc

    @property
    def unification_full(self) -> UnificationFit | None:
        """The line with intercept (thesis form) whichever line the selection kept (None when none was fitted)."""
        return None if self.unification is None else self.unification.unification_full

    def _u0_table(self, u: UnificationFit) -> tuple[dict, dict] | tuple[None, None]:
        """u_cyc,0 and its Fieller interval per (d_p, μ) of the tests; (None, None) without a transition velocity
        (a line through the origin: attrition at any velocity)."""
        if u.through_origin:
            return None, None
        u0, u0ci = {}, {}
        for r in self.conditions.itertuples():
            key = f"{r.d_um:.4g}|{r.solids_loading:.3g}"
            if key in u0:
                continue
            u0[key] = float(u.u0(r.d_um * 1e-6, r.solids_loading))
            u0ci[key] = list(u.u0_interval(r.d_um * 1e-6, r.solids_loading))
        return u0, u0ci

    def kernel_summary(self) -> dict | None:
        u = self.unification
        if u is None:
            return None
        u0, u0ci = self._u0_table(u)
        sel = u.selection_dict()
        origin = u.through_origin  # a dropped b_cyc has no error or interval (null), not 0 ± 0
        doc = {"c_cyc": u.c_cyc, "b_cyc": u.b_cyc, "c_cyc_se": u.c_cyc_se, "b_cyc_se": None if origin else u.b_cyc_se,
               "c_cyc_ci95": list(u.c_cyc_ci), "b_cyc_ci95": None if origin else list(u.b_cyc_ci), "r2": u.line.r2,
               "n": u.line.n,
               "alpha_H_Kc2": u.breakability, "exponents": u.exponents, "through_origin": u.through_origin,
               "method": u.method, "fit_weighting": u.weighting, "fit_errors": u.cov_type,
               "b_cyc_source": (f"model selection ({u.selection.reason})" if u.through_origin and u.selection
                                else "fit"),
               "u_cyc0_m_s": u0, "u_cyc0_ci95_m_s": u0ci,
               "transition_velocity": ("none: the line runs through the origin (b_cyc = 0), attrition at any gas "
                                       "velocity" if u.through_origin else
                                       "Eq 4-4" if u.has_transition else
                                       "none: the fitted intercept is not negative (b_cyc <= 0)"),
               "model_selection": sel,  # the one place of the intercept comparison (with used and policy)
               "equation": ("R = c_cyc * alphaH/Kc^2 * u^3 / (d_p * mu^0.2) (Eq 4-3, the line through the origin "
                            "kept by the model selection; b_cyc = 0, no transition velocity)" if u.through_origin
                            else "R = c_cyc * alphaH/Kc^2 * u^3 / (d_p * mu^0.2) - b_cyc (Eq 4-3 with the fitted "
                            "intercept); u_cyc0 = (b_cyc d_p mu^0.2 / (alphaH/Kc^2 c_cyc))^(1/3) (Eq 4-4, +1/3)")}
        f = u.unification_full
        fu0, fu0ci = self._u0_table(f)
        doc["full_model"] = {"c_cyc": f.c_cyc, "b_cyc": f.b_cyc, "c_cyc_se": f.c_cyc_se, "b_cyc_se": f.b_cyc_se,
                             "c_cyc_ci95": list(f.c_cyc_ci), "b_cyc_ci95": list(f.b_cyc_ci), "r2": f.line.r2,
                             "n": f.line.n, "method": f.method, "covariance": f.covariance.tolist(),
                             "u_cyc0_m_s": fu0,
                             "u_cyc0_ci95_m_s": fu0ci, "used": not u.through_origin}
        return doc

    def to_json(self) -> dict:
        passes = self.passes.drop(columns=[c for c in ("_row",) if c in self.passes.columns])
        conds = []
        for r in self.conditions.to_dict("records"):
            conds.append({k: r[k] for k in ("test_id", "material", "d_um", "feed_lo_um", "feed_hi_um", "cutoff_um",
                                           "gas_velocity_m_s", "solids_loading", "n_passes", "R_mean", "R_mean_se",
                                           "R_minus_mean", "R_plus_mean", "R_trend_per_pass", "R_trend_se",
                                           "R_trend_ci95", "excluded_passes", "in_fits", "source")})
        return {"kind": self.kind, "material": self.material, "settings": self.settings,
                "passes": passes.to_dict("records"), "conditions": conds, "power_law": self.power_law(),
                "kernel": self.kernel_summary(),  # kernel.model_selection: the intercept comparison
                "schumann": self.schumann_fits,
                "flags": [f.to_dict() for f in self.flags]}

    def tables(self) -> dict[str, pd.DataFrame]:
        t = {"passes": self.passes.drop(columns=[c for c in ("_row",) if c in self.passes.columns]),
             "conditions": self.conditions.drop(columns=["R_trend_ci95"]).assign(
                 excluded_passes=[" ".join(map(str, x)) for x in self.conditions["excluded_passes"]])}
        rows = []
        for k in ("u", "mu", "d"):
            v = self.one_variable.get(k)
            rows.append({"variable": k, "method": "one-variable (pooled)", "exponent": v.pooled if v else np.nan,
                         "se": v.pooled_se if v else np.nan, "cv_of_levels": v.cv if v else np.nan,
                         "n": v.n if v else 0, "thesis": THESIS_EXPONENTS[k]})
            if self.joint is not None:
                rows.append({"variable": k, "method": "joint log-linear", "exponent": self.joint.exponents[k],
                             "se": self.joint.exponents_se[k], "cv_of_levels": np.nan, "n": self.joint.n,
                             "thesis": THESIS_EXPONENTS[k]})
        t["power_law"] = pd.DataFrame(rows)
        t["inlet_pipe"] = self.inlet_pipe_table()
        u = self.unification
        if u is not None:
            t["kernel"] = pd.DataFrame(kernel_table_rows(u, self._u0_table(u)[0]))
        return t

    def figures(self) -> dict:
        from labreduce.kinds.cyclone.kind import cyclone_figures

        return cyclone_figures(self)

    def report_sections(self) -> list:
        from labreduce.kinds.cyclone.kind import cyclone_report_sections

        return cyclone_report_sections(self)

    def summary_rows(self) -> list[dict]:
        """Rows for the campaign statistics table (same keys as the other kinds): the fitted kernel constants
        and power indices, each with its 95 % interval."""
        c = self.conditions
        inf = c[c["in_fits"]]
        cond = (f"{len(c)} tests ({len(inf)} in fits), u {inf['gas_velocity_m_s'].min():.3g}-"
                f"{inf['gas_velocity_m_s'].max():.3g} m/s, μ {inf['solids_loading'].min():.2g}-"
                f"{inf['solids_loading'].max():.2g}, d_p {inf['d_um'].min():.4g}-{inf['d_um'].max():.4g} µm"
                if len(inf) else f"{len(c)} tests (none in fits)")
        base = {"experiment": "cyclone", "material": self.material, "condition": cond}
        rows = [{**base, "n": int(len(inf)), "quantity": "mean R per pass (tests in fits)",
                 "value": float(inf["R_mean"].mean()) if len(inf) else None, "unit": "", "ci95_lo": None,
                 "ci95_hi": None}]
        u = self.unification
        if u is not None:
            rows.append({**base, "n": u.line.n, "quantity": "c_cyc", "value": u.c_cyc, "unit": "kg s/m^2",
                         "ci95_lo": u.c_cyc_ci[0], "ci95_hi": u.c_cyc_ci[1]})
            if u.through_origin:  # b_cyc fixed at 0 by the model selection: no interval to report
                rows.append({**base, "n": u.line.n, "quantity": "b_cyc (0: line through the origin, no transition "
                             "velocity)", "value": 0.0, "unit": "", "ci95_lo": None, "ci95_hi": None})
            else:
                rows.append({**base, "n": u.line.n, "quantity": "b_cyc", "value": u.b_cyc, "unit": "",
                             "ci95_lo": u.b_cyc_ci[0], "ci95_hi": u.b_cyc_ci[1]})
        pl = self.power_law()
        for k in ("u", "mu", "d"):
            if pl.get(f"exp_{k}") is not None:
                rows.append({**base, "n": self.joint.n if self.power_law_method == "joint" and self.joint else
                             (self.one_variable[k].n if self.one_variable.get(k) else None),
                             "quantity": f"power index on {k} ({self.power_law_method})", "value": pl[f"exp_{k}"],
                             "unit": "", "ci95_lo": pl[f"exp_{k}_ci95"][0], "ci95_hi": pl[f"exp_{k}_ci95"][1]})
        return rows

    def kernels(self) -> list[dict]:
        u = self.unification
        if u is None:
            return []
        c = self.conditions[self.conditions["in_fits"]]
        e = u.exponents
        unit_c = "kg*s/m^2" if e == LUMP_EXPONENTS else f"kg*s^{e['u'] - 2:g}*m^{-e['u'] - e['d']:g}"
        return [{
            "type": "cyclone", "name": "cyclone", "material": self.material, "equation": "Eq 4-3",
            "parameters": {
                "alpha_H_Kc2": {"value": u.breakability, "unit": "m^2/J", "source": "setting (Table 3-3)"},
                "c_cyc": {"value": u.c_cyc, "unit": unit_c, "stderr": u.c_cyc_se, "source": "fit"},
                "b_cyc": ({"value": 0.0, "unit": "dimensionless",
                           "source": f"model selection ({u.selection.reason if u.selection else 'fixed'})"}
                          if u.through_origin else
                          {"value": u.b_cyc, "unit": "dimensionless", "stderr": u.b_cyc_se, "source": "fit"}),
                "exp_u": {"value": e["u"], "unit": "dimensionless", "source": "Eq 4-3"},
                "exp_d": {"value": e["d"], "unit": "dimensionless", "source": "Eq 4-3"},
                "exp_mu": {"value": e["mu"], "unit": "dimensionless", "source": "Eq 4-3"}},
            "covariance": {"names": u.fitted_names, "matrix": u.fitted_covariance.tolist()},
            "validity": {
                "u_cyc_in": {"min": float(c["gas_velocity_m_s"].min()), "max": float(c["gas_velocity_m_s"].max()),
                             "unit": "m/s"},
                "d_p": {"min": float(c["d_um"].min()), "max": float(c["d_um"].max()), "unit": "um"},
                "mu": {"min": float(c["solids_loading"].min()), "max": float(c["solids_loading"].max()),
                       "unit": "dimensionless"}},
            "source": "fit",
            "notes": (f"Straight line of the 20-pass mean R against X = alphaH/Kc^2 u^3/(d_p mu^0.2) over "
                      f"{u.line.n} conditions (R² = {u.line.r2:.3f}), fitted by {u.method}; "
                      + (f"through the origin: the data do not support an intercept ({u.selection.reason}), "
                         "b_cyc = 0 and there is no transition velocity (model_selection=full gives the line with "
                         "intercept)" if u.through_origin else
                         "b_cyc is the magnitude of the negative intercept; u_cyc0 with exponent +1/3 (Eq 4-4 "
                         "prints -1/3, a typo)")
                      + ". Conditions whose debris was at the balance resolution are excluded."),
            **({"provenance": {"model_selection": u.selection_dict()}} if u.selection is not None else {})}]

    def report(self) -> str:
        lines = [f"[[cyclone reduction]]  {len(self.files)} file(s), {len(self.conditions)} test(s), "
                 f"{len(self.passes)} pass(es)"]
        cols = ["test_id", "d_um", "gas_velocity_m_s", "solids_loading", "R_mean", "R_trend_per_pass",
                "R_trend_se", "in_fits"]
        with pd.option_context("display.width", 160, "display.max_columns", 20):
            lines.append(self.conditions[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        pl = self.power_law()
        lines.append(f"[[power law: {pl['method']}]]")
        for k in ("u", "mu", "d"):
            ci = pl.get(f"exp_{k}_ci95")
            if pl.get(f"exp_{k}") is not None:
                lines.append(f"    exp_{k} = {pl[f'exp_{k}']:.3f}  (95 %: {ci[0]:.3f} .. {ci[1]:.3f}; "
                             f"thesis {THESIS_EXPONENTS[k]})")
        if self.unification is not None:
            lines.append(self.unification.report())
        if self.flags:
            lines.append(f"[[flags: {len(self.flags)}]]")
            lines += [f"    {f}" for f in self.flags[:30]]
            if len(self.flags) > 30:
                lines.append(f"    ... {len(self.flags) - 30} more (see --json)")
        return "\n".join(lines)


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
