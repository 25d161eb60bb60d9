"""Straight-line fits with uncertainties (statsmodels OLS / WLS).

Used wherever the thesis fits a straight line: R against X = ρ_p d_p v_p² sin θ (Eq 3-13/3-14), the cyclone and
jet unification lines. The result carries the parameters, standard errors, 95 % intervals, covariance, R², n and
the residuals, and reports itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from labreduce.core.errors import InputError


@dataclass
class LineFit:
    """Result of :func:`fit_line`: y = slope · x + intercept."""

    slope: float
    intercept: float
    slope_se: float
    intercept_se: float
    slope_ci: tuple[float, float]
    intercept_ci: tuple[float, float]
    covariance: np.ndarray  # 2x2, order (intercept, slope)
    r2: float
    n: int
    dof: int
    sigma: float  # residual standard deviation
    x: np.ndarray
    y: np.ndarray
    residuals: np.ndarray
    weighted: bool = False
    method: str = "OLS"
    notes: list[str] = field(default_factory=list)
    weights: np.ndarray | None = None  # the WLS weights used (ones for OLS): a nested comparison reuses them
    through_origin: bool = False  # intercept fixed at 0 (the nested alternative), not fitted

    def predict(self, x):
        return self.slope * np.asarray(x, float) + self.intercept

    def predict_band(self, x, level: float = 0.95):
        """Confidence band of the mean line at ``x``: returns (lower, upper)."""
        from scipy import stats  # heavy: loaded on first use

        x = np.asarray(x, float)
        X = np.column_stack([np.ones_like(x), x])
        var = np.einsum("ij,jk,ik->i", X, self.covariance, X)
        t = stats.t.ppf(0.5 + level / 2, max(self.dof, 1))
        yhat = self.predict(x)
        half = t * np.sqrt(np.maximum(var, 0.0))
        return yhat - half, yhat + half

    @property
    def threshold(self) -> float:
        """b of the line written y = slope·x − b (the thesis's b_sp, b_cyc): the magnitude of a negative intercept;
        0, not −0, for a line through the origin."""
        return -self.intercept + 0.0

    @property
    def threshold_ci(self) -> tuple[float, float]:
        """Interval of :attr:`threshold` (the intercept's, negated)."""
        lo, hi = self.intercept_ci
        return (-hi + 0.0, -lo + 0.0)

    @property
    def slope_threshold_covariance(self) -> np.ndarray:
        """Covariance of (slope, b) for y = slope·x − b: :attr:`covariance` reordered, the sign of b flipped; the b
        row and column are 0 for a line through the origin."""
        cov = self.covariance
        return np.array([[cov[1, 1], -cov[0, 1]], [-cov[1, 0], cov[0, 0]]]) + 0.0  # + 0.0: no -0

    @property
    def x_intercept(self) -> float:
        """Where the line crosses y = 0."""
        return -self.intercept / self.slope if self.slope != 0 else float("nan")

    def to_dict(self) -> dict:
        return {"slope": self.slope, "intercept": self.intercept, "slope_se": self.slope_se,
                "intercept_se": self.intercept_se, "slope_ci95": list(self.slope_ci),
                "intercept_ci95": list(self.intercept_ci), "r2": self.r2, "n": self.n, "method": self.method}

    def report(self) -> str:
        return "\n".join([
            f"[[Fit: straight line, {self.method}]]",
            f"    n = {self.n}, dof = {self.dof}, R² = {self.r2:.5f}, σ = {self.sigma:.4g}",
            f"    slope     = {self.slope:.6g} ± {self.slope_se:.3g}  (95 %: {self.slope_ci[0]:.6g} .. "
            f"{self.slope_ci[1]:.6g})",
            f"    intercept = {self.intercept:.6g} ± {self.intercept_se:.3g}  (95 %: {self.intercept_ci[0]:.6g} .. "
            f"{self.intercept_ci[1]:.6g})",
        ] + [f"    note: {n}" for n in self.notes])


def fit_line(x, y, weights=None, level: float = 0.95, what: str = "straight-line fit",
             cov_type: str = "nonrobust", through_origin: bool = False) -> LineFit:
    """Least-squares straight line y = slope·x + intercept with standard errors and intervals.

    Parameters
    ----------
    x, y : array_like
        Abscissa and ordinate (plain floats; units are the caller's).
    weights : array_like, optional
        WLS weights (1/variance). Without them, ordinary least squares.
    level : float
        Confidence level of the intervals (default 95 %).
    what : str
        Names the fit in error messages.
    cov_type : str
        statsmodels covariance type: ``"nonrobust"`` (default) or a heteroscedasticity-consistent one (``"HC3"``),
        for when the weights model the variance only approximately.
    through_origin : bool
        Fit y = slope·x (the intercept fixed at 0, its error and interval 0): the simpler nested model of
        :func:`labreduce.fits.modelselect.compare_intercept`. R² stays the centred one, comparable with the full line.

    Raises
    ------
    InputError
        Fewer than three points, non-finite values, or a single abscissa value (the slope is not identified).
    """
    import statsmodels.api as sm  # heavy: loaded when a fit runs

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.shape != y.shape:
        raise ValueError("x and y differ in length")
    ok = np.isfinite(x) & np.isfinite(y)
    if not ok.all():
        raise InputError(f"{what}: {int((~ok).sum())} non-finite value(s)", expected="finite x and y")
    if len(x) < 3:
        raise InputError(f"{what}: {len(x)} point(s) cannot give a line with uncertainties",
                         expected="at least 3 points (2 parameters + 1 degree of freedom)")
    if np.ptp(x) <= 1e-12 * max(1.0, np.max(np.abs(x))):
        raise InputError(f"{what}: all points share one abscissa value, the slope is not identified",
                         expected="at least two distinct x values")
    X = x[:, None] if through_origin else sm.add_constant(x, has_constant="add")
    w = np.ones_like(x) if weights is None else np.asarray(weights, float)
    # use_t: Student-t intervals for robust errors too, so an interval and the F(1, n − k) test of its parameter agree
    res = sm.WLS(y, X, weights=w).fit(cov_type=cov_type, use_t=True)
    method = "OLS" if weights is None else "WLS"
    if through_origin:
        ci1 = np.asarray(res.conf_int(alpha=1 - level))[0]
        c = float(np.asarray(res.cov_params())[0, 0])
        ybar = np.sum(w * y) / np.sum(w)
        r2 = 1.0 - float(res.ssr) / float(np.sum(w * (y - ybar) ** 2))  # centred, as for the full line
        return LineFit(
            slope=float(res.params[0]), intercept=0.0, slope_se=float(res.bse[0]), intercept_se=0.0,
            slope_ci=(float(ci1[0]), float(ci1[1])), intercept_ci=(0.0, 0.0),
            covariance=np.array([[0.0, 0.0], [0.0, c]]), r2=r2, n=int(res.nobs), dof=int(res.df_resid),
            sigma=float(np.sqrt(res.scale)), x=x, y=y, residuals=np.asarray(res.resid),
            weighted=weights is not None, method=method + " through the origin", weights=w, through_origin=True)
    ci = res.conf_int(alpha=1 - level)
    cov = np.asarray(res.cov_params())
    return LineFit(
        slope=float(res.params[1]), intercept=float(res.params[0]),
        slope_se=float(res.bse[1]), intercept_se=float(res.bse[0]),
        slope_ci=(float(ci[1][0]), float(ci[1][1])), intercept_ci=(float(ci[0][0]), float(ci[0][1])),
        covariance=cov, r2=float(res.rsquared), n=int(res.nobs), dof=int(res.df_resid),
        sigma=float(np.sqrt(res.scale)), x=x, y=y, residuals=np.asarray(res.resid), weighted=weights is not None,
        method=method, weights=w)


#: The method string of :func:`fgls_relative_scatter` (``{cov}``: the covariance type of its errors).
FGLS_RELATIVE_METHOD = "FGLS, var(R) = s0² + c²·R̂² (relative scatter + weighing noise), {cov} errors"


def fgls_relative_scatter(x, y, floor, cov_type: str = "HC3", what: str = "straight-line fit",
                          iterations: int = 2) -> LineFit:
    """Feasible weighted least squares of y = slope·x + intercept for the variance model
    var(y) = s₀² + c²·ŷ²: a constant relative scatter c of the measured extent on top of an absolute noise s₀.

    Starting from OLS, s₀² and c² are estimated by a non-negative least-squares regression of the squared
    residuals on (1, ŷ²) (scipy ``nnls``), s₀² is floored at ``floor²`` (the resolution of y: for extents, the
    balance resolution over the mass weighed), and the line is refitted by WLS with weights 1/var;
    ``iterations`` times (two: the estimates settle, Carroll & Ruppert 1988, *Transformation and Weighting in
    Regression*, §2.3). ``cov_type`` (default ``"HC3"``) makes the errors robust to what the variance model
    misses. Used for the impact breakability line (Eq 3-14) and the cyclone unification line (Eq 4-3).

    Parameters
    ----------
    x, y : array_like
        Abscissa and ordinate (plain floats, the caller's units).
    floor : float or array_like
        Lower bound of s₀ per point, in the units of y.

    Returns
    -------
    LineFit
        ``method`` is :data:`FGLS_RELATIVE_METHOD`; ``notes`` give s₀ and c; ``weights`` the final 1/var.
    """
    from scipy.optimize import nnls  # heavy: loaded on first use

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    line = fit_line(x, y, what=what, cov_type=cov_type)
    floor2 = np.asarray(floor, float) ** 2 * np.ones_like(x)
    s02 = c2 = 0.0
    for _ in range(iterations):
        yhat = line.predict(x)
        A = np.column_stack([np.ones_like(x), yhat ** 2])
        (s02, c2), _res = nnls(A, line.residuals ** 2)
        var = np.maximum(s02, floor2) + c2 * yhat ** 2
        line = fit_line(x, y, weights=1.0 / var, what=what, cov_type=cov_type)
    line.method = FGLS_RELATIVE_METHOD.format(cov=cov_type)
    line.notes.append(f"variance model: s0 = {np.sqrt(max(s02, floor2.max())):.3g}, c = {np.sqrt(c2):.3g}")
    return line
