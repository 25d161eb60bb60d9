"""Fluidised-bed jet and bubbling-bed attrition (thesis Chapter 5): filter weighings → normalised loss rates,
steady windows (the 15 % criterion), Ṙ_bb, Ṙ_jet, the jet power law, the unification line, u_jet,0 and the
design checks of §5.3.1.

Inside this module every quantity is a plain SI float (s, kg, m, m s⁻¹, s⁻¹); timestamps are kept as pandas
Timestamps only for reporting.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.linear import LineFit, fit_line
from labreduce.fits.powerlaw import fit_power_law_loglinear, fit_power_law_nls
from labreduce.fits.modelselect import (SELECTION_DEFAULTS, NestedComparison, SelectionPolicy,
                                   jet_power_law_comparisons, selection_policy)
from labreduce.physics import fluidisation as fl
from labreduce.core.result import ReductionResult

BED_MASS_BASES = ("measurement", "interval_start", "initial")
STEADY_VALUES = ("window_mean", "last", "median")
BB_SOURCES = ("conditioning", "all", "first", "last")

DEFAULT_SETTINGS = {
    "bed_mass_basis": "measurement",  # Eq 5-13 evaluated at the weighing that closes the interval
    "steady_threshold_percent": 15.0,  # Eq 5-14 threshold
    "steady_count": 2,  # consecutive e values below the threshold
    "steady_value": "window_mean",  # statistic reported as the steady rate
    "drift_limit_percent": 15.0,  # largest drift across a steady window (None: thesis criterion only)
    "window_from": "run_end",  # run_end: steady from the rate confirming the criterion; run_start: whole run
    "bb_source": "conditioning",  # steady porous-base segments after the first jet (else all) give R_bb
    "fit_weighting": "gls",  # gls: known covariance of the rates (shared R_bb); ols: plain least squares
    "exponents": "fit",  # "fit" (the kept power law, rounded) or "x,y" such as "2,1.7"
    "exponent_decimals": 1,  # rounding of fitted exponents before the unification line (thesis: 2, 1.7)
    "tdh_margin": 1.5,  # freeboard / TDH below this is "marginal" (E-CLC: 1.20)
    "jet_height_ratio_max": 0.5,  # h_jet / h_bed above this fails criterion (b)
    "slug_ratio_max": 2.0,  # h_bed / d_bed above this fails criterion (d) (Yang 2003)
    "u_sup_tolerance": 0.05,  # |u_sup / v_t(d_p,inf) - 1| allowed for the entrainment criterion
    "reference_u_jet_m_s": None,  # u_jet of the d_or series (default: the largest u_jet)
    "reference_d_or_mm": None,  # d_or of the u_jet series (default: the largest d_or)
    "sensitivity": True,  # re-reduce under the other readings of the steady-state rule (a table)
    **SELECTION_DEFAULTS,  # model_selection (simplest|full), selection_criterion (F|aicc), selection_alpha
}


# ------------------------------------------------------------------------------------------- loss rates

def relative_difference_percent(r_prev, r_next):
    """Relative percentage difference of two successive rates, thesis Eq 5-14.

    e = |Ṙ(t+Δt) − Ṙ(t)| / mean(Ṙ(t+Δt), Ṙ(t)) × 100  [%]   (arithmetic mean, as printed)

    A pair whose mean is not positive (noise-dominated, or a filter losing mass) has no relative difference: NaN,
    which never counts as steady.
    """
    a = np.asarray(r_prev, float)
    b = np.asarray(r_next, float)
    m = 0.5 * (a + b)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(m > 0, np.abs(b - a) / np.where(m > 0, m, 1.0) * 100.0, np.nan)


def loss_rates(t_s, filter_kg, replaced, m_bed0_kg: float, basis: str = "measurement") -> pd.DataFrame:
    """Normalised loss rate per weighing interval, thesis Eqs 5-12 and 5-13.

    Ṙ_FB,k = Δm_filter,k / (m_bed,k Δt_k)   (5-12),   m_bed = m_bed,0 − Σ Δm_filter   (5-13)

    Parameters
    ----------
    t_s : array_like
        Weighing times [s] (increasing).
    filter_kg : array_like
        Filter mass at each weighing [kg].
    replaced : array_like of bool
        True where the filter was replaced at that time: that row's mass is the new filter's tare, the interval
        ending there has no measured gain (no rate), and the cumulative loss carries over.
    m_bed0_kg : float
        Initial bed mass [kg].
    basis : {"measurement", "interval_start", "initial"}
        Bed mass used in Eq 5-12: at the weighing that closes the interval (Eq 5-13 summed up to and including
        Δm_k, the reading of "at the time of measurement"), at the start of the interval, or m_bed,0 throughout.

    Returns
    -------
    DataFrame
        One row per interval k = 1..n−1: ``i_end`` (row position of the closing weighing), ``t_start_s``,
        ``t_end_s``, ``dt_s``, ``dm_kg``, ``cum_loss_kg``, ``bed_mass_kg``, ``rate_per_s`` (NaN where not
        measured), ``measured``.
    """
    if basis not in BED_MASS_BASES:
        raise ValueError(f"bed_mass_basis must be one of {BED_MASS_BASES}")
    t = np.asarray(t_s, float)
    m = np.asarray(filter_kg, float)
    rep = np.asarray(replaced, bool)
    rows = []
    cum = 0.0
    for k in range(1, len(t)):
        dt = t[k] - t[k - 1]
        measured = not rep[k]
        dm = m[k] - m[k - 1] if measured else 0.0
        before = cum
        cum += dm
        mb = {"measurement": m_bed0_kg - cum, "interval_start": m_bed0_kg - before, "initial": m_bed0_kg}[basis]
        rate = dm / (mb * dt) if measured else np.nan
        rows.append({"i_end": k, "t_start_s": t[k - 1], "t_end_s": t[k], "dt_s": dt, "dm_kg": dm,
                     "cum_loss_kg": cum, "bed_mass_kg": mb, "rate_per_s": rate, "measured": measured})
    return pd.DataFrame(rows, columns=["i_end", "t_start_s", "t_end_s", "dt_s", "dm_kg", "cum_loss_kg",
                                       "bed_mass_kg", "rate_per_s", "measured"])


@dataclass
class SteadyWindow:
    """Result of :func:`steady_state_window` for one condition segment.

    ``start`` is the position (in the segment's measured rates) of the first rate of the first run of ``count``
    consecutive e values below the threshold; None when the segment never becomes steady.
    """

    steady: bool
    start: int | None
    e_percent: np.ndarray  # e[j] compares rates j-1 and j (e[0] is NaN)
    threshold: float
    count: int
    reason: str = ""


def _drift(t_s, r) -> tuple[float, float]:
    """Linear drift of rates across a window: (total change / mean, t statistic of the slope)."""
    t = (np.asarray(t_s, float) - t_s[0]) / 86400.0
    r = np.asarray(r, float)
    if len(r) < 4 or np.ptp(t) == 0:
        return 0.0, 0.0
    A = np.column_stack([np.ones_like(t), t])
    coef, res, *_ = np.linalg.lstsq(A, r, rcond=None)
    resid = r - A @ coef
    s2 = float(resid @ resid) / (len(r) - 2)
    se = np.sqrt(s2 / float(((t - t.mean()) ** 2).sum())) if s2 > 0 else 0.0
    tstat = coef[1] / se if se > 0 else np.inf
    return float(coef[1] * t[-1] / r.mean()), float(tstat)


def steady_state_window(rates, threshold_percent: float = 15.0, count: int = 2, t_s=None,
                        drift_limit_percent: float | None = None, from_run_start: bool = False) -> SteadyWindow:
    """Steady state by the thesis criterion (§5.3, Eq 5-14).

    "When [e] is less than 15 %, for at least two consecutive values, steady state is assumed to be reached, and the
    loss rate is considered as attrition." The rule is read as ``count`` consecutive e values (``count + 1``
    consecutive rates). Steady state is *reached* at the rate that completes the run (the criterion is confirmed
    there) and holds from that rate to the end of the segment; with ``from_run_start`` the window also takes the
    earlier rates of the run (which may still carry up to ~15 % of a decaying transient).

    The criterion compares neighbours only, so a slow decay (a few % per interval) passes it early. With
    ``drift_limit_percent`` (and ``t_s``), a start is accepted only if the rates from it to the end of the segment do
    not drift by more than that percentage of their mean (linear fit, slope significant at |t| > 2); otherwise the
    next qualifying run is tried. If none passes, the first qualifying run is kept and ``reason`` says it drifts.

    Parameters
    ----------
    rates : array_like
        The segment's measured rates in time order [s⁻¹].
    threshold_percent : float
        Threshold on e [%] (thesis: 15).
    count : int
        Consecutive e values required (thesis: 2). ``count = 1`` is the other reading (two rates, one e).
    t_s : array_like, optional
        Interval end times [s] (needed for the drift check).
    drift_limit_percent : float, optional
        Largest drift accepted across the steady window (None: thesis criterion only).
    from_run_start : bool
        Start the window at the first rate of the qualifying run instead of the rate that completes it.

    Returns
    -------
    SteadyWindow
    """
    r = np.asarray(rates, float)
    count = int(count)
    if count < 1:
        raise ValueError("count must be at least 1")
    e = np.full(len(r), np.nan)
    if len(r) >= 2:
        e[1:] = relative_difference_percent(r[:-1], r[1:])
    if len(r) < count + 1:
        return SteadyWindow(False, None, e, threshold_percent, count,
                            f"too short: {len(r)} rate(s), the criterion needs {count + 1}")
    starts = []
    run = 0
    for j in range(1, len(r)):
        run = run + 1 if e[j] < threshold_percent else 0
        if run >= count:
            starts.append(j - count if from_run_start else j)
    if not starts:
        return SteadyWindow(False, None, e, threshold_percent, count,
                            f"no {count} consecutive relative differences below {threshold_percent:g} %")
    if drift_limit_percent is None or t_s is None:
        return SteadyWindow(True, starts[0], e, threshold_percent, count)
    t = np.asarray(t_s, float)
    for j in starts:
        d, ts = _drift(t[j:], r[j:])
        if abs(d) * 100 <= drift_limit_percent or abs(ts) < 2.0:
            return SteadyWindow(True, j, e, threshold_percent, count)
    d, _ = _drift(t[starts[0]:], r[starts[0]:])
    return SteadyWindow(True, starts[0], e, threshold_percent, count,
                        f"every qualifying window drifts (by {100 * d:.0f} % from the first)")


def window_rate(dm_kg, bed_mass_kg, dt_s, how: str = "window_mean") -> tuple[float, float, int]:
    """The steady rate of a window and its standard error.

    ``window_mean`` is the time-weighted mean Σ Δm / Σ (m_bed Δt) (equal to the mean rate for equal intervals);
    ``median`` and ``last`` are as named. The standard error is the sample standard deviation of the window's
    rates over √n (conservative for pure weighing noise, whose errors cancel between consecutive intervals).

    Returns
    -------
    (rate, se, n) : float, float, int
    """
    dm = np.asarray(dm_kg, float)
    mb = np.asarray(bed_mass_kg, float)
    dt = np.asarray(dt_s, float)
    r = dm / (mb * dt)
    n = len(r)
    if n == 0:
        return float("nan"), float("nan"), 0
    if how == "window_mean":
        val = float(dm.sum() / (mb * dt).sum())
    elif how == "median":
        val = float(np.median(r))
    elif how == "last":
        val = float(r[-1])
    else:
        raise ValueError(f"steady_value must be one of {STEADY_VALUES}")
    se = float(np.std(r, ddof=1) / np.sqrt(n)) if n >= 2 else float("nan")
    return val, se, n


def percent_loss_per_hour(rate_per_s):
    """Percentage loss per hour, thesis Eq 5-10 (Cabello et al. 2016): A = Ṙ · 3600 · 100 [% h⁻¹]."""
    return np.asarray(rate_per_s, float) * 3600.0 * 100.0


def air_jet_index_5h(rate_per_s):
    """ASTM D5757-style air-jet index from a steady rate: % of the bed lost in 5 h, 100 (1 − exp(−5 h · Ṙ)).

    Eq 5-9 (AJI = 100 m_fines,5h / m_solids) measured in the ASTM apparatus (3 × 0.381 mm orifices) from a fresh
    load; here it is the steady-state equivalent of this rig's rate, not the standard test.
    """
    return 100.0 * (1.0 - np.exp(-np.asarray(rate_per_s, float) * 5 * 3600.0))


# ----------------------------------------------------------------------------------- jet power laws

@dataclass
class OffsetPowerLawFit:
    """Result of :func:`fit_offset_power_law`: Ṙ_jet = A (u/u_ref)^x (d/d_ref)^y − b (lmfit)."""

    A: float
    b: float
    x: float
    y: float
    stderr: dict
    ci: dict
    covariance: np.ndarray | None  # order (A, b, x, y)
    u_ref: float
    d_ref: float
    n: int
    dof: int
    r2: float
    aic: float
    notes: list = field(default_factory=list)
    with_threshold: bool = True  # False: b fixed at 0 (the pure power law)
    common: bool = False  # True: y tied to x (one common exponent)

    @property
    def model(self) -> str:
        """Name of the fitted form, as the model-selection comparisons name it."""
        return jet_model_name(self.with_threshold, self.common)

    @property
    def n_params(self) -> int:
        return 4 - int(not self.with_threshold) - int(self.common)

    def predict(self, u, d):
        return self.A * (np.asarray(u, float) / self.u_ref) ** self.x * (np.asarray(d, float) / self.d_ref) ** self.y \
            - self.b

    def to_dict(self) -> dict:
        method = ("nonlinear least squares with intercept (lmfit): R_jet = A (u/u_ref)^x (d/d_ref)^y - b"
                  if self.with_threshold else "nonlinear least squares without threshold (lmfit): R_jet = A "
                  "(u/u_ref)^x (d/d_ref)^y, b = 0")
        if self.common:
            method += ", with x = y (one common exponent)"
        return {"method": method, "model": self.model, "with_threshold": self.with_threshold,
                "common_exponent": self.common, "A_per_s": self.A, "b_per_s": self.b, "x": self.x, "y": self.y,
                "u_ref_m_s": self.u_ref,
                "d_ref_m": self.d_ref, "stderr": self.stderr, "ci95": {k: list(v) for k, v in self.ci.items()},
                "n": self.n, "dof": self.dof, "r2": self.r2, "aic": self.aic, "notes": self.notes}

    def report(self) -> str:
        title = "offset power law" if (self.with_threshold and not self.common) else self.model
        lines = [f"[[Fit: {title}, lmfit]]  n = {self.n}, dof = {self.dof}, R² = {self.r2:.5f}"]
        for k in ("A", "b", "x", "y"):
            lo, hi = self.ci[k]
            lines.append(f"    {k} = {getattr(self, k):.5g} ± {self.stderr[k]:.3g} (95 %: {lo:.5g} .. {hi:.5g})")
        return "\n".join(lines + [f"    note: {n}" for n in self.notes])


def fit_offset_power_law(R, u, d, u_ref: float, d_ref: float, sigma=None, start=(2.0, 1.7),
                         level: float = 0.95, with_threshold: bool = True, common: bool = False) -> OffsetPowerLawFit:
    """Jet power law with the constant term of the unification line, fitted jointly (lmfit, Levenberg-Marquardt).

    Ṙ_jet = A (u_jet/u_ref)^x (d_or/d_ref)^y − b_jet, i.e. Eq 5-25 with the intercept of the fitted line (Table 6-4
    b_jet). Four parameters: it needs at least five conditions.

    With ``sigma`` (the covariance matrix of the rates [s⁻²], e.g. from :func:`jet_rate_covariance`) the residuals
    are whitened by its Cholesky factor and the covariance of the parameters is taken as absolute (known errors,
    like ``curve_fit(absolute_sigma=True)``); intervals are then ±1.96 SE. Without it, ordinary least squares with
    lmfit's residual-scaled covariance and ±t·SE. The response is scaled by its median so that the parameters are
    of order one.

    The simpler nested forms the model selection may keep (:func:`labreduce.fits.modelselect.jet_power_law_comparisons`)
    are the same fit with ``with_threshold=False`` (b fixed at 0: the pure power law, Eq 5-25 without intercept)
    and/or ``common=True`` (y tied to x by an lmfit expression: Ṙ_jet = A (u d / (u_ref d_ref))^x − b); a fixed b
    has standard error and interval 0, a tied y those of x. The defaults are the thesis's full form.
    """
    import lmfit
    from scipy import stats

    from labreduce.fits.powerlaw import check_identifiable

    R = np.asarray(R, float)
    k = 4 - int(not with_threshold) - int(common)
    what = jet_model_name(with_threshold, common) if (common or not with_threshold) else "offset power law"
    if len(R) < k + 1:
        raise InputError(f"{what}: {len(R)} condition(s) for {k} parameters", expected=f"at least {k + 1} jet "
                         "conditions")
    if common:
        check_identifiable({"u_jet·d_or": np.asarray(u, float) * np.asarray(d, float)}, what)
    else:
        check_identifiable({"u_jet": np.asarray(u, float), "d_or": np.asarray(d, float)}, what)
    u = np.asarray(u, float) / u_ref
    d = np.asarray(d, float) / d_ref
    s = float(np.median(np.abs(R))) or 1.0
    y = R / s
    Linv = None
    if sigma is not None:
        Linv = np.linalg.inv(np.linalg.cholesky(np.asarray(sigma, float) / s ** 2))
    p = lmfit.Parameters()
    p.add("A", value=float(np.max(y)) * 1.1, min=0)
    p.add("b", value=0.05 * float(np.max(y)) if with_threshold else 0.0, vary=with_threshold)
    p.add("x", value=0.5 * (start[0] + start[1]) if common else start[0])
    if common:
        p.add("y", expr="x")
    else:
        p.add("y", value=start[1])

    def resid(par):
        pred = par["A"].value * u ** par["x"].value * d ** par["y"].value - par["b"].value
        r = y - pred
        return Linv @ r if Linv is not None else r

    out = lmfit.minimize(resid, p, method="leastsq", scale_covar=Linv is None)
    dof = len(R) - k
    t = stats.norm.ppf(0.5 + level / 2) if Linv is not None else stats.t.ppf(0.5 + level / 2, max(dof, 1))
    notes = []
    scale = {"A": s, "b": s, "x": 1.0, "y": 1.0}
    vals = {k: float(out.params[k].value) * scale[k] for k in scale}
    se = {k: (float(out.params[k].stderr) * scale[k] if out.params[k].stderr is not None else float("nan"))
          for k in scale}
    if not with_threshold:
        se["b"] = 0.0  # fixed, not estimated
    if common and out.covar is not None:
        se["y"] = se["x"]
    if out.covar is None:
        notes.append("covariance could not be estimated; uncertainties are NaN")
        cov = None
    else:
        # (A, b, x, y) in SI: a fixed b has zero rows, a tied y the rows of x
        names = list(out.var_names)
        src = {"A": "A", "b": "b", "x": "x", "y": "x" if common else "y"}
        C = np.asarray(out.covar)
        cov = np.zeros((4, 4))
        for i, a in enumerate(scale):
            for j, b_ in enumerate(scale):
                if src[a] in names and src[b_] in names:
                    cov[i, j] = C[names.index(src[a]), names.index(src[b_])] * scale[a] * scale[b_]
    pred = vals["A"] * u ** vals["x"] * d ** vals["y"] - vals["b"]
    ss_res = float(np.sum((R - pred) ** 2))
    ss_tot = float(np.sum((R - R.mean()) ** 2))
    if Linv is not None:
        notes.append(f"GLS with the rates' covariance (absolute errors); chi-square/dof = "
                     f"{float(out.chisqr) / max(dof, 1):.3g}")
    return OffsetPowerLawFit(A=vals["A"], b=vals["b"], x=vals["x"], y=vals["y"], stderr=se,
                             ci={k: (vals[k] - t * se[k], vals[k] + t * se[k]) for k in scale}, covariance=cov,
                             u_ref=u_ref, d_ref=d_ref, n=len(R), dof=dof,
                             r2=1 - ss_res / ss_tot if ss_tot > 0 else float("nan"), aic=float(out.aic), notes=notes,
                             with_threshold=bool(with_threshold), common=bool(common))


def jet_model_name(with_threshold: bool, common: bool) -> str:
    """Name of a jet power-law form: the threshold family and the exponents, as the comparisons name them."""
    from labreduce.fits.modelselect import THRESHOLD_NAMES, common_exponent_names

    return (f"{THRESHOLD_NAMES[int(bool(with_threshold))]}, "
            f"{common_exponent_names(('u_jet', 'd_or'))[0 if common else 1]}")


def unification_group(alpha_H_Kc2: float, rho_p: float, u_jet, d_or, x: float, y: float, n_or: int = 1):
    """Abscissa of the unification line, X = αH/K_c² · n_or · ρ_p · u_jet^x · d_or^y (Eq 5-25 without c_jet).

    Units: m² J⁻¹ · kg m⁻³ · (m s⁻¹)^x · m^y; for x = 2, y = 1.7 this is m^1.7 (SI).
    """
    return alpha_H_Kc2 * n_or * rho_p * np.asarray(u_jet, float) ** x * np.asarray(d_or, float) ** y


@dataclass
class UnificationFit:
    """Ṙ_jet = c_jet · X − b_jet (§5.4.1, Figure 5-15), with X from :func:`unification_group`."""

    line: LineFit
    x: float
    y: float
    alpha_H_Kc2: float
    rho_p: float
    n_or: int = 1

    @property
    def c_jet(self) -> float:
        return self.line.slope

    @property
    def b_jet(self) -> float:
        return 0.0 - self.line.intercept  # 0.0, not -0.0, through the origin

    @property
    def through_origin(self) -> bool:
        """True when b_jet was not fitted (the model selection kept the line through the origin)."""
        return self.line.through_origin

    @property
    def X0(self) -> float:
        """Abscissa intercept b_jet / c_jet (the group at the transition velocity)."""
        return self.b_jet / self.c_jet

    def c_jet_unit(self) -> str:
        """SI unit of c_jet: Ṙ [1/s] / X [m^(3−x+y)… ] = s^(x−3) m^(3−x−y) (m^-0.7/s for x=2, y=1.7)."""
        ps = self.x - 3.0
        pm = 3.0 - self.x - self.y
        return f"m^{_num(pm)}*s^{_num(ps)}"

    def u_jet0(self, d_or: float) -> tuple[float, float]:
        """Transition velocity at orifice ``d_or`` [m] and its standard error (delta method on (b, c)).

        u_jet,0 = (X₀ / (αH/K_c² n_or ρ_p d_or^y))^(1/x) with X₀ = b_jet/c_jet (§5.4.1; 13.5 m s⁻¹ at 5 mm).
        """
        c, b = self.c_jet, self.b_jet
        if not (c > 0 and b > 0):
            return float("nan"), float("nan")
        k = self.alpha_H_Kc2 * self.n_or * self.rho_p * d_or ** self.y
        u0 = (b / (c * k)) ** (1.0 / self.x)
        # d ln u0 = (1/x)(d ln b − d ln c); covariance order (intercept, slope) with b = −intercept
        cov = self.line.covariance
        var_b, var_c, cov_bc = cov[0, 0], cov[1, 1], -cov[0, 1]
        var_ln = (var_b / b ** 2 + var_c / c ** 2 - 2 * cov_bc / (b * c)) / self.x ** 2
        return float(u0), float(u0 * np.sqrt(max(var_ln, 0.0)))

    def to_dict(self) -> dict:
        d = self.line.to_dict()
        return {"x": self.x, "y": self.y, "c_jet": self.c_jet, "c_jet_unit": self.c_jet_unit(),
                "c_jet_se": self.line.slope_se, "c_jet_ci95": list(self.line.slope_ci), "b_jet_per_s": self.b_jet,
                "b_jet_se": self.line.intercept_se,
                "b_jet_ci95": [-self.line.intercept_ci[1], -self.line.intercept_ci[0]], "X0": self.X0,
                "r2": d["r2"], "n": d["n"], "method": d["method"]}


def _num(v: float) -> str:
    v = round(float(v), 6)
    return f"{v:g}"


def jet_rate_covariance(R_tot_se, R_bb_se: float) -> np.ndarray:
    """Covariance of Ṙ_jet,i = Ṙ_tot,i − Ṙ_bb across conditions [s⁻²]: diag(SE_tot²) + SE_bb² (shared baseline)."""
    se = np.asarray(R_tot_se, float)
    return np.diag(se ** 2) + float(R_bb_se) ** 2


def fit_line_gls(x, y, sigma, level: float = 0.95, what: str = "straight-line fit",
                 through_origin: bool = False) -> LineFit:
    """Generalised least squares line with a known error covariance ``sigma`` (absolute: the parameter covariance
    is (XᵀΣ⁻¹X)⁻¹, not rescaled by the residuals; intervals ±z·SE). Returns a :class:`LineFit`.

    With ``through_origin`` the line y = slope·x (intercept fixed at 0, its error and interval 0, covariance
    [[0, 0], [0, var_slope]], ``method`` ending "through the origin"), as :func:`labreduce.fits.linear.fit_line`.
    """
    import statsmodels.api as sm
    from scipy import stats

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 3:
        raise InputError(f"{what}: {len(x)} point(s) cannot give a line with uncertainties",
                         expected="at least 3 points")
    if np.ptp(x) <= 0:
        raise InputError(f"{what}: all points share one abscissa value", expected="distinct x values")
    X = x[:, None] if through_origin else sm.add_constant(x, has_constant="add")
    res = sm.GLS(y, X, sigma=np.asarray(sigma, float)).fit()
    cov = np.asarray(res.normalized_cov_params)
    se = np.sqrt(np.diag(cov))
    z = stats.norm.ppf(0.5 + level / 2)
    resid = y - X @ res.params
    Sinv = np.linalg.inv(np.asarray(sigma, float))
    chi2 = float(resid @ Sinv @ resid)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    if through_origin:
        c, s1 = float(res.params[0]), float(se[0])
        fit = LineFit(slope=c, intercept=0.0, slope_se=s1, intercept_se=0.0, slope_ci=(c - z * s1, c + z * s1),
                      intercept_ci=(0.0, 0.0), covariance=np.array([[0.0, 0.0], [0.0, float(cov[0, 0])]]),
                      r2=1 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan"), n=len(x),
                      dof=len(x) - 1, sigma=float(np.sqrt(chi2 / max(len(x) - 1, 1))), x=x, y=y, residuals=resid,
                      weighted=True, method="GLS (known covariance) through the origin", through_origin=True)
        fit.notes.append(f"chi-square/dof = {chi2 / max(len(x) - 1, 1):.3g}")
        return fit
    fit = LineFit(slope=float(res.params[1]), intercept=float(res.params[0]), slope_se=float(se[1]),
                  intercept_se=float(se[0]), slope_ci=(float(res.params[1] - z * se[1]), float(res.params[1] + z * se[1])),
                  intercept_ci=(float(res.params[0] - z * se[0]), float(res.params[0] + z * se[0])), covariance=cov,
                  r2=1 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else float("nan"), n=len(x), dof=len(x) - 2,
                  sigma=float(np.sqrt(chi2 / max(len(x) - 2, 1))), x=x, y=y, residuals=resid, weighted=True,
                  method="GLS (known covariance)")
    fit.notes.append(f"chi-square/dof = {chi2 / max(len(x) - 2, 1):.3g} (near 1: the rates' errors explain the "
                     "scatter; well below 1: the standard errors are conservative)")
    return fit


def fit_unification(R_jet, u_jet, d_or, alpha_H_Kc2: float, rho_p: float, x: float, y: float, n_or: int = 1,
                    sigma=None, through_origin: bool = False) -> UnificationFit:
    """Straight line of Ṙ_jet against X = αH/K_c² n_or ρ_p u_jet^x d_or^y: slope c_jet, intercept −b_jet.

    With ``sigma`` (covariance of the rates) a GLS fit with known errors (:func:`fit_line_gls`); without, OLS
    (:func:`labreduce.fits.linear.fit_line`), as the thesis's plain straight line. ``through_origin``: Ṙ_jet =
    c_jet X (b_jet = 0, no transition velocity), the line the model selection keeps when the data do not support
    a threshold term.
    """
    X = unification_group(alpha_H_Kc2, rho_p, u_jet, d_or, x, y, n_or)
    if sigma is None:
        line = fit_line(X, R_jet, what="unification line R_jet against X", through_origin=through_origin)
    else:
        line = fit_line_gls(X, R_jet, sigma, what="unification line R_jet against X", through_origin=through_origin)
    return UnificationFit(line, float(x), float(y), float(alpha_H_Kc2), float(rho_p), int(n_or))


@dataclass
class JetModelSelection:
    """Which jet power law the reduction uses (issue 8: the simplest nested model the data do not reject).

    Two questions, asked one after the other by :func:`labreduce.fits.modelselect.jet_power_law_comparisons` with one
    residual definition (weighted NLS on the original scale): the threshold term b (Ṙ_jet = A u^x d^y − b against
    b = 0), then a common exponent (x = y) within the family kept. ``with_threshold`` and ``common`` are the form
    used: that of the comparisons under ``policy.mode`` "simplest", the thesis's full form (threshold, separate
    exponents) under "full" (and wherever a question cannot be decided).
    """

    threshold: object  # NestedComparison, or the message saying why it could not be decided
    common_exponent: object
    family: str  # the threshold family the common-exponent question was asked in
    policy: SelectionPolicy
    with_threshold: bool = True
    common: bool = False

    @property
    def used(self) -> str:
        return jet_model_name(self.with_threshold, self.common)

    @property
    def is_full(self) -> bool:
        return self.with_threshold and not self.common

    def to_dict(self) -> dict:
        def one(c, used):
            return {**c.to_dict(), "used": used} if isinstance(c, NestedComparison) else {"undecided": c,
                                                                                            "used": used}
        from labreduce.fits.modelselect import THRESHOLD_NAMES, common_exponent_names

        ce_names = common_exponent_names(("u_jet", "d_or"))
        return {"threshold": one(self.threshold, THRESHOLD_NAMES[int(self.with_threshold)]),
                "common_exponent": {**one(self.common_exponent, ce_names[0 if self.common else 1]),
                                    "family": self.family},
                "used": self.used, "policy": self.policy.mode, "criterion": self.policy.criterion,
                "alpha": self.policy.alpha}

    def sentences(self) -> list[str]:
        """The comparisons and the form used, in an analyst's words."""
        out = []
        t = self.threshold
        if isinstance(t, NestedComparison):
            if t.keeps_simple and not self.with_threshold:
                out.append(f"b_jet = 0: the data do not support a threshold term ({_stat_text(t)}); no transition "
                           "velocity")
            elif t.keeps_simple:
                out.append(f"the data do not support a threshold term b_jet ({_stat_text(t)}), kept as the policy "
                           "asks")
            else:
                out.append(f"b_jet ≠ 0: the data support a threshold term ({_stat_text(t)})")
        else:
            out.append(f"Threshold term b_jet: not decided ({t}); the thesis's form with b_jet is used")
        c = self.common_exponent
        within = f"within the {self.family}"
        if isinstance(c, NestedComparison):
            if not np.isfinite(c.p_value) and c.keeps_simple:
                out.append(f"{'x = y' if self.common else 'one common exponent only'} ({within}): {c.reason}")
            elif c.keeps_simple and self.common:
                out.append(f"x = y: the data do not tell the velocity and orifice exponents apart ({within}; "
                           f"{_stat_text(c)})")
            elif c.keeps_simple:
                out.append(f"the data do not tell the velocity and orifice exponents apart ({within}; "
                           f"{_stat_text(c)}), kept separate as the policy asks")
            else:
                out.append(f"x ≠ y: the data tell the velocity and orifice exponents apart ({within}; "
                           f"{_stat_text(c)})")
        else:
            out.append(f"Common exponent: not decided ({c}); separate exponents are used")
        if self.policy.mode == "full":
            out.append("model_selection = full: the kernel uses the thesis's full form (threshold term b_jet, "
                       "separate exponents x, y) whatever the comparisons say")
        else:
            out.append(f"The kernel uses the {self.used}" + ("" if self.with_threshold else
                                                             " (b_jet = 0, no transition velocity)")
                       + "; model_selection = full gives the thesis's full form")
        return out


