"""The result of an impact reduction: :class:`ImpactResult` (runs, breakability fits, angle, fatigue and Schumann
tables) and :class:`BreakabilityFit`, each owning its tables, JSON, report sections, figures and kernels."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from labreduce.core.io import clean_json
from labreduce.core.result import ReductionResult
from labreduce.fits.linear import LineFit
from labreduce.fits.modelselect import NestedComparison
from labreduce.kinds.impact.figures import impact_figures
from labreduce.kinds.impact.report import impact_report_sections, no_transition_text
from labreduce.physics.breakage import representative_size
from labreduce.physics.impact import transition_velocity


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
        return self.line.threshold  # a fixed zero intercept reads 0, not -0

    @property
    def b_sp_ci(self) -> tuple[float, float]:
        return self.line.threshold_ci

    @property
    def transition_defined(self) -> bool:
        return self.b_sp > 0 and self.slope > 0

    def v_p0(self, theta_deg: float = 90.0) -> dict[str, float | None]:
        out = {}
        for lo, hi in self.cuts:
            d = float(representative_size(lo, hi, self.size_method)) * 1e-6
            v = float(transition_velocity(self.slope, self.b_sp, self.density, d, np.deg2rad(theta_deg)))
            out[f"{lo:g}-{hi:g}"] = v if self.transition_defined and np.isfinite(v) else None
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
                lines.append(f"    v_p0({cut} µm) = " + (no_transition_text(f) if v is None else f"{v:.3f} m s⁻¹"))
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


    def figures(self) -> dict:
        # built once per result: the PNG outputs and the PDF report draw the same Figure objects
        cached = getattr(self, "_figure_cache", None)
        if cached is None:
            cached = self._figure_cache = impact_figures(self)
        return dict(cached)

    def report_sections(self) -> list:
        return impact_report_sections(self, self.figures())

    def summary_rows(self) -> list[dict]:
        out = []
        for f in self.fits:
            out.append({"experiment": "impact", "material": f.material, "condition": "washed" if f.washed else
                        "non-washed", "n": f.line.n, "quantity": "αH/K_c²", "value": f.slope, "unit": "m^2/J",
                        "ci95_lo": f.line.slope_ci[0], "ci95_hi": f.line.slope_ci[1]})
            out.append({"experiment": "impact", "material": f.material, "condition": "washed" if f.washed else
                        "non-washed", "n": f.line.n,
                        "quantity": "b_sp (0: model selection)" if f.through_origin else "b_sp", "value": f.b_sp,
                        "unit": "", "ci95_lo": None if f.through_origin else f.b_sp_ci[0],
                        "ci95_hi": None if f.through_origin else f.b_sp_ci[1]})
        return out

    def kernels(self) -> list[dict]:
        out = []
        for f in self.fits:
            if not f.washed:
                continue  # dusty material: the line is not the particle's breakability
            g = self.runs[(self.runs["material"] == f.material) & self.runs["in_fit"] & (self.runs["washed"] == f.washed)]
            cov = f.line.covariance  # (intercept, slope); b_sp = −intercept
            if f.through_origin:  # b_sp fixed at 0 by the model selection: not a fitted parameter
                b_sp = {"value": 0.0, "unit": "dimensionless", "source": f"model selection ({f.selection.reason})"}
                covariance = {"names": ["alpha_H_Kc2"], "matrix": [[float(cov[1, 1])]]}
            else:
                b_sp = {"value": f.b_sp, "unit": "dimensionless", "source": "fit"}
                covariance = {"names": ["alpha_H_Kc2", "b_sp"],
                              "matrix": [[float(cov[1, 1]), float(-cov[0, 1])], [float(-cov[0, 1]), float(cov[0, 0])]]}
            entry = {
                "type": "single_particle", "material": f.material, "equation": "Eq 3-13/3-14 (4-45/4-46 inclined)"
                + (", line through the origin" if f.through_origin else ""),
                "parameters": {"alpha_H_Kc2": {"value": f.slope, "unit": "m^2/J", "source": "fit"}, "b_sp": b_sp,
                               "rho_p": {"value": f.density, "unit": "kg/m^3"}},
                "covariance": covariance,
                "validity": {"v_p": {"min": float(g["velocity_m_s"].min()), "max": float(g["velocity_m_s"].max()),
                                     "unit": "m/s"},
                             "d_p": {"min": float(g["feed_lo_um"].min()), "max": float(g["feed_hi_um"].max()),
                                     "unit": "um"},
                             "theta": {"min": float(g["angle_deg"].min()), "max": float(g["angle_deg"].max()),
                                       "unit": "deg"}},
                "source": "fit", "notes": f"{f.line.method} of {f.r_definition} against X, n = {f.line.n}, "
                                          f"R² = {f.line.r2:.4f}"}
            if f.selection is not None:
                entry["provenance"] = {"model_selection": f.selection_dict()}
            out.append(entry)
        return out
