"""Fluidised-bed jet and bubbling-bed attrition (thesis Chapter 5): validated weighings → condition segments and
their steady windows (:mod:`~labreduce.kinds.jet.steady`), Ṙ_bb, Ṙ_jet per condition (Eq 5-15), the power laws and
the unification line (:mod:`~labreduce.kinds.jet.fits`), the design checks (:mod:`~labreduce.kinds.jet.design`),
and the sensitivity to the reading of the steady-state rule. Pure functions on DataFrames; the result is a
:class:`~labreduce.kinds.jet.result.JetResult`.

Inside this module every quantity is a plain SI float (s, kg, m, m s⁻¹, s⁻¹); timestamps are kept as pandas
Timestamps only for reporting.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.modelselect import (SELECTION_DEFAULTS, NestedComparison, SelectionPolicy,
                                        jet_power_law_comparisons, selection_policy)
from labreduce.kinds.jet.design import Setup, condition_table, design_checks
from labreduce.kinds.jet.fits import (JetUnificationFit, exponents_fitted, fit_unification, jet_power_law_fits,
                                      jet_rate_covariance, kept_power_law, select_jet_model, unification_exponents)
from labreduce.kinds.jet.result import JetCampaign, JetResult
from labreduce.kinds.jet.schema import SCHEMA, read_jet_workbook
from labreduce.kinds.jet.steady import (BED_MASS_BASES, STEADY_VALUES, loss_rates, steady_state_window,
                                        window_drift, window_rate)
from labreduce.physics import fluidisation as fl
from labreduce.readers.workbook import find_workbooks

BB_SOURCES = ("conditioning", "all", "first", "last")
WINDOW_STARTS = ("run_end", "run_start")
FIT_WEIGHTINGS = ("gls", "ols")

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

_CHOICES = {"bed_mass_basis": BED_MASS_BASES, "steady_value": STEADY_VALUES, "window_from": WINDOW_STARTS,
            "fit_weighting": FIT_WEIGHTINGS, "bb_source": BB_SOURCES}


def checked_settings(settings: dict | None) -> dict:
    """The defaults updated by ``settings``; an InputError (naming the setting) for a value out of its choices or
    a steady-state rule that is not a threshold > 0 % with a whole count ≥ 1."""
    st = {**DEFAULT_SETTINGS, **(settings or {})}
    for name, choices in _CHOICES.items():
        if st[name] not in choices:
            raise InputError(f"unknown {name}", field=name, expected=" or ".join(choices), got=st[name])
    try:
        ok = float(st["steady_threshold_percent"]) > 0 and int(st["steady_count"]) == float(st["steady_count"]) >= 1
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InputError("bad steady-state settings", field="steady_threshold_percent/steady_count",
                         expected="a threshold > 0 % and a whole count >= 1",
                         got=f"{st['steady_threshold_percent']}, {st['steady_count']}")
    return st


# ------------------------------------------------------------------------------------------- intervals and segments

def _segments(cond_keys: list[tuple]) -> list[int]:
    """Segment number of each interval: a new segment wherever the condition changes."""
    seg, ids = 0, []
    prev = None
    for k in cond_keys:
        if prev is not None and k != prev:
            seg += 1
        ids.append(seg)
        prev = k
    return ids


def condition_intervals(w: pd.DataFrame, setup: Setup, st: dict, flags: list[Flag]) -> pd.DataFrame:
    """Loss rate per weighing interval (Eqs 5-12, 5-13) with its condition (phase, u_jet, d_or) and segment; a
    filter replacement (no rate for the interval ending there) is flagged."""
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
    return iv


def _cond_text(rec) -> str:
    if rec["phase"] == "porous":
        return "porous base"
    return f"jet {rec['u_jet_m_s']:g} m/s, {rec['d_or_mm']:g} mm"


def steady_segment(s: int, g: pd.DataFrame, iv: pd.DataFrame, st: dict, flags: list[Flag]) -> dict:
    """One condition segment: its steady window by Eq 5-14 (marked in ``iv``) and steady rate, or why not."""
    thr, cnt = float(st["steady_threshold_percent"]), int(st["steady_count"])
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
    if not win.steady:
        flags.append(Flag("not_steady", f"segment {s} ({_cond_text(rec)})", f"never steady: {win.reason}; last "
                          "rates " + ", ".join(f"{v:.3g}" for v in rec["last_rates_per_s"]) + " s⁻¹",
                          level="warning"))
        return rec
    wg = gm.iloc[win.start:]
    iv.loc[wg.index, "steady"] = True
    val, se, n = window_rate(wg["dm_kg"], wg["bed_mass_kg"], wg["dt_s"], st["steady_value"])
    rec.update(steady_from=wg.iloc[0]["t_start"], rate_per_s=val, rate_se_per_s=se, n_window=n)
    if n >= 4:
        drift = window_drift(wg, val)
        rec["drift_fraction"] = float(drift)
        limit = st["drift_limit_percent"] if st["drift_limit_percent"] is not None else thr
        if abs(drift) > limit / 100:
            flags.append(Flag("drift", f"segment {s}", f"rates drift by {100 * drift:.0f} % across the steady "
                              "window (a slow transient the neighbour criterion does not see)", level="warning"))
    return rec


def steady_segments(iv: pd.DataFrame, st: dict, flags: list[Flag]) -> pd.DataFrame:
    """The condition segments with their steady windows (``iv`` gains ``e_percent`` and ``steady``)."""
    iv["e_percent"] = np.nan
    iv["steady"] = False
    return pd.DataFrame([steady_segment(s, g, iv, st, flags) for s, g in iv.groupby("segment", sort=True)])


# ------------------------------------------------------------------------------------------------ rates

def bubbling_bed_baseline(iv: pd.DataFrame, segs: pd.DataFrame, st: dict,
                          flags: list[Flag]) -> tuple[float, float, int]:
    """Ṙ_bb, its standard error and n: the steady windows of the porous-base segments named by ``bb_source``
    (conditioning: those after the first jet)."""
    por = segs[(segs["phase"] == "porous") & segs["steady"]]
    if not len(por):
        flags.append(Flag("no_baseline", "porous base", "no steady porous-base segment: R_bb and R_jet are undefined",
                          level="error"))
        return float("nan"), float("nan"), 0
    first_jet = segs.index[segs["phase"] == "jet"].min() if (segs["phase"] == "jet").any() else None
    cond_por = por[por.index > first_jet] if first_jet is not None else por.iloc[0:0]
    if st["bb_source"] == "conditioning" and not len(cond_por):
        flags.append(Flag("baseline", "porous base", "no steady conditioning phase after a jet: R_bb from every "
                          "steady porous-base segment", level="info"))
    pick = {"conditioning": cond_por if len(cond_por) else por, "all": por, "first": por.iloc[:1],
            "last": por.iloc[-1:]}[st["bb_source"]]
    wg = iv[iv["segment"].isin(pick["segment"]) & iv["steady"] & iv["measured"]]
    return window_rate(wg["dm_kg"], wg["bed_mass_kg"], wg["dt_s"],
                       "window_mean" if st["steady_value"] == "last" else st["steady_value"])


JET_TABLE_COLUMNS = ["u_jet_m_s", "d_or_mm", "d_or_m", "segments", "steady", "R_tot_per_s", "R_tot_se", "n",
                     "R_jet_per_s", "R_jet_se"]


def jet_condition_rates(iv: pd.DataFrame, segs: pd.DataFrame, st: dict, R_bb: float, R_bb_se: float) -> pd.DataFrame:
    """Steady total and jet-induced rates per jet condition (u_jet, d_or): Ṙ_jet = Ṙ_tot − Ṙ_bb (Eq 5-15)."""
    jrows = []
    for (u, dmm), g in segs[segs["phase"] == "jet"].groupby(["u_jet_m_s", "d_or_mm"], sort=True):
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
    jt = pd.DataFrame(jrows, columns=JET_TABLE_COLUMNS)
    return jt.astype({c: float for c in ("u_jet_m_s", "d_or_mm", "d_or_m", "R_tot_per_s", "R_tot_se", "R_jet_per_s",
                                         "R_jet_se")}).astype({"n": int, "steady": bool})


# ------------------------------------------------------------------------------------------------ fits

def _fit_sigma(good: pd.DataFrame, R_bb_se: float, st: dict, flags: list[Flag]):
    """Covariance of the Ṙ_jet for GLS fits (None: ordinary least squares)."""
    if st["fit_weighting"] != "gls":
        return None
    if np.isfinite(good["R_tot_se"]).all() and np.isfinite(R_bb_se) and (good["R_tot_se"] > 0).all():
        return jet_rate_covariance(good["R_tot_se"], R_bb_se)
    flags.append(Flag("weighting", "jet fits", "standard errors missing for some condition (window of one rate): "
                      "fits fall back to ordinary least squares", level="warning"))
    return None


def jet_fits(jt: pd.DataFrame, setup: Setup, st: dict, policy: SelectionPolicy, R_bb_se: float, flags: list[Flag],
             intercept: bool | None = None) -> tuple[dict, JetUnificationFit | None]:
    """The power-law fits, the model selection and the unification line of the steady Ṙ_jet.

    The unification exponents come from the power law kept (with a common exponent x = y), and the line has an
    intercept −b_jet only when the threshold term is kept (else Ṙ_jet = c_jet X, no transition velocity);
    ``intercept`` (True/False) overrides the latter.
    """
    good = jt[np.isfinite(jt["R_jet_per_s"])]
    if not len(good):
        return {}, None
    u_ref = st["reference_u_jet_m_s"] or float(good["u_jet_m_s"].max())
    d_ref = (st["reference_d_or_mm"] or float(good["d_or_mm"].max())) * 1e-3
    sigma = _fit_sigma(good, R_bb_se, st, flags)
    fits = jet_power_law_fits(good, u_ref, d_ref, flags, sigma=sigma)
    fits["u_ref"], fits["d_ref"] = u_ref, d_ref
    # the simpler nested alternatives the data may not reject: no threshold term, then one common exponent
    fits["model_selection"] = jet_power_law_comparisons(
        good, None if sigma is None else np.sqrt(np.diag(sigma)), u_ref, d_ref, policy=policy)
    sel = select_jet_model(fits["model_selection"], policy)
    fits["selection"] = sel
    fits["kept"] = kept_power_law(good, u_ref, d_ref, sigma, sel, fits, flags)
    if not sel.is_full:
        flags.append(Flag("model_selection", "jet power law", "; ".join(sel.sentences()[:2]) + f": the "
                          f"{sel.used} is used (model_selection=full gives the thesis's full form)", level="info"))
    x, y = unification_exponents(st, fits, flags)
    single = [v for v, c in (("jet velocity", "u_jet_m_s"), ("orifice size", "d_or_m")) if good[c].nunique() < 2]
    if x is not None and single and exponents_fitted(st):
        # one level of a variable leaves its exponent unidentified: x = y would be an assumption, not a fit
        flags.append(Flag("not_fitted", "unification", f"one {single[0]} only: its exponent is not identified "
                          "by the data, so no unification line or jet kernel is fitted; give the exponents with "
                          "the setting exponents=x,y (the thesis's 2,1.7)", level="warning"))
        x = y = None
    if x is None:
        return fits, None
    if setup.alpha_H_Kc2 is None:
        flags.append(Flag("not_fitted", "unification", "αH/K_c² of the material is not given (sheet "
                          "materials): the unification line and c_jet are not computed", level="warning"))
        return fits, None
    through_origin = (not sel.with_threshold) if intercept is None else not intercept
    try:
        return fits, fit_unification(good["R_jet_per_s"], good["u_jet_m_s"], good["d_or_m"], setup.alpha_H_Kc2,
                                     setup.rho_p, x, y, setup.n_or, sigma=sigma, through_origin=through_origin)
    except InputError as e:
        flags.append(Flag("not_fitted", "unification", e.message, level="warning"))
        return fits, None


# ------------------------------------------------------------------------------------------- the reduction

def reduce_jet_tables(weighings: pd.DataFrame, setup: Setup, settings: dict, files=(), flags=(),
                      curve: pd.DataFrame | None = None, intercept: bool | None = None) -> JetResult:
    """Reduce validated weighings (SI columns t_s, filter_kg, replaced, phase, u_jet, d_or, timestamp, _row).

    The jet power law and the unification line follow the model selection (settings ``model_selection``,
    ``selection_criterion``, ``selection_alpha``; :func:`~labreduce.kinds.jet.fits.select_jet_model`), see
    :func:`jet_fits`; :func:`steady_state_sensitivity` uses ``intercept`` to keep its rows comparable with the
    main result.
    """
    st = checked_settings(settings)
    policy = selection_policy(st)
    flags = list(flags)
    w = weighings.reset_index(drop=True)
    iv = condition_intervals(w, setup, st, flags)
    segs = steady_segments(iv, st, flags)
    R_bb, R_bb_se, n_bb = bubbling_bed_baseline(iv, segs, st, flags)
    jt = jet_condition_rates(iv, segs, st, R_bb, R_bb_se)
    fits, uni = jet_fits(jt, setup, st, policy, R_bb_se, flags, intercept=intercept)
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


SENSITIVITY_GRID = [(thr, cnt, wf) for thr in (10.0, 15.0, 20.0) for cnt in (1, 2) for wf in WINDOW_STARTS]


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


def reduce_workbook(path: Path, **settings) -> JetResult:
    """Read, validate and reduce one jet workbook (an .xlsx or a folder of sheet CSVs)."""
    book = read_jet_workbook(path)
    res = reduce_jet_tables(book.weighings, book.setup, {**book.settings, **settings}, files=book.files,
                            flags=book.flags, curve=book.curve)
    res.name = Path(path).stem
    return res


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