def _stat_text(c: NestedComparison) -> str:
    """F, p and AICc of a comparison and the decision rule, e.g. "F = 0.54, p = 0.47 ≥ 0.05"."""
    a0, a1 = (f"{v:.1f}" if np.isfinite(v) else "∞" for v in (c.aicc_simple, c.aicc_full))
    if c.criterion == "F":
        rel = "<" if c.p_value < c.alpha else "≥"
        return f"F = {c.F:.3g}, p = {c.p_value:.3g} {rel} {c.alpha:g}; AICc {a0} vs {a1}"
    return f"AICc {a0} vs {a1} (the fuller model needs it lower by more than 2); F = {c.F:.3g}, p = {c.p_value:.3g}"


def select_jet_model(comparisons: dict, policy: SelectionPolicy) -> JetModelSelection:
    """The jet power-law form to use from :func:`labreduce.fits.modelselect.jet_power_law_comparisons` and the policy:
    a simpler form only where its comparison kept it and the policy allows it (``policy.choose``)."""
    thr, ce = comparisons.get("threshold"), comparisons.get("common_exponent")
    with_threshold = not (isinstance(thr, NestedComparison) and policy.choose(thr))
    common = isinstance(ce, NestedComparison) and policy.choose(ce)
    return JetModelSelection(thr, ce, comparisons.get("common_exponent_family", ""), policy, with_threshold, common)


