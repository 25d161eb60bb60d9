"""Flowsheet configuration of the PBM: plain dicts (case tables) or TOML files, validated into typed settings.

Every rejected value raises :class:`~labreduce.core.errors.InputError` naming the field (``units[1].d_cyc``,
``schedule[2].t_start_days``, ``simulation.dt_s``, ...), which the CLI turns into exit code 2.

Layout (all SI unless the key says otherwise; see ``labreduce/pbm/data/cfb_default.toml`` and
``cfb_two_cyclones.toml``)::

    name = "my-cfb"
    kernel_set = "table6-4"            # or "table6-2"
    [simulation]  scheme, dt_s, t_days, save_dt_s, n_classes, d_max_um, edges_um, psd_times_days,
                  subtract_intercepts, hydrodynamics ("step" | "segment"), u_mf_m_s, substep_limit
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
from labreduce.pbm.kernels import AttritionKernels, kernels_from_mapping

BED_DEFAULTS = {"name": "bed", "d_bed": 0.1, "h_tot": 0.986, "n_or": 1, "d_or": 0.005, "u_jet": 55.0,
                "q_pb": 0.0, "eps_mf": None, "entrainment": "choi", "choi_a": 1.0}
CYCLONE_DEFAULTS = {"name": "cyclone", "a_in": 0.02, "b_in": 0.01, "d_cyc": 0.04, "d_exit": 0.01, "d_vf": 0.02,
                    "h_body": 0.08, "h_vf": 0.03, "h_tot": 0.16, "L_inlet": 0.35, "h_cyc_tau": "total",
                    "lambda_0": 0.005, "K_main": 0.025, "D_grade": 3.0, "attrition": True}
RECYCLE_DEFAULTS = {"name": "recycle", "h_rec": 0.826, "from": None}
SIM_DEFAULTS = {"scheme": "thesis", "dt_s": 0.5, "t_days": 10.0, "save_dt_s": 40.0, "n_classes": 490,
                "d_max_um": 735.0, "edges_um": None, "psd_times_days": None, "subtract_intercepts": False,
                "hydrodynamics": "step", "u_mf_m_s": None, "substep_limit": 0.1}
MATERIAL_DEFAULTS = {"name": "F-CLC", "rho_p": 3300.0, "breakability": 1.0}
GAS_DEFAULTS = {"name": "air", "T_K": 298.15, "P_Pa": 101325.0, "rho": None, "mu": None}
PSD_DEFAULTS = {"mass_kg": 3.2, "kind": "gaussian", "mean_um": 338.8, "d32_um": 294.7, "sigma_um": None,
                "edges_um": None, "fractions": None, "path": None}
MAKEUP_DEFAULTS = {"tolerance": 0.005}
UNIT_TYPES = {"bed": BED_DEFAULTS, "cyclone": CYCLONE_DEFAULTS, "recycle": RECYCLE_DEFAULTS}
TOP_KEYS = {"name", "description", "kernel_set", "simulation", "material", "gas", "kernels", "initial_psd",
            "makeup", "units", "schedule"}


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


def _section(raw: dict, key: str, defaults: dict, where: str) -> dict:
    sec = raw.get(key, {}) or {}
    if not isinstance(sec, dict):
        raise InputError("expected a table", field=where, got=sec)
    for k in sec:
        if k not in defaults:
            raise InputError(f"unknown key '{k}'", field=f"{where}.{k}",
                             expected="one of " + ", ".join(sorted(defaults)))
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
    name = str(raw.get("name", "custom"))
    sim = _simulation(raw)
    mat = _section(raw, "material", MATERIAL_DEFAULTS, "material")
    mat["rho_p"] = _num(mat["rho_p"], "material.rho_p", positive=True)
    mat["breakability"] = _num(mat["breakability"], "material.breakability", positive=True)
    gas = _gas(raw)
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
    bed, cyclones, recycles = _units(raw.get("units"))
    schedule = _schedule(raw.get("schedule"), bed, sim)
    return FlowsheetConfig(name=name, raw=raw, simulation=sim, material=mat, gas=gas, kernel_set=kernel_set,
                           kernel_overrides=kov, initial_psd=psd, makeup=mk, bed=bed, cyclones=cyclones,
                           recycles=recycles, schedule=schedule, source=source)


def _simulation(raw: dict) -> dict:
    sim = _section(raw, "simulation", SIM_DEFAULTS, "simulation")
    if sim["scheme"] not in ("thesis", "fast"):
        raise InputError("unknown scheme", field="simulation.scheme", got=sim["scheme"], expected="thesis or fast")
    sim["dt_s"] = _num(sim["dt_s"], "simulation.dt_s", positive=True)
    sim["t_days"] = _num(sim["t_days"], "simulation.t_days", positive=True)
    sim["save_dt_s"] = _num(sim["save_dt_s"], "simulation.save_dt_s", positive=True)
    sim["n_classes"] = _num(sim["n_classes"], "simulation.n_classes", positive=True, integer=True)
    sim["d_max_um"] = _num(sim["d_max_um"], "simulation.d_max_um", positive=True)
    sim["u_mf_m_s"] = _num(sim["u_mf_m_s"], "simulation.u_mf_m_s", positive=True, allow_none=True)
    sim["substep_limit"] = _num(sim["substep_limit"], "simulation.substep_limit", positive=True)
    if sim["substep_limit"] >= 1:
        raise InputError("sub-step limit must be below 1", field="simulation.substep_limit", got=sim["substep_limit"])
    if sim["hydrodynamics"] not in ("step", "segment"):
        raise InputError("unknown hydrodynamics update", field="simulation.hydrodynamics",
                         got=sim["hydrodynamics"], expected="step or segment")
    if sim["edges_um"] is not None:
        e = np.asarray(sim["edges_um"], float)
        if e.ndim != 1 or e.size < 3 or np.any(~np.isfinite(e)) or e[0] < 0 or np.any(np.diff(e) <= 0):
            raise InputError("class edges must be >= 0 and strictly increasing (at least 2 classes)",
                             field="simulation.edges_um")
    if sim["psd_times_days"] is not None:
        for i, t in enumerate(sim["psd_times_days"]):
            _num(t, f"simulation.psd_times_days[{i}]", nonneg=True)
    return sim


def _gas(raw: dict) -> dict:
    gas = _section(raw, "gas", GAS_DEFAULTS, "gas")
    gas["T_K"] = _num(gas["T_K"], "gas.T_K", positive=True)
    gas["P_Pa"] = _num(gas["P_Pa"], "gas.P_Pa", positive=True)
    gas["rho"] = _num(gas["rho"], "gas.rho", positive=True, allow_none=True)
    gas["mu"] = _num(gas["mu"], "gas.mu", positive=True, allow_none=True)
    if str(gas["name"]).lower() not in ("air", "n2", "nitrogen") and (gas["rho"] is None or gas["mu"] is None):
        raise InputError("unknown gas; give rho and mu", field="gas.name", got=gas["name"])
    return gas


def _initial_psd(raw: dict) -> dict:
    psd = _section(raw, "initial_psd", PSD_DEFAULTS, "initial_psd")
    psd["mass_kg"] = _num(psd["mass_kg"], "initial_psd.mass_kg", positive=True)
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
        f = np.asarray(psd["fractions"], float)
        if np.any(f < 0) or f.sum() <= 0 or len(f) != len(psd["edges_um"]) - 1:
            raise InputError("fractions must be >= 0, not all zero, one per class", field="initial_psd.fractions")
    else:
        if not psd["path"]:
            raise InputError("a file PSD needs a path", field="initial_psd.path")
    return psd


def _bed(d: dict, i: int, where: str, bed) -> dict:
    """Validate a ``type = "bed"`` unit table (already merged with BED_DEFAULTS)."""
    if bed is not None:
        raise InputError("only one bed per flowsheet is supported", field=f"{where}.type")
    if i != 0:
        raise InputError("the bed must be the first unit (flow order)", field=f"{where}.type")
    for k in ("d_bed", "h_tot", "d_or"):
        d[k] = _num(d[k], f"{where}.{k}", positive=True)
    d["n_or"] = _num(d["n_or"], f"{where}.n_or", nonneg=True, integer=True)
    d["u_jet"] = _num(d["u_jet"], f"{where}.u_jet", nonneg=True)
    d["q_pb"] = _num(d["q_pb"], f"{where}.q_pb", nonneg=True)
    d["choi_a"] = _num(d["choi_a"], f"{where}.choi_a", nonneg=True)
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
    for k in ("a_in", "b_in", "d_cyc", "d_exit", "d_vf", "h_body", "h_vf", "h_tot", "lambda_0", "K_main"):
        d[k] = _num(d[k], f"{where}.{k}", positive=True)
    d["L_inlet"] = _num(d["L_inlet"], f"{where}.L_inlet", nonneg=True)
    d["D_grade"] = _num(d["D_grade"], f"{where}.D_grade", positive=True)
    if d["D_grade"] <= 1:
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
    d.update({k: v for k, v in u.items() if k != "type"})
    d["type"] = t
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
            d["h_rec"] = _num(d["h_rec"], f"{where}.h_rec", positive=True)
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
        u = _num(s.get("u_jet", bed["u_jet"]), f"{where}.u_jet", nonneg=True)
        d = _num(s.get("d_or", bed["d_or"]), f"{where}.d_or", positive=True)
        q = _num(s.get("q_pb", bed["q_pb"]), f"{where}.q_pb", nonneg=True)
        segs.append(Segment(t0 * 86400.0, t1 * 86400.0, u, d, q))
        prev = t1 * 86400.0
    if abs(prev - t_end) > 1e-6:
        raise InputError("schedule must end at the simulated time", field=f"schedule[{len(sched) - 1}].t_end_days",
                         got=prev / 86400.0, expected=f"{sim['t_days']:g} (simulation.t_days)")
    return segs
