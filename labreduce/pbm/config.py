"""Flowsheet configuration of the PBM: plain dicts (case tables) or TOML files, validated into typed settings.

Every rejected value raises :class:`~labreduce.core.errors.InputError` naming the field (``units[1].d_cyc``,
``schedule[2].t_start_days``, ``simulation.dt_s``, ...), which the CLI turns into exit code 2.

Layout (all SI unless the key says otherwise; see ``labreduce/pbm/data/cfb_default.toml`` and
``cfb_two_cyclones.toml``)::

    name = "my-cfb"
    kernel_set = "table6-4"            # or "table6-2"
    [simulation]  scheme, dt_s, t_days, save_dt_s, n_classes, d_max_um, edges_um, psd_times_days,
                  subtract_intercepts, hydrodynamics ("step" | "segment"), u_mf_m_s, substep_limit,
                  grid ("uniform" | "geometric"), d_min_um (first edge of the geometric grid),
                  numerics ("converged" | "thesis": labreduce.pbm.numerics)
    [model]       open modelling choices (MODEL_CHOICES, docs/pbm.md): debris_beta_norm ("gamma" | "factorial"),
                  u_mf ("recomputed" | "fixed"), u_sup ("flow" | "printed")
    [material]    rho_p, breakability
    [gas]         name, T_K, P_Pa, rho, mu
    [kernels]     overrides of AttritionKernels fields
    [initial_psd] mass_kg, kind = "gaussian" (mean_um + sigma_um, or mean_um + d32_um) | "table" (edges_um,
                  fractions) | "file" (path of a two-column CSV size_um, volume_percent)
    [makeup]      tolerance (fraction of the reference mass; 1.0 = never)
    [[units]]     type = "bed" | "cyclone" | "recycle" in flow order; cyclones are in series, each with one
                  recycle leg (``from`` = cyclone name) returning its underflow to the bed
    [[schedule]]  t_start_days, t_end_days, u_jet, d_or, q_pb (contiguous segments covering the run)
"""
from __future__ import annotations

import copy
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from labreduce.core.errors import InputError
from labreduce.pbm import numerics
from labreduce.pbm.kernels import AttritionKernels, kernels_from_mapping

BED_DEFAULTS = {"name": "bed", "d_bed": 0.1, "h_tot": 0.986, "n_or": 1, "d_or": 0.005, "u_jet": 55.0,
                "q_pb": 0.0, "eps_mf": None, "entrainment": "choi", "choi_a": 1.0}
CYCLONE_DEFAULTS = {"name": "cyclone", "a_in": 0.02, "b_in": 0.01, "d_cyc": 0.04, "d_exit": 0.01, "d_vf": 0.02,
                    "h_body": 0.08, "h_vf": 0.03, "h_tot": 0.16, "L_inlet": 0.35, "h_cyc_tau": "total",
                    "lambda_0": 0.005, "K_main": 0.025, "D_grade": 3.0, "attrition": True}
RECYCLE_DEFAULTS = {"name": "recycle", "h_rec": 0.826, "from": None}
SIM_DEFAULTS = {"scheme": "thesis", "dt_s": 0.5, "t_days": 10.0, "save_dt_s": 40.0, "n_classes": 490,
                "d_max_um": 735.0, "edges_um": None, "psd_times_days": None, "subtract_intercepts": False,
                "hydrodynamics": "step", "u_mf_m_s": None, "substep_limit": 0.1, "grid": "uniform",
                "d_min_um": 0.2, "numerics": None, "loop": "subcycled"}
MATERIAL_DEFAULTS = {"name": "F-CLC", "rho_p": 3300.0, "breakability": 1.0}
GAS_DEFAULTS = {"name": "air", "T_K": 298.15, "P_Pa": 101325.0, "rho": None, "mu": None}
PSD_DEFAULTS = {"mass_kg": 3.2, "kind": "gaussian", "mean_um": 338.8, "d32_um": 294.7, "sigma_um": None,
                "edges_um": None, "fractions": None, "path": None}