def jet_power_law_fits(table: pd.DataFrame, u_ref: float, d_ref: float, flags: list[Flag], sigma=None) -> dict:
    """All power-law fits of the steady Ṙ_jet per condition (columns u_jet_m_s, d_or_m, R_jet_per_s)."""
    out: dict = {"loglinear": None, "nls": None, "offset_nls": None}
    t = table[np.isfinite(table["R_jet_per_s"])]
    pos = t[t["R_jet_per_s"] > 0]
    if len(pos) < len(t):
        flags.append(Flag("excluded", "power law", f"{len(t) - len(pos)} condition(s) with R_jet ≤ 0 left out of "
                          "the log-linear and pure power-law fits", level="warning"))
    xs = {"u_jet": pos["u_jet_m_s"].to_numpy(float), "d_or": pos["d_or_m"].to_numpy(float)}
    try:
        out["loglinear"] = fit_power_law_loglinear(pos["R_jet_per_s"].to_numpy(float), xs,
                                                   what="jet power law (log-linear)")
        out["nls"] = fit_power_law_nls(pos["R_jet_per_s"].to_numpy(float), xs, what="jet power law (NLS)",
                                       start=out["loglinear"])
    except InputError as e:
        flags.append(Flag("not_fitted", "power law", e.message, level="warning"))
    try:
        out["offset_nls"] = fit_offset_power_law(t["R_jet_per_s"].to_numpy(float), t["u_jet_m_s"].to_numpy(float),
                                                 t["d_or_m"].to_numpy(float), u_ref, d_ref, sigma=sigma)
    except InputError as e:
        flags.append(Flag("not_fitted", "offset power law", e.message, level="warning"))
    return out


