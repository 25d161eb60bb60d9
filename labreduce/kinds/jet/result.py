"""The result of a jet reduction: :class:`JetResult` (one experiment) owns its tables, figures, report sections,
kernels, summary rows and JSON; :class:`JetCampaign` (all experiments of a folder) joins them and adds the PBM
validation against the bed PSDs when the folder has them.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.result import ReductionResult
from labreduce.kinds.jet import figures, report
from labreduce.kinds.jet.design import Setup
from labreduce.kinds.jet.fits import JetUnificationFit, exponents_fitted
from labreduce.kinds.jet.steady import air_jet_index_5h, percent_loss_per_hour
from labreduce.kinds.jet.validation import validate
from labreduce.pbm import from_kernel_set, thesis_kernels
from labreduce.physics import jet as fj


def _iso(t):
    if t is None or (isinstance(t, float) and t != t) or pd.isna(t):
        return None
    return pd.Timestamp(t).isoformat()


def _f(v):
    if v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if np.isfinite(v) else None


def _fit_json(f) -> dict | None:
    return None if f is None else f.to_dict()


@dataclass
class JetResult(ReductionResult):
    """Everything one jet experiment reduces to (one workbook)."""

    setup: Setup = None
    intervals: pd.DataFrame = None
    segments: pd.DataFrame = None
    R_bb: float = float("nan")
    R_bb_se: float = float("nan")
    R_bb_n: int = 0
    jet_table: pd.DataFrame = None
    fits: dict = field(default_factory=dict)
    unification: JetUnificationFit | None = None
    conditions: pd.DataFrame = None
    checks: pd.DataFrame = None
    derived: dict = field(default_factory=dict)
    curve: object = None  # FluidisationCurve
    curve_data: pd.DataFrame = None
    t0: pd.Timestamp = None
    name: str = ""
    sensitivity: pd.DataFrame = None

    def u_jet0_table(self) -> dict:
        """u_jet,0 and its standard error at each orifice of the jet conditions, keyed by d_or in mm."""
        if self.unification is None:
            return {}
        ds = sorted(set(self.jet_table["d_or_m"].round(9))) if self.jet_table is not None else []
        out = {}
        for d in ds:
            u0, se = self.unification.u_jet0(d)
            out[f"{d * 1e3:g}"] = {"value": u0, "se": se, "d_or_mm": d * 1e3}
        return out

    def to_json(self) -> dict:
        """The JSON document of one jet experiment (keys as issue #5 lists them, plus settings and flags)."""
        basis = self.settings["bed_mass_basis"]
        iv = self.intervals
        intervals = [{"t_start": _iso(a.t_start), "t_end": _iso(a.t_end), "rate_per_s": _f(a.rate_per_s),
                      "bed_mass_kg": _f(a.bed_mass_kg), "e_percent": _f(a.e_percent), "segment": int(a.segment),
                      "dm_g": _f(a.dm_kg * 1e3), "steady": bool(a.steady), "bed_mass_basis": basis}
                     for a in iv.itertuples()]
        segments = []
        for s in self.segments.to_dict("records"):
            segments.append({"segment": s["segment"], "phase": s["phase"], "u_jet_m_s": _f(s["u_jet_m_s"]),
                             "d_or_mm": _f(s["d_or_mm"]), "steady": bool(s["steady"]),
                             "steady_from": _iso(s["steady_from"]), "rate_per_s": _f(s["rate_per_s"]),
                             "rate_se_per_s": _f(s["rate_se_per_s"]), "n_window": int(s["n_window"]),
                             "t_start": _iso(s["t_start"]), "t_end": _iso(s["t_end"]),
                             "last_rates_per_s": s["last_rates_per_s"], "reason": s["reason"] or None,
                             "percent_loss_per_h": _f(percent_loss_per_hour(s["rate_per_s"]))
                             if s["rate_per_s"] is not None else None, "bed_mass_basis": basis})
        rjet = [{"u_jet_m_s": _f(a.u_jet_m_s), "d_or_mm": _f(a.d_or_mm), "steady": bool(a.steady),
                 "R_tot_per_s": _f(a.R_tot_per_s), "R_tot_se": _f(a.R_tot_se), "R_jet_per_s": _f(a.R_jet_per_s),
                 "R_jet_se": _f(a.R_jet_se), "n": int(a.n), "segments": list(a.segments),
                 "R_tot_percent_loss_per_h": _f(percent_loss_per_hour(a.R_tot_per_s)),
                 "R_tot_air_jet_index_5h_percent": _f(air_jet_index_5h(a.R_tot_per_s))}
                for a in self.jet_table.itertuples()]
        pl = {"loglinear": _fit_json(self.fits.get("loglinear")), "nls": _fit_json(self.fits.get("nls")),
              "offset_nls": _fit_json(self.fits.get("offset_nls")), "u_ref_m_s": _f(self.fits.get("u_ref")),
              "d_ref_mm": _f(self.fits.get("d_ref") * 1e3) if self.fits.get("d_ref") else None,
              "model_selection": self.fits["selection"].to_dict() if self.fits.get("selection") else {},
              "kept": _fit_json(self.fits.get("kept"))}
        if self.unification is not None:
            u = self.unification.to_dict()
            kernel = {"c_jet": u["c_jet"], "c_jet_unit": u["c_jet_unit"], "c_jet_se": u["c_jet_se"],
                      "c_jet_ci95": u["c_jet_ci95"], "b_jet": u["b_jet_per_s"], "b_jet_se": u["b_jet_se"],
                      "b_jet_ci95": u["b_jet_ci95"], "x": u["x"], "y": u["y"], "X0": u["X0"],
                      "alpha_H_Kc2": self.setup.alpha_H_Kc2, "rho_p": self.setup.rho_p, "line": u,
                      "u_jet0_m_s": {k: {"value": _f(v["value"]), "se": _f(v["se"])}
                                     for k, v in self.u_jet0_table().items()},
                      "through_origin": self.unification.through_origin,
                      "model": self.fits["selection"].used if self.fits.get("selection") else None}
            if self.unification.through_origin:
                kernel["transition_velocity"] = "none: b_jet = 0 by model selection (no transition velocity)"
        else:
            kernel = {"c_jet": None, "b_jet": None, "x": None, "y": None, "u_jet0_m_s": {}}
        checks = [{k: (_f(v) if isinstance(v, (float, np.floating)) else v) for k, v in rec.items()}
                  for rec in self.checks.to_dict("records")]
        conds = [{k: _f(v) for k, v in rec.items()} for rec in self.conditions.to_dict("records")]
        bb_rate = self.R_bb
        return {"experiment": getattr(self, "name", None), "material": self.setup.material,
                "intervals": intervals, "segments": segments, "R_bb_per_s": _f(self.R_bb), "R_bb_se": _f(self.R_bb_se),
                "R_bb_n": int(self.R_bb_n), "R_jet": rjet, "power_law": pl, "kernel": kernel, "design_checks": checks,
                "conditions": conds, "derived": {k: _f(v) for k, v in self.derived.items()},
                "u_mf_curve": self.curve.to_dict() if self.curve is not None else None,
                "indices": {"R_bb_percent_loss_per_h": _f(percent_loss_per_hour(bb_rate)),
                            "R_bb_air_jet_index_5h_percent": _f(air_jet_index_5h(bb_rate)),
                            "fines_cut_um": self.setup.d_p_inf * 1e6, "mass_basis": self.settings["bed_mass_basis"],
                            "time_window": "steady windows of the porous-base segments used for R_bb",
                            "note": "Eq 5-10 counts fines < 45 µm; here the fines are the filter catch, i.e. particles "
                                    f"elutriated at u_sup (cut ≈ d_p,inf = {self.setup.d_p_inf * 1e6:g} µm). The AJI is the "
                                    "steady-state equivalent of Eq 5-9 (5 h), not the ASTM D5757 test."},
                "sensitivity": None if self.sensitivity is None else [
                    {k: (_f(v) if isinstance(v, (float, np.floating)) else v) for k, v in rec.items()}
                    for rec in self.sensitivity.to_dict("records")],
                "settings": self.settings, "flags": [f.to_dict() for f in self.flags]}

    def tables(self, prefix: str = "") -> dict:
        """The CSV tables: intervals, segments, jet rates, conditions, design checks, the sensitivity table."""
        iv = self.intervals.drop(columns=["i_end"]).copy()
        sg = self.segments.copy()
        sg["last_rates_per_s"] = sg["last_rates_per_s"].map(lambda v: " ".join(f"{x:.4g}" for x in v))
        jt = self.jet_table.copy()
        jt["segments"] = jt["segments"].map(lambda v: " ".join(map(str, v)))
        out = {prefix + "intervals": iv, prefix + "segments": sg, prefix + "jet_rates": jt,
               prefix + "conditions": self.conditions, prefix + "design_checks": self.checks}
        if self.sensitivity is not None:
            out[prefix + "steady_state_sensitivity"] = self.sensitivity
        return out

    def figures(self, prefix: str = "") -> dict:
        """Loss rate, jet power law, unification line and fluidisation curve (those there are data for)."""
        figs = {prefix + "loss_rate": figures.figure_rates(self)}
        if self.fits.get("offset_nls") is not None or self.fits.get("loglinear") is not None:
            figs[prefix + "jet_power_law"] = figures.figure_power_law(self)
        if self.unification is not None:
            figs[prefix + "unification"] = figures.figure_unification(self)
        if self.curve is not None:
            figs[prefix + "fluidisation_curve"] = figures.figure_curve(self)
        return figs

    def report_sections(self, named: bool = False) -> list:
        """Methods, loss rates, fits and design checks (section titles prefixed with the name when ``named``)."""
        return report.experiment_sections(self, named)

    def report_lines(self) -> list[str]:
        """Plain-text summary lines of this experiment."""
        return report.experiment_text(self)

    def summary_rows(self) -> list[dict]:
        """Rows of the campaign summary: R_bb, c_jet, b_jet, u_jet,0 per orifice and the kept exponents."""
        base = {"experiment": "jet", "material": self.setup.material}
        rows = [{**base, "condition": "porous base", "n": self.R_bb_n, "quantity": "R_bb", "value": _f(self.R_bb),
                 "unit": "1/s", "ci95_lo": _f(self.R_bb - 1.96 * self.R_bb_se),
                 "ci95_hi": _f(self.R_bb + 1.96 * self.R_bb_se)}]
        u = self.unification
        if u is not None:
            rows.append({**base, "condition": f"x = {u.x:g}, y = {u.y:g}", "n": u.line.n, "quantity": "c_jet",
                         "value": u.c_jet, "unit": u.c_jet_unit(), "ci95_lo": u.line.slope_ci[0],
                         "ci95_hi": u.line.slope_ci[1]})
            rows.append({**base, "condition": f"x = {u.x:g}, y = {u.y:g}" + (", b_jet = 0 by model selection"
                                                                              if u.through_origin else ""),
                         "n": u.line.n, "quantity": "b_jet", "value": u.b_jet, "unit": "1/s",
                         "ci95_lo": None if u.through_origin else -u.line.intercept_ci[1],
                         "ci95_hi": None if u.through_origin else -u.line.intercept_ci[0]})
            for k, v in ({} if u.through_origin else self.u_jet0_table()).items():
                rows.append({**base, "condition": f"d_or = {k} mm", "n": u.line.n, "quantity": "u_jet0",
                             "value": _f(v["value"]), "unit": "m/s", "ci95_lo": _f(v["value"] - 1.96 * v["se"]),
                             "ci95_hi": _f(v["value"] + 1.96 * v["se"])})
        f = self.fits.get("kept", self.fits.get("offset_nls"))
        if f is not None:
            cond = "offset power law" if (f.with_threshold and not f.common) else f.model
            for k in ("x", "y"):
                rows.append({**base, "condition": cond, "n": f.n, "quantity": k, "value": getattr(f, k),
                             "unit": "", "ci95_lo": f.ci[k][0], "ci95_hi": f.ci[k][1]})
        return rows

    def kernels(self) -> list[dict]:
        """Kernel-file entries: the jet kernel (Eq 5-25 / 6-43) and the bubbling-bed kernel (Eq 6-54)."""
        out = []
        jt = self.jet_table[np.isfinite(self.jet_table["R_jet_per_s"])]
        u = self.unification
        tdh_ok = not any(fl.kind == "design" and "TDH" in fl.where for fl in self.flags)
        if u is not None:
            sel = self.fits.get("selection")
            cov = u.line.covariance  # (intercept, slope); b_jet = −intercept
            params = {"alpha_H_Kc2": {"value": u.alpha_H_Kc2, "unit": "m^2/J"},
                      "c_jet": {"value": u.c_jet, "unit": u.c_jet_unit(), "stderr": u.line.slope_se, "source": "fit"},
                      "b_jet": {"value": u.b_jet, "unit": "1/s", "stderr": u.line.intercept_se, "source": "fit"},
                      "x": {"value": u.x, "unit": "dimensionless", "source": "fit (power law, rounded)"},
                      "y": {"value": u.y, "unit": "dimensionless", "source": "fit (power law, rounded)"},
                      "rho_p": {"value": u.rho_p, "unit": "kg/m^3"}}
            covariance = {"names": ["c_jet", "b_jet"], "matrix": [[float(cov[1, 1]), float(-cov[0, 1])],
                                                                  [float(-cov[0, 1]), float(cov[0, 0])]]}
            if u.through_origin:
                why = sel.threshold.reason if sel is not None and hasattr(sel.threshold, "reason") else "no intercept"
                params["b_jet"] = {"value": 0.0, "unit": "1/s", "source": f"model selection ({why})"}
                covariance = {"names": ["c_jet"], "matrix": [[float(cov[1, 1])]]}
            if not exponents_fitted(self.settings):
                params["x"]["source"] = params["y"]["source"] = "setting (exponents)"
            elif sel is not None and sel.common:
                src = f"model selection (x = y: {sel.common_exponent.reason})"
                params["x"]["source"] = params["y"]["source"] = src
            d_ref = float(jt["d_or_m"].max())
            u0, se0 = u.u_jet0(d_ref)
            if np.isfinite(u0) and not u.through_origin:
                params["u_jet0"] = {"value": u0, "unit": "m/s", "stderr": se0, "source": "fit"}
                params["d_or_ref"] = {"value": d_ref, "unit": "m"}
            entry = {
                "type": "jet", "material": self.setup.material,
                "equation": "Eq 5-25 / 6-43 " + ("through the origin (b_jet = 0, no transition velocity)"
                                                  if u.through_origin else "with the fitted intercept"),
                "parameters": params, "covariance": covariance,
                "validity": {"u_jet": {"min": float(jt["u_jet_m_s"].min()), "max": float(jt["u_jet_m_s"].max()),
                                       "unit": "m/s"},
                             "d_or": {"min": float(jt["d_or_mm"].min()), "max": float(jt["d_or_mm"].max()),
                                      "unit": "mm"}},
                "source": "fit",
                "notes": f"{u.line.method} of R_jet against X, n = {u.line.n}, exponents x = {u.x:g}, y = {u.y:g}; single "
                         f"jet, room temperature, steady state only" + ("" if tdh_ok else "; UNRELIABLE: freeboard close "
                                                                       "to or below the TDH (loss rate may exceed "
                                                                       "attrition)")
                         + ("; no transition velocity (b_jet = 0 by model selection)" if u.through_origin else "")}
            if sel is not None:
                entry["provenance"] = {"model_selection": sel.to_dict()}
            out.append(entry)
        if np.isfinite(self.R_bb):
            u_sup = self.derived["u_sup_m_s"]
            u_mf = self.setup.u_mf_exp or self.derived["u_mf_theor_m_s"]
            params = {"R_bb": {"value": self.R_bb, "unit": "1/s", "stderr": self.R_bb_se, "source": "fit"},
                      "u_sup_ref": {"value": u_sup, "unit": "m/s"}, "u_mf_ref": {"value": u_mf, "unit": "m/s"},
                      "u_mf": {"value": u_mf, "unit": "m/s"}}
            if self.setup.alpha_H_Kc2:
                c_bb = fj.bubbling_bed_constant(self.R_bb, self.setup.alpha_H_Kc2, u_sup, u_mf)
                params["alpha_H_Kc2"] = {"value": self.setup.alpha_H_Kc2, "unit": "m^2/J"}
                params["c_bb"] = {"value": c_bb, "unit": "kg/(m*s^2)", "stderr": c_bb * self.R_bb_se / self.R_bb,
                                  "source": "fit"}
            out.append({"type": "bubbling_bed", "material": self.setup.material, "equation": "Eq 6-54",
                        "parameters": params,
                        "validity": {"u_sup": {"min": u_sup, "max": u_sup, "unit": "m/s"}},
                        "source": "fit",
                        "notes": f"steady porous-base loss rate ({self.settings['bb_source']} segments, n = {self.R_bb_n}); "
                                 f"u_mf from {'the fluidisation curve' if self.setup.u_mf_exp else 'Baeyens-Geldart'}"})
        return out



@dataclass
class JetCampaign(ReductionResult):
    """All jet experiments of a folder; with one experiment it behaves as that experiment."""

    experiments: list = field(default_factory=list)
    folder: Path | None = None

    def pbm_validation(self):
        """The PBM validation of this campaign's own jet and bubbling-bed kernels against the bed PSDs in
        ``bed_psd/initial.csv`` and ``bed_psd/final.csv`` (thesis 6.3.1; other kernels from Table 6-2), or None
        when the folder has no bed PSDs or more than one experiment."""
        if getattr(self, "_validation", False) is not False:
            return self._validation
        self._validation = None
        bed = None if self.folder is None else Path(self.folder) / "bed_psd"
        if bed is not None and (bed / "initial.csv").is_file() and (bed / "final.csv").is_file() \
                and len(self.experiments) == 1 and Path(self.experiments[0].files[0]).is_file():
            own = [k for k in self.kernels() if k["type"] in ("jet", "bubbling_bed")]
            k, _ = from_kernel_set(own, base=thesis_kernels("table6-2"))
            self._validation = validate(bed / "initial.csv", bed / "final.csv", self.experiments[0].files[0], k,
                                        scheme="fast", dt=60.0,
                                        kernel_source="of this jet campaign (jet, bubbling bed) and Table 6-2")
        return self._validation

    def to_json(self) -> dict:
        """One experiment: its document; several: their documents with the joined flags and settings."""
        if len(self.experiments) == 1:
            return self.experiments[0].to_json()
        return {"experiments": [e.to_json() for e in self.experiments],
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def _prefix(self, e) -> str:
        return "" if len(self.experiments) == 1 else f"{e.name}_"

    def tables(self) -> dict:
        """The experiments' tables, names prefixed with the experiment name when there are several."""
        return {k: v for e in self.experiments for k, v in e.tables(self._prefix(e)).items()}

    def figures(self) -> dict:
        """The experiments' figures, names prefixed as :meth:`tables`."""
        return {k: v for e in self.experiments for k, v in e.figures(self._prefix(e)).items()}

    def report_sections(self) -> list:
        """The experiments' sections, then the PBM validation when the folder has bed PSDs."""
        out = [s for e in self.experiments for s in e.report_sections(len(self.experiments) > 1)]
        v = self.pbm_validation()
        if v is not None:
            out.append(v.report_section())
        return out

    def summary_rows(self) -> list[dict]:
        """The experiments' summary rows."""
        return [row for e in self.experiments for row in e.summary_rows()]

    def kernels(self) -> list[dict]:
        """The experiments' kernel entries."""
        return [k for e in self.experiments for k in e.kernels()]

    def materials(self) -> list[str]:
        """The materials of the experiments, sorted."""
        return sorted({e.setup.material for e in self.experiments})

    def report(self) -> str:
        """Plain-text summary: segments, R_bb, R_jet per condition, fits, kernel, design checks, flags."""
        lines = [f"[[jet reduction]]  {len(self.experiments)} experiment(s), {len(self.files)} file(s)"]
        for e in self.experiments:
            lines += e.report_lines()
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)

    def date_range(self):
        """First and last day of the weighings (ISO dates)."""
        ts = [t for e in self.experiments for t in (e.intervals["t_start"].min(), e.intervals["t_end"].max())]
        return (pd.Timestamp(min(ts)).date().isoformat(), pd.Timestamp(max(ts)).date().isoformat())