MAKEUP_DEFAULTS = {"tolerance": 0.005}
MODEL_DEFAULTS = {"debris_beta_norm": "gamma", "u_mf": "recomputed", "u_sup": "flow"}
UNIT_TYPES = {"bed": BED_DEFAULTS, "cyclone": CYCLONE_DEFAULTS, "recycle": RECYCLE_DEFAULTS}
TOP_KEYS = {"name", "description", "kernel_set", "simulation", "material", "gas", "kernels", "initial_psd",
            "makeup", "units", "schedule", "model"}

#: physical bounds of the numbers a flowsheet gives (SI); outside them a value is refused naming the field
BOUNDS = {"material.rho_p": (100.0, 25000.0), "material.breakability": (1e-9, 1e12), "gas.T_K": (50.0, 3000.0),
          "gas.P_Pa": (1e3, 1e8), "gas.rho": (1e-3, 1e3), "gas.mu": (1e-7, 1e-2), "initial_psd.mass_kg": (0.0, 1e6),
          "simulation.dt_s": (1e-3, 86400.0), "simulation.t_days": (0.0, 1e4), "simulation.n_classes": (2, 100000),
          "simulation.d_max_um": (1.0, 1e5), "simulation.save_dt_s": (1e-3, 1e8), "simulation.d_min_um": (1e-3, 1e4),
          "u_jet": (0.0, 2000.0), "length": (0.0, 1e3), "q_pb": (0.0, 1e3), "n_or": (0, 100000)}
#: the [model] table: open modelling choices, each with its allowed values (first = default) and source
MODEL_CHOICES = {
    "debris_beta_norm": (("gamma", "factorial"), "choice: Γ-normalised Beta(e_a+1, e_b+1) (unit area) against "
                         "Eq 6-60's integer-part factorials as printed"),
    "u_mf": (("recomputed", "fixed"), "thesis §6.2.5 (u_mf of the current bed d32 every step) against u_mf fixed at "
             "each segment's start"),
    "u_sup": (("flow", "printed"), "Eq 6-33 u_sup = Q/A (0.1375 m/s at 55 m/s) against the printed 0.139 m/s of "
              "Table 6-4 (scaled by Q)"),
}


@dataclass
class Segment:
    """One constant-operation interval of the schedule."""

    t_start_s: float
    t_end_s: float
    u_jet: float
    d_or: float
    q_pb: float


@dataclass
class FlowsheetConfig:
    """A validated flowsheet: the raw mapping plus the normalised sections."""

    name: str
    raw: dict
    simulation: dict
    material: dict
    gas: dict
    kernel_set: str
    kernel_overrides: dict
    initial_psd: dict
    makeup: dict
    bed: dict
    cyclones: list = field(default_factory=list)
    recycles: list = field(default_factory=list)
    schedule: list = field(default_factory=list)
    source: str | None = None
    model: dict = field(default_factory=lambda: dict(MODEL_DEFAULTS))
    explicit_paths: tuple = ()  # fields whose file the user named by an explicit option (not confined)

    @property
    def configuration(self) -> str:
        return "CFB" if self.cyclones else "FB"


def _num(v, fld, *, positive=False, nonneg=False, integer=False, allow_none=False):
    if v is None and allow_none:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError("expected a number", field=fld, got=v)
    v = float(v)
    if not math.isfinite(v):
        raise InputError("expected a finite number", field=fld, got=v)
    if positive and v <= 0:
        raise InputError("must be positive", field=fld, got=v, expected="a value > 0")
    if nonneg and v < 0:
        raise InputError("must not be negative", field=fld, got=v, expected="a value >= 0")
    if integer:
        if v != int(v):
            raise InputError("expected an integer", field=fld, got=v)
        return int(v)
    return v


