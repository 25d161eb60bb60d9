"""Named PBM cases of thesis Chapter 6: ``fb-1`` … ``fb-10`` (Table 6-5), ``cfb-1`` … ``cfb-12`` (Table 6-6) with
the Table 6-4 defaults, and ``validation`` (Table 6-2 set-up with the EXP 1 history of Table 5-3).

Each case is a plain flowsheet mapping (the same layout as a TOML file, see :mod:`labreduce.pbm.config`).
"""
from __future__ import annotations

import copy
from importlib import resources

import numpy as np

from labreduce.core.errors import InputError

#: Table 6-5 rows: (Δt [s], u_jet [m/s], breakability multiplier); all 10 days, loss tolerance 100 %.
FB_TABLE = {1: (0.1, 55, 1), 2: (0.5, 55, 1), 3: (1.0, 55, 1), 4: (0.5, 75, 1), 5: (0.5, 95, 1),
            6: (0.5, 115, 1), 7: (0.5, 55, 0.01), 8: (0.5, 55, 0.1), 9: (0.5, 55, 10), 10: (0.5, 55, 100)}
#: Table 6-6 rows: (Δt [s], u_jet [m/s], breakability multiplier, t_tot [days]); loss tolerance 0.5 %.
CFB_TABLE = {1: (0.1, 55, 1, 10), 2: (0.25, 55, 1, 10), 3: (0.5, 55, 1, 10), 4: (1.0, 55, 1, 10),
             5: (0.5, 75, 1, 10), 6: (0.5, 95, 1, 10), 7: (0.5, 115, 1, 10), 8: (0.5, 55, 0.01, 10),
             9: (0.5, 55, 0.1, 10), 10: (0.5, 55, 10, 10), 11: (0.5, 55, 100, 10), 12: (0.5, 55, 1, 0.2)}

#: Table 6-4 column, cyclone (Stairmand, Fig 4-4) and return leg.
BED_TABLE_6_4 = {"type": "bed", "name": "bed", "d_bed": 0.1, "h_tot": 0.986, "n_or": 1, "d_or": 0.005,
                 "u_jet": 55.0, "q_pb": 0.0}
CYCLONE_TABLE_6_4 = {"type": "cyclone", "name": "cyclone", "a_in": 0.02, "b_in": 0.01, "d_cyc": 0.04,
                     "d_exit": 0.01, "d_vf": 0.02, "h_body": 0.08, "h_vf": 0.03, "h_tot": 0.16, "L_inlet": 0.35}
RECYCLE_TABLE_6_4 = {"type": "recycle", "name": "recycle", "h_rec": 0.826, "from": "cyclone"}

#: EXP 1 history: (duration [days], u_jet [m/s], d_or [m], Q_pb [m³/s]). The conditions are Table 5-3's
#: (Q_pb = Q_tot − Q_jet, Q_tot = 0.00189 m³/s); their order and durations are printed only in Fig 5-11, so they
#: are those of the example campaign's EXP 1 workbook (raw_data/jet/EXP1_F-CLC.xlsx, 67 days, porous-base-only
#: intervals between the jet conditions; see docs/decisions.md).
EXP1_HISTORY = [
    (15.9771, 0.0, 0.005, 0.00189),
    (6.0104, 30.0, 0.005, 0.001301),
    (2.9896, 0.0, 0.005, 0.00189),
    (5.0278, 42.5, 0.005, 0.001056),
    (2.9812, 0.0, 0.005, 0.00189),
    (4.9910, 48.75, 0.005, 0.000933),
    (1.0069, 0.0, 0.005, 0.00189),
    (4.9938, 55.0, 0.005, 0.00081),
    (3.0354, 0.0, 0.005, 0.00189),
    (4.9778, 55.0, 0.004, 0.001199),
    (2.9896, 0.0, 0.005, 0.00189),
    (6.0187, 55.0, 0.003, 0.001501),
    (6.0118, 0.0, 0.005, 0.00189),
]