# ------------------------------------------------------------------------------------------- design

@dataclass
class Setup:
    """Rig and operating set-up of a jet campaign, SI floats (sheet ``setup`` + ``materials``)."""

    material: str
    m_bed0: float  # kg
    d_bed: float  # m
    h_tot: float  # m
    h_bed: float  # m
    T: float  # K
    P: float  # Pa
    gas: str
    rho_p: float  # kg/m3
    d_p_saut: float  # m, bed Sauter mean
    d_p_inf: float = 53e-6  # m, particle size at terminal velocity = u_sup
    u_sup: float | None = None  # m/s
    q_tot: float | None = None  # m3/s
    d_exp: float | None = None  # m, expansion-section diameter (TDH velocity)
    tdh: float | None = None  # m, TDH given (overrides Eq 5-19)
    rho_g: float | None = None
    mu_g: float | None = None
    n_or: int = 1
    alpha_H_Kc2: float | None = None  # m2/J
    u_mf_exp: float | None = None  # m/s from the fluidisation curve

    def gas_props(self) -> tuple[float, float]:
        rho, mu = fl.gas_properties(self.gas, self.T, self.P)
        return (self.rho_g or rho, self.mu_g or mu)

    @property
    def area(self) -> float:
        return fl.column_area(self.d_bed)

    def superficial_velocity(self) -> float:
        if self.u_sup:
            return self.u_sup
        if self.q_tot:
            return self.q_tot / self.area
        rho, mu = self.gas_props()
        return fl.terminal_velocity(self.d_p_inf, self.rho_p, rho, mu)

    def total_flow(self) -> float:
        if self.q_tot:
            return self.q_tot
        return self.superficial_velocity() * self.area