def _bounded(v, fld, bounds_key=None, **kw):
    """A number (``_num``) inside its physical bounds (``BOUNDS``; the lower bound is exclusive when 0)."""
    v = _num(v, fld, **kw)
    if v is None:
        return v
    lo, hi = BOUNDS[bounds_key or fld]
    if not (lo <= v <= hi) or (lo == 0.0 and kw.get("positive") and v <= 0):
        raise InputError("outside the physical range", field=fld, got=v, expected=f"{lo:g} to {hi:g}")
    return v


def _typed(v, default, fld):
    """Check a value against the type of its default (numbers, text, true/false); None defaults are checked by
    the section's own validator."""
    if default is None:
        return
    if isinstance(default, bool):
        if not isinstance(v, bool):
            raise InputError("expected true or false", field=fld, got=v)
    elif isinstance(default, (int, float)):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError("expected a number", field=fld, got=v)
    elif isinstance(default, str) and not isinstance(v, str):
        raise InputError("expected text", field=fld, got=v)


def _number_list(v, fld, *, min_len=1) -> np.ndarray:
    """A list of finite numbers (TOML array) as a float array."""
    if not isinstance(v, (list, tuple)) or len(v) < min_len:
        raise InputError(f"expected a list of at least {min_len} numbers", field=fld, got=v)
    for i, x in enumerate(v):
        _num(x, f"{fld}[{i}]")
    return np.asarray(v, float)


def _section(raw: dict, key: str, defaults: dict, where: str) -> dict:
    sec = raw.get(key, {}) or {}
    if not isinstance(sec, dict):
        raise InputError("expected a table", field=where, got=sec)
    for k in sec:
        if k not in defaults:
            raise InputError(f"unknown key '{k}'", field=f"{where}.{k}",
                             expected="one of " + ", ".join(sorted(defaults)))
        _typed(sec[k], defaults[k], f"{where}.{k}")
    out = copy.deepcopy(defaults)
    out.update(sec)
    return out


def load_toml(path: str | Path) -> dict:
    """Read a flowsheet TOML file into a mapping (syntax errors are InputErrors naming the file)."""
    p = Path(path)
    if not p.is_file():
        raise InputError("configuration file not found", file=p)
    try:
        with open(p, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"not valid TOML: {e}", file=p) from None
    except UnicodeDecodeError as e:
        raise InputError(f"not UTF-8 text (TOML files must be UTF-8): byte {e.start}", file=p) from None


def parse(raw: dict, source: str | None = None) -> FlowsheetConfig:
    """Validate a flowsheet mapping; raise InputError naming the first bad field."""
    try:
        return _parse(raw, source)
    except InputError as e:
        raise e.located(file=source) if source else e


def _parse(raw: dict, source) -> FlowsheetConfig:
    if not isinstance(raw, dict):
        raise InputError("configuration must be a table")
    for k in raw:
        if k not in TOP_KEYS:
            raise InputError(f"unknown top-level key '{k}'", field=k, expected="one of " + ", ".join(sorted(TOP_KEYS)))
    for k in ("name", "description", "kernel_set"):
        if k in raw and not isinstance(raw[k], str):
            raise InputError("expected text", field=k, got=raw[k])
    name = str(raw.get("name", "custom"))
    sim = _simulation(raw)
    mat = _section(raw, "material", MATERIAL_DEFAULTS, "material")
    mat["rho_p"] = _bounded(mat["rho_p"], "material.rho_p", positive=True)
    mat["breakability"] = _bounded(mat["breakability"], "material.breakability", positive=True)
    gas = _gas(raw)
    model = _model(raw)
    kernel_set = raw.get("kernel_set", "table6-4")
    if kernel_set not in ("table6-4", "table6-2"):
        raise InputError("unknown kernel set", field="kernel_set", got=kernel_set, expected="table6-4 or table6-2")
    kov = raw.get("kernels", {}) or {}
    if not isinstance(kov, dict):
        raise InputError("expected a table", field="kernels")
    kernels_from_mapping(AttritionKernels(), kov)  # names and values checked here, applied in build
    psd = _initial_psd(raw)
    mk = _section(raw, "makeup", MAKEUP_DEFAULTS, "makeup")
    mk["tolerance"] = _num(mk["tolerance"], "makeup.tolerance", positive=True)
    if mk["tolerance"] > 1.0:
        raise InputError("make-up tolerance is a fraction of the inventory", field="makeup.tolerance",
                         got=mk["tolerance"], expected="a value in (0, 1] (1 = never)")
    bed, cyclones, recycles = _units(raw.get("units"))
    schedule = _schedule(raw.get("schedule"), bed, sim)
    return FlowsheetConfig(name=name, raw=raw, simulation=sim, material=mat, gas=gas, kernel_set=kernel_set,
                           kernel_overrides=kov, initial_psd=psd, makeup=mk, bed=bed, cyclones=cyclones,
                           recycles=recycles, schedule=schedule, source=source, model=model)


