"""Cyclone workbook schema and reading (thesis Chapter 4): the sheets of ``labreduce template cyclone``, the typed
settings, and every workbook's tests and passes as checked DataFrames (each bad cell or record named by file,
sheet, row and column; each pass's extents computed as it is checked, so its flags follow the test's).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.modelselect import SELECTION_DEFAULTS, selection_policy
from labreduce.kinds.sieving import feed_cut_columns
from labreduce.kinds.cyclone.reduction import (DEFAULT_SETTINGS, TABLE_6_4_GEOMETRY, chaining_differences,
                                               gas_density, inlet_velocity, pass_extents, solids_loading)
from labreduce.kinds.cyclone.result import unification_errors
from labreduce.physics.breakage import cutoff_sieve, fragmentation_threshold, representative_size
from labreduce.readers.workbook import (Column, Sheet, WorkbookSchema, check_recovery, find_workbooks, read_workbook,
                                        row_error)

#: a cyclone pass returns the mother particles and the debris of its feed (thesis losses are a few per cent per
#: pass): a larger loss is a unit or typing mistake, not a measurement
MAX_LOSS_FRACTION = 0.5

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
            *feed_cut_columns(),
            Column("gas_velocity", "m_s", min=0, min_exclusive=True, max=1_000.0, blank_ok=True, required=False,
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


def _set_point(c: pd.DataFrame, i: int, column: str, computed: float, rtol: float, flags: list[Flag],
               inconsistent: str, expected: str) -> tuple[float, bool]:
    """A test's set point in ``column`` of row ``i``: the given value (a warning ``inconsistent``, formatted with
    ``given`` and ``computed``, when the value computed from the flows differs by more than ``rtol``), else the
    computed one; a row error expecting ``expected`` when neither is finite. Returns ``(value, computed?)``."""
    given = float(c[column].iloc[i])
    if np.isfinite(given):
        if np.isfinite(computed) and abs(computed - given) > rtol * given:
            flags.append(Flag("inconsistent", f"test {c['test_id'].iloc[i]}",
                              inconsistent.format(given=given, computed=computed)))
        return given, False
    if np.isfinite(computed):
        return computed, True
    what = column.rsplit("_m_s", 1)[0].replace("_", " ")
    raise row_error(c, i, column, f"{what} neither given nor computable", expected=expected)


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
        u_comp = float(inlet_velocity(Q, geom["a_cyc_m"], geom["b_cyc_m"])) if np.isfinite(Q) else np.nan
        u, computed = _set_point(
            c, i, "gas_velocity_m_s", u_comp, st["velocity_rtol"], flags, "given gas velocity {given:.4g} m/s differs "
            "from gas_flow/(a·b) = {computed:.4g} m/s; the given value is used",
            "gas_velocity_m_s, or gas_flow_m3_s with the inlet a_cyc_m, b_cyc_m of sheet 'cyclone'")
        if computed and geom.get("_default"):
            flags.append(Flag("default_geometry", f"test {tid}", "no sheet 'cyclone': the gas velocity is computed "
                              "with the Table 6-4 inlet slot (0.02 m × 0.01 m)", level="info"))
        ms = float(r["solids_rate_g_s"])
        mu_comp = float(solids_loading(ms * 1e-3, Q, rho)) if np.isfinite(ms) and np.isfinite(Q) else np.nan
        mu, computed = _set_point(
            c, i, "solids_loading", mu_comp, st["velocity_rtol"], flags, "given solids loading {given:.4g} differs "
            "from solids_rate/(ρ_gas·gas_flow) = {computed:.4g}; the given value is used",
            "solids_loading, or solids_rate_g_s and gas_flow_m3_s (Eq 4-2)")
        if computed and not (np.isfinite(r["T_C"]) and np.isfinite(r["P_Pa"])):
            flags.append(Flag("default_gas_state", f"test {tid}", f"T_C or P_Pa blank: the gas density of the "
                              f"loading is that of air at {T_C:g} °C, {P:g} Pa", level="info"))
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


@dataclass
class CycloneSheets:
    """The checked sheets of every cyclone workbook at a path: tests and passes pooled (test ids unique across
    workbooks), each workbook's settings and geometry, the flags raised reading them and the raw files."""

    conditions: pd.DataFrame
    passes: pd.DataFrame
    schumann: pd.DataFrame | None
    settings: list = field(default_factory=list)  # one dict per workbook, in reading order
    geometries: list = field(default_factory=list)
    flags: list = field(default_factory=list)
    files: list = field(default_factory=list)


def read_cyclone(path: Path, settings: dict | None = None) -> CycloneSheets:
    """Read every cyclone workbook at ``path`` (a workbook, a CSV folder, or a folder of them); ``settings``
    override each workbook's sheet 'settings' (keys of :data:`DEFAULT_SETTINGS`)."""
    path = Path(path)
    settings = settings or {}
    flags: list[Flag] = []
    conds, passes, sch, raw_files, sts, geoms = [], [], [], [], [], []
    seen: dict[str, str] = {}
    for f in find_workbooks(path, SCHEMA):
        book = read_workbook(f, SCHEMA)
        # a header unit that disagrees with its values (grams under m_feed_kg) shows as a loss no pass has
        check_recovery(book["passes"], "m_feed_g", ("m_mother_g", "m_debris_g"), max_loss=MAX_LOSS_FRACTION)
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
    return CycloneSheets(conditions=pd.concat(conds, ignore_index=True), passes=pd.concat(passes, ignore_index=True),
                         schumann=pd.concat(sch, ignore_index=True) if sch else None, settings=sts,
                         geometries=geoms, flags=flags, files=raw_files)
