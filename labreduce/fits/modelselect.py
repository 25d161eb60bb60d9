"""Nested-model comparison: keep the simplest model the data do not reject (issue 8).

Every fit in labreduce has a simpler nested alternative the thesis does not test:

* a power law with a threshold (offset) term, Ṙ = A Π x_k^e_k − b (Eq 5-25 with the line's intercept), against the
  pure power law Ṙ = A Π x_k^e_k (b = 0);
* separate exponents for two variables, ln R = ln A + x ln u + y ln d, against a common one (x = y), for data that
  cannot tell the orifice and velocity terms apart;
* a straight line with an intercept (R = cX − b, the unification lines) against one through the origin;
* a mixture of K components against K − 1.

Two criteria (both on the same residuals, the sum of squares of the possibly weighted residuals):

``"F"`` (default for linear-in-parameters nested pairs)
    F = [(RSS₀ − RSS₁)/(k₁ − k₀)] / [RSS₁/(n − k₁)] on (k₁ − k₀, n − k₁) degrees of freedom; the larger model is
    kept only when p < α (α = 0.05). Exact for nested linear Gaussian models, approximate for nonlinear ones
    (Seber & Wild 1989, *Nonlinear Regression*, §5.3).
``"aicc"``
    Small-sample corrected Akaike criterion of a least-squares fit, AICc = n ln(RSS/n) + 2K + 2K(K+1)/(n − K − 1),
    K = parameters + 1 for the variance (Burnham & Anderson 2002, *Model Selection and Multimodel Inference*,
    Eq 2.14); the larger model is kept when its AICc is lower by more than 2 (their "substantial support" rule).
    Used for mixtures, where the mixture with one component fewer lies on the boundary of the larger one (a
    weight of 0) and the F distribution does not apply.

The result, :class:`NestedComparison`, says which model is kept and why, and carries both statistics.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from labreduce.core.errors import InputError
from labreduce.fits.linear import fit_line
from labreduce.fits.powerlaw import check_identifiable, check_power_law_inputs, fit_power_law_loglinear

CRITERIA = ("F", "aicc")
POLICIES = ("simplest", "full")

#: Settings every reduction with a nested alternative takes (impact, cyclone, jet).
SELECTION_DEFAULTS = {"model_selection": "simplest", "selection_criterion": "F", "selection_alpha": 0.05}
SELECTION_MEANINGS = {
    "model_selection": "simplest: export the simplest nested model the data do not reject (no intercept/threshold, "
                       "a common exponent); full: always the thesis's full form",
    "selection_criterion": "F (nested F-test, default) or aicc (small-sample Akaike, lower by more than 2)",
    "selection_alpha": "significance level of the F-test that rejects the simpler model",
}


@dataclass(frozen=True)
class SelectionPolicy:
    """How a reduction chooses between a model and its simpler nested alternative (settings
    ``model_selection``, ``selection_criterion``, ``selection_alpha``)."""

    mode: str = "simplest"
    criterion: str = "F"
    alpha: float = 0.05

    def choose(self, comparison: "NestedComparison") -> bool:
        """True when the simpler model is the one to use: the comparison kept it and the mode allows it."""
        return self.mode == "simplest" and comparison.keeps_simple


def selection_policy(settings: dict) -> SelectionPolicy:
    """The :class:`SelectionPolicy` of a reduction's settings, refusing unknown values (InputError naming the
    setting)."""
    mode = str(settings.get("model_selection", "simplest")).strip().lower()
    if mode not in POLICIES:
        raise InputError("unknown model-selection policy", field="model_selection", expected=" or ".join(POLICIES),
                         got=settings.get("model_selection"))
    crit = str(settings.get("selection_criterion", "F")).strip()
    crit = {"f": "F", "aicc": "aicc", "aic": "aicc"}.get(crit.lower(), crit)
    if crit not in CRITERIA:
        raise InputError("unknown model-selection criterion", field="selection_criterion",
                         expected=" or ".join(CRITERIA), got=settings.get("selection_criterion"))
    try:
        alpha = float(settings.get("selection_alpha", 0.05))
    except (TypeError, ValueError):
        alpha = math.nan
    if not 0.0 < alpha < 0.5:
        raise InputError("significance level out of range", field="selection_alpha", expected="a number in (0, 0.5)",
                         got=settings.get("selection_alpha"))
    return SelectionPolicy(mode, crit, alpha)


def aicc_least_squares(rss: float, n: int, k: int) -> float:
    """AICc of a least-squares fit with k fitted parameters and Gaussian errors of unknown variance (constant
    terms dropped): AICc = n ln(RSS/n) + 2K + 2K(K+1)/(n − K − 1) with K = k + 1, the variance counted as a
    parameter (Burnham & Anderson 2002, Eqs 2.13-2.14; The Book of Statistical Proofs, P309).

    Infinite when n ≤ K + 1 (the correction is undefined: too few points for the parameters).
    """
    K = k + 1
    if n <= K + 1:
        return math.inf
    rss = max(float(rss), 1e-300)
    return n * math.log(rss / n) + 2 * K + 2 * K * (K + 1) / (n - K - 1)


@dataclass
class NestedComparison:
    """Comparison of a simple model nested in a fuller one, on the same data and residual definition."""

    simple: str
    full: str
    n: int
    k_simple: int
    k_full: int
    rss_simple: float
    rss_full: float
    criterion: str
    alpha: float
    F: float
    p_value: float
    aicc_simple: float
    aicc_full: float
    kept: str  # the name of the model kept (simple or full)
    reason: str
    fits: dict = field(default_factory=dict, repr=False)  # name -> fitted object, when the comparison made them

    @property
    def keeps_simple(self) -> bool:
        return self.kept == self.simple

    @property
    def delta_aicc(self) -> float:
        """AICc(simple) − AICc(full): positive values favour the fuller model."""
        return self.aicc_simple - self.aicc_full

    def to_dict(self) -> dict:
        return {"simple": self.simple, "full": self.full, "n": self.n, "k_simple": self.k_simple,
                "k_full": self.k_full, "rss_simple": self.rss_simple, "rss_full": self.rss_full,
                "criterion": self.criterion, "alpha": self.alpha, "F": self.F, "p_value": self.p_value,
                "aicc_simple": self.aicc_simple, "aicc_full": self.aicc_full, "kept": self.kept,
                "reason": self.reason}

    def record(self, simple_used: bool, policy: str) -> dict:
        """:meth:`to_dict` with the model the reduction used and its policy (what JSON and kernel provenance
        carry)."""
        return {**self.to_dict(), "used": self.simple if simple_used else self.full, "policy": policy}

    def report(self) -> str:
        return "\n".join([
            f"[[Nested models: {self.simple} (k={self.k_simple}) within {self.full} (k={self.k_full}), n={self.n}]]",
            f"    RSS {self.rss_simple:.5g} -> {self.rss_full:.5g}; F = {self.F:.4g}, p = {self.p_value:.4g}; "
            f"AICc {self.aicc_simple:.3f} vs {self.aicc_full:.3f}",
            f"    kept: {self.kept} ({self.reason})"])


def compare_nested(rss_simple: float, k_simple: int, rss_full: float, k_full: int, n: int, *,
                   simple: str = "simple", full: str = "full", criterion: str = "F", alpha: float = 0.05,
                   fits: dict | None = None, wald: tuple[float, str] | None = None) -> NestedComparison:
    """Decide between a simple model and a fuller one it is nested in.

    Parameters
    ----------
    rss_simple, rss_full : float
        Sums of squared (weighted) residuals of the two fits on the same data.
    k_simple, k_full : int
        Numbers of fitted parameters (k_full > k_simple).
    n : int
        Number of points.
    criterion : {"F", "aicc"}
        See the module docstring.
    alpha : float
        Significance level of the F-test.
    wald : (F, label), optional
        A Wald F statistic of the restriction computed with a heteroscedasticity-robust covariance (label names
        it, e.g. "HC3"); it replaces the RSS-based F so that the test agrees with the intervals the fit reports
        (for one restriction F = t² of the dropped parameter). AICc stays RSS-based.

    Returns
    -------
    NestedComparison
        ``kept`` is the simple model unless the data reject it. Where the fuller model has no residual degrees
        of freedom (n ≤ k_full) it cannot be tested and the simple one is kept, saying so.
    """
    from scipy import stats  # heavy: loaded on first use

    if criterion not in CRITERIA:
        raise InputError("unknown model-selection criterion", field="criterion", expected=" or ".join(CRITERIA),
                         got=criterion)
    if not k_full > k_simple >= 1:
        raise ValueError("the full model must have more parameters than the simple one")
    if n <= k_simple:
        raise InputError(f"{n} point(s) cannot support even the simpler model ({k_simple} parameters)",
                         expected=f"more than {k_simple} points")
    dof = n - k_full
    drss = max(rss_simple - rss_full, 0.0)  # a nested full fit cannot be worse; guard a local-minimum full fit
    test = "F-test"
    if dof > 0 and wald is not None:
        F, test = float(wald[0]), f"{wald[1]} Wald F-test"
        p = float(stats.f.sf(F, k_full - k_simple, dof))
    elif dof > 0 and rss_full > 0:
        F = (drss / (k_full - k_simple)) / (rss_full / dof)
        p = float(stats.f.sf(F, k_full - k_simple, dof))
    elif dof > 0:
        F, p = math.inf, 0.0
    else:
        F, p = math.nan, math.nan
    a0, a1 = aicc_least_squares(rss_simple, n, k_simple), aicc_least_squares(rss_full, n, k_full)
    if dof <= 0:
        kept, why = simple, (f"the {full} model leaves no degrees of freedom ({n} points, {k_full} parameters): "
                             "it cannot be tested against the data")
    elif criterion == "F":
        if p < alpha:
            kept, why = full, f"{test} rejects the {simple} model (p = {p:.3g} < {alpha:g})"
        else:
            kept, why = simple, f"{test} does not reject the {simple} model (p = {p:.3g} ≥ {alpha:g})"
    elif not (math.isfinite(a0) and math.isfinite(a1)):
        # AICc's correction is undefined for n ≤ K + 1: it cannot judge, so the F-test (still defined) decides
        K = (k_full if not math.isfinite(a1) else k_simple) + 1
        pre = f"AICc undefined ({n} points for K = {K}, n ≤ K + 1), decided by the {test}: "
        if p < alpha:
            kept, why = full, pre + f"it rejects the {simple} model (p = {p:.3g} < {alpha:g})"
        else:
            kept, why = simple, pre + f"it does not reject the {simple} model (p = {p:.3g} ≥ {alpha:g})"
    else:
        if a0 - a1 > 2.0:
            kept, why = full, f"AICc lower by {a0 - a1:.2f} (> 2) for the {full} model"
        else:
            kept, why = simple, f"AICc of the {full} model is not lower by more than 2 ({a0 - a1:+.2f})"
    return NestedComparison(simple, full, int(n), int(k_simple), int(k_full), float(rss_simple), float(rss_full),
                            criterion, float(alpha), float(F), p, a0, a1, kept, why, dict(fits or {}))


# ---------------------------------------------------------------------------------- the three questions

def _positive_logs(y, xs: dict, what: str):
    return check_power_law_inputs(y, xs, what)


def compare_common_exponent(y, xs: dict, pair: tuple[str, str], criterion: str = "F", alpha: float = 0.05,
                            what: str = "power law") -> NestedComparison:
    """Separate exponents for the two variables in ``pair`` against one common exponent (log-linear OLS).

    Full: ln y = ln A + Σ e_k ln x_k. Simple: the exponents of ``pair`` are equal, ln y = ln A + e (ln x_a + ln x_b)
    + Σ_others e_k ln x_k. Both on log axes with the same residuals (ln y − fit), so the F-test is exact for
    log-normal scatter. Raises InputError when the full model is not identified (see
    :func:`labreduce.fits.powerlaw.fit_power_law_loglinear`), except that collinear ``pair`` variables are
    allowed here: then only the common-exponent model is identified and it is kept with that reason.
    """
    import statsmodels.api as sm  # heavy: loaded when a fit runs

    a, b = pair
    if a not in xs or b not in xs:
        raise ValueError(f"pair {pair} not among the variables {list(xs)}")
    others = [k for k in xs if k not in pair]
    ly = np.log(np.asarray(y, float))
    simple_xs = {f"{a}·{b}": np.asarray(xs[a], float) * np.asarray(xs[b], float),
                 **{k: np.asarray(xs[k], float) for k in others}}
    _positive_logs(y, simple_xs, what)
    Xs = sm.add_constant(np.column_stack([np.log(v) for v in simple_xs.values()]), has_constant="add")
    rs = sm.OLS(ly, Xs).fit()
    n = len(ly)
    names = (f"common exponent for {a} and {b}", f"separate exponents for {a} and {b}")
    try:
        _positive_logs(y, {k: np.asarray(v, float) for k, v in xs.items()}, what)
    except InputError as e:
        if "collinear" not in e.message and "single value" not in e.message:
            raise
        return NestedComparison(names[0], names[1], n, len(simple_xs) + 1, len(xs) + 1, float(rs.ssr), math.nan,
                                criterion, alpha, math.nan, math.nan, aicc_least_squares(rs.ssr, n, len(simple_xs) + 1),
                                math.nan, names[0], f"the separate exponents are not identified: {e.message}",
                                {names[0]: rs})
    Xf = sm.add_constant(np.column_stack([np.log(np.asarray(xs[k], float)) for k in xs]), has_constant="add")
    rf = sm.OLS(ly, Xf).fit()
    return compare_nested(float(rs.ssr), Xs.shape[1], float(rf.ssr), Xf.shape[1], n, simple=names[0],
                          full=names[1], criterion=criterion, alpha=alpha, fits={names[0]: rs, names[1]: rf})


@dataclass
class ThresholdFit:
    """Least-squares power law with an optional threshold term: y = A Π (x_k/ref_k)^e_k − b (b = 0 when not
    fitted); with ``common`` = (a, b) the two exponents are one parameter (e_a = e_b)."""

    A: float
    b: float
    exponents: dict
    rss: float
    n: int
    k: int
    success: bool
    refs: dict = field(default_factory=dict)
    common: tuple | None = None  # (a, b): e_b tied to e_a
    with_threshold: bool = False

    def predict(self, **x):
        y = np.full(np.shape(next(iter(x.values()))), self.A, float)
        for k, e in self.exponents.items():
            y = y * (np.asarray(x[k], float) / self.refs.get(k, 1.0)) ** e
        return y - self.b


def _fit_threshold_power_law(y, xs, refs, weights, with_threshold: bool, start=None,
                             common: tuple[str, str] | None = None) -> ThresholdFit:
    """Nonlinear least squares (lmfit, Levenberg-Marquardt) of y = A Π (x_k/ref_k)^e_k − b on the original scale.

    Residuals (y − prediction)·w with w = ``weights`` (1/σ) or 1; ``with_threshold`` False fixes b = 0; ``common``
    = (a, b) ties e_b to e_a (lmfit ``expr``), the common-exponent model, one parameter fewer. The RSS is that of
    the weighted residuals (unweighted: in the units of y²), so every model of one question shares one residual
    definition. ``start`` (a ThresholdFit) gives the starting values; a common exponent starts at the mean of the
    start's two exponents.
    """
    import lmfit  # heavy: loaded when a fit runs

    y = np.asarray(y, float)
    xr = {k: np.asarray(v, float) / refs[k] for k, v in xs.items()}
    s = float(np.median(np.abs(y))) or 1.0
    w = np.ones_like(y) if weights is None else np.asarray(weights, float) * s  # residuals in y/s units
    p = lmfit.Parameters()
    p.add("A", value=(start.A / s) if start else float(np.max(y / s)), min=0)
    e0 = {k: (start.exponents[k] if start else 1.0) for k in xs}
    if common:
        e0[common[0]] = e0[common[1]] = 0.5 * (e0[common[0]] + e0[common[1]])
    for k in xs:
        if common and k == common[1]:
            p.add(f"e_{k}", expr=f"e_{common[0]}")
        else:
            p.add(f"e_{k}", value=e0[k])
    p.add("b", value=(start.b / s) if (start and with_threshold) else 0.0, vary=with_threshold)

    def resid(par):
        pred = par["A"].value * np.prod([xr[k] ** par[f"e_{k}"].value for k in xs], axis=0) - par["b"].value
        return (y / s - pred) * w

    # a misspecified threshold law drifts towards its boundary x → 0, A, b → ∞ (A (1 + x ln z) − b, a line in
    # ln z) without converging: cap the evaluations (the RSS there changes by < 0.1 % in the tests' cases)
    out = lmfit.minimize(resid, p, method="leastsq", nan_policy="omit", max_nfev=3000)
    r = resid(out.params)
    return ThresholdFit(A=float(out.params["A"].value) * s, b=float(out.params["b"].value) * s,
                        exponents={k: float(out.params[f"e_{k}"].value) for k in xs},
                        rss=float(np.sum(r ** 2)) * (1.0 if weights is not None else s * s), n=len(y),
                        k=len(xs) + 1 + int(with_threshold) - int(bool(common)), success=bool(out.success),
                        refs=dict(refs), common=tuple(common) if common else None,
                        with_threshold=bool(with_threshold))


def _loglinear_start(y, xs, refs, what):
    pos = y > 0
    ll = fit_power_law_loglinear(y[pos], {k: v[pos] / refs[k] for k, v in xs.items()}, what=what)
    return ThresholdFit(ll.prefactor, 0.0, ll.exponents, math.nan, len(y), len(xs) + 1, True, dict(refs))


THRESHOLD_NAMES = ("power law without threshold", "power law with threshold")


def compare_threshold(y, xs: dict, weights=None, refs: dict | None = None, criterion: str = "F",
                      alpha: float = 0.05, what: str = "power law") -> NestedComparison:
    """Power law with a threshold term, y = A Π (x_k/ref_k)^e_k − b, against the pure power law (b = 0).

    Both are fitted by nonlinear least squares (lmfit) on the original scale, with residuals multiplied by
    ``weights`` (1/σ) if given; the pure law starts from the log-linear fit and the threshold law from the pure
    law, so the fuller fit cannot end worse than the simpler one by a bad start. Points with y ≤ 0 are allowed
    (a threshold law can predict them) but the pure law's log-linear start uses only y > 0.
    """
    y = np.asarray(y, float)
    xs = {k: np.asarray(v, float) for k, v in xs.items()}
    refs = refs or {k: float(np.median(v)) for k, v in xs.items()}
    start = _loglinear_start(y, xs, refs, what)
    if len(y) <= len(xs) + 2:
        raise InputError(f"{what}: {len(y)} point(s) cannot test a threshold term ({len(xs) + 2} parameters)",
                         expected=f"more than {len(xs) + 2} points")
    pure = _fit_threshold_power_law(y, xs, refs, weights, False, start)
    thr = _fit_threshold_power_law(y, xs, refs, weights, True, pure)
    names = THRESHOLD_NAMES
    return compare_nested(pure.rss, pure.k, thr.rss, thr.k, len(y), simple=names[0], full=names[1],
                          criterion=criterion, alpha=alpha, fits={names[0]: pure, names[1]: thr})


def common_exponent_names(pair: tuple[str, str]) -> tuple[str, str]:
    a, b = pair
    return f"common exponent for {a} and {b}", f"separate exponents for {a} and {b}"


def compare_common_exponent_nls(y, xs: dict, pair: tuple[str, str], weights=None, refs: dict | None = None,
                                with_threshold: bool = False, criterion: str = "F", alpha: float = 0.05,
                                what: str = "power law", full_fit: ThresholdFit | None = None) -> NestedComparison:
    """Separate exponents for the two variables in ``pair`` against one common exponent, within one power-law
    family (with or without the threshold term b), by the same weighted NLS as :func:`compare_threshold`.

    Full: y = A Π (x_k/ref_k)^e_k − b; simple: the same with e_a = e_b (lmfit ``expr``). Both on the original
    scale with residuals (y − fit)·weights, the residual definition of the threshold question, so the two
    questions can be asked one after the other (Seber & Wild 1989, §5.3: the F-test is approximate for a
    nonlinear model). The common-exponent fit starts from the log-linear fit of y against x_a·x_b; the separate
    one from the common fit, so the fuller fit cannot end worse by a bad start; ``full_fit``, a fit of the full
    model already made (step 1's), is used instead when it is already no worse than the common fit, and otherwise
    when it is better than the refit.

    Where the pair's variables are collinear on log axes or one takes a single value, only the common exponent is
    identified: it is kept with that reason (no F, p). Raises InputError when even it is not identified.
    """
    a, b = pair
    if a not in xs or b not in xs:
        raise ValueError(f"pair {pair} not among the variables {list(xs)}")
    y = np.asarray(y, float)
    xs = {k: np.asarray(v, float) for k, v in xs.items()}
    refs = refs or {k: float(np.median(v)) for k, v in xs.items()}
    names = common_exponent_names(pair)
    n = len(y)
    k_full = len(xs) + 1 + int(with_threshold)
    if n <= k_full - 1:
        raise InputError(f"{what}: {n} point(s) cannot test a common exponent ({k_full} parameters)",
                         expected=f"more than {k_full - 1} points")
    # the common-exponent model is a power law of x_a·x_b: start from its log-linear fit
    prod = {f"{a}·{b}": xs[a] * xs[b], **{k: v for k, v in xs.items() if k not in pair}}
    prod_refs = {f"{a}·{b}": refs[a] * refs[b], **{k: refs[k] for k in xs if k not in pair}}
    ll = _loglinear_start(y, prod, prod_refs, what)
    e = ll.exponents[f"{a}·{b}"]
    start = ThresholdFit(ll.A, 0.0, {k: (e if k in pair else ll.exponents[k]) for k in xs}, math.nan, n,
                         k_full - 1, True, dict(refs))
    simple = _fit_threshold_power_law(y, xs, refs, weights, with_threshold, start, common=pair)
    try:
        check_identifiable(xs, what)
    except InputError as err:
        if "collinear" not in err.message and "single value" not in err.message:
            raise
        return NestedComparison(names[0], names[1], n, simple.k, k_full, simple.rss, math.nan, criterion, alpha,
                                math.nan, math.nan, aicc_least_squares(simple.rss, n, simple.k), math.nan, names[0],
                                f"the separate exponents are not identified: {err.message}", {names[0]: simple})
    if full_fit is not None and full_fit.rss <= simple.rss:
        full = full_fit  # already no worse than the nested simple fit: no need to refit from its start
    else:
        full = _fit_threshold_power_law(y, xs, refs, weights, with_threshold, simple)
        if full_fit is not None and full_fit.rss < full.rss:
            full = full_fit
    return compare_nested(simple.rss, simple.k, full.rss, full.k, n, simple=names[0], full=names[1],
                          criterion=criterion, alpha=alpha, fits={names[0]: simple, names[1]: full})


def compare_intercept(x, y, weights=None, criterion: str = "F", alpha: float = 0.05,
                      what: str = "straight line", cov_type: str = "nonrobust") -> NestedComparison:
    """Straight line with intercept, y = c x − b, against a line through the origin (b = 0); (weighted) OLS.

    The unification lines of the cyclone (Fig 4-13) and impact (Eq 3-14) data: a line through the origin means
    no transition velocity (any impact energy breaks particles). With a robust ``cov_type`` (e.g. ``"HC3"``, what
    the impact fit reports its intervals with) the F statistic is the robust Wald one, (b / se_HC3(b))², so the test
    and the interval of b agree; otherwise the classical RSS F-test.
    """
    import statsmodels.api as sm  # heavy: loaded when a fit runs

    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 3 or np.ptp(x) == 0:
        raise InputError(f"{what}: needs at least three points with distinct x", expected="3 or more distinct x")
    w = np.ones_like(x) if weights is None else np.asarray(weights, float)
    r0 = sm.WLS(y, x[:, None], weights=w).fit()
    r1 = sm.WLS(y, sm.add_constant(x, has_constant="add"), weights=w).fit()
    wald = None
    if cov_type != "nonrobust" and len(x) > 2:
        rr = sm.WLS(y, sm.add_constant(x, has_constant="add"), weights=w).fit(cov_type=cov_type)
        wald = (float((rr.params[0] / rr.bse[0]) ** 2), cov_type)
    names = ("line through the origin", "line with intercept")
    return compare_nested(float(r0.ssr), 1, float(r1.ssr), 2, len(x), simple=names[0], full=names[1],
                          criterion=criterion, alpha=alpha, fits={names[0]: r0, names[1]: r1}, wald=wald)


def select_line_through_origin(line, policy: SelectionPolicy, cov_type: str = "nonrobust",
                               what: str = "straight line"):
    """The straight line the data support: ``line`` (y = c x − b) or the nested line through the origin.

    The intercept is tested by :func:`compare_intercept` on ``line``'s own weights and ``cov_type`` errors (with
    robust errors the Wald F, so the test agrees with the interval of b the fit reports). Where ``policy.choose``
    keeps the simpler line, it is refitted through the origin with the same weights and errors. Used by the impact
    breakability line and the cyclone unification line.

    Returns
    -------
    (used, comparison)
        ``used`` is ``line`` or the line through the origin (a :class:`labreduce.fits.linear.LineFit` with
        ``through_origin`` True); ``comparison`` is None when the test cannot be made (fewer than three points).
    """
    w = line.weights if line.weighted else None
    try:
        cmp = compare_intercept(line.x, line.y, weights=w, criterion=policy.criterion, alpha=policy.alpha,
                                what=what, cov_type=cov_type)
    except InputError:
        return line, None
    if not policy.choose(cmp):
        return line, cmp
    used = fit_line(line.x, line.y, weights=w, what=what, cov_type=cov_type, through_origin=True)
    if line.method not in ("OLS", "WLS"):  # a bare estimator name already reads "OLS through the origin"
        used.method = f"{line.method}, through the origin"
    used.notes = list(line.notes) + [f"intercept dropped: {cmp.reason}"]
    return used, cmp


@dataclass
class ComponentSelection:
    """Fewest mixture components not rejected: a chain of K−1 against K comparisons by AICc."""

    comparisons: list[NestedComparison]
    n_components: int
    reason: str

    def to_dict(self) -> dict:
        return {"n_components": self.n_components, "reason": self.reason,
                "comparisons": [c.to_dict() for c in self.comparisons]}

    def report(self) -> str:
        return "\n".join([f"[[Mixture components: {self.n_components} kept ({self.reason})]]"]
                         + [c.report() for c in self.comparisons])


def compare_mixture_components(candidates, criterion: str = "aicc") -> ComponentSelection:
    """Walk K = 1, 2, … over fitted mixtures (objects with ``n_components``, ``rss``, ``n``, ``n_params``, e.g.
    :class:`labreduce.fits.mixture.MixtureFit` or ``MixtureSelection.candidates``) and keep the first K that the
    next one does not improve on (AICc by default: K − 1 is a boundary case of K, see the module docstring)."""
    cands = sorted(candidates, key=lambda c: c.n_components)
    if not cands:
        raise InputError("no mixture candidates to compare", expected="fits with 1, 2, ... components")
    comps = []
    for a, b in zip(cands[:-1], cands[1:]):
        c = compare_nested(a.rss, a.n_params, b.rss, b.n_params, a.n, simple=f"{a.n_components} component(s)",
                           full=f"{b.n_components} components", criterion=criterion, fits={"simple": a, "full": b})
        comps.append(c)
        if c.keeps_simple:
            return ComponentSelection(comps, a.n_components, c.reason)
    last = cands[-1].n_components
    return ComponentSelection(comps, last, "every added component was supported" if comps else "only one candidate")


def jet_power_law_comparisons(table, sigma=None, u_ref: float = 55.0, d_ref: float = 0.005,
                              policy: SelectionPolicy | None = None) -> dict:
    """The two nested questions of the jet power law, asked one after the other on a table of steady jet rates
    (columns ``u_jet_m_s``, ``d_or_m``, ``R_jet_per_s``, as :func:`labreduce.kinds.jet.reduction.jet_power_law_fits`
    takes), both by NLS on the original scale with residuals weighted by 1/σ (``sigma``: the rates' standard
    errors; unweighted without), i.e. one residual definition:

    1. ``threshold``: Ṙ = A (u/u_ref)^x (d/d_ref)^y − b against b = 0 (separate exponents);
    2. ``common_exponent``: x = y against separate x, y, *within the family step 1 keeps* (with the threshold term
       unless ``policy`` uses the pure law; without ``policy``, the family the data keep; when step 1 cannot be
       decided, the thesis's family with the threshold).

    ``policy`` (a :class:`SelectionPolicy`) gives the criterion and α (default F, 0.05) and, with mode "full",
    asks step 2 within the threshold family the full model uses. Each value is a :class:`NestedComparison` or,
    when it cannot be decided, the InputError's message; ``common_exponent_family`` names the family of step 2.
    """
    policy = policy or SelectionPolicy()
    ok = np.isfinite(table["R_jet_per_s"]).to_numpy()
    t = table[ok]
    R = t["R_jet_per_s"].to_numpy(float)
    xs = {"u_jet": t["u_jet_m_s"].to_numpy(float), "d_or": t["d_or_m"].to_numpy(float)}
    refs = {"u_jet": u_ref, "d_or": d_ref}
    out: dict = {}
    w = None if sigma is None else 1.0 / np.asarray(sigma, float)[ok]
    try:
        out["threshold"] = compare_threshold(R, xs, weights=w, refs=refs, criterion=policy.criterion,
                                             alpha=policy.alpha, what="jet power law")
    except InputError as e:
        out["threshold"] = e.message
    thr = out["threshold"]
    with_threshold = not (isinstance(thr, NestedComparison) and policy.choose(thr))
    full_fit = thr.fits.get(THRESHOLD_NAMES[int(with_threshold)]) if isinstance(thr, NestedComparison) else None
    out["common_exponent_family"] = THRESHOLD_NAMES[int(with_threshold)]
    try:
        out["common_exponent"] = compare_common_exponent_nls(
            R, xs, ("u_jet", "d_or"), weights=w, refs=refs, with_threshold=with_threshold,
            criterion=policy.criterion, alpha=policy.alpha, what="jet power law", full_fit=full_fit)
    except InputError as e:
        out["common_exponent"] = e.message
    return out