def _model(raw: dict) -> dict:
    """The ``[model]`` table: each open modelling choice one of its documented alternatives."""
    m = _section(raw, "model", MODEL_DEFAULTS, "model")
    for k, (allowed, _source) in MODEL_CHOICES.items():
        if m[k] not in allowed:
            raise InputError("unknown modelling choice", field=f"model.{k}", got=m[k],
                             expected=" or ".join(str(a).lower() for a in allowed))
    return m


def _simulation(raw: dict) -> dict:
    sim = _section(raw, "simulation", SIM_DEFAULTS, "simulation")
    if sim["scheme"] not in ("thesis", "fast"):
        raise InputError("unknown scheme", field="simulation.scheme", got=sim["scheme"], expected="thesis or fast")
    if sim["grid"] not in ("uniform", "geometric"):
        raise InputError("unknown size grid", field="simulation.grid", got=sim["grid"], expected="uniform or geometric")
    if sim["loop"] not in ("single_pass", "subcycled"):
        raise InputError("unknown circulation-loop integration", field="simulation.loop", got=sim["loop"],
                         expected="subcycled or single_pass")
    if sim["numerics"] not in (None, "thesis", "converged"):
        raise InputError("unknown numerics", field="simulation.numerics", got=sim["numerics"],
                         expected="thesis or converged")
    numerics.preset_defaults(sim, raw.get("simulation") or {})
    for k in ("dt_s", "t_days", "save_dt_s", "d_max_um", "d_min_um"):
        sim[k] = _bounded(sim[k], f"simulation.{k}", positive=True)
    sim["n_classes"] = _bounded(sim["n_classes"], "simulation.n_classes", positive=True, integer=True)
    if sim["d_min_um"] >= sim["d_max_um"]:
        raise InputError("the geometric grid's first edge must be below d_max", field="simulation.d_min_um",
                         got=sim["d_min_um"], expected=f"< {sim['d_max_um']:g}")
    sim["u_mf_m_s"] = _num(sim["u_mf_m_s"], "simulation.u_mf_m_s", positive=True, allow_none=True)
    if not isinstance(sim["subtract_intercepts"], bool):
        raise InputError("expected true or false", field="simulation.subtract_intercepts",
                         got=sim["subtract_intercepts"])
    sim["substep_limit"] = _num(sim["substep_limit"], "simulation.substep_limit", positive=True)
    if sim["substep_limit"] >= 1:
        raise InputError("sub-step limit must be below 1", field="simulation.substep_limit", got=sim["substep_limit"])
    if sim["hydrodynamics"] not in ("step", "segment"):
        raise InputError("unknown hydrodynamics update", field="simulation.hydrodynamics",
                         got=sim["hydrodynamics"], expected="step or segment")
    if sim["edges_um"] is not None:
        e = _number_list(sim["edges_um"], "simulation.edges_um", min_len=3)
        if e[0] < 0 or np.any(np.diff(e) <= 0) or e.size > BOUNDS["simulation.n_classes"][1] + 1:
            raise InputError("class edges must be >= 0 and strictly increasing (2 to 100000 classes)",
                             field="simulation.edges_um")
    if sim["psd_times_days"] is not None:
        _number_list(sim["psd_times_days"], "simulation.psd_times_days", min_len=0)
        for i, t in enumerate(sim["psd_times_days"]):
            _num(t, f"simulation.psd_times_days[{i}]", nonneg=True)
    return sim


