"""Power-law fits y = A · Π x_k^{e_k}: joint log-linear OLS (statsmodels) and nonlinear least squares (lmfit).

The thesis fits its cyclone (Table 4-2) and jet (Eq 5-15 ff.) power indices on log-log axes; the joint fit gives
each exponent with an interval and tells when two variables cannot be told apart (collinear logs).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from labreduce.core.errors import InputError


@dataclass
class PowerLawFit:
    """Result of a power-law fit: ``y = prefactor · Π x_k ** exponents[k]``."""

    prefactor: float
    prefactor_se: float
    exponents: dict[str, float]
    exponents_se: dict[str, float]
    exponents_ci: dict[str, tuple[float, float]]
    covariance: np.ndarray  # order (log A or A, exponents...)
    names: list[str]
    r2: float
    n: int
    dof: int
    aic: float
    method: str
    notes: list[str] = field(default_factory=list)

    def predict(self, **x):
        y = np.full(np.shape(next(iter(x.values()))), self.prefactor, dtype=float)
        for k, e in self.exponents.items():
            y = y * np.asarray(x[k], float) ** e
        return y

    def to_dict(self) -> dict:
        return {"method": self.method, "prefactor": self.prefactor, "prefactor_se": self.prefactor_se,
                "exponents": self.exponents, "exponents_se": self.exponents_se,
                "exponents_ci95": {k: list(v) for k, v in self.exponents_ci.items()}, "r2": self.r2, "n": self.n,
                "aic": self.aic}

    def report(self) -> str:
        lines = [f"[[Fit: power law, {self.method}]]", f"    n = {self.n}, R² = {self.r2:.5f}, AIC = {self.aic:.3f}",
                 f"    prefactor = {self.prefactor:.6g} ± {self.prefactor_se:.3g}"]
        for k in self.names:
            lo, hi = self.exponents_ci[k]
            lines.append(f"    exponent[{k}] = {self.exponents[k]:.4f} ± {self.exponents_se[k]:.3g} "
                         f"(95 %: {lo:.4f} .. {hi:.4f})")
        return "\n".join(lines + [f"    note: {n}" for n in self.notes])


def check_power_law_inputs(y, xs: dict, what: str):
    """The response and explanatory variables as float arrays, refused (InputError) when a power law cannot be
    fitted to them: non-positive responses, unidentifiable variables (:func:`check_identifiable`), too few points."""
    y = np.asarray(y, float)
    if not xs:
        raise ValueError("no explanatory variable")
    arrs = {k: np.asarray(v, float) for k, v in xs.items()}
    for k, v in arrs.items():
        if v.shape != y.shape:
            raise ValueError(f"{k} and y differ in length")
    bad = ~np.isfinite(y) | (y <= 0)
    if bad.any():
        raise InputError(f"{what}: {int(bad.sum())} zero, negative or non-finite value(s) of the response cannot "
                         "be put under a logarithm", expected="positive values")
    check_identifiable(arrs, what)
    p = len(arrs) + 1
    if len(y) <= p:
        raise InputError(f"{what}: {len(y)} point(s) for {p} parameters", expected=f"more than {p} points")
    return y, arrs


def set_point_levels(values, rtol: float = 0.03) -> np.ndarray:
    """Integer level labels of nearly equal values (a set point read off instruments): sorted, a new level starts
    where a value exceeds the first value of the current level by more than ``rtol`` of it. The fixed levels of a
    one-variable power-law design (thesis Table 4-2 method)."""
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


def check_identifiable(xs: dict, what: str = "power-law fit") -> None:
    """Refuse explanatory variables whose exponents a power law cannot identify: non-positive values (no
    logarithm), a variable taking one value only, or variables collinear on log axes (varied together)."""
    arrs = {k: np.asarray(v, float) for k, v in xs.items()}
    for k, v in arrs.items():
        if (~np.isfinite(v) | (v <= 0)).any():
            raise InputError(f"{what}: zero or negative {k} under a logarithm", expected=f"positive {k}")
        if np.ptp(np.log(v)) < 1e-12:
            raise InputError(f"{what}: {k} takes a single value, its exponent is not identified",
                             expected=f"at least two distinct values of {k}")
    if len(arrs) > 1:
        L = np.column_stack([np.log(v) for v in arrs.values()])
        Z = np.column_stack([np.ones(len(L)), L - L.mean(0)])
        s = np.linalg.svd(Z, compute_uv=False)
        if s[-1] / s[0] < 1e-8:
            raise InputError(f"{what}: the variables {', '.join(arrs)} are collinear on log axes; their exponents "
                             "cannot be told apart", expected="variables varied independently")


def fit_power_law_loglinear(y, xs: dict, level: float = 0.95, what: str = "power-law fit") -> PowerLawFit:
    """Joint log-linear OLS: ln y = ln A + Σ e_k ln x_k.

    Returns exponents with standard errors and intervals; the prefactor's SE comes from the delta method
    (SE_A = A · SE_lnA). The AIC is that of the log-space model.
    """
    import statsmodels.api as sm  # heavy: loaded when a fit runs

    y, arrs = check_power_law_inputs(y, xs, what)
    names = list(arrs)
    X = sm.add_constant(np.column_stack([np.log(arrs[k]) for k in names]), has_constant="add")
    res = sm.OLS(np.log(y), X).fit()
    ci = res.conf_int(alpha=1 - level)
    A = float(np.exp(res.params[0]))
    return PowerLawFit(
        prefactor=A, prefactor_se=float(A * res.bse[0]),
        exponents={k: float(res.params[i + 1]) for i, k in enumerate(names)},
        exponents_se={k: float(res.bse[i + 1]) for i, k in enumerate(names)},
        exponents_ci={k: (float(ci[i + 1][0]), float(ci[i + 1][1])) for i, k in enumerate(names)},
        covariance=np.asarray(res.cov_params()), names=names, r2=float(res.rsquared), n=int(res.nobs),
        dof=int(res.df_resid), aic=float(res.aic), method="log-linear OLS")


def fit_power_law_nls(y, xs: dict, weights=None, level: float = 0.95, what: str = "power-law fit",
                      start: PowerLawFit | None = None) -> PowerLawFit:
    """Nonlinear least squares on the original scale (lmfit, Levenberg-Marquardt): y = A Π x_k^{e_k}.

    Starts from the log-linear solution. ``weights`` multiply the residuals (lmfit convention: 1/σ).
    Intervals are ±t·SE from the covariance lmfit estimates.
    """
    import lmfit  # heavy: loaded when a fit runs
    from scipy import stats

    y, arrs = check_power_law_inputs(y, xs, what)
    names = list(arrs)
    s0 = start or fit_power_law_loglinear(y, arrs, what=what)
    params = lmfit.Parameters()
    params.add("A", value=s0.prefactor, min=0)
    for k in names:
        params.add(f"e_{k}", value=s0.exponents[k])
    w = None if weights is None else np.asarray(weights, float)

    def resid(p):
        pred = p["A"].value * np.prod([arrs[k] ** p[f"e_{k}"].value for k in names], axis=0)
        r = y - pred
        return r * w if w is not None else r

    out = lmfit.minimize(resid, params, method="leastsq")
    dof = len(y) - len(params)
    t = stats.t.ppf(0.5 + level / 2, max(dof, 1))
    notes = []
    if out.covar is None:
        notes.append("covariance could not be estimated (singular Jacobian); uncertainties are NaN")
        cov = np.full((len(params), len(params)), np.nan)
    else:
        cov = np.asarray(out.covar)
    se = lambda n: float(out.params[n].stderr) if out.params[n].stderr is not None else float("nan")  # noqa: E731
    pred = y - resid(out.params) if w is None else y - resid(out.params) / w
    ss_res = float(np.sum((y - pred) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ex = {k: float(out.params[f"e_{k}"].value) for k in names}
    exse = {k: se(f"e_{k}") for k in names}
    return PowerLawFit(
        prefactor=float(out.params["A"].value), prefactor_se=se("A"), exponents=ex, exponents_se=exse,
        exponents_ci={k: (ex[k] - t * exse[k], ex[k] + t * exse[k]) for k in names}, covariance=cov, names=names,
        r2=1 - ss_res / ss_tot if ss_tot > 0 else float("nan"), n=len(y), dof=dof, aic=float(out.aic),
        method="nonlinear least squares (lmfit)" + (", weighted" if w is not None else ""), notes=notes)