def condition_table(setup: Setup, conditions: list[tuple[float, float]]) -> pd.DataFrame:
    """Tables 5-3/5-4: per (u_jet, d_or): h_jet (Merry), Q_jet, Q_pb = Q_tot − Q_jet, Q_tot, u_sup, X_jet.

    ``conditions`` are (u_jet [m/s], d_or [m]); u_jet = 0 is the porous base only.
    """
    rho, mu = setup.gas_props()
    q_tot = setup.total_flow()
    u_sup = setup.superficial_velocity()
    rows = []
    for u, d in conditions:
        hj = fl.merry_jet_height(d, u, rho, setup.rho_p, setup.d_p_saut) if u > 0 else 0.0
        qj = fl.orifice_flow(u, d, setup.n_or) if u > 0 else 0.0
        rows.append({"u_jet_m_s": u, "d_or_mm": d * 1e3 if d == d else float("nan"), "h_jet_m": hj,
                     "Q_jet_m3_s": qj, "Q_pb_m3_s": q_tot - qj, "Q_tot_m3_s": q_tot, "u_sup_m_s": u_sup,
                     "X_jet": hj / setup.h_bed})
    return pd.DataFrame(rows)


def design_checks(setup: Setup, cond: pd.DataFrame, st: dict) -> tuple[pd.DataFrame, list[Flag], dict]:
    """Design checks of thesis §5.3.1 (a)-(e) plus the entrainment criterion, as a pass/fail table.

    Returns the table, the flags raised, and the derived quantities (v_t, u_mf, TDH, ...).
    """
    rho, mu = setup.gas_props()
    u_sup = setup.superficial_velocity()
    flags: list[Flag] = []
    rows = []
    vt = fl.terminal_velocity(setup.d_p_inf, setup.rho_p, rho, mu)
    ratio = u_sup / vt
    tol = st["u_sup_tolerance"]
    rows.append({"criterion": "entrainment: u_sup = v_p,inf(d_p,inf) (Eqs 5-16 to 5-18)",
                 "value": u_sup, "limit": vt, "unit": "m/s",
                 "status": "pass" if abs(ratio - 1) <= tol else "fail",
                 "note": f"v_t of {setup.d_p_inf * 1e6:g} µm = {vt:.4g} m/s; u_sup/v_t = {ratio:.3f} "
                         f"(tolerance {tol:.0%})"})
    # (a) TDH against the freeboard
    u_exp = u_sup * (setup.d_bed / setup.d_exp) ** 2 if setup.d_exp else u_sup
    tdh_calc = fl.transport_disengaging_height(setup.h_bed, setup.d_p_saut, u_exp, setup.rho_p, rho, mu)
    tdh = setup.tdh if setup.tdh else tdh_calc
    src = "setup (given)" if setup.tdh else ("Eq 5-19 at the expansion section" if setup.d_exp else
                                             "Eq 5-19 at u_sup (no expansion section given)")
    free = setup.h_tot - setup.h_bed
    margin = free / tdh
    if margin <= 1.0:
        status = "fail"
    elif margin < st["tdh_margin"]:
        status = "marginal"
    else:
        status = "pass"
    rows.append({"criterion": "a) TDH < freeboard h_tot - h_bed (Eq 5-19)", "value": tdh, "limit": free,
                 "unit": "m", "status": status,
                 "note": f"TDH from {src} (Eq 5-19 gives {tdh_calc:.3g} m); freeboard/TDH = {margin:.2f}"})
    if status != "pass":
        flags.append(Flag("design", "criterion (a) TDH", f"freeboard {free:.3f} m is only {100 * (margin - 1):.0f} % "
                          f"above the TDH {tdh:.3f} m: mother-size particles may be elutriated, so the loss rate "
                          "may exceed the attrition rate (thesis §5.4.2, the E-CLC case)" if margin > 1 else
                          f"freeboard {free:.3f} m is below the TDH {tdh:.3f} m: loss rate ≠ attrition rate",
                          level="warning" if margin > 1 else "error"))
    # (b) jet height against bed height
    jets = cond[cond["u_jet_m_s"] > 0]
    if len(jets):
        hmax = float(jets["h_jet_m"].max())
        r = hmax / setup.h_bed
        rows.append({"criterion": "b) h_jet << h_bed (Merry 1975, Eq 5-21 standard form)", "value": hmax,
                     "limit": st["jet_height_ratio_max"] * setup.h_bed, "unit": "m",
                     "status": "pass" if r <= st["jet_height_ratio_max"] else "fail",
                     "note": f"largest h_jet/h_bed = {r:.3f} (limit {st['jet_height_ratio_max']:g})"})
        rows.append({"criterion": "c) u_jet as high as possible", "value": float(jets["u_jet_m_s"].max()),
                     "limit": float("nan"), "unit": "m/s", "status": "info",
                     "note": "largest jet velocity used; no pass/fail (a trade-off against a-b)"})
    # (d) slugging
    sr = setup.h_bed / setup.d_bed
    d_ok = sr <= st["slug_ratio_max"]
    rows.append({"criterion": "d) h_bed < 2 d_bed (slugging, Yang 2003)", "value": setup.h_bed,
                 "limit": st["slug_ratio_max"] * setup.d_bed, "unit": "m", "status": "pass" if d_ok else "fail",
                 "note": f"h_bed/d_bed = {sr:.2f}" + ("" if d_ok else " (thesis: 2.43 for F-CLC, no slugging "
                                                                     "observed)")})
    if not d_ok:
        flags.append(Flag("design", "criterion (d) slugging", f"h_bed/d_bed = {sr:.2f} exceeds "
                          f"{st['slug_ratio_max']:g}; check that no slugging was observed", level="warning"))
    # (e) background flow against minimum fluidisation
    u_mf_theor = fl.u_mf_baeyens_geldart(setup.d_p_saut, setup.rho_p, rho, mu)
    u_mf = setup.u_mf_exp or u_mf_theor
    q_mf = u_mf * setup.area
    qpb = float(cond["Q_pb_m3_s"].min())
    rows.append({"criterion": "e) Q_pb >= Q_mf", "value": qpb, "limit": q_mf, "unit": "m3/s",
                 "status": "pass" if qpb >= q_mf else "fail",
                 "note": f"u_mf = {u_mf:.4g} m/s ({'fluidisation curve' if setup.u_mf_exp else 'Baeyens-Geldart'}); "
                         f"smallest Q_pb over the conditions"})
    if qpb < q_mf:
        flags.append(Flag("design", "criterion (e)", f"porous-base flow {qpb:.3g} m3/s below Q_mf {q_mf:.3g} m3/s: "
                          "stagnant solids possible", level="warning"))
    rows.append({"criterion": "u_sup/u_mf", "value": u_sup / u_mf, "limit": float("nan"), "unit": "-",
                 "status": "info", "note": f"u_sup/u_mf,theor = {u_sup / u_mf_theor:.2f}"
                 + (f", u_sup/u_mf,exp = {u_sup / setup.u_mf_exp:.2f}" if setup.u_mf_exp else "")})
    if setup.q_tot and setup.u_sup:
        a_eff = setup.q_tot / setup.u_sup
        if abs(a_eff / setup.area - 1) > 0.05:
            flags.append(Flag("setup", "setup", f"q_tot/u_sup = {a_eff:.4g} m² differs by more than 5 % from the "
                              f"column area {setup.area:.4g} m²", level="warning"))
    derived = {"v_t_m_s": vt, "u_sup_m_s": u_sup, "u_mf_theor_m_s": u_mf_theor, "u_mf_exp_m_s": setup.u_mf_exp,
               "tdh_m": tdh, "tdh_eq519_m": tdh_calc, "freeboard_m": free, "rho_gas_kg_m3": rho, "mu_gas_Pa_s": mu,
               "Q_tot_m3_s": setup.total_flow()}
    return pd.DataFrame(rows), flags, derived