def _gas(raw: dict) -> dict:
    gas = _section(raw, "gas", GAS_DEFAULTS, "gas")
    for k in ("T_K", "P_Pa", "rho", "mu"):
        gas[k] = _bounded(gas[k], f"gas.{k}", positive=True, allow_none=k in ("rho", "mu"))
    if str(gas["name"]).lower() not in ("air", "n2", "nitrogen") and (gas["rho"] is None or gas["mu"] is None):
        raise InputError("unknown gas; give rho and mu", field="gas.name", got=gas["name"])
    return gas


def _initial_psd(raw: dict) -> dict:
    psd = _section(raw, "initial_psd", PSD_DEFAULTS, "initial_psd")
    psd["mass_kg"] = _bounded(psd["mass_kg"], "initial_psd.mass_kg", positive=True)
    if psd["kind"] not in ("gaussian", "table", "file"):
        raise InputError("unknown initial PSD kind", field="initial_psd.kind", got=psd["kind"],
                         expected="gaussian, table or file")
    if psd["kind"] == "gaussian":
        psd["mean_um"] = _num(psd["mean_um"], "initial_psd.mean_um", positive=True)
        if psd["sigma_um"] is not None:
            psd["sigma_um"] = _num(psd["sigma_um"], "initial_psd.sigma_um", positive=True)
        else:
            psd["d32_um"] = _num(psd["d32_um"], "initial_psd.d32_um", positive=True)
            if psd["d32_um"] >= psd["mean_um"]:
                raise InputError("Sauter diameter must be below the mass mean", field="initial_psd.d32_um")
    elif psd["kind"] == "table":
        if psd["edges_um"] is None or psd["fractions"] is None:
            raise InputError("a table PSD needs edges_um and fractions", field="initial_psd.fractions")
        e = _number_list(psd["edges_um"], "initial_psd.edges_um", min_len=2)
        if e[0] < 0 or np.any(np.diff(e) <= 0):
            raise InputError("size edges must be >= 0 and strictly increasing", field="initial_psd.edges_um")
        f = _number_list(psd["fractions"], "initial_psd.fractions")
        if np.any(f < 0) or f.sum() <= 0 or len(f) != len(psd["edges_um"]) - 1:
            raise InputError("fractions must be >= 0, not all zero, one per class", field="initial_psd.fractions")
    else:
        if not psd["path"] or not isinstance(psd["path"], str):
            raise InputError("a file PSD needs a path", field="initial_psd.path", got=psd["path"])
    return psd


def _bed(d: dict, i: int, where: str, bed) -> dict:
    """Validate a ``type = "bed"`` unit table (already merged with BED_DEFAULTS)."""
    if bed is not None:
        raise InputError("only one bed per flowsheet is supported", field=f"{where}.type")
    if i != 0:
        raise InputError("the bed must be the first unit (flow order)", field=f"{where}.type")
    for k in ("d_bed", "h_tot", "d_or"):
        d[k] = _bounded(d[k], f"{where}.{k}", "length", positive=True)
    d["n_or"] = _bounded(d["n_or"], f"{where}.n_or", "n_or", nonneg=True, integer=True)
    d["u_jet"] = _bounded(d["u_jet"], f"{where}.u_jet", "u_jet", nonneg=True)
    d["q_pb"] = _bounded(d["q_pb"], f"{where}.q_pb", "q_pb", nonneg=True)
    d["choi_a"] = _num(d["choi_a"], f"{where}.choi_a", nonneg=True)
    if d["choi_a"] > 1e3:
        raise InputError("outside the physical range", field=f"{where}.choi_a", got=d["choi_a"], expected="0 to 1000")
    if d["eps_mf"] is not None:
        d["eps_mf"] = _num(d["eps_mf"], f"{where}.eps_mf", positive=True)
        if d["eps_mf"] >= 1:
            raise InputError("voidage must be below 1", field=f"{where}.eps_mf")
    if d["entrainment"] not in ("choi", "none"):
        raise InputError("unknown entrainment model", field=f"{where}.entrainment", got=d["entrainment"])
    if d["d_or"] >= d["d_bed"]:
        raise InputError("orifice larger than the bed", field=f"{where}.d_or")
    return d


