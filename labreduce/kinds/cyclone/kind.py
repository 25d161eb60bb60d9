"""Experiment kind ``cyclone``: multi-pass cyclone attrition tests, thesis Chapter 4.

A narrow size cut (15 g) passes a Stairmand cyclone 20 times; after each pass it is sieved on the cut-off sieve and
only the mother particles are fed to the next pass. This module holds the data-entry schema, reads and validates
workbooks (every bad cell or record named by file, sheet, row and column), calls the pure reductions of
:mod:`labreduce.kinds.cyclone.reduction`, and draws the figures and report sections. :func:`synthetic_campaign` builds
the example campaign of ``raw_data/cyclone/`` (``scripts/generate_cyclone.py``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.kinds import ExperimentKind, register
from labreduce.fits.modelselect import POLICIES, SELECTION_DEFAULTS, SELECTION_MEANINGS, selection_policy
from labreduce.readers.workbook import Column, Sheet, WorkbookSchema, read_workbook, row_error, find_workbooks
from labreduce.physics.breakage import cutoff_sieve, fragmentation_threshold, representative_size
from labreduce.kinds.cyclone.reduction import (FIT_ERRORS, FIT_WEIGHTINGS, LUMP_EXPONENTS, THESIS_EXPONENTS,
                                          CycloneResult, chaining_differences, fit_across_conditions, gas_density,
                                          inlet_velocity, pass_extents, solids_loading, summarise_conditions,
                                          unification_errors)

#: Cyclone geometry of thesis Table 6-4 ("Cyclone (Figure 4-4)"), metres. The inlet pipe is 0.33 m in the Ch.4
#: text and 0.35 m in Table 6-4; the template keeps the table's value.
TABLE_6_4_GEOMETRY = {"a_cyc_m": 0.02, "b_cyc_m": 0.01, "d_cyc_m": 0.04, "d_rec_m": 0.01, "d_VF_m": 0.02,
                      "h_body_m": 0.08, "h_VF_m": 0.03, "h_tot_m": 0.16, "L_inlet_m": 0.35}

DEFAULT_SETTINGS = {
    "balance_resolution_g": 1e-4,  # thesis §4.2.3
    "chain_tolerance_g": None,  # feed of pass n above mother of pass n-1 by more than this: an error (None: 10
    # balance resolution steps, 1e-3 g for the thesis's balance)
    "breakability_m2_J": 2.69e-5,  # αH/K_c² of washed F-CLC, Table 3-3
    "representative_size": "arithmetic",  # Table 4-1: "arithmetic mean of above"
    "power_law_method": "joint",  # which exponents `power_law` reports: joint | one_variable
    "min_passes": 3,  # passes left after exclusions for a test to enter the fits
    "velocity_rtol": 0.05,  # given and computed velocity / loading may differ by this before a warning
    "fit_weighting": "passes",  # estimator of the unification line: passes (WLS on the SE of each mean, see
    # benchmarks/cyclone_unification.py) | ols (the thesis) | relative (FGLS)
    "fit_errors": "auto",  # its errors: auto (textbook for ols and passes, HC3 for relative) | nonrobust | HC3
    **SELECTION_DEFAULTS,  # issue 8: the unification line through the origin unless the data reject it
}

SETTING_MEANINGS = {
    "balance_resolution_g": "balance resolution; passes with debris at or below it are excluded from fits",
    "chain_tolerance_g": "largest excess of a pass feed over the previous mother mass accepted (with a warning)",
    "breakability_m2_J": "single-particle breakability index αH/K_c² in the lumped group X",
    "representative_size": "representative size of a sieve cut (arithmetic as Table 4-1, or geometric)",
    "power_law_method": "which power-law exponents are reported as the result (joint or one_variable)",
    "min_passes": "passes remaining after exclusions for a test to enter the fits",
    "velocity_rtol": "relative difference between a given and a computed velocity/loading before a warning",
    "fit_weighting": "estimator of the unification line: passes (default; WLS with 1/SE² of each test's mean over "
                     "its passes), ols (the thesis's) or relative (FGLS for var(R) = s0² + c²R̂², as the impact kind)",
    "fit_errors": "standard errors of the unification line and its intercept test: auto (textbook for ols and "
                  "passes, HC3 for relative), nonrobust or HC3 (robust Wald F-test of the intercept)",
    **SELECTION_MEANINGS,
}

def _significance_level(value) -> float:
    """``selection_alpha`` read by :func:`labreduce.fits.modelselect.selection_policy`, so that a bad value gets the
    message the impact and jet kinds give ("significance level out of range ... got 'abc'")."""
    return selection_policy({**SELECTION_DEFAULTS, "selection_alpha": value}).alpha


_SETTING_TYPES = {"balance_resolution_g": float, "chain_tolerance_g": float, "breakability_m2_J": float,
                  "representative_size": str, "power_law_method": str, "min_passes": int, "velocity_rtol": float,
                  "model_selection": str, "selection_criterion": str, "selection_alpha": _significance_level,
                  "fit_weighting": str, "fit_errors": str}

INSTRUCTIONS = """
Cyclone multi-pass attrition tests (thesis Chapter 4). One row per test in sheet 'conditions', one row per pass in
sheet 'passes'. Masses in grams as weighed after each pass: m_feed_g fed to the pass (pass 1: the fresh charge,
later passes: the mother particles recovered from the previous pass), m_mother_g retained on the cut-off sieve,
m_debris_g passing it (catch-pot), filter_gain_g the mass gain of the filter (counted as debris).
Pass numbers run 1, 2, 3 ... without gaps for every test. wall_cleaned (optional, true/false) marks a pass before
which the cyclone walls were cleaned of fines; the trend is then fitted as parallel lines per segment.
gas_velocity_m_s may be blank: it is then gas_flow_m3_s / (a_cyc_m * b_cyc_m) of sheet 'cyclone'.
solids_loading may be blank: it is then solids_rate_g_s / (rho_gas * gas_flow_m3_s), rho_gas of air at T_C and
P_Pa (default 20 C, 101325 Pa). cutoff_um may be blank: two sieves below feed_lo_um (ISO 565 R20 and R40/3).
Sheet 'cyclone' (optional): the geometry, default thesis Table 6-4. Sheet 'settings' (optional; setting, value):
balance_resolution_g (1e-4), chain_tolerance_g (10 x resolution), breakability_m2_J (2.69e-5), representative_size
(arithmetic|geometric), power_law_method (joint|one_variable), min_passes (3), model_selection (simplest: the
unification line through the origin unless the data reject it | full: always the line with intercept b_cyc),
selection_criterion (F|aicc), selection_alpha (0.05), fit_weighting (passes|ols|relative: the estimator of the
unification line, default passes), fit_errors (auto|nonrobust|HC3).
Sheet 'schumann' (optional): cumulative undersize of debris or product against size, per series, for the Schumann
plot of cyclone debris against single-particle debris.
Each sheet may also be given as <sheet>.csv in a folder. Reduce with: labreduce reduce cyclone PATH
"""

SCHEMA = WorkbookSchema(
    kind="cyclone",
    instructions=INSTRUCTIONS,
    sheets=(
        Sheet("conditions", (
            Column("test_id", kind="str", description="unique test identifier"),
            Column("material", kind="str", required=False, default="F-CLC", description="material name"),
            Column("feed_lo", "um", min=0, min_exclusive=True, description="lower sieve of the feed cut"),
            Column("feed_hi", "um", min=0, min_exclusive=True, description="upper sieve of the feed cut"),
            Column("cutoff", "um", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="cut-off sieve; blank = two sieves below feed_lo"),
            Column("gas_velocity", "m_s", min=0, min_exclusive=True, blank_ok=True, required=False,
                   default=np.nan, description="gas inlet velocity u_cyc,in; blank = gas flow / inlet area"),
            Column("solids_loading", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="solids loading μ [kg solids/kg gas] (Eq 4-2); blank = computed from the flows"),
            Column("gas_flow", "m3_s", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="gas volume flow (rotameter)"),
            Column("solids_rate", "g_s", min=0, min_exclusive=True, blank_ok=True, required=False,
                   default=np.nan, description="feeder solids rate (calibration)"),
            Column("T", "C", min=-50, max=200, blank_ok=True, required=False, default=np.nan,
                   description="gas temperature (blank: 20 °C)"),
            Column("P", "Pa", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="gas absolute pressure (blank: 101325 Pa)"),
        ), unique=("test_id",), description="one row per test (condition)",
            example_rows=({"test_id": "C-355-u20-mu0.1", "material": "F-CLC", "feed_lo_um": 355, "feed_hi_um": 400,
                           "cutoff_um": 300, "gas_velocity_m_s": 20, "solids_loading": 0.1,
                           "gas_flow_m3_s": 0.004, "solids_rate_g_s": 0.482, "T_C": 20, "P_Pa": 101325},)),
        Sheet("passes", (
            Column("test_id", kind="str", description="test, as in sheet 'conditions'"),
            Column("pass_no", kind="int", min=1, description="pass number 1, 2, 3 ..."),
            Column("m_feed", "g", min=0, min_exclusive=True, description="mass fed to this pass"),
            Column("m_mother", "g", min=0, description="mass retained on the cut-off sieve"),
            Column("m_debris", "g", min=0, description="catch-pot mass passing the cut-off sieve"),
            Column("filter_gain", "g", min=0, blank_ok=True, required=False, default=0.0,
                   description="mass gain of the filter (counts as debris)"),
            Column("wall_cleaned", kind="bool", blank_ok=True, required=False, default=False,
                   description="true if the cyclone walls were cleaned of fines before this pass"),
        ), unique=("test_id", "pass_no"), description="one row per pass",
            example_rows=({"test_id": "C-355-u20-mu0.1", "pass_no": 1, "m_feed_g": 15.0, "m_mother_g": 14.9712,
                           "m_debris_g": 0.0192, "filter_gain_g": 0.0041},
                          {"test_id": "C-355-u20-mu0.1", "pass_no": 2, "m_feed_g": 14.9712,
                           "m_mother_g": 14.9431, "m_debris_g": 0.0188, "filter_gain_g": 0.0039})),
        Sheet("cyclone", tuple(
            Column(k[:-2], "m", min=0, min_exclusive=True, blank_ok=True, required=False, default=v,
                   description=d) for (k, v), d in zip(TABLE_6_4_GEOMETRY.items(), (
                       "inlet height a_cyc", "inlet base b_cyc", "cyclone diameter", "bottom exit diameter",
                       "vortex finder diameter", "height of the cylindrical body",
                       "vortex finder height within the body", "total height", "inlet pipe length"))),
            required=False, description="cyclone geometry (default thesis Table 6-4)",
            example_rows=(dict(TABLE_6_4_GEOMETRY),)),
        Sheet("settings", (
            Column("setting", kind="str"),
            Column("value", kind="str"),
        ), required=False, unique=("setting",),
            example_rows=({"setting": "balance_resolution_g", "value": "0.0001"},)),
        Sheet("schumann", (
            Column("series", kind="str", description="e.g. 'cyclone 24 m/s' or 'single particle 26 m/s'"),
            Column("source", kind="str", choices=("cyclone", "single_particle"), description="test type"),
            Column("d", "um", min=0, min_exclusive=True, description="size (sieve opening or laser bin edge)"),
            Column("cum_undersize", "pct", min=0, max=100, description="cumulative mass undersize"),
            Column("d_feed", "um", min=0, min_exclusive=True, description="size the axis is normalised by "
                   "(lower sieve of the feed cut)"),
        ), required=False, unique=("series", "d_um"), description="optional Schumann-plot data"),
    ),
)


# ------------------------------------------------------------------------------------------------ reading

def _book_settings(book, settings: dict, flags: list[Flag]) -> dict:
    st = dict(DEFAULT_SETTINGS)
    s = book.get("settings")
    if s is not None:
        for i in range(len(s)):
            key = str(s["setting"].iloc[i]).strip()
            if key not in _SETTING_TYPES:
                raise row_error(s, i, "setting", "unknown setting", expected="one of " + ", ".join(_SETTING_TYPES),
                                got=key)
            try:
                st[key] = _SETTING_TYPES[key](s["value"].iloc[i])
                if key in SELECTION_DEFAULTS:  # checked here, where the row can still be named
                    selection_policy({key: st[key]})
            except InputError as e:  # selection_policy's message, located in the sheet
                raise row_error(s, i, "value", e.message, expected=e.expected, field=key,
                                got=s["value"].iloc[i]) from None
            except ValueError:
                raise row_error(s, i, "value", "bad setting value", expected=_SETTING_TYPES[key].__name__,
                                got=s["value"].iloc[i]) from None
    for k, v in settings.items():
        if k not in _SETTING_TYPES:
            # `labreduce run --set` hands every kind the same settings: one meant for another kind is noted, not fatal
            if not any(f.kind == "setting_ignored" and f.where == k for f in flags):
                flags.append(Flag("setting_ignored", k, "not a cyclone setting (known: " + ", ".join(_SETTING_TYPES)
                                  + "); ignored", level="warning"))
            continue
        try:
            st[k] = _SETTING_TYPES[k](v)
        except InputError:
            raise  # selection_alpha: selection_policy's InputError, naming the setting
        except ValueError:
            raise InputError("bad setting value", field=k, expected=_SETTING_TYPES[k].__name__, got=v) from None
    if st["representative_size"] not in ("arithmetic", "geometric"):
        raise InputError("bad setting value", field="representative_size", expected="arithmetic or geometric",
                         got=st["representative_size"])
    if st["power_law_method"] not in ("joint", "one_variable"):
        raise InputError("bad setting value", field="power_law_method", expected="joint or one_variable",
                         got=st["power_law_method"])
    for k in ("balance_resolution_g", "breakability_m2_J"):
        if not st[k] > 0:
            raise InputError("bad setting value", field=k, expected="a positive number", got=st[k])
    st["fit_weighting"] = str(st["fit_weighting"]).strip().lower()
    err = str(st["fit_errors"]).strip().lower()
    st["fit_errors"] = "HC3" if err == "hc3" else err
    unification_errors(st["fit_weighting"], st["fit_errors"])  # InputError naming fit_weighting / fit_errors
    pol = selection_policy(st)  # InputError naming model_selection / selection_criterion / selection_alpha
    st.update(model_selection=pol.mode, selection_criterion=pol.criterion, selection_alpha=pol.alpha)
    if st["chain_tolerance_g"] is None:
        st["chain_tolerance_g"] = 10 * st["balance_resolution_g"]
    if st["chain_tolerance_g"] < st["balance_resolution_g"]:
        raise InputError("chain tolerance below the balance resolution", field="chain_tolerance_g",
                         expected=f">= {st['balance_resolution_g']:g} g", got=st["chain_tolerance_g"])
    return st


def _geometry(book, flags: list[Flag]) -> dict:
    g = book.get("cyclone")
    if g is None or not len(g):
        return dict(TABLE_6_4_GEOMETRY, _default=True)
    if len(g) > 1:
        raise row_error(g, 1, None, "more than one geometry row", expected="one row describing the cyclone")
    return {k: float(g[k].iloc[0]) for k in TABLE_6_4_GEOMETRY}


def _conditions(book, geom: dict, st: dict, flags: list[Flag]) -> pd.DataFrame:
    c = book["conditions"].copy()
    out = []
    for i in range(len(c)):
        r = c.iloc[i]
        tid = r["test_id"]
        lo, hi = float(r["feed_lo_um"]), float(r["feed_hi_um"])
        if hi <= lo:
            raise row_error(c, i, "feed_hi_um", "upper sieve not above the lower one", expected=f"> {lo:g} µm",
                            got=hi)
        cut = float(r["cutoff_um"])
        if not np.isfinite(cut):
            try:
                cut = cutoff_sieve(lo)
            except ValueError as e:
                raise row_error(c, i, "cutoff_um", f"cut-off sieve blank and not derivable: {e}",
                                expected="a cut-off sieve opening in µm") from None
        if cut >= lo:
            raise row_error(c, i, "cutoff_um", "cut-off sieve not below the feed cut", expected=f"< {lo:g} µm",
                            got=cut)
        Q = float(r["gas_flow_m3_s"])
        T_C = float(r["T_C"]) if np.isfinite(r["T_C"]) else 20.0
        P = float(r["P_Pa"]) if np.isfinite(r["P_Pa"]) else 101325.0
        rho = float(gas_density(T_C + 273.15, P))
        u_given = float(r["gas_velocity_m_s"])
        u_comp = float(inlet_velocity(Q, geom["a_cyc_m"], geom["b_cyc_m"])) if np.isfinite(Q) else np.nan
        if np.isfinite(u_given):
            u = u_given
            if np.isfinite(u_comp) and abs(u_comp - u_given) > st["velocity_rtol"] * u_given:
                flags.append(Flag("inconsistent", f"test {tid}", f"given gas velocity {u_given:.4g} m/s differs "
                                  f"from gas_flow/(a·b) = {u_comp:.4g} m/s; the given value is used"))
        elif np.isfinite(u_comp):
            u = u_comp
            if geom.get("_default"):
                flags.append(Flag("default_geometry", f"test {tid}", "no sheet 'cyclone': the gas velocity is computed "
                                  "with the Table 6-4 inlet slot (0.02 m × 0.01 m)", level="info"))
        else:
            raise row_error(c, i, "gas_velocity_m_s", "gas velocity neither given nor computable",
                            expected="gas_velocity_m_s, or gas_flow_m3_s with the inlet a_cyc_m, b_cyc_m of sheet "
                                     "'cyclone'")
        mu_given = float(r["solids_loading"])
        ms = float(r["solids_rate_g_s"])
        mu_comp = float(solids_loading(ms * 1e-3, Q, rho)) if np.isfinite(ms) and np.isfinite(Q) else np.nan
        if np.isfinite(mu_given):
            mu = mu_given
            if np.isfinite(mu_comp) and abs(mu_comp - mu_given) > st["velocity_rtol"] * mu_given:
                flags.append(Flag("inconsistent", f"test {tid}", f"given solids loading {mu_given:.4g} differs "
                                  f"from solids_rate/(ρ_gas·gas_flow) = {mu_comp:.4g}; the given value is used"))
        elif np.isfinite(mu_comp):
            mu = mu_comp
            if not (np.isfinite(r["T_C"]) and np.isfinite(r["P_Pa"])):
                flags.append(Flag("default_gas_state", f"test {tid}", f"T_C or P_Pa blank: the gas density of the "
                                  f"loading is that of air at {T_C:g} °C, {P:g} Pa", level="info"))
        else:
            raise row_error(c, i, "solids_loading", "solids loading neither given nor computable",
                            expected="solids_loading, or solids_rate_g_s and gas_flow_m3_s (Eq 4-2)")
        d = float(representative_size(lo, hi, st["representative_size"]))
        out.append({"test_id": tid, "material": r["material"], "feed_lo_um": lo, "feed_hi_um": hi, "cutoff_um": cut,
                    "d_um": d, "gas_velocity_m_s": u, "solids_loading": mu, "gas_flow_m3_s": Q,
                    "gas_density_kg_m3": rho, "R_prime": float(fragmentation_threshold(cut, lo)),
                    "source": Path(book.path).name, "_row": int(r["_row"])})
    df = pd.DataFrame(out)
    df.attrs.update(c.attrs)
    return df


def _passes(book, conds: pd.DataFrame, st: dict, flags: list[Flag]) -> pd.DataFrame:
    p = book["passes"]
    res, tol = st["balance_resolution_g"], st["chain_tolerance_g"]
    known = set(conds["test_id"])
    for i in range(len(p)):
        if p["test_id"].iloc[i] not in known:
            raise row_error(p, i, "test_id", "test not listed in sheet 'conditions'",
                            expected="one of " + ", ".join(sorted(known)[:8]), got=p["test_id"].iloc[i])
    out = []
    for ci, c in enumerate(conds.itertuples()):
        sel = np.flatnonzero((p["test_id"] == c.test_id).to_numpy())
        if not len(sel):
            raise InputError("test has no passes in sheet 'passes'", file=conds.attrs.get("file"),
                             sheet="conditions", row=int(c._row), column="test_id", got=c.test_id)
        g = p.iloc[sel]
        order = np.argsort(g["pass_no"].to_numpy(), kind="stable")
        g = g.iloc[order]
        pos = sel[order]  # positions in the sheet frame, for row_error
        nos = g["pass_no"].to_numpy()
        expect = np.arange(1, len(nos) + 1)
        if not np.array_equal(nos, expect):
            j = int(np.flatnonzero(nos != expect)[0])
            missing = int(expect[j])
            if j and nos[j] == nos[j - 1]:  # (the reader's uniqueness check normally catches this first)
                why = f"pass {int(nos[j])} of test {c.test_id} is repeated (also row {int(g['_row'].iloc[j - 1])})"
            elif j:
                why = (f"pass {missing} of test {c.test_id} is missing (passes go from {int(nos[j - 1])} to "
                       f"{int(nos[j])})")
            else:
                why = f"pass {missing} of test {c.test_id} is missing (the lowest pass number is {int(nos[0])})"
            raise row_error(p, int(pos[j]), "pass_no", why, expected="pass numbers 1, 2, 3 ... without gaps")
        mf = g["m_feed_g"].to_numpy(float)
        mm = g["m_mother_g"].to_numpy(float)
        md = g["m_debris_g"].to_numpy(float)
        fg = g["filter_gain_g"].to_numpy(float)
        cleaned = g["wall_cleaned"].fillna(False).astype(bool).to_numpy().copy()
        cleaned[0] = False  # cleaning before the first pass starts no new segment
        segment = np.cumsum(cleaned)
        if cleaned.any():
            flags.append(Flag("wall_cleaned", f"test {c.test_id}", "cyclone walls cleaned before pass(es) "
                              + ", ".join(str(int(n)) for n in nos[cleaned]) + "; the trend over passes is fitted "
                              "as parallel lines, one intercept per segment (thesis Fig 4-8)", level="info"))
        for j in range(len(g)):
            if mm[j] > mf[j] + res:
                raise row_error(p, int(pos[j]), "m_mother_g", "mother mass exceeds the pass feed",
                                expected=f"<= m_feed_g = {mf[j]:g} g", got=mm[j])
            excess = mm[j] + md[j] + fg[j] - mf[j]
            if excess > tol:
                raise row_error(p, int(pos[j]), "m_debris_g", f"mother + debris + filter gain exceed the feed by "
                                f"{excess:.4g} g, beyond the tolerance {tol:g} g", expected="a closed mass balance")
            if excess > res:
                flags.append(Flag("mass_balance", f"test {c.test_id} pass {int(nos[j])}", f"collected mass exceeds "
                                  f"the feed by {excess:.4g} g (within the tolerance {tol:g} g)"))
        dchain = chaining_differences(mf, mm)
        for j in range(1, len(g)):
            dj = dchain[j]
            if dj > tol:
                raise row_error(p, int(pos[j]), "m_feed_g", f"feed of pass {int(nos[j])} ({mf[j]:g} g) exceeds the "
                                f"mother mass of pass {int(nos[j - 1])} ({mm[j - 1]:g} g, row "
                                f"{int(g['_row'].iloc[j - 1])}) by {dj:.4g} g, beyond the tolerance {tol:g} g",
                                expected="only the previous pass's mother particles are fed")
            if abs(dj) > res * (1 + 1e-6):
                flags.append(Flag("chaining", f"test {c.test_id} pass {int(nos[j])}",
                                  f"feed differs from the previous pass's mother mass by {dj:+.4g} g"))
        ext = pass_extents(mf, mm, md, fg, res)
        frag = ext["R"] > c.R_prime
        excluded = ext["at_resolution"] | frag
        for j in range(len(g)):
            out.append({"test_id": c.test_id, "pass_no": int(nos[j]), "m_feed_g": mf[j], "m_mother_g": mm[j],
                        "m_debris_g": md[j], "filter_gain_g": fg[j], "m_debris_total_g": ext["m_debris_total"][j],
                        "R_minus": ext["R_minus"][j], "R_plus": ext["R_plus"][j], "R_star": ext["R_star"][j],
                        "R": ext["R"][j], "loss_g": ext["loss"][j], "loss_fraction": ext["loss_fraction"][j],
                        "error_band": ext["error_band"][j], "chain_diff_g": dchain[j],
                        "wall_cleaned": bool(cleaned[j]), "segment": int(segment[j]),
                        "excluded": bool(excluded[j]),
                        "exclusion": ("above the fragmentation threshold R′" if frag[j] else
                                      "debris at or below the balance resolution" if excluded[j] else ""),
                        "source": c.source, "_row": int(g["_row"].iloc[j])})
        at_res = ext["at_resolution"] & ~frag
        if at_res.any():
            nx = [int(n) for n in nos[at_res]]
            which = "all passes" if len(nx) == len(g) else "passes " + ", ".join(map(str, nx))
            flags.append(Flag("excluded", f"test {c.test_id}", f"{len(nx)} of {len(g)} passes have debris at or "
                              f"below the balance resolution {res:g} g and are left out of the fits (as the thesis "
                              f"did with its 12 m/s data): {which}", level="info"))
        if frag.any():
            flags.append(Flag("fragmentation", f"test {c.test_id}", f"R above the fragmentation threshold R′ = "
                              f"{c.R_prime:.3f} (Eq 3-11) in passes {', '.join(str(int(n)) for n in nos[frag])}: "
                              "the mother/debris split is invalid; excluded from the fits", level="error"))
    return pd.DataFrame(out)


def _schumann(book) -> pd.DataFrame | None:
    s = book.get("schumann")
    if s is None or not len(s):
        return None
    s = s.copy()
    s["d_over_df"] = s["d_um"] / s["d_feed_um"]
    return s.drop(columns=["_row"])


def schumann_slopes(sch: pd.DataFrame, max_undersize_pct: float = 80.0) -> list[dict]:
    """Schumann (Gates-Gaudin-Schuhmann) slope m of each series: log F against log(d/d_f) over 0 < F < 80 %.

    Parallel lines (equal m) for cyclone and single-particle debris suggest the same breakage mechanism (thesis
    §4.2.4.2, Fig 4-10; the fitting of m is labreduce's addition, the thesis compares the curves by eye).
    """
    from labreduce.fits.linear import fit_line

    out = []
    for name, g in sch.groupby("series", sort=False):
        g = g[(g["cum_undersize_pct"] > 0) & (g["cum_undersize_pct"] < max_undersize_pct)]
        row = {"series": name, "source": g["source"].iloc[0] if len(g) else None, "n": int(len(g)),
               "slope_m": None, "slope_se": None, "slope_ci95": None}
        if len(g) >= 3:
            fit = fit_line(np.log(g["d_over_df"]), np.log(g["cum_undersize_pct"]), what=f"Schumann slope of {name}")
            row.update(slope_m=fit.slope, slope_se=fit.slope_se, slope_ci95=list(fit.slope_ci))
        out.append(row)
    return out


def reduce(path: Path, **settings) -> CycloneResult:
    """Read every cyclone workbook at ``path`` (a workbook, a CSV folder, or a folder of them) and reduce them.

    All tests of all workbooks are pooled for the power laws and the unification line (test ids must be unique
    across workbooks). ``settings`` override each workbook's sheet 'settings' (keys of :data:`DEFAULT_SETTINGS`).
    """
    path = Path(path)
    files = find_workbooks(path, SCHEMA)
    flags: list[Flag] = []
    conds, passes, sch, raw_files, sts, geoms = [], [], [], [], [], []
    seen: dict[str, str] = {}
    for f in files:
        book = read_workbook(f, SCHEMA)
        flags += book.flags
        st = _book_settings(book, settings, flags)
        geom = _geometry(book, flags)
        geoms.append({k: v for k, v in geom.items() if not k.startswith("_")})
        c = _conditions(book, geom, st, flags)
        for i, tid in enumerate(c["test_id"]):
            if tid in seen:
                raise InputError("test id used in two workbooks", file=c.attrs.get("file"), sheet="conditions",
                                 row=int(c["_row"].iloc[i]), column="test_id", got=tid,
                                 expected=f"unique test ids (also in {seen[tid]})")
            seen[tid] = c.attrs.get("file") or str(f)
        p = _passes(book, c, st, flags)
        conds.append(c)
        passes.append(p)
        s = _schumann(book)
        if s is not None:
            sch.append(s)
        raw_files += list(book.files)
        sts.append(st)
    st = sts[0]
    for other in sts[1:]:
        for k in ("breakability_m2_J", "representative_size", "power_law_method", "model_selection",
                  "selection_criterion", "selection_alpha", "fit_weighting", "fit_errors"):
            if other[k] != st[k]:
                flags.append(Flag("settings", k, f"workbooks disagree on {k} ({st[k]} and {other[k]}); the first "
                                  "workbook's value is used for the pooled fits"))
    conditions = pd.concat(conds, ignore_index=True)
    passes_df = pd.concat(passes, ignore_index=True)
    mats = conditions["material"].unique()
    if len(mats) > 1:
        flags.append(Flag("materials", "conditions", f"{len(mats)} materials ({', '.join(map(str, mats))}) are "
                          "pooled in one unification line"))
    summary, trends = summarise_conditions(passes_df, conditions.drop(columns=["_row"]), st["min_passes"])
    summary = summary.sort_values(["d_um", "gas_velocity_m_s", "solids_loading"], ascending=[False, True, True],
                                  kind="stable").reset_index(drop=True)
    for r in summary.itertuples():
        if not r.in_fits and len(r.excluded_passes) < r.n_passes:
            flags.append(Flag("excluded", f"test {r.test_id}", f"left out of the power laws and the unification "
                              f"line: fewer than {st['min_passes']} passes above the balance resolution",
                              level="info"))
    one, joint, uni = fit_across_conditions(summary, st["breakability_m2_J"], flags, selection_policy(st),
                                            weighting=st["fit_weighting"],
                                            cov_type=unification_errors(st["fit_weighting"], st["fit_errors"]),
                                            r_floor=_mean_extent_resolution(passes_df, summary,
                                                                            st["balance_resolution_g"]))
    sch_df = pd.concat(sch, ignore_index=True) if sch else None
    result = CycloneResult(kind="cyclone", files=sorted(set(Path(x) for x in raw_files)), flags=flags,
                           settings={k: st[k] for k in DEFAULT_SETTINGS}, passes=passes_df, conditions=summary,
                           trends=trends, one_variable=one, joint=joint, power_law_method=st["power_law_method"],
                           unification=uni, schumann=sch_df,
                           schumann_fits=schumann_slopes(sch_df) if sch_df is not None else [],
                           geometry=geoms[0],
                           material=str(pd.Series(conditions["material"]).mode().iloc[0]))
    return result


def _mean_extent_resolution(passes: pd.DataFrame, summary: pd.DataFrame, resolution_g: float) -> float:
    """Resolution of a test's mean extent: the balance resolution over the charge (the median first-pass feed),
    over √(median number of passes used) [-]: the floor of each mean's SE (fit_weighting=passes) and of s₀ in the
    FGLS variance model (fit_weighting=relative)."""
    first = passes.sort_values("pass_no").groupby("test_id")["m_feed_g"].first()
    n_used = (summary["n_passes"] - summary["excluded_passes"].map(len)).clip(lower=1)
    return float(resolution_g / np.median(first.to_numpy(float)) / np.sqrt(np.median(n_used)))


# ------------------------------------------------------------------------------------------------ figures

def _cond_label(r) -> str:
    return f"{r.feed_lo_um:g}-{r.feed_hi_um:g} µm, μ {r.solids_loading:.2g}"


def figure_R_vs_pass(result: CycloneResult):
    """R against pass number, one panel per gas velocity level, with the fitted trend lines."""
    import matplotlib.pyplot as plt

    from labreduce.kinds.cyclone.reduction import _levels

    c = result.conditions
    lv = _levels(c["gas_velocity_m_s"])
    levels = sorted(set(lv))
    n = len(levels)
    ncol = min(3, n)
    nrow = int(np.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.3 * ncol, 2.8 * nrow), squeeze=False)
    for k, L in enumerate(levels):
        ax = axes.flat[k]
        sub = c[lv == L]
        for j, r in enumerate(sub.itertuples()):
            p = result.passes[result.passes["test_id"] == r.test_id]
            col = f"C{j % 10}"
            ok = ~p["excluded"]
            ax.plot(p.loc[ok, "pass_no"], p.loc[ok, "R"], "o", ms=3, color=col, label=_cond_label(r))
            if (~ok).any():
                ax.plot(p.loc[~ok, "pass_no"], p.loc[~ok, "R"], "o", ms=3, mfc="none", color=col)
            tr = result.trends.get(r.test_id)
            if tr is not None:
                for sg, ps in p.groupby("segment"):
                    xs = np.array([ps["pass_no"].min(), ps["pass_no"].max()], float)
                    if sg in getattr(tr, "intercepts", {sg: None}):
                        ys = tr.predict(xs, sg) if hasattr(tr, "intercepts") else tr.predict(xs)
                        ax.plot(xs, ys, "-", lw=0.8, color=col)
        ax.set_title(f"u = {sub['gas_velocity_m_s'].mean():.3g} m/s", fontsize=9)
        ax.set_xlabel("pass number [-]")
        ax.set_ylabel("R per pass [-]")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
        ax.grid(alpha=0.3)
        ax.legend(fontsize=5.5)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    return fig


def figure_power_laws(result: CycloneResult):
    """Mean R against u, μ and d_p on log-log axes with the one-variable fits (Table 4-2 method)."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    from labreduce.kinds.cyclone.reduction import _levels

    c = result.conditions[result.conditions["in_fits"]]
    x_of = {"u": c["gas_velocity_m_s"].to_numpy(), "mu": c["solids_loading"].to_numpy(),
            "d": c["d_um"].to_numpy()}
    labels = {"u": "gas inlet velocity u [m/s]", "mu": "solids loading μ [kg/kg]", "d": "particle size d_p [µm]"}
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
    R = c["R_mean"].to_numpy()
    for ax, k in zip(axes, ("u", "mu", "d")):
        others = [o for o in ("u", "mu", "d") if o != k]
        keys = np.column_stack([_levels(x_of[o]) for o in others])
        ov = result.one_variable.get(k)
        groups = {}
        for i, key in enumerate(map(tuple, keys)):
            groups.setdefault(key, []).append(i)
        j = 0
        for key, idx in sorted(groups.items()):
            idx = np.array(idx)
            if len(np.unique(_levels(x_of[k][idx]))) < 3:
                continue
            col = f"C{j % 10}"
            j += 1
            names = {"u": "u", "mu": "μ", "d": "d_p"}
            lab = ", ".join(f"{names[o]} {np.mean(x_of[o][idx]):.3g}" for o in others)
            ax.plot(x_of[k][idx], R[idx], "o", ms=4, color=col, label=lab)
            xs = np.linspace(x_of[k][idx].min(), x_of[k][idx].max(), 20)
            # per-level log-log line through that level's points
            b = np.polyfit(np.log(x_of[k][idx]), np.log(R[idx]), 1)
            ax.plot(xs, np.exp(np.polyval(b, np.log(xs))), "-", lw=0.8, color=col)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(labels[k])
        ax.set_ylabel("mean R per pass [-]")
        title = f"index on {k}: " + (f"{ov.pooled:.2f} ± {ov.pooled_se:.2f}" if ov else "n/a")
        ax.set_title(title + f" (thesis {THESIS_EXPONENTS[k]})", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        if j:
            ax.legend(fontsize=5.5)
    fig.tight_layout()
    return fig


def figure_unification(result: CycloneResult):
    """Mean R against the lumped group X with the fitted line, its 95 % band and the excluded tests (Fig 4-13)."""
    import matplotlib.pyplot as plt

    from labreduce.physics.cyclone import lumped_group

    u = result.unification
    c = result.conditions
    X = lumped_group(c["gas_velocity_m_s"], c["d_um"] * 1e-6, c["solids_loading"],
                     result.settings["breakability_m2_J"])
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    inf = c["in_fits"].to_numpy()
    ax.errorbar(X[inf], c.loc[inf, "R_mean"], yerr=[c.loc[inf, "R_mean"] - c.loc[inf, "R_minus_mean"],
                                                    c.loc[inf, "R_plus_mean"] - c.loc[inf, "R_mean"]],
                fmt="o", ms=4, capsize=2, lw=0.8, label="mean R over the passes (bars: R⁻ … R⁺)")
    if (~inf).any():
        ax.plot(X[~inf], c.loc[~inf, "R_mean"], "s", color="0.6", ms=4, mfc="none",
                label="excluded (debris at balance resolution)")
    if u is not None:
        xs = np.linspace(0, X.max() * 1.05, 200)
        lo, hi = u.line.predict_band(xs)
        ax.fill_between(xs, lo, hi, color="C1", alpha=0.2, label="95 % band of the line")
        ax.plot(xs, u.line.predict(xs), "C1-", lw=1.2,
                label=(f"R = {u.c_cyc:.3g}·X (through the origin, b_cyc = 0; used)" if u.through_origin
                       else f"R = {u.c_cyc:.3g}·X − {u.b_cyc:.3g}"))
        if u.full is not None:  # the line with intercept the selection did not keep, for comparison
            p = u.selection.p_value if u.selection is not None else float("nan")
            ax.plot(xs, u.full.line.predict(xs), "k--", lw=0.8,
                    label=f"R = {u.full.c_cyc:.3g}·X − {u.full.b_cyc:.3g} (with intercept, not used; p = {p:.2g})")
    ax.axhline(0, color="0.5", lw=0.6)
    ax.set_xlabel("X = αH/K_c² u³ / (d_p μ^0.2) [m² kg⁻¹ s⁻¹]")
    ax.set_ylabel("mean extent of attrition per pass R [-]")
    ax.set_title("Cyclone unification line (thesis Fig 4-13, Eq 4-3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def figure_schumann(result: CycloneResult):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for name, g in result.schumann.groupby("series", sort=False):
        mk = "o-" if g["source"].iloc[0] == "cyclone" else "s--"
        ax.plot(g["d_over_df"], g["cum_undersize_pct"].clip(lower=1e-4), mk, ms=3.5, label=str(name))
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d / d_f [-]")
    ax.set_ylabel("cumulative undersize [%]")
    ax.set_title("Schumann plot: cyclone against single-particle debris (thesis Fig 4-10)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def cyclone_figures(result: CycloneResult) -> dict:
    figs = {"R_vs_pass": figure_R_vs_pass(result)}
    if result.conditions["in_fits"].sum() >= 3:
        figs["mean_R_vs_variables"] = figure_power_laws(result)
    figs["unification"] = figure_unification(result)
    if result.schumann is not None and len(result.schumann):
        figs["schumann"] = figure_schumann(result)
    return figs


_CAPTIONS = {
    "R_vs_pass": "Extent of attrition per pass against pass number, one panel per gas velocity; lines: the linear "
                 "trend per test; open markers: passes excluded (debris at or below the balance resolution).",
    "mean_R_vs_variables": "Mean R over the passes against gas velocity, solids loading and particle size at fixed "
                           "levels of the other two, with the per-level log-log lines (thesis Table 4-2 method).",
    "unification": "Mean R against the lumped group X with the unification line the kernel uses and its 95 % "
                   "confidence band (thesis Fig 4-13); when the model selection kept the line through the origin, "
                   "the dashed line is the line with intercept R = c_cyc X − b_cyc it was compared with.",
    "schumann": "Schumann plot: cumulative undersize against size normalised by the feed's lower sieve.",
}


def _estimator_sentence(st: dict) -> str:
    """The estimator of the unification line (settings fit_weighting, fit_errors) in words, for the Methods."""
    from labreduce.kinds.cyclone.reduction import unification_errors

    cov = unification_errors(st["fit_weighting"], st["fit_errors"])
    errs = ("heteroscedasticity-robust HC3 errors, the intercept tested by the HC3 Wald F-test" if cov == "HC3"
            else "textbook errors, the intercept tested by the nested F-test on the same weights")
    what = {"ols": "ordinary least squares, as the thesis (every test weighted alike)",
            "passes": "weighted least squares with weights 1/SE² of each test's mean over its passes (the SE from "
                      "the scatter about the test's trend; the scatter of the means grows with R, so unweighted "
                      "least squares lets the largest R dominate)",
            "relative": "feasible weighted least squares for a relative scatter, var(R) = s₀² + c²R̂² (as the "
                        "impact breakability line)"}[st["fit_weighting"]]
    return (f"The unification line is fitted by {what}, with {errs} (settings fit_weighting = "
            f"{st['fit_weighting']}, fit_errors = {st['fit_errors']}; benchmarks/cyclone_unification.py compares "
            "the estimators).")


def _selection_sentence(ks: dict, fn) -> str:
    """The nested comparison of the unification line in words: which line the kernel uses and why."""
    ms = ks.get("model_selection")
    if not ms:
        return ""
    n = f"n = {ms['n']}"
    aic = f"AICc {fn(ms['aicc_simple'])} without, {fn(ms['aicc_full'])} with the intercept"
    if not np.isfinite(ms["F"]):
        stat = f"{ms['reason']}; {n}"
    elif ms["criterion"] == "F":
        rel = "≥" if ms["p_value"] >= ms["alpha"] else "<"
        stat = f"F = {fn(ms['F'])}, p = {fn(ms['p_value'])} {rel} {fn(ms['alpha'])}; {aic}; {n}"
    else:
        stat = f"{aic}: {ms['reason']}; F = {fn(ms['F'])}, p = {fn(ms['p_value'])}; {n}"
    head = "Is the intercept needed? Line with intercept against the line through the origin. "
    if ks["through_origin"]:
        return (head + f"b_cyc = 0: the data do not support an intercept ({stat}), so the kernel uses the line "
                "through the origin R = c_cyc X and there is no transition velocity (attrition at any gas "
                "velocity). Setting model_selection = full gives the line with intercept (thesis Fig 4-13).")
    if ms["kept"] == ms["simple"]:  # model_selection = full overrode the comparison
        return (head + f"The data do not support an intercept ({stat}), but model_selection = full: the kernel "
                "uses the line with intercept, as the thesis does.")
    return (head + f"The data reject the line through the origin ({stat}): the kernel uses the line with intercept "
            "and its transition velocity.")


def _kernel_blocks(result: CycloneResult, ks: dict, fn, Paragraph, Table) -> list:
    """Report blocks of the unification line: the constants used, the model comparison, u_cyc,0 or its absence,
    and the full line when it is not the one used."""
    blocks = []
    thesis = "Thesis Table 6-4: c_cyc = 1.67×10⁻⁶ kg s m⁻², b_cyc = 4.95×10⁻⁵."
    cpart = (f"c_cyc = {fn(ks['c_cyc'])} ± {fn(ks['c_cyc_se'])} kg s m⁻² (95 %: {fn(ks['c_cyc_ci95'][0])} … "
             f"{fn(ks['c_cyc_ci95'][1])})")
    if ks["through_origin"]:
        blocks.append(Paragraph(f"Kernel: R = c_cyc X through the origin, {cpart}; b_cyc = 0 (model selection); "
                                f"R² = {fn(ks['r2'])}, n = {ks['n']}; fitted by {ks['method']}. {thesis}"))
    else:
        blocks.append(Paragraph(
            f"Kernel: R = c_cyc X − b_cyc, {cpart}; b_cyc = {fn(ks['b_cyc'])} ± {fn(ks['b_cyc_se'])} (95 %: "
            f"{fn(ks['b_cyc_ci95'][0])} … {fn(ks['b_cyc_ci95'][1])}); R² = {fn(ks['r2'])}, n = {ks['n']}; fitted by "
            f"{ks['method']}. {thesis}"))
    sentence = _selection_sentence(ks, fn)
    if sentence:
        blocks.append(Paragraph(sentence))
    fm = ks["full_model"]
    if ks["through_origin"]:
        blocks.append(Table("The two nested unification lines: the one the kernel uses (through the origin) and the "
                            "line with intercept it was compared with", pd.DataFrame([
                                {"line": "through the origin (used)", "c_cyc [kg s m⁻²]": ks["c_cyc"],
                                 "± SE": ks["c_cyc_se"], "b_cyc [-]": 0.0, "± SE ": None, "b_cyc 95 % low": None,
                                 "b_cyc 95 % high": None, "R² [-]": ks["r2"]},
                                {"line": "with intercept (model_selection=full)", "c_cyc [kg s m⁻²]": fm["c_cyc"],
                                 "± SE": fm["c_cyc_se"], "b_cyc [-]": fm["b_cyc"], "± SE ": fm["b_cyc_se"],
                                 "b_cyc 95 % low": fm["b_cyc_ci95"][0], "b_cyc 95 % high": fm["b_cyc_ci95"][1],
                                 "R² [-]": fm["r2"]}])))
        blocks.append(Paragraph("No transition velocity u_cyc,0: the line through the origin predicts attrition at "
                                "any gas velocity (Eq 4-4 needs b_cyc > 0)."))
    elif ks["u_cyc0_m_s"]:
        u0 = pd.DataFrame([{"d_p [µm]": float(k.split("|")[0]), "μ [-]": float(k.split("|")[1]),
                            "u_cyc,0 [m s⁻¹]": v, "95 % low": ks["u_cyc0_ci95_m_s"][k][0],
                            "95 % high": ks["u_cyc0_ci95_m_s"][k][1]} for k, v in ks["u_cyc0_m_s"].items()])
        blocks.append(Table("Transition velocity u_cyc,0 (Eq 4-4, exponent +1/3) per size and loading, with "
                            "its 95 % interval from Fieller's theorem for the abscissa intercept b_cyc/c_cyc "
                            "(a lower bound of 0: a line through the origin is not excluded)", u0))
    return blocks


def kernel_section_blocks(result: CycloneResult) -> list:
    """The blocks of the report section "Unification line and cyclone kernel" before its figure: the constants the
    kernel uses, the model comparison in words, u_cyc,0 or its absence, the full line when it is not the one used
    (no figures drawn: many-campaign tests read it)."""
    from labreduce.reports import Paragraph, Table
    from labreduce.core.format import fmt_number as fn

    ks = result.kernel_summary()
    if not ks:
        return [Paragraph("The unification line could not be fitted (see the flags).")]
    return _kernel_blocks(result, ks, fn, Paragraph, Table)


def cyclone_report_sections(result: CycloneResult) -> list:
    from labreduce.reports import Equation, Figure, Paragraph, Section, Table
    from labreduce.core.format import fmt_number as fn

    st = result.settings
    methods = Section("Methods", [
        Paragraph("Each test passes a narrow size cut (15 g in the thesis) through the cyclone repeatedly; after "
                  "each pass the catch-pot is sieved on the cut-off sieve and only the mother particles are fed to "
                  "the next pass (thesis §4.2.3). The filter's mass gain counts as debris. Per pass:"),
        Equation("R⁻ = m_de / m_f,  R⁺ = (m_f − m_mp) / m_f,  R* = m_de / (m_de + m_mp)", "3-6 to 3-8"),
        Equation("R = (R⁻ + R⁺) / 2,   m_de = catch-pot undersize + filter gain"),
        Equation("μ = ṁ_solids / ṁ_fluid,  ṁ_fluid = ρ_f Q,  u_cyc,in = Q / (a_cyc b_cyc)", "4-2"),
        Equation("X = αH/K_c² · u_cyc,in³ / (d_p μ^0.2),   R = c_cyc · X − b_cyc  (u > u_cyc,0)", "4-3"),
        Equation("u_cyc,0 = ( b_cyc d_p μ^0.2 / (αH/K_c² c_cyc) )^(+1/3)", "4-4"),
        Paragraph("Eq 4-4 is printed with the exponent −1/3; only +1/3 is the zero of the fitted line (it gives "
                  "about 6.4 m/s for 355-400 µm at μ = 0.1, consistent with attrition vanishing near 12 m/s), so "
                  "+1/3 is used (docs/decisions.md). Eq 4-3 is printed without the constant term; the fitted line "
                  "of Fig 4-13 has it. This reduction fits both and keeps the simpler line through the origin "
                  "(b_cyc = 0, no transition velocity) unless the data reject it "
                  + (f"(nested F-test at α = {fn(st['selection_alpha'])}" if st["selection_criterion"] == "F"
                     else "(AICc lower by more than 2 for the line with intercept")
                  + f"; setting model_selection = {st['model_selection']}"
                  + (", the line with intercept always used)." if st["model_selection"] == "full" else ").")
                  + " " + _estimator_sentence(st)),
        Paragraph(f"The chaining check compares each pass's feed with the previous pass's mother mass: a difference "
                  f"above the balance resolution ({fn(st['balance_resolution_g'])} g) is a warning, a feed larger "
                  f"than the previous mother mass by more than {fn(st['chain_tolerance_g'])} g an error. Passes whose "
                  "debris is at or below the balance resolution cannot be told from no attrition and are left out "
                  "of every fit, as the thesis did with its 12 m/s data. The mean R per test is the arithmetic mean "
                  "over the remaining passes; the trend is an OLS line of R against pass number. Power indices: "
                  "the thesis's one-variable log-log fits at fixed levels of the other two variables (reported as "
                  "one common slope over the levels, with the per-level spread as CV) and a joint log-linear fit "
                  "of ln R on ln u, ln μ, ln d_p; the "
                  + ("joint" if result.power_law_method == "joint" else "one-variable")
                  + " exponents are reported as the result (setting power_law_method). The representative size "
                  f"of a cut is the {st['representative_size']} mean of its sieves; αH/K_c² = "
                  f"{fn(st['breakability_m2_J'])} m² J⁻¹. Intervals are 95 % (Student t)."),
    ])
    c = result.conditions
    ctab = pd.DataFrame({"test": c["test_id"], "cut [µm]": c["feed_lo_um"].map("{:g}".format) + "-"
                         + c["feed_hi_um"].map("{:g}".format), "d_p [µm]": c["d_um"],
                         "u [m s⁻¹]": c["gas_velocity_m_s"], "μ [-]": c["solids_loading"],
                         "passes": c["n_passes"], "excluded": c["excluded_passes"].map(len),
                         "mean R [-]": c["R_mean"], "trend [pass⁻¹]": c["R_trend_per_pass"],
                         "trend SE": c["R_trend_se"], "in fits": c["in_fits"]})
    excl = c[c["excluded_passes"].map(len) > 0]
    if len(excl):
        pp = result.passes
        n_res = int((pp["exclusion"] == "debris at or below the balance resolution").sum())
        n_frag = int((pp["exclusion"] == "above the fragmentation threshold R′").sum())
        etext = (f"{n_res + n_frag} pass(es) of {len(excl)} test(s) are excluded from the fits: "
                 + (f"{n_res} had debris at or below the balance resolution ({fn(st['balance_resolution_g'])} g), as "
                    "the thesis excluded its 12 m/s data" if n_res else "")
                 + ("; " if n_res and n_frag else "")
                 + (f"{n_frag} had R above the fragmentation threshold R′ (Eq 3-11)" if n_frag else "")
                 + ". Per test: " + "; ".join(f"{r.test_id} ({len(r.excluded_passes)} of {r.n_passes})"
                                              for r in excl.itertuples()) + ".")
        out = c[~c["in_fits"]]
        if len(out):
            etext += (" Tests left out of the power laws and the unification line altogether: "
                      + ", ".join(out["test_id"]) + ".")
    else:
        etext = "No pass had debris at or below the balance resolution; no pass was excluded."
    figs = cyclone_figures(result)
    per = Section("Per-test extents and trends over passes", [
        Paragraph(etext),
        Table("Mean extent per pass and its linear trend against pass number, per test", ctab),
        Figure(_CAPTIONS["R_vs_pass"], figs.pop("R_vs_pass")),
    ])
    pl = result.power_law()
    rows = []
    for k in ("u", "mu", "d"):
        v = result.one_variable.get(k)
        rows.append({"variable": k, "one-variable (pooled)": v.pooled if v else None,
                     "± SE": v.pooled_se if v else None, "CV of levels": v.cv if v else None,
                     "joint": result.joint.exponents[k] if result.joint else None,
                     "± SE ": result.joint.exponents_se[k] if result.joint else None,
                     "thesis Table 4-2": THESIS_EXPONENTS[k], "lumped group": LUMP_EXPONENTS[k]})
    pw = Section("Power indices of mean R on gas velocity, loading and size", [
        Paragraph(f"Result: {pl['method']}. " + " ".join(
            f"exp_{k} = {fn(pl[f'exp_{k}'])} (95 %: {fn(pl[f'exp_{k}_ci95'][0])} … {fn(pl[f'exp_{k}_ci95'][1])})."
            for k in ("u", "mu", "d") if pl.get(f"exp_{k}") is not None)),
        Table("Power indices: one-variable fits (thesis method), joint log-linear fit, thesis values and the "
              "rounded exponents of the lumped group", pd.DataFrame(rows)),
    ])
    if "mean_R_vs_variables" in figs:
        pw.blocks.append(Figure(_CAPTIONS["mean_R_vs_variables"], figs.pop("mean_R_vs_variables")))
    ip = result.inlet_pipe_table()
    pw.blocks += [
        Paragraph("The size index may be \"an artefact of the experimental set up allowing smaller particles to "
                  "accelerate faster than larger ones\" (thesis §4.2.4.4). The CFD-DEM correlation of the particle "
                  "velocity along the inlet pipe (d_p in µm, L_max = 1 m; fitted for F-CLC, 196-377.5 µm) gives the "
                  "velocity ratio each cut reaches:"),
        Equation("v_p,cyc,in = u_cyc,in · A_p L/L_max / (B_p + L/L_max),  A_p = 1.134 d_p^−0.136,  "
                 "B_p = 1.186×10⁻⁴ d_p^1.181", "4-59 to 4-61"),
        Table(f"Particle to gas velocity ratio at the end of the {fn(float(ip['L_inlet_m'].iloc[0]))} m inlet pipe "
              "and at L_max", pd.DataFrame({"d_p [µm]": ip["d_um"], "A_p [-]": ip["A_p"], "B_p [-]": ip["B_p"],
                                            "v_p/u at L [-]": ip["v_p_over_u_at_L"],
                                            "v_p/u at L_max [-]": ip["v_p_over_u_at_Lmax"]}))]
    kern = Section("Unification line and cyclone kernel", kernel_section_blocks(result))
    kern.blocks.append(Figure(_CAPTIONS["unification"], figs.pop("unification")))
    sections = [methods, per, pw, kern]
    if "schumann" in figs:
        sm = pd.DataFrame([{"series": r["series"], "source": r["source"], "n": r["n"], "slope m": r["slope_m"],
                            "± SE": r["slope_se"]} for r in result.schumann_fits])
        sections.append(Section("Breakage pattern (Schumann plot)", [
            Paragraph("Cumulative undersize against size normalised by the lower sieve of the feed, on log-log axes. "
                      "Parallel lines of cyclone and single-particle debris point to the same mechanism (surface "
                      "abrasion and chipping below the fragmentation limit, thesis §4.2.4.2). The slope m is fitted "
                      "over 0 < F < 80 %."),
            Table("Schumann slopes", sm), Figure(_CAPTIONS["schumann"], figs.pop("schumann"))]))
    per.blocks.insert(1, Paragraph(f"Every pass's masses, R⁻, R⁺, R*, R, loss, error band and chaining difference "
                                   f"({len(result.passes)} passes) are in the passes.csv output table."))
    return sections


# ------------------------------------------------------------------------------------ synthetic campaign

#: Table 4-1 test matrix: (feed_lo, feed_hi) µm, gas velocities m/s, loadings.
TABLE_4_1 = {
    "velocity_loading": {"cut": (355, 400), "u": (12, 16, 20, 24), "mu": (0.1, 0.3, 0.6, 1.0)},
    "size": {"cuts": ((300, 355), (250, 280), (212, 250), (180, 212)), "u": 20, "mu": 0.1},
}


def model_mean_R(u, d_p, mu, model="line", c_cyc=1.67e-6, b_cyc=4.95e-5, breakability=2.69e-5,
                 exponents=None):
    """Mean extent per pass the synthetic campaign is generated from.

    ``model="line"``: R = c_cyc X − b_cyc (Eq 4-3 with its fitted constant term, Table 6-4 values).
    ``model="power"``: R = R_ref (u/20)^e_u (μ/0.1)^e_μ (d_p/377.5 µm)^e_d with the Table 4-2 indices, anchored to
    the line model at 20 m/s, μ = 0.1, 377.5 µm. SI inputs (d_p in m).
    """
    from labreduce.physics.cyclone import lumped_group

    line = lambda uu, dd, mm: c_cyc * lumped_group(uu, dd, mm, breakability) - b_cyc  # noqa: E731
    if model == "line":
        return line(np.asarray(u, float), np.asarray(d_p, float), np.asarray(mu, float))
    if model == "power":
        e = dict(THESIS_EXPONENTS, **(exponents or {}))
        ref = line(20.0, 377.5e-6, 0.1)
        return (ref * (np.asarray(u, float) / 20.0) ** e["u"] * (np.asarray(mu, float) / 0.1) ** e["mu"]
                * (np.asarray(d_p, float) / 377.5e-6) ** e["d"])
    raise ValueError(f"unknown model '{model}' (line, power)")


def synthetic_campaign(seed: int = 4, model: str = "line", n_passes: int = 20, m_charge_g: float = 15.0,
                       resolution_g: float = 1e-4, sigma_condition: float = 0.06, sigma_pass: float = 0.08,
                       undetectable_below_m_s: float = 14.0, noise: bool = True, extension: bool = True,
                       c_cyc: float = 1.67e-6, b_cyc: float = 4.95e-5) -> dict:
    """The Table 4-1 cyclone campaign, generated from known parameters.

    Parameters
    ----------
    seed : int
        Seed of the random generator (numpy PCG64).
    model : str
        "line" (Eq 4-3 with c_cyc = 1.67e-6, b_cyc = 4.95e-5, αH/K_c² = 2.69e-5) or "power" (Table 4-2 indices).
    n_passes, m_charge_g, resolution_g
        20 passes of a 15 g charge, balance resolution 1e-4 g (thesis §4.2.3).
    sigma_condition, sigma_pass : float
        Log-normal scatter of a test's mean R about the model, and of each pass about the test's trend line.
    undetectable_below_m_s : float
        Tests below this gas velocity get debris at the balance resolution, as the thesis observed at 12 m/s
        (Eq 4-3 with the Table 6-4 constants would predict R ≈ 3e-4 there; see docs/decisions.md).
    noise : bool
        False gives the exact model means (no scatter, no rounding): the oracle of the round-trip tests.
    extension : bool
        Run 355-400 µm at 20 m/s, μ 0.1 to 40 passes with the walls cleaned before pass 21 (thesis Fig 4-8).
    c_cyc, b_cyc : float
        Slope [kg s/m²] and intercept magnitude [-] of the generating line (Table 6-4 values by default, which
        the example campaign uses); ``b_cyc=0`` generates the nested line through the origin (model-selection
        tests).

    Returns
    -------
    dict
        ``{"workbooks": {name: {sheet: DataFrame}}, "truth": DataFrame}``; truth has per test the model mean R,
        the realised mean R (before weighing) and the true trend per pass.

    Notes
    -----
    Per pass n the extent follows a linear decline over passes, R_n = R_c (1 + k (n̄ − n)/(n̄ − 1)) with k rising
    with velocity and loading (thesis §4.2.4.1 and Ch.7), times log-normal scatter. A handling loss of 30-90 % of
    the pass's attrition is split evenly between mother and debris sides, so that (R⁻ + R⁺)/2 is the model R and
    R⁻, R⁺ differ widely, as the thesis found; 10-30 % of the debris is on the filter. Every mass is rounded to
    the balance resolution, and each pass is fed the previous pass's mother mass.
    """
    rng = np.random.default_rng(seed)
    tests = []
    lo, hi = TABLE_4_1["velocity_loading"]["cut"]
    for u in TABLE_4_1["velocity_loading"]["u"]:
        for mu in TABLE_4_1["velocity_loading"]["mu"]:
            tests.append(("velocity_loading_355-400", lo, hi, float(u), float(mu)))
    for lo2, hi2 in TABLE_4_1["size"]["cuts"]:
        tests.append(("size_series_20ms", lo2, hi2, float(TABLE_4_1["size"]["u"]), float(TABLE_4_1["size"]["mu"])))
    a, b = TABLE_6_4_GEOMETRY["a_cyc_m"], TABLE_6_4_GEOMETRY["b_cyc_m"]
    books: dict[str, dict[str, list]] = {}
    truth = []
    nbar = (n_passes + 1) / 2
    for book, lo, hi, u, mu in tests:
        tid = f"F-{lo}-{hi}-u{u:g}-mu{mu:g}"
        d = float(representative_size(lo, hi, "arithmetic")) * 1e-6
        T_C = float(np.round(rng.uniform(18.5, 22.5), 1)) if noise else 20.0
        rho = float(gas_density(T_C + 273.15, 101325.0))
        Q = u * a * b
        ms = mu * rho * Q * 1e3  # g/s
        Rm = float(model_mean_R(u, d, mu, model, c_cyc=c_cyc, b_cyc=b_cyc))
        detectable = u >= undetectable_below_m_s
        Rc = Rm * (float(np.exp(rng.normal(0, sigma_condition))) if noise else 1.0)
        k = 0.2 + 0.1 * (u - 16) / 8 + 0.05 * (mu - 0.1) / 0.9 + (rng.uniform(-0.03, 0.03) if noise else 0.0)
        rows = []
        mf = float(np.round(m_charge_g + (rng.uniform(-0.002, 0.002) if noise else 0.0), 4))
        Rs = []
        # the thesis's extension test (Fig 4-8): 355-400 µm at 20 m/s, μ 0.1 run to 40 passes, the walls cleaned
        # of fines before pass 21, after which the decline repeats
        extended = extension and book.startswith("velocity_loading") and u == 20.0 and mu == 0.1
        for n in range(1, (2 if extended else 1) * n_passes + 1):
            n_seg = (n - 1) % n_passes + 1
            Rn = Rc * (1 + k * (nbar - n_seg) / (nbar - 1))
            if noise:
                Rn *= float(np.exp(rng.normal(0, sigma_pass)))
            if detectable:
                loss = (rng.uniform(0.3, 0.9) if noise else 0.6) * Rn * mf
                deb = Rn * mf - loss / 2
                mother = mf * (1 - Rn) - loss / 2
            else:
                deb = float(rng.choice([0.0, resolution_g])) if noise else resolution_g
                loss = float(rng.uniform(5, 20) * resolution_g) if noise else 10 * resolution_g
                mother = mf - deb - loss
            ffrac = rng.uniform(0.1, 0.3) if noise else 0.2
            filt, sieve = deb * ffrac, deb * (1 - ffrac)
            if noise:
                mother, sieve, filt = (float(np.round(x / resolution_g) * resolution_g) for x in (mother, sieve, filt))
                mother, sieve, filt = round(mother, 4), round(sieve, 4), round(filt, 4)
            rows.append({"test_id": tid, "pass_no": n, "m_feed_g": mf, "m_mother_g": mother, "m_debris_g": sieve,
                         "filter_gain_g": filt, "wall_cleaned": n_seg == 1 and n > 1})
            Rs.append(Rn)
            mf = mother
        bk = books.setdefault(book, {"conditions": [], "passes": []})
        cond = {"test_id": tid, "material": "F-CLC", "feed_lo_um": lo, "feed_hi_um": hi,
                "cutoff_um": cutoff_sieve(lo), "gas_velocity_m_s": u, "solids_loading": mu,
                "gas_flow_m3_s": float(f"{Q:.4g}"), "solids_rate_g_s": float(f"{ms:.4g}"), "T_C": T_C,
                "P_Pa": 101325.0}
        if book == "size_series_20ms":  # the lab records flows; let the reduction compute u and μ here
            cond["gas_velocity_m_s"] = None
            cond["solids_loading"] = None
        bk["conditions"].append(cond)
        bk["passes"] += rows
        truth.append({"test_id": tid, "d_um": d * 1e6, "gas_velocity_m_s": u, "solids_loading": mu,
                      "R_model": Rm, "R_condition": Rc, "R_realised_mean": float(np.mean(Rs)),
                      "trend_per_pass": -k * Rc / (nbar - 1), "detectable": detectable})
    out = {}
    for name, bk in books.items():
        sheets = {"conditions": pd.DataFrame(bk["conditions"]), "passes": pd.DataFrame(bk["passes"]),
                  "cyclone": pd.DataFrame([TABLE_6_4_GEOMETRY]),
                  "settings": pd.DataFrame([{"setting": "balance_resolution_g", "value": str(resolution_g)}])}
        out[name] = sheets
    # Schumann data (illustrative; the thesis shows Fig 4-10 only): Gates-Gaudin-Schuhmann debris below the
    # cut-off, slopes 1.0 (cyclone) and 1.1 (single particle), scaled by the extent, on the sieve series.
    sizes = [300, 250, 212, 180, 150, 106, 75, 53, 38, 25]
    sch = []
    r_cyc = float(model_mean_R(24.0, 377.5e-6, 0.1, model, c_cyc=c_cyc, b_cyc=b_cyc))
    r_sp = 2.69e-5 * 3300 * 377.5e-6 * 26.0 ** 2 - 2.32e-5  # Eq 3-13, normal impact at 26 m/s
    for series, source, r, m in (("cyclone 355-400 µm, 24 m/s, μ 0.1", "cyclone", r_cyc, 1.0),
                                 ("single particle 355-400 µm, 26 m/s normal", "single_particle", r_sp, 1.1)):
        for s in sizes:
            F = 100 * r * (s / 300.0) ** m * (float(np.exp(rng.normal(0, 0.03))) if noise else 1.0)
            sch.append({"series": series, "source": source, "d_um": s, "cum_undersize_pct": float(f"{F:.4g}"),
                        "d_feed_um": 355})
    out["velocity_loading_355-400"]["schumann"] = pd.DataFrame(sch)
    return {"workbooks": out, "truth": pd.DataFrame(truth)}


def write_synthetic_campaign(dest: Path, fmt: str = "xlsx", **kw) -> list[Path]:
    """Write :func:`synthetic_campaign` into ``dest``: one ``.xlsx`` per workbook (``fmt="xlsx"``) or one folder of
    sheet CSVs per workbook (``fmt="csv"``)."""
    from labreduce.core.io import write_csv
    from labreduce.readers.workbook import write_workbook

    camp = synthetic_campaign(**kw)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    if fmt == "xlsx":
        return [write_workbook(dest / f"{name}.xlsx", sheets) for name, sheets in camp["workbooks"].items()]
    if fmt == "csv":
        out = []
        for name, sheets in camp["workbooks"].items():
            for sheet, df in sheets.items():
                write_csv(dest / name / f"{sheet}.csv", df)
            out.append(dest / name)
        return out
    raise ValueError(f"unknown format '{fmt}' (xlsx, csv)")


# --------------------------------------------------------------------------------------------- registration

def _add_arguments(p):
    p.add_argument("--resolution-g", type=float, help="balance resolution in g (default 1e-4)")
    p.add_argument("--chain-tolerance-g", type=float, help="chaining tolerance in g (default 10 x resolution)")
    p.add_argument("--breakability", type=float, help="αH/K_c² in m²/J (default 2.69e-5, Table 3-3)")
    p.add_argument("--size", choices=("arithmetic", "geometric"), help="representative size of a cut")
    p.add_argument("--power-law", choices=("joint", "one_variable"), help="which exponents are the result")
    p.add_argument("--fit-weighting", choices=FIT_WEIGHTINGS,
                   help="estimator of the unification line: passes (default; WLS with the SE of each test's mean), "
                        "ols (the thesis's) or relative (FGLS for a relative scatter of R)")
    p.add_argument("--fit-errors", choices=FIT_ERRORS,
                   help="errors of the unification line: auto (textbook for ols and passes, HC3 for relative), "
                        "nonrobust or HC3")
    p.add_argument("--model-selection", choices=POLICIES,
                   help="simplest (default): the unification line through the origin (b_cyc = 0) unless an F-test "
                        "rejects it; full: always the line with intercept (the thesis's Eq 4-3 fit)")


def _settings_from_args(args) -> dict:
    s = {}
    for attr, key in (("resolution_g", "balance_resolution_g"), ("chain_tolerance_g", "chain_tolerance_g"),
                      ("breakability", "breakability_m2_J"), ("size", "representative_size"),
                      ("power_law", "power_law_method"), ("model_selection", "model_selection"),
                      ("fit_weighting", "fit_weighting"), ("fit_errors", "fit_errors")):
        v = getattr(args, attr, None)
        if v is not None:
            s[key] = v
    return s


register(ExperimentKind(
    name="cyclone", title="Cyclone multi-pass attrition tests", reduce=reduce, schema=SCHEMA, folder="cyclone",
    order=20, add_arguments=_add_arguments, settings_from_args=_settings_from_args,
    help="Reduce cyclone multi-pass attrition tests: R⁻, R⁺, R*, R per pass with the chaining check, the trend "
         "over passes and the mean per test, power indices on gas velocity, loading and size (one-variable and "
         "joint), the unification line R = c_cyc X − b_cyc with u_cyc,0 (Eq 4-4) or, when the data do not support "
         "the intercept, R = c_cyc X through the origin, and the cyclone kernel.",
    extra={"setting_meanings": SETTING_MEANINGS}))
