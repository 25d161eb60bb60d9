"""Experiment kind ``jet``: fluidised-bed jet and bubbling-bed attrition from sleeve-filter weighings (thesis Ch. 5).

One workbook per experiment (EXP 1, EXP 2, ...): sheets ``weighings``, ``setup``, ``materials``, optionally
``fluidisation_curve`` and ``settings``. A campaign folder ``jet/`` may hold several; sub-folders of CSVs without a
``weighings.csv`` (such as ``jet/bed_psd/`` PSD exports) are ignored.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.kinds import ExperimentKind, register
from labreduce.fits.modelselect import POLICIES, SELECTION_DEFAULTS, SELECTION_MEANINGS, selection_policy
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, row_error, find_workbooks
from labreduce.kinds.jet import reduction as rj
from labreduce.kinds.jet.reduction import JetResult, Setup, reduce_jet_tables
from labreduce.core.result import ReductionResult

INSTRUCTIONS = """
Sheet 'weighings': one row per weighing of the sleeve filter, in time order (timestamp as 2019-02-04 08:30).
The first row is the starting tare. phase, u_jet_m_s and d_or_mm describe the condition that ran during the
interval ENDING at that weighing: phase 'porous' (porous base only; leave u_jet/d_or blank or 0) or 'jet'
(give u_jet_m_s and d_or_mm). When the filter is replaced, weigh the full filter as usual, then add a row for the
new, clean filter with filter_replaced = true: its mass starts a new tare, the short interval ending there gets no
rate and the cumulative loss carries over. The filter mass may not fall otherwise.
Sheet 'setup' (one row): material (as in 'materials'), initial bed mass, column diameter and total height, bed
height, temperature, absolute pressure, gas (air or N2); the superficial velocity u_sup_m_s and/or the total flow
q_tot_m3_s (if both are blank, u_sup = terminal velocity of d_p_inf, Eqs 5-16..5-18); d_p_inf_um (default 53), the
bed Sauter mean d_p_saut_um; optional d_exp_m (expansion-section diameter, for the TDH velocity), tdh_m (a TDH to
use instead of Eq 5-19), rho_gas_kg_m3 / mu_gas_Pa_s (override the ideal-gas / Sutherland values), n_or.
Sheet 'materials': density_kg_m3 and the breakability index alpha_H_Kc2_m2_J (for the unification line).
Optional sheet 'fluidisation_curve': u_m_s, dp_Pa (porous base only) for u_mf from the two-line intersection.
Optional sheet 'settings' (setting, value): bed_mass_basis (measurement|interval_start|initial),
steady_threshold_percent (15), steady_count (2), steady_value (window_mean|median|last), window_from
(run_end|run_start), drift_limit_percent (15), bb_source (conditioning|all|first|last), fit_weighting (gls|ols),
exponents (fit or x,y such as 2,1.7), exponent_decimals (1), tdh_margin (1.5), model_selection (simplest|full),
selection_criterion (F|aicc), selection_alpha (0.05).
Each sheet may also be given as <sheet>.csv in a folder. Reduce with: labreduce reduce jet PATH
"""

_NAN = float("nan")

SCHEMA = WorkbookSchema(
    kind="jet",
    instructions=INSTRUCTIONS,
    sheets=(
        Sheet("weighings", (
            Column("timestamp", kind="datetime", description="date and time of the weighing"),
            Column("filter_mass", "g", min=0, min_exclusive=True, description="sleeve filter mass as weighed"),
            Column("phase", kind="str", choices=("porous", "jet"),
                   description="condition during the interval ending here: porous (base only) or jet"),
            Column("u_jet", "m_s", min=0, blank_ok=True, required=False, default=_NAN,
                   description="jet (orifice) gas velocity, jet rows"),
            Column("d_or", "mm", min=0, blank_ok=True, required=False, default=_NAN,
                   description="orifice diameter, jet rows"),
            Column("filter_replaced", kind="bool", required=False, default=False,
                   description="true: a new filter, this mass is its tare"),
            Column("note", kind="str", required=False, blank_ok=True, default=""),
        ), description="twice-daily filter weighings",
            example_rows=({"timestamp": "2019-02-04 08:30", "filter_mass_g": 412.37, "phase": "porous"},
                          {"timestamp": "2019-02-04 18:00", "filter_mass_g": 416.91, "phase": "porous"})),
        Sheet("setup", (
            Column("material", kind="str"),
            Column("m_bed0", "kg", min=0, min_exclusive=True, description="initial bed mass"),
            Column("d_bed", "m", min=0, min_exclusive=True, description="column (bed) diameter"),
            Column("h_tot", "m", min=0, min_exclusive=True, description="total column height"),
            Column("h_bed", "m", min=0, min_exclusive=True, description="bed height (measured)"),
            Column("T", "C", min=-273.15, min_exclusive=True, default=25.0, required=False,
                   description="gas temperature"),
            Column("P", "Pa", min=0, min_exclusive=True, default=101325.0, required=False,
                   description="absolute pressure"),
            Column("gas", kind="str", choices=("air", "N2"), default="air", required=False),
            Column("u_sup", "m_s", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="superficial gas velocity"),
            Column("q_tot", "m3_s", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="total gas flow (porous base + jet)"),
            Column("d_p_inf", "um", min=0, min_exclusive=True, default=53.0, required=False,
                   description="particle size whose terminal velocity is u_sup"),
            Column("d_p_saut", "um", min=0, min_exclusive=True, description="bed Sauter mean diameter"),
            Column("d_exp", "m", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="expansion-section diameter (TDH velocity)"),
            Column("tdh", "m", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="TDH to use instead of Eq 5-19"),
            Column("rho_gas", "kg_m3", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN),
            Column("mu_gas_Pa_s", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="gas viscosity in Pa s"),
            Column("n_or", kind="int", min=1, default=1, required=False, description="number of orifices"),
            Column("note", kind="str", required=False, blank_ok=True, default=""),
        ), description="one row: rig and operating set-up"),
        Sheet("materials", (
            Column("material", kind="str"),
            Column("density", "kg_m3", min=0, min_exclusive=True, description="particle envelope density"),
            Column("alpha_H_Kc2", "m2_J", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
                   description="breakability index αH/K_c² (impact tests)"),
        ), unique=("material",), example_rows=({"material": "F-CLC", "density_kg_m3": 3300,
                                                 "alpha_H_Kc2_m2_J": 2.69e-5},)),
        Sheet("fluidisation_curve", (
            Column("u", "m_s", min=0, description="superficial velocity"),
            Column("dp", "Pa", description="bed pressure drop ΔP₂"),
        ), required=False, description="porous base only, for u_mf"),
        Sheet("settings", (
            Column("setting", kind="str"),
            Column("value", kind="str"),
        ), required=False, unique=("setting",)),
    ),
)


def _bool(s):
    return str(s).strip().lower() in ("1", "true", "yes")


def _opt_float(s):
    return None if str(s).strip().lower() in ("", "none", "null") else float(s)


_SETTING_TYPES = {"bed_mass_basis": str, "steady_threshold_percent": float, "steady_count": int, "steady_value": str,
                  "window_from": str, "drift_limit_percent": _opt_float, "bb_source": str, "fit_weighting": str,
                  "exponents": str, "exponent_decimals": int, "tdh_margin": float, "jet_height_ratio_max": float,
                  "slug_ratio_max": float, "u_sup_tolerance": float, "reference_u_jet_m_s": _opt_float,
                  "reference_d_or_mm": _opt_float, "sensitivity": _bool, "model_selection": str,
                  "selection_criterion": str, "selection_alpha": float}


def _nan_none(v):
    return None if v is None or (isinstance(v, float) and not np.isfinite(v)) else float(v)


def _read_settings(book) -> dict:
    s = book.get("settings")
    out = {}
    if s is None:
        return out
    for i, r in s.iterrows():
        key = r["setting"].strip()
        if key not in _SETTING_TYPES:
            raise row_error(s, i, "setting", "unknown setting", expected="one of " + ", ".join(_SETTING_TYPES), got=key)
        try:
            out[key] = _SETTING_TYPES[key](r["value"])
        except (ValueError, TypeError):
            raise row_error(s, i, "value", "bad setting value", got=r["value"]) from None
        if key in SELECTION_DEFAULTS:  # checked here, where the row can still be named
            try:
                selection_policy({key: out[key]})
            except InputError as e:
                raise row_error(s, i, "value", e.message, expected=e.expected, got=r["value"]) from None
    return out


def validate_weighings(w: pd.DataFrame) -> pd.DataFrame:
    """Check the weighings sheet and return SI columns (t_s, filter_kg, replaced, phase, u_jet, d_or).

    Raises InputError (file/sheet/row/column) for timestamps out of order or duplicated, a filter mass that falls
    without ``filter_replaced``, jet rows without u_jet or d_or, and porous rows with a jet.
    """
    if len(w) < 2:
        raise InputError("fewer than two weighings", file=w.attrs.get("file"), sheet="weighings",
                         expected="a starting tare and at least one more weighing")
    ts = pd.to_datetime(w["timestamp"])
    for i in range(1, len(w)):
        if ts.iloc[i] == ts.iloc[i - 1]:
            raise row_error(w, i, "timestamp", "duplicated timestamp", expected="each weighing at its own time",
                            got=f"{ts.iloc[i]} (also in row {int(w['_row'].iloc[i - 1])})")
        if ts.iloc[i] < ts.iloc[i - 1]:
            raise row_error(w, i, "timestamp", "timestamp out of order", expected=f"after {ts.iloc[i - 1]} "
                            f"(row {int(w['_row'].iloc[i - 1])})", got=str(ts.iloc[i]))
    m = w["filter_mass_g"].to_numpy(float)
    rep = w["filter_replaced"].astype(bool).to_numpy()
    for i in range(1, len(w)):
        if m[i] < m[i - 1] and not rep[i]:
            raise row_error(w, i, "filter_mass_g", "filter mass fell without filter_replaced",
                            expected=f"at least {m[i - 1]:g} g (row {int(w['_row'].iloc[i - 1])}) or "
                                     "filter_replaced = true", got=m[i])
    for i in range(len(w)):
        ph = w["phase"].iloc[i]
        u, d = w["u_jet_m_s"].iloc[i], w["d_or_mm"].iloc[i]
        if ph == "jet":
            if not (u == u) or u <= 0:
                raise row_error(w, i, "u_jet_m_s", "jet row without a jet velocity", expected="u_jet > 0 in m/s",
                                got=None if u != u else u)
            if not (d == d) or d <= 0:
                raise row_error(w, i, "d_or_mm", "jet row without an orifice diameter", expected="d_or > 0 in mm",
                                got=None if d != d else d)
        elif u == u and u > 0:
            raise row_error(w, i, "u_jet_m_s", "porous-base row with a jet velocity",
                            expected="blank or 0 for phase porous (or phase jet)", got=u)
    return pd.DataFrame({
        "timestamp": ts.to_numpy(), "t_s": (ts - ts.iloc[0]).dt.total_seconds().to_numpy(),
        "filter_kg": m * 1e-3, "replaced": rep, "phase": w["phase"].to_numpy(),
        "u_jet": np.where(w["phase"] == "jet", w["u_jet_m_s"].to_numpy(float), 0.0),
        "d_or": np.where(w["phase"] == "jet", w["d_or_mm"].to_numpy(float) * 1e-3, np.nan),
        "_row": w["_row"].to_numpy()})


def setup_from_sheets(s: pd.DataFrame, mats: pd.DataFrame) -> Setup:
    """Build a :class:`Setup` (SI) from the one-row 'setup' sheet and the 'materials' sheet."""
    if len(s) != 1:
        raise row_error(s, min(1, len(s) - 1) if len(s) else 0, None, "the setup sheet must hold exactly one row",
                        expected="one row", got=f"{len(s)} rows") if len(s) else InputError(
            "the setup sheet is empty", file=s.attrs.get("file"), sheet="setup", expected="one row")
    r = s.iloc[0]
    mat = mats[mats["material"] == r["material"]]
    if mat.empty:
        raise row_error(s, 0, "material", "material not in sheet 'materials'",
                        expected="one of " + ", ".join(mats["material"].astype(str)), got=r["material"])
    mrow = mat.iloc[0]
    h_tot, h_bed = float(r["h_tot_m"]), float(r["h_bed_m"])
    if h_bed >= h_tot:
        raise row_error(s, 0, "h_bed_m", "bed height not below the column height", expected=f"< {h_tot:g} m",
                        got=h_bed)
    return Setup(material=str(r["material"]), m_bed0=float(r["m_bed0_kg"]), d_bed=float(r["d_bed_m"]), h_tot=h_tot,
                 h_bed=h_bed, T=float(r["T_C"]) + 273.15, P=float(r["P_Pa"]), gas=str(r["gas"]),
                 rho_p=float(mrow["density_kg_m3"]), d_p_saut=float(r["d_p_saut_um"]) * 1e-6,
                 d_p_inf=float(r["d_p_inf_um"]) * 1e-6, u_sup=_nan_none(r["u_sup_m_s"]),
                 q_tot=_nan_none(r["q_tot_m3_s"]), d_exp=_nan_none(r["d_exp_m"]), tdh=_nan_none(r["tdh_m"]),
                 rho_g=_nan_none(r["rho_gas_kg_m3"]), mu_g=_nan_none(r["mu_gas_Pa_s"]), n_or=int(r["n_or"]),
                 alpha_H_Kc2=_nan_none(mrow["alpha_H_Kc2_m2_J"]))


def reduce_workbook(path: Path, **settings) -> JetResult:
    """Read, validate and reduce one jet workbook (an .xlsx or a folder of sheet CSVs)."""
    book = read_workbook(path, SCHEMA)
    st = {**_read_settings(book), **settings}
    w = validate_weighings(book["weighings"])
    setup = setup_from_sheets(book["setup"], book["materials"])
    curve = None
    fc = book.get("fluidisation_curve")
    if fc is not None and len(fc):
        curve = pd.DataFrame({"u": fc["u_m_s"].to_numpy(float), "dp": fc["dp_Pa"].to_numpy(float)})
        if len(curve) >= 4:
            from labreduce.physics.fluidisation import u_mf_from_curve

            try:
                setup.u_mf_exp = u_mf_from_curve(curve["u"], curve["dp"]).u_mf
            except ValueError as e:
                raise InputError(f"fluidisation curve: {e}", file=book.source("fluidisation_curve"),
                                 sheet="fluidisation_curve") from None
    flags = list(book.flags)
    if curve is not None and len(curve) < 4:
        flags.append(Flag("fluidisation_curve", "fluidisation_curve", f"{len(curve)} point(s): at least 4 are needed "
                          "for two lines; u_mf from Baeyens-Geldart", level="warning"))
    if setup.u_sup is None and setup.q_tot is None:
        flags.append(Flag("setup", "setup", "neither u_sup nor q_tot given: u_sup = terminal velocity of d_p_inf "
                          "(Eqs 5-16 to 5-18)", level="info"))
    res = reduce_jet_tables(w, setup, st, files=book.files, flags=flags, curve=curve)
    res.name = Path(path).stem
    return res


# ------------------------------------------------------------------------------------------------ JSON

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


def result_json(r: JetResult) -> dict:
    """The JSON document of one jet experiment (keys as issue #5 lists them, plus settings and flags)."""
    basis = r.settings["bed_mass_basis"]
    iv = r.intervals
    intervals = [{"t_start": _iso(a.t_start), "t_end": _iso(a.t_end), "rate_per_s": _f(a.rate_per_s),
                  "bed_mass_kg": _f(a.bed_mass_kg), "e_percent": _f(a.e_percent), "segment": int(a.segment),
                  "dm_g": _f(a.dm_kg * 1e3), "steady": bool(a.steady), "bed_mass_basis": basis}
                 for a in iv.itertuples()]
    segments = []
    for s in r.segments.to_dict("records"):
        segments.append({"segment": s["segment"], "phase": s["phase"], "u_jet_m_s": _f(s["u_jet_m_s"]),
                         "d_or_mm": _f(s["d_or_mm"]), "steady": bool(s["steady"]),
                         "steady_from": _iso(s["steady_from"]), "rate_per_s": _f(s["rate_per_s"]),
                         "rate_se_per_s": _f(s["rate_se_per_s"]), "n_window": int(s["n_window"]),
                         "t_start": _iso(s["t_start"]), "t_end": _iso(s["t_end"]),
                         "last_rates_per_s": s["last_rates_per_s"], "reason": s["reason"] or None,
                         "percent_loss_per_h": _f(rj.percent_loss_per_hour(s["rate_per_s"]))
                         if s["rate_per_s"] is not None else None, "bed_mass_basis": basis})
    rjet = [{"u_jet_m_s": _f(a.u_jet_m_s), "d_or_mm": _f(a.d_or_mm), "steady": bool(a.steady),
             "R_tot_per_s": _f(a.R_tot_per_s), "R_tot_se": _f(a.R_tot_se), "R_jet_per_s": _f(a.R_jet_per_s),
             "R_jet_se": _f(a.R_jet_se), "n": int(a.n), "segments": list(a.segments),
             "R_tot_percent_loss_per_h": _f(rj.percent_loss_per_hour(a.R_tot_per_s)),
             "R_tot_air_jet_index_5h_percent": _f(rj.air_jet_index_5h(a.R_tot_per_s))}
            for a in r.jet_table.itertuples()]
    pl = {"loglinear": _fit_json(r.fits.get("loglinear")), "nls": _fit_json(r.fits.get("nls")),
          "offset_nls": _fit_json(r.fits.get("offset_nls")), "u_ref_m_s": _f(r.fits.get("u_ref")),
          "d_ref_mm": _f(r.fits.get("d_ref") * 1e3) if r.fits.get("d_ref") else None,
          "model_selection": r.fits["selection"].to_dict() if r.fits.get("selection") else {},
          "kept": _fit_json(r.fits.get("kept"))}
    if r.unification is not None:
        u = r.unification.to_dict()
        kernel = {"c_jet": u["c_jet"], "c_jet_unit": u["c_jet_unit"], "c_jet_se": u["c_jet_se"],
                  "c_jet_ci95": u["c_jet_ci95"], "b_jet": u["b_jet_per_s"], "b_jet_se": u["b_jet_se"],
                  "b_jet_ci95": u["b_jet_ci95"], "x": u["x"], "y": u["y"], "X0": u["X0"],
                  "alpha_H_Kc2": r.setup.alpha_H_Kc2, "rho_p": r.setup.rho_p, "line": u,
                  "u_jet0_m_s": {k: {"value": _f(v["value"]), "se": _f(v["se"])} for k, v in r.u_jet0_table().items()},
                  "through_origin": r.unification.through_origin,
                  "model": r.fits["selection"].used if r.fits.get("selection") else None}
        if r.unification.through_origin:
            kernel["transition_velocity"] = "none: b_jet = 0 by model selection (no transition velocity)"
    else:
        kernel = {"c_jet": None, "b_jet": None, "x": None, "y": None, "u_jet0_m_s": {}}
    checks = [{k: (_f(v) if isinstance(v, (float, np.floating)) else v) for k, v in rec.items()}
              for rec in r.checks.to_dict("records")]
    conds = [{k: _f(v) for k, v in rec.items()} for rec in r.conditions.to_dict("records")]
    bb_rate = r.R_bb
    return {"experiment": getattr(r, "name", None), "material": r.setup.material,
            "intervals": intervals, "segments": segments, "R_bb_per_s": _f(r.R_bb), "R_bb_se": _f(r.R_bb_se),
            "R_bb_n": int(r.R_bb_n), "R_jet": rjet, "power_law": pl, "kernel": kernel, "design_checks": checks,
            "conditions": conds, "derived": {k: _f(v) for k, v in r.derived.items()},
            "u_mf_curve": r.curve.to_dict() if r.curve is not None else None,
            "indices": {"R_bb_percent_loss_per_h": _f(rj.percent_loss_per_hour(bb_rate)),
                        "R_bb_air_jet_index_5h_percent": _f(rj.air_jet_index_5h(bb_rate)),
                        "fines_cut_um": r.setup.d_p_inf * 1e6, "mass_basis": r.settings["bed_mass_basis"],
                        "time_window": "steady windows of the porous-base segments used for R_bb",
                        "note": "Eq 5-10 counts fines < 45 µm; here the fines are the filter catch, i.e. particles "
                                f"elutriated at u_sup (cut ≈ d_p,inf = {r.setup.d_p_inf * 1e6:g} µm). The AJI is the "
                                "steady-state equivalent of Eq 5-9 (5 h), not the ASTM D5757 test."},
            "sensitivity": None if r.sensitivity is None else [
                {k: (_f(v) if isinstance(v, (float, np.floating)) else v) for k, v in rec.items()}
                for rec in r.sensitivity.to_dict("records")],
            "settings": r.settings, "flags": [f.to_dict() for f in r.flags]}


# --------------------------------------------------------------------------------------------- campaign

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
            from labreduce.pbm.kernels import from_kernel_set, thesis_kernels
            from labreduce.kinds.jet.validation import validate

            own = [k for k in self.kernels() if k["type"] in ("jet", "bubbling_bed")]
            k, _ = from_kernel_set(own, base=thesis_kernels("table6-2"))
            self._validation = validate(bed / "initial.csv", bed / "final.csv", self.experiments[0].files[0], k,
                                        scheme="fast", dt=60.0,
                                        kernel_source="of this jet campaign (jet, bubbling bed) and Table 6-2")
        return self._validation

    def to_json(self) -> dict:
        if len(self.experiments) == 1:
            return result_json(self.experiments[0])
        return {"experiments": [result_json(e) for e in self.experiments],
                "flags": [f.to_dict() for f in self.flags], "settings": self.settings}

    def _prefix(self, e) -> str:
        return "" if len(self.experiments) == 1 else f"{e.name}_"

    def tables(self) -> dict:
        out = {}
        for e in self.experiments:
            p = self._prefix(e)
            iv = e.intervals.drop(columns=["i_end"]).copy()
            out[p + "intervals"] = iv
            sg = e.segments.copy()
            sg["last_rates_per_s"] = sg["last_rates_per_s"].map(lambda v: " ".join(f"{x:.4g}" for x in v))
            out[p + "segments"] = sg
            jt = e.jet_table.copy()
            jt["segments"] = jt["segments"].map(lambda v: " ".join(map(str, v)))
            out[p + "jet_rates"] = jt
            out[p + "conditions"] = e.conditions
            out[p + "design_checks"] = e.checks
            if e.sensitivity is not None:
                out[p + "steady_state_sensitivity"] = e.sensitivity
        return out

    def figures(self) -> dict:
        figs = {}
        for e in self.experiments:
            p = self._prefix(e)
            figs[p + "loss_rate"] = figure_rates(e)
            if e.fits.get("offset_nls") is not None or e.fits.get("loglinear") is not None:
                figs[p + "jet_power_law"] = figure_power_law(e)
            if e.unification is not None:
                figs[p + "unification"] = figure_unification(e)
            if e.curve is not None:
                figs[p + "fluidisation_curve"] = figure_curve(e)
        return figs

    def report_sections(self) -> list:
        out = []
        for e in self.experiments:
            out += report_sections(e, len(self.experiments) > 1)
        v = self.pbm_validation()
        if v is not None:
            out.append(v.report_section())
        return out

    def summary_rows(self) -> list[dict]:
        rows = []
        for e in self.experiments:
            rows += summary_rows(e)
        return rows

    def kernels(self) -> list[dict]:
        out = []
        for e in self.experiments:
            out += kernels(e)
        return out

    def materials(self) -> list[str]:
        return sorted({e.setup.material for e in self.experiments})

    def report(self) -> str:
        """Plain-text summary: segments, R_bb, R_jet per condition, fits, kernel, design checks, flags."""
        from labreduce.reports import fmt_number as n

        lines = [f"[[jet reduction]]  {len(self.experiments)} experiment(s), {len(self.files)} file(s)"]
        for e in self.experiments:
            st = e.settings
            lines.append(f"[[{e.name}: {e.setup.material}, m_bed,0 = {n(e.setup.m_bed0)} kg]]")
            lines.append(f"    bed-mass basis '{st['bed_mass_basis']}'; steady when e < "
                         f"{n(st['steady_threshold_percent'])} % for {st['steady_count']} consecutive values")
            for s in e.segments.to_dict("records"):
                cond = _seg_label(s)
                if s["steady"]:
                    lines.append(f"    segment {s['segment']:>2} {cond:<14} steady from "
                                 f"{pd.Timestamp(s['steady_from']):%Y-%m-%d %H:%M}: Ṙ = {n(s['rate_per_s'])} ± "
                                 f"{n(s['rate_se_per_s'])} 1/s (n = {s['n_window']})")
                else:
                    lines.append(f"    segment {s['segment']:>2} {cond:<14} NOT STEADY ({s['reason']}); last rates "
                                 + ", ".join(n(x) for x in s["last_rates_per_s"]) + " 1/s")
            lines.append(f"    R_bb = {n(e.R_bb)} ± {n(e.R_bb_se)} 1/s (n = {e.R_bb_n}, {st['bb_source']})")
            for j in e.jet_table.to_dict("records"):
                lines.append(f"    R_jet[{j['u_jet_m_s']:g} m/s, {j['d_or_mm']:g} mm] = {n(j['R_jet_per_s'])} ± "
                             f"{n(j['R_jet_se'])} 1/s" + ("" if j["steady"] else " (not steady)"))
            for key in ("loglinear", "nls"):
                f = e.fits.get(key)
                if f is not None:
                    lines.append(f"    power law ({f.method}): x = {n(f.exponents['u_jet'])}, "
                                 f"y = {n(f.exponents['d_or'])}")
            f = e.fits.get("offset_nls")
            if f is not None:
                lines.append(f"    power law with intercept (lmfit): x = {n(f.x)} [{n(f.ci['x'][0])}, "
                             f"{n(f.ci['x'][1])}], y = {n(f.y)} [{n(f.ci['y'][0])}, {n(f.ci['y'][1])}]")
            k = e.fits.get("kept")
            if k is not None and k is not f:
                lines.append(f"    kept: {k.model} (lmfit): x = {n(k.x)} [{n(k.ci['x'][0])}, {n(k.ci['x'][1])}], "
                             f"y = {n(k.y)}, b = {n(k.b)} 1/s")
            sel = e.fits.get("selection")
            if sel is not None:
                lines += [f"    model selection: {t}" for t in sel.sentences()]
            u = e.unification
            if u is not None and u.through_origin:
                lines.append(f"    kernel (x = {n(u.x)}, y = {n(u.y)}): c_jet = {n(u.c_jet)} {u.c_jet_unit()} "
                             f"[{n(u.line.slope_ci[0])}, {n(u.line.slope_ci[1])}], b_jet = 0 (model selection; "
                             "line through the origin)")
                lines.append("    u_jet,0: none (no transition velocity: b_jet = 0)")
            elif u is not None:
                lines.append(f"    kernel (x = {n(u.x)}, y = {n(u.y)}): c_jet = {n(u.c_jet)} {u.c_jet_unit()} "
                             f"[{n(u.line.slope_ci[0])}, {n(u.line.slope_ci[1])}], b_jet = {n(u.b_jet)} 1/s "
                             f"[{n(-u.line.intercept_ci[1])}, {n(-u.line.intercept_ci[0])}]")
                lines.append("    u_jet,0: " + ", ".join(f"{k} mm {n(v['value'])} ± {n(v['se'])} m/s"
                                                     for k, v in e.u_jet0_table().items()))
            for c in e.checks.to_dict("records"):
                lines.append(f"    check {c['status']:<8} {c['criterion']}: {c['note']}")
        if self.flags:
            lines.append("[[flags]]")
            lines += [f"    {f}" for f in self.flags]
        return "\n".join(lines)

    def date_range(self):
        ts = [t for e in self.experiments for t in (e.intervals["t_start"].min(), e.intervals["t_end"].max())]
        return (pd.Timestamp(min(ts)).date().isoformat(), pd.Timestamp(max(ts)).date().isoformat())


def reduce(path: Path, **settings) -> JetCampaign:
    """Reduce every jet workbook at ``path`` (a workbook, a CSV folder, or a folder of them)."""
    path = Path(path)
    exps = [reduce_workbook(f, **settings) for f in find_workbooks(path, SCHEMA)]
    names = [e.name for e in exps]
    if len(set(names)) < len(names):
        for i, e in enumerate(exps):
            e.name = f"{e.name}_{i + 1}"
    flags = []
    for e in exps:
        for f in e.flags:
            if len(exps) > 1:
                f = Flag(f.kind, f"{e.name}: {f.where}", f.message, f.level, f.extra)
            flags.append(f)
    files = {Path(p) for e in exps for p in e.files}
    bed = path / "bed_psd"
    if path.is_dir() and (bed / "initial.csv").is_file() and (bed / "final.csv").is_file():
        files |= {bed / "initial.csv", bed / "final.csv"}  # read by the PBM validation section
    return JetCampaign(kind="jet", files=sorted(files), flags=flags, settings=exps[0].settings, experiments=exps,
                       folder=path if path.is_dir() else None)


# ------------------------------------------------------------------------------------------------ figures

def _days(r: JetResult, t):
    return (pd.to_datetime(t) - pd.Timestamp(r.t0)) / pd.Timedelta(days=1)


def _seg_label(s) -> str:
    return "[0; porous]" if s["phase"] == "porous" else f"[{s['u_jet_m_s']:g}; {s['d_or_mm']:g}]"


def figure_rates(r: JetResult):
    """Ṙ(t) on a log axis, segments labelled [u_jet; d_or] as Figure 5-14, steady windows shaded."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9.0, 4.4))
    iv = r.intervals[r.intervals["measured"]]
    tmid = 0.5 * (_days(r, iv["t_start"]) + _days(r, iv["t_end"]))
    for ph, mk, c in (("porous", "o", "C0"), ("jet", "s", "C3")):
        sel = (iv["phase"] == ph).to_numpy()
        ax.plot(tmid[sel], iv["rate_per_s"][sel], mk, ms=3, color=c, mfc="none",
                label="porous base only" if ph == "porous" else "with jet")
    ymax = float(np.nanmax(iv["rate_per_s"])) if len(iv) else 1e-8
    shaded = False
    for s in r.segments.to_dict("records"):
        a, b = _days(r, s["t_start"]), _days(r, s["t_end"])
        ax.axvline(a, color="0.8", lw=0.6)
        if s["steady"]:
            ax.axvspan(_days(r, s["steady_from"]), b, color="C2", alpha=0.15, lw=0,
                       label=None if shaded else "steady window (Eq 5-14)")
            shaded = True
            ax.hlines(s["rate_per_s"], _days(r, s["steady_from"]), b, color="k", lw=1.0)
        ax.text(0.5 * (a + b), ymax * 1.6, _seg_label(s) + ("" if s["steady"] else " ✗"), rotation=90,
                fontsize=6, ha="center", va="bottom", color="0.25" if s["steady"] else "C3")
    if np.isfinite(r.R_bb):
        ax.axhline(r.R_bb, color="C0", ls="--", lw=0.8, label=f"Ṙ_bb = {r.R_bb:.3g} s⁻¹")
    ax.set_yscale("log")
    ax.set_ylim(top=ymax * 8)
    ax.set_xlabel("time since the first weighing [days]")
    ax.set_ylabel("normalised loss rate Ṙ [s⁻¹] (Eq 5-12)")
    ax.set_title(f"{r.setup.material}: loss rate, bed-mass basis '{r.settings['bed_mass_basis']}' (✗ = never steady)",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4, frameon=False)
    fig.tight_layout()
    return fig


def figure_power_law(r: JetResult):
    """Ṙ_jet against u_jet (at the reference orifice) and against d_or (at the reference velocity), with fits."""
    import matplotlib.pyplot as plt

    jt = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    u_ref, d_ref = r.fits["u_ref"], r.fits["d_ref"]
    off, ll = r.fits.get("offset_nls"), r.fits.get("loglinear")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.8))
    s1 = jt[np.isclose(jt["d_or_m"], d_ref)]
    s2 = jt[np.isclose(jt["u_jet_m_s"], u_ref)]
    a1.errorbar(s1["u_jet_m_s"], s1["R_jet_per_s"], yerr=1.96 * s1["R_jet_se"], fmt="o", ms=4, capsize=2,
                label=f"steady Ṙ_jet, d_or = {d_ref * 1e3:g} mm")
    a2.errorbar(s2["d_or_mm"], s2["R_jet_per_s"], yerr=1.96 * s2["R_jet_se"], fmt="s", ms=4, capsize=2,
                label=f"steady Ṙ_jet, u_jet = {u_ref:g} m/s")
    uu = np.linspace(max(1.0, 0.8 * jt["u_jet_m_s"].min()), 1.05 * jt["u_jet_m_s"].max(), 100)
    dd = np.linspace(0.8 * jt["d_or_m"].min(), 1.05 * jt["d_or_m"].max(), 100)
    if off is not None:
        a1.plot(uu, off.predict(uu, d_ref), "C0-", lw=1, label=f"A u^{off.x:.2f} d^{off.y:.2f} − b (lmfit)")
        a2.plot(dd * 1e3, off.predict(u_ref, dd), "C0-", lw=1, label=f"A u^{off.x:.2f} d^{off.y:.2f} − b (lmfit)")
    kept = r.fits.get("kept")
    if kept is not None and kept is not off:
        a1.plot(uu, kept.predict(uu, d_ref), "C2-.", lw=1.2, label=f"kept: {kept.model}")
        a2.plot(dd * 1e3, kept.predict(u_ref, dd), "C2-.", lw=1.2, label=f"kept: {kept.model}")
    if ll is not None:
        a1.plot(uu, ll.predict(u_jet=uu, d_or=np.full_like(uu, d_ref)), "C1--", lw=1,
                label=f"pure power law, log-linear: x = {ll.exponents['u_jet']:.2f}")
        a2.plot(dd * 1e3, ll.predict(u_jet=np.full_like(dd, u_ref), d_or=dd), "C1--", lw=1,
                label=f"pure power law, log-linear: y = {ll.exponents['d_or']:.2f}")
    a1.set_xlabel("jet velocity u_jet [m s⁻¹]")
    a2.set_xlabel("orifice diameter d_or [mm]")
    for a in (a1, a2):
        a.set_ylabel("Ṙ_jet = Ṙ_tot − Ṙ_bb [s⁻¹] (Eq 5-15)")
        a.grid(alpha=0.3)
        a.legend(fontsize=6, loc="upper left")
    fig.suptitle(f"{r.setup.material}: jet-induced attrition (bars: 95 %)", fontsize=9)
    fig.tight_layout()
    return fig


def figure_unification(r: JetResult):
    """Ṙ_jet against X = αH/K_c² ρ_p u_jet^x d_or^y with the fitted line, its band and X₀ (Figure 5-15)."""
    import matplotlib.pyplot as plt

    u = r.unification
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    jt = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    X = u.line.x
    ax.errorbar(X, u.line.y, yerr=1.96 * jt["R_jet_se"].to_numpy(), fmt="o", ms=4, capsize=2, label="steady Ṙ_jet")
    xs = np.linspace(0, X.max() * 1.05, 200)
    lo, hi = u.line.predict_band(xs)
    ax.fill_between(xs, lo, hi, color="C0", alpha=0.2, label="95 % band of the line")
    ax.plot(xs, u.line.predict(xs), "C0-", lw=1.2, label=f"Ṙ_jet = {u.c_jet:.3g}·X" + (
        " (through the origin: b_jet = 0 by model selection)" if u.through_origin else f" − {u.b_jet:.3g}"))
    if u.X0 > 0:
        ax.plot([u.X0], [0], "kx", ms=7, label=f"X₀ = b/c = {u.X0:.3g}")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set_xlabel(f"X = αH/K_c² ρ_p u_jet^{u.x:g} d_or^{u.y:g} [SI]")
    ax.set_ylabel("Ṙ_jet [s⁻¹]")
    ax.set_title(f"{r.setup.material}: unification line (c_jet in {u.c_jet_unit()})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    return fig


def figure_curve(r: JetResult):
    """Fluidisation curve ΔP₂(u) with the fixed- and fluidised-bed lines and u_mf."""
    import matplotlib.pyplot as plt

    c, d = r.curve, r.curve_data
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    ax.plot(d["u"], d["dp"], "o", ms=4, mfc="none", label="ΔP₂ (porous base only)")
    uu = np.linspace(0, float(d["u"].max()) * 1.05, 100)
    ax.plot(uu, c.fixed_line(uu), "C1--", lw=1, label="fixed-bed line")
    ax.plot(uu, c.fluidised_line(uu), "C2--", lw=1, label="fluidised-bed line")
    ax.axvline(c.u_mf, color="k", lw=0.8, label=f"u_mf = {c.u_mf:.4g} m/s")
    ax.set_ylim(0, float(d["dp"].max()) * 1.2)
    ax.set_xlabel("superficial velocity u [m s⁻¹]")
    ax.set_ylabel("bed pressure drop ΔP₂ [Pa]")
    ax.set_title(f"{r.setup.material}: fluidisation curve", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


# ------------------------------------------------------------------------------------------------ report

def _policy_text(st: dict) -> str:
    from labreduce.fits.modelselect import selection_policy

    pol = selection_policy(st)
    return (f"a nested F-test at α = {pol.alpha:g}" if pol.criterion == "F"
            else "AICc (the fuller form is kept when it lowers AICc by more than 2)")


def report_sections(r: JetResult, named: bool = False) -> list:
    from labreduce.reports import Equation, Figure, Paragraph, Section, Table, fmt_number

    st = r.settings
    pre = f"{r.name}: " if named else ""
    methods = Section(pre + "Methods: loss rates, steady state and the jet kernel", [
        Paragraph("The sleeve filter is weighed about twice a day. Each interval between weighings gives a normalised "
                  "loss rate; the bed mass decreases by the fines collected (thesis §5.3):"),
        Equation("Ṙ_FB = Δm_filter / (m_bed Δt)", "5-12"),
        Equation("m_bed = m_bed,0 − Σ Δm_filter", "5-13"),
        Paragraph(f"Bed-mass basis: '{st['bed_mass_basis']}' ("
                  + {"measurement": "bed mass at the weighing that closes the interval",
                     "interval_start": "bed mass at the start of the interval",
                     "initial": "m_bed,0 throughout"}[st["bed_mass_basis"]] + "). An interval belongs to the condition "
                  "recorded on its closing weighing; a filter replacement starts a new tare, the interval ending at it "
                  "has no rate and the cumulative loss carries over."),
        Equation("e = |Ṙ(t+Δt) − Ṙ(t)| / mean(Ṙ(t+Δt), Ṙ(t)) × 100", "5-14"),
        Paragraph(f"Steady state: e < {fmt_number(st['steady_threshold_percent'])} % for {st['steady_count']} "
                  f"consecutive values; the window starts at the "
                  + ("rate that confirms the criterion" if st["window_from"] == "run_end" else
                     "first rate of the qualifying run")
                  + " and ends with the segment; a start is skipped when the rates after it drift by more than "
                  + (f"{fmt_number(st['drift_limit_percent'])} %" if st["drift_limit_percent"] is not None else
                     "(no drift check)")
                  + f". Steady value: {st['steady_value'].replace('_', ' ')} of the window (time-weighted), standard "
                  "error s/√n. A segment that never meets the criterion is reported as not steady with its last rates "
                  f"and enters no fit. Ṙ_bb: steady porous-base windows ({st['bb_source']})."),
        Equation("Ṙ_jet = Ṙ_tot − Ṙ_bb", "5-15"),
        Equation("Ṙ_jet = A (u_jet/u_ref)^x (d_or/d_ref)^y − b_jet   (lmfit; and the pure power law, b = 0)"),
        Equation("Ṙ_jet = c_jet · X − b_jet,   X = αH/K_c² · n_or · ρ_p · u_jet^x · d_or^y", "5-25"),
        Equation("u_jet,0(d_or) = (b_jet / (c_jet αH/K_c² n_or ρ_p d_or^y))^(1/x)"),
        Paragraph("Model selection (" + ("model_selection = full: the thesis's form is used; the comparisons are "
                                         "reported only" if st["model_selection"] == "full" else
                                         "model_selection = simplest") + "): first the power law without the "
                  "threshold term (b_jet = 0) is tested against the one with it, then one common exponent (x = y) "
                  "against separate ones within the family kept; both by nonlinear least squares on Ṙ_jet with "
                  f"residuals weighted by 1/SE, {_policy_text(st)}. The "
                  "simpler form is used unless the data reject it; without b_jet the unification line goes "
                  "through the origin (Ṙ_jet = c_jet X) and there is no transition velocity."),
        Paragraph("Fit weighting: " + ("generalised least squares with the rates' known covariance (each Ṙ_tot's "
                                       "standard error, plus the shared Ṙ_bb error in every pair); intervals ±1.96 SE"
                                       if st["fit_weighting"] == "gls" else
                                       "ordinary least squares; intervals from the residual scatter (Student t)")
                  + ". Exponents of the unification line: " + (
                      f"from the power law kept by the model selection, rounded to {st['exponent_decimals']} "
                      "decimal(s)"
                      if str(st["exponents"]).strip().lower() == "fit" else f"given ({st['exponents']})") + "."),
        Paragraph("Design checks (§5.3.1): terminal velocity by iterating Eqs 5-16 to 5-18; TDH by Sciazko et al. "
                  "(Eq 5-19, 5-20); jet height by Merry (1975) in its standard form (the printed Eq 5-21 is garbled); "
                  "u_mf by Baeyens and Geldart (Eq 5-22 with ρ_f^0.066; the printed 0.006 is a typo) and from the "
                  "fluidisation curve; slugging h_bed < 2 d_bed; Q_pb ≥ Q_mf."),
        Equation("v_p,∞ = √(4 g d_p,∞ (ρ_p − ρ_f) / (3 ρ_f C_D)), C_D(Re) piecewise, Re = ρ_f d_p u / μ_f",
                 "5-16 to 5-18"),
        Equation("TDH = 1500 h_bed Re_p / Ar,   Ar = g d_p³ ρ_f (ρ_p − ρ_f) / μ_f²", "5-19, 5-20"),
        Equation("h_jet / d_or = 5.2 (ρ_f d_or / (ρ_p d_p))^0.3 [1.3 (u_jet² / (g d_or))^0.2 − 1]", "5-21 (Merry)"),
        Equation("u_mf = (ρ_p − ρ_f)^0.934 g^0.934 d_p^1.8 / (1110 μ_f^0.87 ρ_f^0.066)", "5-22"),
        Equation("A = Ṙ · 3600 · 100 [% h⁻¹];   AJI(5 h) = 100 (1 − exp(−Ṙ · 5 h))", "5-10, 5-9"),
    ])
    seg = r.segments
    seg_tab = pd.DataFrame({
        "seg": seg["segment"], "condition": [_seg_label(s) for s in seg.to_dict("records")],
        "from": pd.to_datetime(seg["t_start"]).dt.strftime("%Y-%m-%d %H:%M"), "rates": seg["n_rates"],
        "steady": seg["steady"].map(lambda b: "yes" if b else "NOT STEADY"),
        "steady from": [pd.Timestamp(t).strftime("%Y-%m-%d %H:%M") if s else "–"
                        for t, s in zip(seg["steady_from"], seg["steady"])],
        "n": seg["n_window"], "Ṙ [s⁻¹]": [fmt_number(v) if v is not None else "–" for v in seg["rate_per_s"]],
        "SE": [fmt_number(v) if v is not None else "–" for v in seg["rate_se_per_s"]],
        "last rates [s⁻¹]": [", ".join(fmt_number(x, 3) for x in v) for v in seg["last_rates_per_s"]]})
    jt = r.jet_table
    jet_tab = pd.DataFrame({"u_jet [m/s]": jt["u_jet_m_s"], "d_or [mm]": jt["d_or_mm"],
                            "steady": jt["steady"].map(lambda b: "yes" if b else "no"), "n": jt["n"],
                            "Ṙ_tot [s⁻¹]": jt["R_tot_per_s"], "SE": jt["R_tot_se"],
                            "Ṙ_jet [s⁻¹]": jt["R_jet_per_s"], "SE(Ṙ_jet)": jt["R_jet_se"]})
    res = Section(pre + "Loss rates and steady values", [
        Paragraph(f"Material {r.setup.material}, m_bed,0 = {fmt_number(r.setup.m_bed0)} kg, "
                  f"{int(r.intervals['measured'].sum())} measured intervals in {len(seg)} condition segments. "
                  f"Bubbling-bed baseline Ṙ_bb = {fmt_number(r.R_bb)} ± {fmt_number(r.R_bb_se)} s⁻¹ "
                  f"(n = {r.R_bb_n}; bed-mass basis '{st['bed_mass_basis']}'), i.e. "
                  f"{fmt_number(float(rj.percent_loss_per_hour(r.R_bb)))} % h⁻¹ (Eq 5-10) and an air-jet-index "
                  f"equivalent of {fmt_number(float(rj.air_jet_index_5h(r.R_bb)))} % in 5 h; fines = filter catch "
                  f"(cut ≈ d_p,∞ = {fmt_number(r.setup.d_p_inf * 1e6)} µm, not the < 45 µm of Eq 5-10)."),
        Table("Condition segments, steady windows (Eq 5-14) and steady rates", seg_tab),
        Table("Steady total and jet-induced rates per condition (Eq 5-15)", jet_tab),
    ])
    figs = {"loss_rate": figure_rates(r)}
    fit_blocks = []
    if r.fits.get("offset_nls") is not None or r.fits.get("loglinear") is not None:
        rows = []
        for key, label in (("loglinear", "pure power law, log-linear OLS (thesis)"),
                           ("nls", "pure power law, NLS (lmfit)")):
            f = r.fits.get(key)
            if f is not None:
                rows.append({"fit": label, "x": fmt_number(f.exponents["u_jet"]),
                             "x 95 %": f"{fmt_number(f.exponents_ci['u_jet'][0])} … "
                                       f"{fmt_number(f.exponents_ci['u_jet'][1])}",
                             "y": fmt_number(f.exponents["d_or"]),
                             "y 95 %": f"{fmt_number(f.exponents_ci['d_or'][0])} … "
                                       f"{fmt_number(f.exponents_ci['d_or'][1])}", "b [s⁻¹]": "0 (none)",
                             "R²": fmt_number(f.r2)})
        f = r.fits.get("offset_nls")
        if f is not None:
            rows.append({"fit": "with intercept, NLS (lmfit)", "x": fmt_number(f.x),
                         "x 95 %": f"{fmt_number(f.ci['x'][0])} … {fmt_number(f.ci['x'][1])}", "y": fmt_number(f.y),
                         "y 95 %": f"{fmt_number(f.ci['y'][0])} … {fmt_number(f.ci['y'][1])}",
                         "b [s⁻¹]": fmt_number(f.b), "R²": fmt_number(f.r2)})
        k = r.fits.get("kept")
        if k is not None and k is not f:
            rows.append({"fit": f"kept: {k.model} (lmfit)", "x": fmt_number(k.x),
                         "x 95 %": f"{fmt_number(k.ci['x'][0])} … {fmt_number(k.ci['x'][1])}", "y": fmt_number(k.y),
                         "y 95 %": f"{fmt_number(k.ci['y'][0])} … {fmt_number(k.ci['y'][1])}",
                         "b [s⁻¹]": fmt_number(k.b) if k.with_threshold else "0 (model selection)",
                         "R²": fmt_number(k.r2)})
        fit_blocks.append(Table("Jet power law Ṙ_jet ∝ u_jet^x d_or^y", pd.DataFrame(rows)))
        figs["jet_power_law"] = figure_power_law(r)
    if r.unification is not None:
        u = r.unification
        krows = [{"quantity": "c_jet", "value": fmt_number(u.c_jet), "unit": u.c_jet_unit(),
                  "95 %": f"{fmt_number(u.line.slope_ci[0])} … {fmt_number(u.line.slope_ci[1])}"},
                 {"quantity": "b_jet", "value": fmt_number(u.b_jet), "unit": "s^-1",
                  "95 %": f"{fmt_number(-u.line.intercept_ci[1])} … {fmt_number(-u.line.intercept_ci[0])}"}
                 if not u.through_origin else {"quantity": "b_jet", "value": "0 (model selection)", "unit": "s^-1",
                                               "95 %": "–"},
                 {"quantity": "x, y", "value": f"{fmt_number(u.x)}, {fmt_number(u.y)}", "unit": "-", "95 %": "–"}]
        if u.through_origin:
            krows.append({"quantity": "u_jet,0", "value": "none: no transition velocity (b_jet = 0)", "unit": "m/s",
                          "95 %": "–"})
        else:
            for k, v in r.u_jet0_table().items():
                krows.append({"quantity": f"u_jet,0 at {k} mm", "value": fmt_number(v["value"]), "unit": "m/s",
                              "95 %": f"± {fmt_number(1.96 * v['se'])}" if v["se"] == v["se"] else "–"})
        fit_blocks.append(Table(f"Jet kernel from the unification line (αH/K_c² = {fmt_number(u.alpha_H_Kc2)} m² J⁻¹, "
                                f"ρ_p = {fmt_number(u.rho_p)} kg m⁻³)", pd.DataFrame(krows)))
        figs["unification"] = figure_unification(r)
    if r.sensitivity is not None:
        sv = r.sensitivity
        fit_blocks.append(Table("Sensitivity to the reading of the steady-state rule (Eq 5-14): threshold, number of "
                                "consecutive e values, and where the window starts; c_jet and b_jet at the exponents "
                                "and line form (with or without b_jet) of the main result; p: each reading's own "
                                "test of b_jet = 0; all else as set",
                                pd.DataFrame({"e < [%]": sv["threshold_percent"], "count": sv["count"],
                                              "window from": sv["window_from"],
                                              "steady segments": [f"{a}/{b}" for a, b in
                                                                  zip(sv["steady_segments"], sv["segments"])],
                                              "Ṙ_bb [s⁻¹]": sv["R_bb_per_s"], "c_jet": sv["c_jet"],
                                              "b_jet [s⁻¹]": sv["b_jet_per_s"], "x (fit)": sv["x_fit"],
                                              "y (fit)": sv["y_fit"],
                                              "u_jet,0 [m/s]": sv["u_jet0_m_s"],
                                              "p (b = 0)": sv["threshold_p"] if "threshold_p" in sv
                                              else np.nan})))
    sel = r.fits.get("selection")
    if sel is not None:
        fit_blocks.append(Paragraph("Model selection (the simplest nested power law the data do not reject, asked in "
                                    "turn with one residual definition, NLS weighted by 1/SE): "
                                    + "; ".join(sel.sentences()) + "."))
        rows = []
        for label, c in (("threshold term b_jet", sel.threshold), ("common exponent x = y", sel.common_exponent)):
            if hasattr(c, "kept"):
                rows.append({"question": label, "simpler": c.simple, "fuller": c.full, "n": c.n,
                             "F": fmt_number(c.F), "p": fmt_number(c.p_value),
                             "AICc simpler": fmt_number(c.aicc_simple), "AICc fuller": fmt_number(c.aicc_full),
                             "kept by the data": c.kept})
            else:
                rows.append({"question": label, "simpler": "–", "fuller": "–", "n": "–", "F": "–", "p": "–",
                             "AICc simpler": "–", "AICc fuller": "–", "kept by the data": f"not decided: {c}"})
        fit_blocks.append(Table(f"Nested jet power laws ({sel.policy.criterion}, α = {sel.policy.alpha:g}); the "
                                f"kernel uses the {sel.used} (model_selection = {sel.policy.mode})",
                                pd.DataFrame(rows)))
    fits = Section(pre + "Jet power law, unification line and transition velocity", fit_blocks or [
        Paragraph("Not enough steady jet conditions for the fits (see the flags).")])
    ck = r.checks
    design = Section(pre + "Design checks (thesis §5.3.1)", [
        Table("Criteria a-e with pass/fail", pd.DataFrame({"criterion": ck["criterion"], "value": ck["value"],
                                                           "limit": ck["limit"], "unit": ck["unit"],
                                                           "status": ck["status"], "note": ck["note"]}),
              col_widths=[48, 16, 16, 12, 14, 74]),
        Table("Operating conditions (as Tables 5-3/5-4)", pd.DataFrame({
            "u_jet [m/s]": r.conditions["u_jet_m_s"], "d_or [mm]": r.conditions["d_or_mm"],
            "h_jet [m]": r.conditions["h_jet_m"], "Q_jet [m³/s]": r.conditions["Q_jet_m3_s"],
            "Q_pb [m³/s]": r.conditions["Q_pb_m3_s"], "Q_tot [m³/s]": r.conditions["Q_tot_m3_s"],
            "u_sup [m/s]": r.conditions["u_sup_m_s"], "X_jet = h_jet/h_bed": r.conditions["X_jet"]})),
    ])
    if r.curve is not None:
        figs["fluidisation_curve"] = figure_curve(r)
    caps = {"loss_rate": "Normalised loss rate against time (log axis); segments labelled [u_jet; d_or] as in "
                         "Figure 5-14, steady windows shaded, steady values as black lines",
            "jet_power_law": "Ṙ_jet against u_jet and against d_or with the fitted power laws (bars: 95 %)",
            "unification": "Unification line Ṙ_jet = c_jet X − b_jet with its 95 % band (Figure 5-15)",
            "fluidisation_curve": "Fluidisation curve with the fixed-bed and fluidised-bed lines and u_mf"}
    res.blocks.append(Figure(caps["loss_rate"], figs.pop("loss_rate")))
    for k in ("jet_power_law", "unification"):
        if k in figs:
            fits.blocks.append(Figure(caps[k], figs.pop(k)))
    if "fluidisation_curve" in figs:
        design.blocks.append(Figure(caps["fluidisation_curve"], figs.pop("fluidisation_curve")))
    return [methods, res, fits, design]


def summary_rows(r: JetResult) -> list[dict]:
    base = {"experiment": "jet", "material": r.setup.material}
    rows = [{**base, "condition": "porous base", "n": r.R_bb_n, "quantity": "R_bb", "value": _f(r.R_bb),
             "unit": "1/s", "ci95_lo": _f(r.R_bb - 1.96 * r.R_bb_se), "ci95_hi": _f(r.R_bb + 1.96 * r.R_bb_se)}]
    u = r.unification
    if u is not None:
        rows.append({**base, "condition": f"x = {u.x:g}, y = {u.y:g}", "n": u.line.n, "quantity": "c_jet",
                     "value": u.c_jet, "unit": u.c_jet_unit(), "ci95_lo": u.line.slope_ci[0],
                     "ci95_hi": u.line.slope_ci[1]})
        rows.append({**base, "condition": f"x = {u.x:g}, y = {u.y:g}" + (", b_jet = 0 by model selection"
                                                                          if u.through_origin else ""),
                     "n": u.line.n, "quantity": "b_jet", "value": u.b_jet, "unit": "1/s",
                     "ci95_lo": None if u.through_origin else -u.line.intercept_ci[1],
                     "ci95_hi": None if u.through_origin else -u.line.intercept_ci[0]})
        for k, v in ({} if u.through_origin else r.u_jet0_table()).items():
            rows.append({**base, "condition": f"d_or = {k} mm", "n": u.line.n, "quantity": "u_jet0",
                         "value": _f(v["value"]), "unit": "m/s", "ci95_lo": _f(v["value"] - 1.96 * v["se"]),
                         "ci95_hi": _f(v["value"] + 1.96 * v["se"])})
    f = r.fits.get("kept", r.fits.get("offset_nls"))
    if f is not None:
        cond = "offset power law" if (f.with_threshold and not f.common) else f.model
        for k in ("x", "y"):
            rows.append({**base, "condition": cond, "n": f.n, "quantity": k, "value": getattr(f, k),
                         "unit": "", "ci95_lo": f.ci[k][0], "ci95_hi": f.ci[k][1]})
    return rows


def kernels(r: JetResult) -> list[dict]:
    out = []
    jt = r.jet_table[np.isfinite(r.jet_table["R_jet_per_s"])]
    u = r.unification
    tdh_ok = not any(fl.kind == "design" and "TDH" in fl.where for fl in r.flags)
    if u is not None:
        sel = r.fits.get("selection")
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
        from labreduce.kinds.jet.reduction import _exponents_fitted

        if not _exponents_fitted(r.settings):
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
            "type": "jet", "material": r.setup.material,
            "equation": "Eq 5-25 / 6-43 " + ("through the origin (b_jet = 0, no transition velocity)"
                                              if u.through_origin else "with the fitted intercept"),
            "parameters": params, "covariance": covariance,
            "validity": {"u_jet": {"min": float(jt["u_jet_m_s"].min()), "max": float(jt["u_jet_m_s"].max()),
                                   "unit": "m/s"},
                         "d_or": {"min": float(jt["d_or_mm"].min()), "max": float(jt["d_or_mm"].max()), "unit": "mm"}},
            "source": "fit",
            "notes": f"{u.line.method} of R_jet against X, n = {u.line.n}, exponents x = {u.x:g}, y = {u.y:g}; single "
                     f"jet, room temperature, steady state only" + ("" if tdh_ok else "; UNRELIABLE: freeboard close "
                                                                   "to or below the TDH (loss rate may exceed "
                                                                   "attrition)")
                     + ("; no transition velocity (b_jet = 0 by model selection)" if u.through_origin else "")}
        if sel is not None:
            entry["provenance"] = {"model_selection": sel.to_dict()}
        out.append(entry)
    if np.isfinite(r.R_bb):
        u_sup = r.derived["u_sup_m_s"]
        u_mf = r.setup.u_mf_exp or r.derived["u_mf_theor_m_s"]
        params = {"R_bb": {"value": r.R_bb, "unit": "1/s", "stderr": r.R_bb_se, "source": "fit"},
                  "u_sup_ref": {"value": u_sup, "unit": "m/s"}, "u_mf_ref": {"value": u_mf, "unit": "m/s"},
                  "u_mf": {"value": u_mf, "unit": "m/s"}}
        if r.setup.alpha_H_Kc2:
            c_bb = r.R_bb / (r.setup.alpha_H_Kc2 * (u_sup - u_mf))
            params["alpha_H_Kc2"] = {"value": r.setup.alpha_H_Kc2, "unit": "m^2/J"}
            params["c_bb"] = {"value": c_bb, "unit": "kg/(m*s^2)", "stderr": c_bb * r.R_bb_se / r.R_bb,
                              "source": "fit"}
        out.append({"type": "bubbling_bed", "material": r.setup.material, "equation": "Eq 6-54",
                    "parameters": params,
                    "validity": {"u_sup": {"min": u_sup, "max": u_sup, "unit": "m/s"}},
                    "source": "fit",
                    "notes": f"steady porous-base loss rate ({r.settings['bb_source']} segments, n = {r.R_bb_n}); "
                             f"u_mf from {'the fluidisation curve' if r.setup.u_mf_exp else 'Baeyens-Geldart'}"})
    return out


# ------------------------------------------------------------------------------------------------ CLI

def _add_arguments(p):
    p.add_argument("--basis", choices=rj.BED_MASS_BASES, help="bed-mass basis of Eq 5-12 (default measurement)")
    p.add_argument("--threshold", type=float, help="steady-state threshold on e in %% (default 15)")
    p.add_argument("--count", type=int, help="consecutive e values below the threshold (default 2)")
    p.add_argument("--steady-value", choices=rj.STEADY_VALUES, help="statistic of the steady window")
    p.add_argument("--bb-source", choices=rj.BB_SOURCES, help="porous-base segments giving R_bb")
    p.add_argument("--exponents", help="'fit' (default) or x,y for the unification line, e.g. 2,1.7")
    p.add_argument("--weighting", "--fit-weighting", dest="weighting", choices=("gls", "ols"),
                   help="fit weighting (default gls)")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): the simplest nested jet power law the data do not reject (no "
                        "threshold b_jet, a common exponent); full: always the thesis's form")


def _settings_from_args(args) -> dict:
    s = {}
    for a, k in (("basis", "bed_mass_basis"), ("threshold", "steady_threshold_percent"), ("count", "steady_count"),
                 ("steady_value", "steady_value"), ("bb_source", "bb_source"), ("exponents", "exponents"),
                 ("weighting", "fit_weighting"), ("model_selection", "model_selection")):
        v = getattr(args, a, None)
        if v is not None:
            s[k] = v
    return s


SETTING_MEANINGS = {
    "bed_mass_basis": "bed mass in Eq 5-12: at the closing weighing (measurement), at the interval start, or m_bed,0",
    "steady_threshold_percent": "threshold on e, the relative difference of consecutive rates (Eq 5-14) [%]",
    "steady_count": "consecutive e values that must be below the threshold",
    "steady_value": "statistic of the steady window reported as the steady rate",
    "window_from": "steady from the rate completing the qualifying run (run_end) or from the run's first rate",
    "drift_limit_percent": "largest linear drift across a steady window before a later start is tried [%]",
    "bb_source": "porous-base segments whose steady windows give R_bb",
    "fit_weighting": "gls: known covariance of the R_jet values (shared R_bb); ols: plain least squares",
    "exponents": "exponents of the unification line: fit (the power law kept by the model selection, rounded) or x,y",
    "exponent_decimals": "decimals the fitted exponents are rounded to before the unification line",
    "tdh_margin": "freeboard/TDH below this is marginal (criterion a)",
    "jet_height_ratio_max": "largest h_jet/h_bed for criterion b",
    "slug_ratio_max": "largest h_bed/d_bed for criterion d",
    "u_sup_tolerance": "allowed |u_sup/v_t(d_p,inf) - 1| for the entrainment criterion",
    "reference_u_jet_m_s": "u_jet of the d_or series in the fits (default: the largest)",
    "reference_d_or_mm": "d_or of the u_jet series in the fits (default: the largest)",
    "sensitivity": "also re-reduce with e < 10/15/20 %, count 1/2 and both window starts (a table)",
    **SELECTION_MEANINGS,
}

register(ExperimentKind(
    name="jet", title="Fluidised-bed jet and bubbling-bed attrition", reduce=reduce, schema=SCHEMA, folder="jet",
    order=40, add_arguments=_add_arguments, settings_from_args=_settings_from_args,
    extra={"setting_meanings": SETTING_MEANINGS},
    help="Reduce sleeve-filter weighings of a fluidised-bed jet-attrition campaign: normalised loss rates (Eqs "
         "5-12/5-13), steady windows by the 15 % criterion (Eq 5-14), R_bb, R_jet per condition (Eq 5-15), the jet "
         "power law, the unification line (c_jet, b_jet), u_jet,0 per orifice and the design checks of §5.3.1."))