def _cyclone(d: dict, where: str, bed) -> dict:
    """Validate a ``type = "cyclone"`` unit table (already merged with CYCLONE_DEFAULTS)."""
    if bed is None:
        raise InputError("a cyclone must come after the bed", field=f"{where}.type")
    for k in ("a_in", "b_in", "d_cyc", "d_exit", "d_vf", "h_body", "h_vf", "h_tot"):
        d[k] = _bounded(d[k], f"{where}.{k}", "length", positive=True)
    for k in ("lambda_0", "K_main"):
        d[k] = _num(d[k], f"{where}.{k}", positive=True)
        if d[k] >= 1:
            raise InputError("friction and limit-loading constants are below 1", field=f"{where}.{k}", got=d[k])
    d["L_inlet"] = _bounded(d["L_inlet"], f"{where}.L_inlet", "length", nonneg=True)
    d["D_grade"] = _num(d["D_grade"], f"{where}.D_grade", positive=True)
    if d["D_grade"] <= 1 or d["D_grade"] > 100:
        raise InputError("grade-efficiency width D must exceed 1", field=f"{where}.D_grade")
    if d["h_cyc_tau"] not in ("total", "body"):
        raise InputError("h_cyc_tau must be total or body", field=f"{where}.h_cyc_tau")
    if d["d_vf"] >= d["d_cyc"] or d["b_in"] >= d["d_cyc"] / 2 or d["d_exit"] >= d["d_cyc"]:
        raise InputError("inconsistent cyclone geometry (vortex finder, inlet or exit too wide)",
                         field=f"{where}.d_cyc")
    if d["h_body"] >= d["h_tot"] or d["h_vf"] >= d["h_tot"]:
        raise InputError("cyclone body and vortex finder must be shorter than the cyclone",
                         field=f"{where}.h_tot")
    return d


def _unit_table(u, i: int, names: set) -> dict:
    """A ``[[units]]`` table merged with its type's defaults (unknown type or key, duplicate name rejected)."""
    where = f"units[{i}]"
    if not isinstance(u, dict):
        raise InputError("expected a table", field=where)
    t = u.get("type")
    if t not in UNIT_TYPES:
        raise InputError(f"unknown unit type '{t}'", field=f"{where}.type", expected="bed, cyclone or recycle")
    d = copy.deepcopy(UNIT_TYPES[t])
    for k in u:
        if k != "type" and k not in d:
            raise InputError(f"unknown key '{k}' for a {t}", field=f"{where}.{k}",
                             expected="one of " + ", ".join(sorted(d)))
    for k, v in u.items():
        if k != "type":
            _typed(v, UNIT_TYPES[t][k], f"{where}.{k}")
    d.update({k: v for k, v in u.items() if k != "type"})
    d["type"] = t
    if t == "recycle" and d["from"] is not None and not isinstance(d["from"], str):
        raise InputError("expected the name of a cyclone", field=f"{where}.from", got=d["from"])
    if d["name"] in names:
        raise InputError("duplicate unit name", field=f"{where}.name", got=d["name"])
    names.add(d["name"])
    return d