# ------------------------------------------------------------------------------------------- the reduction

@dataclass
class JetResult(ReductionResult):
    """Everything a jet campaign reduces to."""

    setup: Setup = None
    intervals: pd.DataFrame = None
    segments: pd.DataFrame = None
    R_bb: float = float("nan")
    R_bb_se: float = float("nan")
    R_bb_n: int = 0
    jet_table: pd.DataFrame = None
    fits: dict = field(default_factory=dict)
    unification: UnificationFit | None = None
    conditions: pd.DataFrame = None
    checks: pd.DataFrame = None
    derived: dict = field(default_factory=dict)
    curve: object = None  # FluidisationCurve
    curve_data: pd.DataFrame = None
    t0: pd.Timestamp = None
    name: str = ""
    sensitivity: pd.DataFrame = None

    def u_jet0_table(self) -> dict:
        if self.unification is None:
            return {}
        ds = sorted(set(self.jet_table["d_or_m"].round(9))) if self.jet_table is not None else []
        out = {}
        for d in ds:
            u0, se = self.unification.u_jet0(d)
            out[f"{d * 1e3:g}"] = {"value": u0, "se": se, "d_or_mm": d * 1e3}
        return out

    def to_json(self) -> dict:  # implemented in labreduce.kinds.jet.kind (figures and JSON live with the kind)
        from labreduce.kinds.jet.kind import result_json

        return result_json(self)


def _segments(cond_keys: list[tuple]) -> list[int]:
    seg, ids = 0, []
    prev = None
    for k in cond_keys:
        if prev is not None and k != prev:
            seg += 1
        ids.append(seg)
        prev = k
    return ids


