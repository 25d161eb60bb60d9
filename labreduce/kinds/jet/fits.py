"""Jet power laws, the unification line and the model selection (thesis §5.4.1, Figure 5-15, Eq 5-25).

The steady Ṙ_jet per condition are fitted with the offset power law Ṙ_jet = A (u/u_ref)^x (d/d_ref)^y − b (lmfit;
and the pure power law, b = 0), the simplest nested form the data do not reject is kept
(:func:`labreduce.fits.modelselect.jet_power_law_comparisons`), and its rounded exponents give the abscissa X of
the unification line Ṙ_jet = c_jet X − b_jet (:class:`JetUnificationFit`; X and u_jet,0 from
:mod:`labreduce.physics.jet`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.core.format import fmt_number
from labreduce.fits.linear import LineFit, fit_line
from labreduce.fits.modelselect import THRESHOLD_NAMES, NestedComparison, SelectionPolicy, common_exponent_names
from labreduce.fits.powerlaw import check_identifiable, fit_power_law_loglinear, fit_power_law_nls
from labreduce.physics import jet as fj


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
    import lmfit  # heavy optional dependencies, loaded when a fit runs
    from scipy import stats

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
    return (f"{THRESHOLD_NAMES[int(bool(with_threshold))]}, "
            f"{common_exponent_names(('u_jet', 'd_or'))[0 if common else 1]}")


@dataclass
class JetUnificationFit:
    """Ṙ_jet = c_jet · X − b_jet (§5.4.1, Figure 5-15), X from :func:`labreduce.physics.jet.unification_group`."""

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

        u_jet,0 = (b_jet / (c_jet αH/K_c² n_or ρ_p d_or^y))^(1/x)
        (:func:`labreduce.physics.jet.jet_transition_velocity`; §5.4.1, 13.5 m s⁻¹ at 5 mm); NaN without a positive
        slope and threshold.
        """
        c, b = self.c_jet, self.b_jet
        if not (c > 0 and b > 0):
            return float("nan"), float("nan")
        u0 = fj.jet_transition_velocity(self.alpha_H_Kc2, c, b, self.rho_p, d_or, self.x, self.y, self.n_or)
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
    import statsmodels.api as sm  # heavy optional dependencies, loaded when a fit runs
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
                    sigma=None, through_origin: bool = False) -> JetUnificationFit:
    """Straight line of Ṙ_jet against X = αH/K_c² n_or ρ_p u_jet^x d_or^y: slope c_jet, intercept −b_jet.

    With ``sigma`` (covariance of the rates) a GLS fit with known errors (:func:`fit_line_gls`); without, OLS
    (:func:`labreduce.fits.linear.fit_line`), as the thesis's plain straight line. ``through_origin``: Ṙ_jet =
    c_jet X (b_jet = 0, no transition velocity), the line the model selection keeps when the data do not support
    a threshold term.
    """
    X = fj.unification_group(alpha_H_Kc2, rho_p, u_jet, d_or, x, y, n_or)
    if sigma is None:
        line = fit_line(X, R_jet, what="unification line R_jet against X", through_origin=through_origin)
    else:
        line = fit_line_gls(X, R_jet, sigma, what="unification line R_jet against X", through_origin=through_origin)
    return JetUnificationFit(line, float(x), float(y), float(alpha_H_Kc2), float(rho_p), int(n_or))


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
    # AICc is undefined with too few points for its correction (n ≤ k + 1): said so, not printed as "inf"
    a0, a1 = (f"{v:.1f}" if np.isfinite(v) else "undefined (too few points)" for v in (c.aicc_simple, c.aicc_full))
    F, p = fmt_number(c.F, 3), fmt_number(c.p_value, 3)
    if c.criterion == "F":
        rel = "<" if c.p_value < c.alpha else "≥"
        return f"F = {F}, p = {p} {rel} {c.alpha:g}; AICc {a0} vs {a1}"
    return f"AICc {a0} vs {a1} (the fuller model needs it lower by more than 2); F = {F}, p = {p}"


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



def kept_power_law(good: pd.DataFrame, u_ref: float, d_ref: float, sigma, sel: JetModelSelection, fits: dict,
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


def exponents_fitted(st: dict) -> bool:
    """True when the unification exponents come from the fits (setting exponents = fit), not given."""
    e = st["exponents"]
    return isinstance(e, str) and e.strip().lower() == "fit"


def unification_exponents(st: dict, fits: dict, flags: list[Flag]):
    """The (x, y) of the unification line: those of the kept power law rounded to ``exponent_decimals`` (flagged),
    or the given ``x,y``; (None, None) when there is no fit to take them from."""
    e = st["exponents"]
    if exponents_fitted(st):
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

