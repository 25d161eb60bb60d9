"""The result of a cyclone reduction: :class:`CycloneResult` (passes, tests, power indices, the unification line
and the cyclone kernel) and :class:`CycloneUnificationFit`, the line R = c_cyc X − b_cyc of Fig 4-13 (Eqs 4-3,
4-4), each owning its tables, JSON, report and kernel entries."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from labreduce.core.errors import InputError
from labreduce.core.result import ReductionResult
from labreduce.fits.linear import LineFit
from labreduce.fits.modelselect import NestedComparison
from labreduce.fits.powerlaw import PowerLawFit
from labreduce.kinds.cyclone.figures import cyclone_figures
from labreduce.kinds.cyclone.report import cyclone_report_sections
from labreduce.physics.cyclone import (LUMP_EXPONENTS, THESIS_EXPONENTS, inlet_pipe_A, inlet_pipe_B,
                                       inlet_pipe_particle_velocity, transition_velocity)

#: Estimators of the unification line (setting ``fit_weighting``): the thesis's OLS; WLS with the variance of each
#: test's mean over its passes; FGLS for a relative scatter of R (as the impact breakability line).
FIT_WEIGHTINGS = ("ols", "passes", "relative")
#: Standard errors of the unification line (setting ``fit_errors``); "auto": the estimator's own (see
#: :func:`unification_errors`).
FIT_ERRORS = ("auto", "nonrobust", "HC3")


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



@dataclass
class CycloneUnificationFit:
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

    line: LineFit  # R = slope·X + intercept: c_cyc = slope, b_cyc = −intercept
    breakability: float
    exponents: dict
    full: "CycloneUnificationFit | None" = None  # the line with intercept, when this one is the simpler one kept
    selection: NestedComparison | None = None
    policy: str | None = None  # the model_selection mode that chose this line; None: not selected (a bare fit)
    weighting: str = "ols"  # setting fit_weighting: ols | passes | relative
    cov_type: str = "nonrobust"  # the errors of the line and of the intercept test (HC3: robust Wald F)

    @property
    def c_cyc(self) -> float:
        """Cyclone attrition index, the slope of the line [kg s/m² for the Eq 4-3 exponents]."""
        return self.line.slope

    @property
    def b_cyc(self) -> float:
        """Magnitude of the negative intercept [-]."""
        return self.line.threshold

    @property
    def c_cyc_se(self) -> float:
        return self.line.slope_se

    @property
    def b_cyc_se(self) -> float:
        return self.line.intercept_se

    @property
    def c_cyc_ci(self) -> tuple[float, float]:
        return self.line.slope_ci

    @property
    def b_cyc_ci(self) -> tuple[float, float]:
        return self.line.threshold_ci

    @property
    def covariance(self) -> np.ndarray:
        """Covariance of (c_cyc, b_cyc): the line's (intercept, slope) one reordered, the sign of b flipped; the
        b_cyc row and column are 0 for a line through the origin."""
        return self.line.slope_threshold_covariance

    @property
    def method(self) -> str:
        """The estimator that fitted the line, in words (e.g. "OLS", "FGLS, var(R) = s0² + c²·R̂² ..., HC3 errors")."""
        return self.line.method

    @property
    def through_origin(self) -> bool:
        """True when b_cyc is fixed at 0 (the line through the origin of the model selection)."""
        return self.line.through_origin

    @property
    def unification_full(self) -> "CycloneUnificationFit":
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
        from scipy import stats  # heavy optional dependency: loaded when an interval is asked for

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



def kernel_table_rows(u: CycloneUnificationFit, u0: dict | None) -> list[dict]:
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
    unification : CycloneUnificationFit or None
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
    unification: CycloneUnificationFit | None = None
    schumann: pd.DataFrame | None = None
    schumann_fits: list = field(default_factory=list)
    material: str = ""
    geometry: dict = field(default_factory=dict)

    def inlet_pipe_table(self) -> pd.DataFrame:
        """Particle to gas velocity ratio at the end of the inlet pipe per size cut (Eqs 4-59 to 4-61), at the
        geometry's pipe length and at L_max = 1 m: the entrance effect the thesis suspects behind the size index."""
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
    def unification_full(self) -> CycloneUnificationFit | None:
        """The line with intercept (thesis form) whichever line the selection kept (None when none was fitted)."""
        return None if self.unification is None else self.unification.unification_full

    def _u0_table(self, u: CycloneUnificationFit) -> tuple[dict, dict] | tuple[None, None]:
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
        return cyclone_figures(self)

    def report_sections(self) -> list:
        return cyclone_report_sections(self, self.figures())

    @property
    def unification_cov_type(self) -> str:
        """The covariance type of the unification line's errors for this result's settings
        (:func:`unification_errors`)."""
        return unification_errors(self.settings["fit_weighting"], self.settings["fit_errors"])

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