def _base(name: str, dt: float, t_days: float, u_jet: float, chi: float) -> dict:
    return {
        "name": name,
        "kernel_set": "table6-4",
        "simulation": {"scheme": "thesis", "dt_s": dt, "t_days": t_days, "save_dt_s": 40.0, "n_classes": 490,
                       "d_max_um": 735.0, "psd_times_days": [t_days / 2, t_days]},
        "material": {"name": "F-CLC", "rho_p": 3300.0, "breakability": chi},
        "gas": {"name": "air", "T_K": 298.15, "P_Pa": 101325.0},
        "initial_psd": {"mass_kg": 3.2, "kind": "gaussian", "mean_um": 338.8, "d32_um": 294.7},
        "units": [dict(BED_TABLE_6_4, u_jet=float(u_jet))],
    }


def fb_case(n: int) -> dict:
    """Table 6-5 case ``n`` (FB: column only; no make-up, loss tolerance 100 %)."""
    dt, u, chi = FB_TABLE[n]
    c = _base(f"fb-{n}", dt, 10.0, u, chi)
    c["makeup"] = {"tolerance": 1.0}
    return c


def cfb_case(n: int) -> dict:
    """Table 6-6 case ``n`` (CFB: column, cyclone, return leg; make-up at 0.5 % loss)."""
    dt, u, chi, days = CFB_TABLE[n]
    c = _base(f"cfb-{n}", dt, days, u, chi)
    c["units"] += [dict(CYCLONE_TABLE_6_4), dict(RECYCLE_TABLE_6_4)]
    c["makeup"] = {"tolerance": 0.005}
    if n == 12:  # start-up study: saving step = integration step
        c["simulation"]["save_dt_s"] = dt
    return c


def validation_case() -> dict:
    """Table 6-2 set-up: FB, 82 laser-diffraction classes to 735 µm, C_bb 4.85e-4, 67 days of EXP 1 history.

    The initial PSD is the example campaign's initial bed export shipped as package data."""
    c = _base("validation", 0.5, round(sum(h[0] for h in EXP1_HISTORY), 6), 55.0, 1.0)
    c["kernel_set"] = "table6-2"
    c["makeup"] = {"tolerance": 1.0}
    path = resources.files("labreduce.pbm") / "data" / "validation_initial_psd.csv"
    c["initial_psd"] = {"mass_kg": 3.2, "kind": "file", "path": str(path)}
    edges = validation_edges_um()
    c["simulation"].update({"n_classes": len(edges) - 1, "edges_um": edges, "psd_times_days": []})
    c["schedule"] = exp1_schedule()
    return c


def validation_edges_um() -> list[float]:
    """82 laser-diffraction classes to 735 µm (log-spaced, 20 per decade as a Mastersizer 3000; Table 6-2 gives
    only N = 82, d_max 735 µm and "variable" span): first class from 0."""
    top = 735.0
    uppers = top / 10 ** (np.arange(81, -1, -1) / 20.0)
    return [0.0] + [float(u) for u in uppers]


def exp1_schedule() -> list[dict]:
    """The EXP 1 history as schedule segments (u_jet, d_or, porous-base flow Q_pb)."""
    out, t = [], 0.0
    for days, u, d, q in EXP1_HISTORY:
        out.append({"t_start_days": round(t, 6), "t_end_days": round(t + days, 6), "u_jet": u, "d_or": d, "q_pb": q})
        t += days
    return out


def case_names() -> list[str]:
    return [f"fb-{i}" for i in FB_TABLE] + [f"cfb-{i}" for i in CFB_TABLE] + ["validation"]


def get_case(name: str) -> dict:
    """The flowsheet mapping of a named case (a deep copy)."""
    key = str(name).strip().lower()
    try:
        if key.startswith("fb-"):
            return copy.deepcopy(fb_case(int(key[3:])))
        if key.startswith("cfb-"):
            return copy.deepcopy(cfb_case(int(key[4:])))
    except (KeyError, ValueError):
        pass
    if key == "validation":
        return validation_case()
    raise InputError(f"unknown case '{name}'", field="case", expected="one of " + ", ".join(case_names()))


def describe(name: str) -> str:
    c = get_case(name)
    u = c["units"][0]
    kind = "CFB" if len(c["units"]) > 1 else "FB"
    return (f"{c['name']:<11} {kind:<4} dt {c['simulation']['dt_s']:<5g} s  u_jet {u['u_jet']:<6g} m/s  "
            f"breakability x{c['material']['breakability']:<5g} {c['simulation']['t_days']:g} days  "
            f"make-up at {c.get('makeup', {}).get('tolerance', 1.0) * 100:g} % loss")
