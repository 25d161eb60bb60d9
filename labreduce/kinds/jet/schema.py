"""Workbook schema of the jet kind and the reading of one workbook into validated SI tables (thesis Ch. 5).

One workbook per experiment (EXP 1, EXP 2, ...): sheets ``weighings``, ``setup``, ``materials``, optionally
``fluidisation_curve`` and ``settings``. A campaign folder ``jet/`` may hold several; sub-folders of CSVs without a
``weighings.csv`` (such as ``jet/bed_psd/`` PSD exports) are ignored. :func:`read_jet_workbook` gives the weighings
in SI columns, the :class:`~labreduce.kinds.jet.design.Setup`, the fluidisation curve, the settings and the flags.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.modelselect import SELECTION_DEFAULTS, SELECTION_MEANINGS, selection_policy
from labreduce.kinds.jet.design import Setup
from labreduce.physics.fluidisation import u_mf_from_curve
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, row_error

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

WEIGHINGS_SHEET = Sheet("weighings", (
    Column("timestamp", kind="datetime", description="date and time of the weighing"),
    Column("filter_mass", "g", min=0, min_exclusive=True, description="sleeve filter mass as weighed"),
    Column("phase", kind="str", choices=("porous", "jet"),
           description="condition during the interval ending here: porous (base only) or jet"),
    Column("u_jet", "m_s", min=0, max=1_000.0,  # physical ceiling (issue 18)
           blank_ok=True, required=False, default=_NAN,
           description="jet (orifice) gas velocity, jet rows"),
    Column("d_or", "mm", min=0, blank_ok=True, required=False, default=_NAN,
           description="orifice diameter, jet rows"),
    Column("filter_replaced", kind="bool", required=False, default=False,
           description="true: a new filter, this mass is its tare"),
    Column("note", kind="str", required=False, blank_ok=True, default=""),
), description="twice-daily filter weighings",
    example_rows=({"timestamp": "2019-02-04 08:30", "filter_mass_g": 412.37, "phase": "porous"},
                  {"timestamp": "2019-02-04 18:00", "filter_mass_g": 416.91, "phase": "porous"}))

SETUP_SHEET = Sheet("setup", (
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
), description="one row: rig and operating set-up")

MATERIALS_SHEET = Sheet("materials", (
    Column("material", kind="str"),
    Column("density", "kg_m3", min=0, min_exclusive=True, max=25_000.0,  # denser than any solid (issue 18)
           description="particle envelope density"),
    Column("alpha_H_Kc2", "m2_J", min=0, min_exclusive=True, blank_ok=True, required=False, default=_NAN,
           description="breakability index αH/K_c² (impact tests)"),
), unique=("material",), example_rows=({"material": "F-CLC", "density_kg_m3": 3300,
                                         "alpha_H_Kc2_m2_J": 2.69e-5},))

FLUIDISATION_CURVE_SHEET = Sheet("fluidisation_curve", (
    Column("u", "m_s", min=0, max=1_000.0, description="superficial velocity"),
    Column("dp", "Pa", description="bed pressure drop ΔP₂"),
), required=False, description="porous base only, for u_mf")

SETTINGS_SHEET = Sheet("settings", (
    Column("setting", kind="str"),
    Column("value", kind="str"),
), required=False, unique=("setting",))

SCHEMA = WorkbookSchema(kind="jet", instructions=INSTRUCTIONS, sheets=(
    WEIGHINGS_SHEET, SETUP_SHEET, MATERIALS_SHEET, FLUIDISATION_CURVE_SHEET, SETTINGS_SHEET))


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


def read_settings(book) -> dict:
    """The optional 'settings' sheet as typed values; a bad row is an InputError naming file, sheet and row."""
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


@dataclass
class JetWorkbook:
    """One jet workbook read and validated: SI weighings (:func:`validate_weighings`), the set-up, the
    fluidisation curve (u [m/s], dp [Pa]; None without the sheet), the sheet settings, flags and files."""

    weighings: pd.DataFrame
    setup: Setup
    curve: pd.DataFrame | None
    settings: dict
    flags: list[Flag] = field(default_factory=list)
    files: list = field(default_factory=list)


def read_jet_workbook(path) -> JetWorkbook:
    """Read and validate one jet workbook (an .xlsx or a folder of sheet CSVs); u_mf from the fluidisation curve
    (two-line intersection) when it has at least 4 points."""
    book = read_workbook(Path(path), SCHEMA)
    settings = read_settings(book)
    w = validate_weighings(book["weighings"])
    setup = setup_from_sheets(book["setup"], book["materials"])
    curve = None
    fc = book.get("fluidisation_curve")
    if fc is not None and len(fc):
        curve = pd.DataFrame({"u": fc["u_m_s"].to_numpy(float), "dp": fc["dp_Pa"].to_numpy(float)})
        if len(curve) >= 4:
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
    return JetWorkbook(w, setup, curve, settings, flags, list(book.files))