def _units(units) -> tuple[dict, list, list]:
    """The bed, the cyclones in series and their recycle legs (in cyclone order) of the ``[[units]]`` list."""
    if not units or not isinstance(units, list):
        raise InputError("a flowsheet needs a list of units (at least one bed)", field="units")
    bed = None
    cyclones, recycles = [], []
    names = set()
    for i, u in enumerate(units):
        where = f"units[{i}]"
        d = _unit_table(u, i, names)
        if d["type"] == "bed":
            bed = _bed(d, i, where, bed)
        elif d["type"] == "cyclone":
            cyclones.append(_cyclone(d, where, bed))
        else:
            d["h_rec"] = _bounded(d["h_rec"], f"{where}.h_rec", "length", positive=True)
            recycles.append(d)
        d["index"] = i
    if bed is None:
        raise InputError("a flowsheet needs a bed", field="units")
    return bed, cyclones, _recycles_by_cyclone(cyclones, recycles)


def _recycles_by_cyclone(cyclones: list, recycles: list) -> list:
    """Each cyclone's one recycle leg, in cyclone order (``from`` defaults to the only cyclone)."""
    cyc_names = [c["name"] for c in cyclones]
    by_cyc = {}
    for r in recycles:
        src = r["from"] if r["from"] is not None else (cyc_names[-1] if len(cyc_names) == 1 else None)
        if src not in cyc_names:
            raise InputError("recycle leg must name the cyclone whose underflow it returns",
                             field=f"units[{r['index']}].from", got=r["from"], expected=" or ".join(cyc_names) or
                             "a cyclone (none defined)")
        if src in by_cyc:
            raise InputError("a cyclone can have only one recycle leg", field=f"units[{r['index']}].from")
        by_cyc[src] = r
        r["from"] = src
    for c in cyclones:
        if c["name"] not in by_cyc:
            raise InputError("each cyclone needs a recycle leg returning its underflow to the bed",
                             field=f"units[{c['index']}].name", got=c["name"])
    return [by_cyc[c["name"]] for c in cyclones]


def _schedule(sched, bed, sim) -> list[Segment]:
    t_end = sim["t_days"] * 86400.0
    if not sched:
        return [Segment(0.0, t_end, bed["u_jet"], bed["d_or"], bed["q_pb"])]
    if not isinstance(sched, list):
        raise InputError("schedule must be a list of tables", field="schedule")
    segs = []
    prev = 0.0
    for i, s in enumerate(sched):
        where = f"schedule[{i}]"
        if not isinstance(s, dict):
            raise InputError("expected a table", field=where)
        for k in s:
            if k not in ("t_start_days", "t_end_days", "u_jet", "d_or", "q_pb"):
                raise InputError(f"unknown key '{k}'", field=f"{where}.{k}")
        t0 = _num(s.get("t_start_days"), f"{where}.t_start_days", nonneg=True)
        t1 = _num(s.get("t_end_days"), f"{where}.t_end_days", positive=True)
        if abs(t0 * 86400.0 - prev) > 1e-6:
            raise InputError("schedule has a gap or overlap: each segment must start where the previous one ends",
                             field=f"{where}.t_start_days", got=t0, expected=f"{prev / 86400.0:g}")
        if t1 <= t0:
            raise InputError("segment must end after it starts", field=f"{where}.t_end_days", got=t1)
        u = _bounded(s.get("u_jet", bed["u_jet"]), f"{where}.u_jet", "u_jet", nonneg=True)
        d = _bounded(s.get("d_or", bed["d_or"]), f"{where}.d_or", "length", positive=True)
        q = _bounded(s.get("q_pb", bed["q_pb"]), f"{where}.q_pb", "q_pb", nonneg=True)
        segs.append(Segment(t0 * 86400.0, t1 * 86400.0, u, d, q))
        prev = t1 * 86400.0
    if abs(prev - t_end) > 1e-6:
        raise InputError("schedule must end at the simulated time", field=f"schedule[{len(sched) - 1}].t_end_days",
                         got=prev / 86400.0, expected=f"{sim['t_days']:g} (simulation.t_days)")
    return segs