def reduce_jet_tables(weighings: pd.DataFrame, setup: Setup, settings: dict, files=(), flags=(),
                      curve: pd.DataFrame | None = None, intercept: bool | None = None) -> JetResult:
    """Reduce validated weighings (SI columns t_s, filter_kg, replaced, phase, u_jet, d_or, timestamp, _row).

    The jet power law and the unification line follow the model selection (settings ``model_selection``,
    ``selection_criterion``, ``selection_alpha``; :func:`select_jet_model`): the unification exponents come from
    the power law kept (with a common exponent x = y), and the line has an intercept −b_jet only when the
    threshold term is kept (else Ṙ_jet = c_jet X, no transition velocity). ``intercept`` (True/False) overrides
    the latter; :func:`steady_state_sensitivity` uses it to keep its rows comparable with the main result.
    """
    st = {**DEFAULT_SETTINGS, **(settings or {})}
    policy = selection_policy(st)
    flags = list(flags)
    if st["bed_mass_basis"] not in BED_MASS_BASES:
        raise InputError("unknown bed_mass_basis", field="bed_mass_basis", expected=" or ".join(BED_MASS_BASES),
                         got=st["bed_mass_basis"])
    if st["steady_value"] not in STEADY_VALUES:
        raise InputError("unknown steady_value", field="steady_value", expected=" or ".join(STEADY_VALUES),
                         got=st["steady_value"])
    try:
        ok = float(st["steady_threshold_percent"]) > 0 and int(st["steady_count"]) == float(st["steady_count"]) >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError("bad steady-state settings", field="steady_threshold_percent/steady_count",
                         expected="a threshold > 0 % and a whole count >= 1",
                         got=f"{st['steady_threshold_percent']}, {st['steady_count']}")
    if st["window_from"] not in ("run_end", "run_start"):
        raise InputError("unknown window_from", field="window_from", expected="run_end or run_start",
                         got=st["window_from"])
    if st["fit_weighting"] not in ("gls", "ols"):
        raise InputError("unknown fit_weighting", field="fit_weighting", expected="gls or ols",
                         got=st["fit_weighting"])
    if st["bb_source"] not in BB_SOURCES:
        raise InputError("unknown bb_source", field="bb_source", expected=" or ".join(BB_SOURCES),
                         got=st["bb_source"])
    w = weighings.reset_index(drop=True)
    iv = loss_rates(w["t_s"], w["filter_kg"], w["replaced"], setup.m_bed0, st["bed_mass_basis"])
    # an interval belongs to the condition recorded on the weighing that closes it
    closing = w.iloc[iv["i_end"].to_numpy()].reset_index(drop=True)
    iv["phase"] = closing["phase"].to_numpy()
    iv["u_jet_m_s"] = np.where(closing["phase"] == "jet", closing["u_jet"], 0.0)
    iv["d_or_m"] = np.where(closing["phase"] == "jet", closing["d_or"], np.nan)
    iv["t_start"] = w["timestamp"].iloc[iv["i_end"] - 1].to_numpy()
    iv["t_end"] = closing["timestamp"].to_numpy()
    iv["row"] = closing["_row"].to_numpy()
    keys = [(p, round(u, 9), round(d, 12) if d == d else None) for p, u, d in
            zip(iv["phase"], iv["u_jet_m_s"], iv["d_or_m"])]
    iv["segment"] = _segments(keys)
    if (~iv["measured"]).any():
        for _, r in iv[~iv["measured"]].iterrows():
            flags.append(Flag("filter_replaced", f"row {int(r['row'])}", f"filter replaced: no rate for the "
                              f"{r['dt_s'] / 3600:.2g} h interval ending here (its loss is not measured)",
                              level="info"))
    thr, cnt = float(st["steady_threshold_percent"]), int(st["steady_count"])
    iv["e_percent"] = np.nan
    iv["steady"] = False
    seg_rows = []
    for s, g in iv.groupby("segment", sort=True):
        gm = g[g["measured"]]
        win = steady_state_window(gm["rate_per_s"].to_numpy(), thr, cnt, t_s=gm["t_end_s"].to_numpy(),
                                  drift_limit_percent=st["drift_limit_percent"],
                                  from_run_start=st["window_from"] == "run_start")
        iv.loc[gm.index, "e_percent"] = win.e_percent
        first = g.iloc[0]
        rec = {"segment": int(s), "phase": first["phase"], "u_jet_m_s": float(first["u_jet_m_s"]),
               "d_or_mm": float(first["d_or_m"] * 1e3) if first["phase"] == "jet" else None,
               "t_start": first["t_start"], "t_end": g.iloc[-1]["t_end"], "n_rates": len(gm),
               "steady": win.steady, "steady_from": None, "rate_per_s": None, "rate_se_per_s": None,
               "n_window": 0, "last_rates_per_s": [float(v) for v in gm["rate_per_s"].to_numpy()[-3:]],
               "reason": win.reason, "bed_mass_basis": st["bed_mass_basis"]}
        if win.steady:
            wg = gm.iloc[win.start:]
            iv.loc[wg.index, "steady"] = True
            val, se, n = window_rate(wg["dm_kg"], wg["bed_mass_kg"], wg["dt_s"], st["steady_value"])
            rec.update(steady_from=wg.iloc[0]["t_start"], rate_per_s=val, rate_se_per_s=se, n_window=n)
            # drift inside the window: the criterion compares neighbours only and can pass a slow decay
            if n >= 4:
                tt = (wg["t_end_s"].to_numpy() - wg["t_end_s"].iloc[0]) / 86400
                sl = np.polyfit(tt, wg["rate_per_s"].to_numpy(), 1)[0]
                drift = sl * tt[-1] / val if val else 0.0
                rec["drift_fraction"] = float(drift)
                limit = st["drift_limit_percent"] if st["drift_limit_percent"] is not None else thr
                if abs(drift) > limit / 100:
                    flags.append(Flag("drift", f"segment {s}", f"rates drift by {100 * drift:.0f} % across the steady "
                                      "window (a slow transient the neighbour criterion does not see)",
                                      level="warning"))
        else:
            flags.append(Flag("not_steady", f"segment {s} ({_cond_text(rec)})", f"never steady: {win.reason}; last "
                              "rates " + ", ".join(f"{v:.3g}" for v in rec["last_rates_per_s"]) + " s⁻¹",
                              level="warning"))
        seg_rows.append(rec)
    segs = pd.DataFrame(seg_rows)
    # bubbling-bed baseline
    R_bb, R_bb_se, n_bb = float("nan"), float("nan"), 0
    por = segs[(segs["phase"] == "porous") & segs["steady"]]
    if len(por):
        first_jet = segs.index[segs["phase"] == "jet"].min() if (segs["phase"] == "jet").any() else None
        cond_por = por[por.index > first_jet] if first_jet is not None else por.iloc[0:0]
        if st["bb_source"] == "conditioning" and not len(cond_por):
            flags.append(Flag("baseline", "porous base", "no steady conditioning phase after a jet: R_bb from every "
                              "steady porous-base segment", level="info"))
        pick = {"conditioning": cond_por if len(cond_por) else por, "all": por, "first": por.iloc[:1],
                "last": por.iloc[-1:]}[st["bb_source"]]
        wg = iv[iv["segment"].isin(pick["segment"]) & iv["steady"] & iv["measured"]]
        R_bb, R_bb_se, n_bb = window_rate(wg["dm_kg"], wg["bed_mass_kg"], wg["dt_s"],
                                          "window_mean" if st["steady_value"] == "last" else st["steady_value"])
    else:
        flags.append(Flag("no_baseline", "porous base", "no steady porous-base segment: R_bb and R_jet are undefined",
                          level="error"))
    # jet conditions
    jrows = []
    jet_segs = segs[segs["phase"] == "jet"]
    for (u, dmm), g in jet_segs.groupby(["u_jet_m_s", "d_or_mm"], sort=True):
        ok = g[g["steady"]]
        rec = {"u_jet_m_s": float(u), "d_or_mm": float(dmm), "d_or_m": float(dmm) * 1e-3,
               "segments": [int(s) for s in g["segment"]], "steady": bool(len(ok)), "R_tot_per_s": float("nan"),
               "R_tot_se": float("nan"), "n": 0, "R_jet_per_s": float("nan"), "R_jet_se": float("nan")}
        if len(ok):
            wg = iv[iv["segment"].isin(ok["segment"]) & iv["steady"] & iv["measured"]]
            v, se, n = window_rate(wg["dm_kg"], wg["bed_mass_kg"], wg["dt_s"], st["steady_value"])
            rec.update(R_tot_per_s=v, R_tot_se=se, n=n, R_jet_per_s=v - R_bb,
                       R_jet_se=float(np.hypot(se, R_bb_se)))
        jrows.append(rec)
    jt = pd.DataFrame(jrows, columns=["u_jet_m_s", "d_or_mm", "d_or_m", "segments", "steady", "R_tot_per_s",
                                      "R_tot_se", "n", "R_jet_per_s", "R_jet_se"])
    # power laws
    fits, uni = {}, None
    jt = jt.astype({c: float for c in ("u_jet_m_s", "d_or_mm", "d_or_m", "R_tot_per_s", "R_tot_se", "R_jet_per_s",
                                       "R_jet_se")}).astype({"n": int, "steady": bool})
    good = jt[np.isfinite(jt["R_jet_per_s"])]
    if len(good):
        u_ref = st["reference_u_jet_m_s"] or float(good["u_jet_m_s"].max())
        d_ref = (st["reference_d_or_mm"] or float(good["d_or_mm"].max())) * 1e-3
        sigma = None
        if st["fit_weighting"] == "gls":
            if np.isfinite(good["R_tot_se"]).all() and np.isfinite(R_bb_se) and (good["R_tot_se"] > 0).all():
                sigma = jet_rate_covariance(good["R_tot_se"], R_bb_se)
            else:
                flags.append(Flag("weighting", "jet fits", "standard errors missing for some condition (window of "
                                  "one rate): fits fall back to ordinary least squares", level="warning"))
        fits = jet_power_law_fits(good, u_ref, d_ref, flags, sigma=sigma)
        fits["u_ref"], fits["d_ref"] = u_ref, d_ref
        # the simpler nested alternatives the data may not reject: no threshold term, then one common exponent
        fits["model_selection"] = jet_power_law_comparisons(
            good, None if sigma is None else np.sqrt(np.diag(sigma)), u_ref, d_ref, policy=policy)
        sel = select_jet_model(fits["model_selection"], policy)
        fits["selection"] = sel
        fits["kept"] = _kept_power_law(good, u_ref, d_ref, sigma, sel, fits, flags)
        if not sel.is_full:
            flags.append(Flag("model_selection", "jet power law", "; ".join(sel.sentences()[:2]) + f": the "
                              f"{sel.used} is used (model_selection=full gives the thesis's full form)",
                              level="info"))
        x, y = _unification_exponents(st, fits, flags)
        single = [v for v, c in (("jet velocity", "u_jet_m_s"), ("orifice size", "d_or_m")) if good[c].nunique() < 2]
        if x is not None and single and _exponents_fitted(st):
            # one level of a variable leaves its exponent unidentified: x = y would be an assumption, not a fit
            flags.append(Flag("not_fitted", "unification", f"one {single[0]} only: its exponent is not identified "
                              "by the data, so no unification line or jet kernel is fitted; give the exponents with "
                              "the setting exponents=x,y (the thesis's 2,1.7)", level="warning"))
            x = y = None
        through_origin = (not sel.with_threshold) if intercept is None else not intercept
        if x is not None:
            if setup.alpha_H_Kc2 is None:
                flags.append(Flag("not_fitted", "unification", "αH/K_c² of the material is not given (sheet "
                                  "materials): the unification line and c_jet are not computed", level="warning"))
            else:
                try:
                    uni = fit_unification(good["R_jet_per_s"], good["u_jet_m_s"], good["d_or_m"], setup.alpha_H_Kc2,
                                          setup.rho_p, x, y, setup.n_or, sigma=sigma, through_origin=through_origin)
                except InputError as e:
                    flags.append(Flag("not_fitted", "unification", e.message, level="warning"))
    # design
    conds = [(0.0, float("nan"))] + [(r["u_jet_m_s"], r["d_or_m"]) for _, r in jt.iterrows()]
    ct = condition_table(setup, conds)
    checks, cflags, derived = design_checks(setup, ct, st)
    flags += cflags
    crv = None
    if curve is not None and len(curve) >= 4:
        try:
            crv = fl.u_mf_from_curve(curve["u"], curve["dp"])
        except ValueError as e:
            flags.append(Flag("fluidisation_curve", "fluidisation_curve", str(e), level="warning"))
    sens = None
    if st["sensitivity"]:
        sens = steady_state_sensitivity(weighings, setup, st, exponents=(uni.x, uni.y) if uni is not None else None,
                                        intercept=None if uni is None else not uni.through_origin)
    return JetResult(kind="jet", files=list(files), flags=flags, settings=st, setup=setup, intervals=iv,
                     segments=segs, R_bb=R_bb, R_bb_se=R_bb_se, R_bb_n=n_bb, jet_table=jt, fits=fits,
                     unification=uni, conditions=ct, checks=checks, derived=derived, curve=crv, curve_data=curve,
                     t0=w["timestamp"].iloc[0], sensitivity=sens)


SENSITIVITY_GRID = [(thr, cnt, wf) for thr in (10.0, 15.0, 20.0) for cnt in (1, 2) for wf in ("run_end", "run_start")]


def steady_state_sensitivity(weighings: pd.DataFrame, setup: Setup, settings: dict,
                             exponents: tuple[float, float] | None = None,
                             intercept: bool | None = None) -> pd.DataFrame:
    """R_bb, c_jet, b_jet, the fitted x, y and u_jet,0 under the other readings of the steady-state rule.

    The thesis calls its 15 % "arbitrary", and "two consecutive values" may mean two e values or two rates
    (spec §4.2). Each row re-reduces the weighings with one (threshold, count, window_from); everything else is as
    in ``settings`` (the model-selection policy included), except that the unification line keeps ``exponents``
    and ``intercept`` (those of the main result: with or without b_jet, as its model selection chose) so that
    c_jet stays comparable; ``x_fit``, ``y_fit`` are the unrounded offset-power-law (full-form) exponents of each
    reading, and ``threshold_p``, ``threshold_kept`` what each reading's own threshold comparison says (p of the
    test of b = 0 and whether the data keep b), to show whether the selection itself depends on the reading.
    """
    rows = []
    for thr, cnt, wf in SENSITIVITY_GRID:
        st = {**settings, "steady_threshold_percent": thr, "steady_count": cnt, "window_from": wf,
              "sensitivity": False}
        if exponents is not None:
            st["exponents"] = list(exponents)
        r = reduce_jet_tables(weighings, setup, st, intercept=intercept)
        u = r.unification
        off = r.fits.get("offset_nls")
        ok = r.segments["steady"]
        tc = (r.fits.get("model_selection") or {}).get("threshold")
        row = {"threshold_percent": thr, "count": cnt, "window_from": wf, "steady_segments": int(ok.sum()),
               "segments": len(ok), "R_bb_per_s": r.R_bb, "c_jet": u.c_jet if u else np.nan,
               "b_jet_per_s": u.b_jet if u else np.nan, "x_fit": off.x if off else np.nan,
               "y_fit": off.y if off else np.nan, "u_jet0_m_s": np.nan,
               "threshold_p": tc.p_value if isinstance(tc, NestedComparison) else np.nan,
               "threshold_kept": (not tc.keeps_simple) if isinstance(tc, NestedComparison) else None}
        if u is not None and len(r.jet_table):
            row["u_jet0_m_s"] = u.u_jet0(float(r.jet_table["d_or_m"].max()))[0]
        rows.append(row)
    return pd.DataFrame(rows)


def _kept_power_law(good: pd.DataFrame, u_ref: float, d_ref: float, sigma, sel: JetModelSelection, fits: dict,
                    flags: list[Flag]):
    """The power law of the form the selection keeps, fitted as the full one (:func:`fit_offset_power_law`, the
    same GLS weighting): the full fit itself when the full form is kept; None when it cannot be fitted (flagged)."""
    if sel.is_full:
        return fits.get("offset_nls")
    try:
        return fit_offset_power_law(good["R_jet_per_s"].to_numpy(float), good["u_jet_m_s"].to_numpy(float),
                                    good["d_or_m"].to_numpy(float), u_ref, d_ref, sigma=sigma,
                                    with_threshold=sel.with_threshold, common=sel.common)
    except InputError as e:
        flags.append(Flag("not_fitted", sel.used, e.message, level="warning"))
        return None


def _cond_text(rec) -> str:
    if rec["phase"] == "porous":
        return "porous base"
    return f"jet {rec['u_jet_m_s']:g} m/s, {rec['d_or_mm']:g} mm"


def _exponents_fitted(st: dict) -> bool:
    e = st["exponents"]
    return isinstance(e, str) and e.strip().lower() == "fit"


def _unification_exponents(st: dict, fits: dict, flags: list[Flag]):
    e = st["exponents"]
    if isinstance(e, str) and e.strip().lower() == "fit":
        f = fits.get("kept", fits.get("offset_nls"))
        src = f.model if f is not None else "offset power law"
        if f is not None and f.with_threshold and not f.common:
            src = "offset power law"
        if f is None or not np.isfinite(f.x):
            f2 = fits.get("loglinear")
            if f2 is None:
                flags.append(Flag("not_fitted", "unification", "no power-law fit to take the exponents from; give "
                                  "them with the setting exponents=x,y", level="warning"))
                return None, None
            x, y, src = f2.exponents["u_jet"], f2.exponents["d_or"], "log-linear power law"
        else:
            x, y = f.x, f.y
        nd = int(st["exponent_decimals"])
        xr, yr = round(x, nd), round(y, nd)
        flags.append(Flag("exponents", "unification", f"exponents from the {src}: x = {x:.3f} → {xr:g}, "
                          f"y = {y:.3f} → {yr:g} (rounded to {nd} decimal(s), as the thesis's 2 and 1.7)",
                          level="info"))
        return xr, yr
    try:
        if isinstance(e, (list, tuple)):
            x, y = (float(v) for v in e)
        else:
            x, y = (float(v) for v in str(e).split(","))
    except (ValueError, TypeError):
        raise InputError("bad exponents setting", field="exponents", expected="'fit' or 'x,y' such as 2,1.7",
                         got=e) from None
    return x, y
