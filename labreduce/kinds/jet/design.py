"""The rig and its design checks (thesis §5.3.1): the set-up record, the operating conditions of Tables 5-3/5-4
(jet height by Merry, flows) and the pass/fail criteria a-e with the entrainment criterion.

Correlations (terminal velocity, TDH, Merry, Baeyens-Geldart) come from :mod:`labreduce.physics.fluidisation`.
"""
from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from labreduce.core.errors import Flag
from labreduce.physics import fluidisation as fl


@dataclass
class Setup:
    """Rig and operating set-up of a jet campaign, SI floats (sheet ``setup`` + ``materials``)."""

    material: str
    m_bed0: float  # kg
    d_bed: float  # m
    h_tot: float  # m
    h_bed: float  # m
    T: float  # K
    P: float  # Pa
    gas: str
    rho_p: float  # kg/m3
    d_p_saut: float  # m, bed Sauter mean
    d_p_inf: float = 53e-6  # m, particle size at terminal velocity = u_sup
    u_sup: float | None = None  # m/s
    q_tot: float | None = None  # m3/s
    d_exp: float | None = None  # m, expansion-section diameter (TDH velocity)
    tdh: float | None = None  # m, TDH given (overrides Eq 5-19)
    rho_g: float | None = None
    mu_g: float | None = None
    n_or: int = 1
    alpha_H_Kc2: float | None = None  # m2/J
    u_mf_exp: float | None = None  # m/s from the fluidisation curve

    def gas_props(self) -> tuple[float, float]:
        rho, mu = fl.gas_properties(self.gas, self.T, self.P)
        return (self.rho_g or rho, self.mu_g or mu)

    @property
    def area(self) -> float:
        return fl.column_area(self.d_bed)

    def superficial_velocity(self) -> float:
        if self.u_sup:
            return self.u_sup
        if self.q_tot:
            return self.q_tot / self.area
        rho, mu = self.gas_props()
        return fl.terminal_velocity(self.d_p_inf, self.rho_p, rho, mu)

    def total_flow(self) -> float:
        if self.q_tot:
            return self.q_tot
        return self.superficial_velocity() * self.area


def condition_table(setup: Setup, conditions: list[tuple[float, float]]) -> pd.DataFrame:
    """Tables 5-3/5-4: per (u_jet, d_or): h_jet (Merry), Q_jet, Q_pb = Q_tot − Q_jet, Q_tot, u_sup, X_jet.

    ``conditions`` are (u_jet [m/s], d_or [m]); u_jet = 0 is the porous base only.
    """
    rho, mu = setup.gas_props()
    q_tot = setup.total_flow()
    u_sup = setup.superficial_velocity()
    rows = []
    for u, d in conditions:
        hj = fl.merry_jet_height(d, u, rho, setup.rho_p, setup.d_p_saut) if u > 0 else 0.0
        qj = fl.orifice_flow(u, d, setup.n_or) if u > 0 else 0.0
        rows.append({"u_jet_m_s": u, "d_or_mm": d * 1e3 if d == d else float("nan"), "h_jet_m": hj,
                     "Q_jet_m3_s": qj, "Q_pb_m3_s": q_tot - qj, "Q_tot_m3_s": q_tot, "u_sup_m_s": u_sup,
                     "X_jet": hj / setup.h_bed})
    return pd.DataFrame(rows)


def design_checks(setup: Setup, cond: pd.DataFrame, st: dict) -> tuple[pd.DataFrame, list[Flag], dict]:
    """Design checks of thesis §5.3.1 (a)-(e) plus the entrainment criterion, as a pass/fail table.

    Returns the table, the flags raised, and the derived quantities (v_t, u_mf, TDH, ...).
    """
    rho, mu = setup.gas_props()
    u_sup = setup.superficial_velocity()
    flags: list[Flag] = []
    rows = []
    vt = fl.terminal_velocity(setup.d_p_inf, setup.rho_p, rho, mu)
    ratio = u_sup / vt
    tol = st["u_sup_tolerance"]
    rows.append({"criterion": "entrainment: u_sup = v_p,inf(d_p,inf) (Eqs 5-16 to 5-18)",
                 "value": u_sup, "limit": vt, "unit": "m/s",
                 "status": "pass" if abs(ratio - 1) <= tol else "fail",
                 "note": f"v_t of {setup.d_p_inf * 1e6:g} µm = {vt:.4g} m/s; u_sup/v_t = {ratio:.3f} "
                         f"(tolerance {tol:.0%})"})
    # (a) TDH against the freeboard
    u_exp = u_sup * (setup.d_bed / setup.d_exp) ** 2 if setup.d_exp else u_sup
    tdh_calc = fl.transport_disengaging_height(setup.h_bed, setup.d_p_saut, u_exp, setup.rho_p, rho, mu)
    tdh = setup.tdh if setup.tdh else tdh_calc
    src = "setup (given)" if setup.tdh else ("Eq 5-19 at the expansion section" if setup.d_exp else
                                             "Eq 5-19 at u_sup (no expansion section given)")
    free = setup.h_tot - setup.h_bed
    margin = free / tdh
    if margin <= 1.0:
        status = "fail"
    elif margin < st["tdh_margin"]:
        status = "marginal"
    else:
        status = "pass"
    rows.append({"criterion": "a) TDH < freeboard h_tot - h_bed (Eq 5-19)", "value": tdh, "limit": free,
                 "unit": "m", "status": status,
                 "note": f"TDH from {src} (Eq 5-19 gives {tdh_calc:.3g} m); freeboard/TDH = {margin:.2f}"})
    if status != "pass":
        flags.append(Flag("design", "criterion (a) TDH", f"freeboard {free:.3f} m is only {100 * (margin - 1):.0f} % "
                          f"above the TDH {tdh:.3f} m: mother-size particles may be elutriated, so the loss rate "
                          "may exceed the attrition rate (thesis §5.4.2, the E-CLC case)" if margin > 1 else
                          f"freeboard {free:.3f} m is below the TDH {tdh:.3f} m: loss rate ≠ attrition rate",
                          level="warning" if margin > 1 else "error"))
    # (b) jet height against bed height
    jets = cond[cond["u_jet_m_s"] > 0]
    if len(jets):
        hmax = float(jets["h_jet_m"].max())
        r = hmax / setup.h_bed
        rows.append({"criterion": "b) h_jet << h_bed (Merry 1975, Eq 5-21 standard form)", "value": hmax,
                     "limit": st["jet_height_ratio_max"] * setup.h_bed, "unit": "m",
                     "status": "pass" if r <= st["jet_height_ratio_max"] else "fail",
                     "note": f"largest h_jet/h_bed = {r:.3f} (limit {st['jet_height_ratio_max']:g})"})
        rows.append({"criterion": "c) u_jet as high as possible", "value": float(jets["u_jet_m_s"].max()),
                     "limit": float("nan"), "unit": "m/s", "status": "info",
                     "note": "largest jet velocity used; no pass/fail (a trade-off against a-b)"})
    # (d) slugging
    sr = setup.h_bed / setup.d_bed
    d_ok = sr <= st["slug_ratio_max"]
    rows.append({"criterion": "d) h_bed < 2 d_bed (slugging, Yang 2003)", "value": setup.h_bed,
                 "limit": st["slug_ratio_max"] * setup.d_bed, "unit": "m", "status": "pass" if d_ok else "fail",
                 "note": f"h_bed/d_bed = {sr:.2f}" + ("" if d_ok else " (thesis: 2.43 for F-CLC, no slugging "
                                                                     "observed)")})
    if not d_ok:
        flags.append(Flag("design", "criterion (d) slugging", f"h_bed/d_bed = {sr:.2f} exceeds "
                          f"{st['slug_ratio_max']:g}; check that no slugging was observed", level="warning"))
    # (e) background flow against minimum fluidisation
    u_mf_theor = fl.u_mf_baeyens_geldart(setup.d_p_saut, setup.rho_p, rho, mu)
    u_mf = setup.u_mf_exp or u_mf_theor
    q_mf = u_mf * setup.area
    qpb = float(cond["Q_pb_m3_s"].min())
    rows.append({"criterion": "e) Q_pb >= Q_mf", "value": qpb, "limit": q_mf, "unit": "m3/s",
                 "status": "pass" if qpb >= q_mf else "fail",
                 "note": f"u_mf = {u_mf:.4g} m/s ({'fluidisation curve' if setup.u_mf_exp else 'Baeyens-Geldart'}); "
                         f"smallest Q_pb over the conditions"})
    if qpb < q_mf:
        flags.append(Flag("design", "criterion (e)", f"porous-base flow {qpb:.3g} m3/s below Q_mf {q_mf:.3g} m3/s: "
                          "stagnant solids possible", level="warning"))
    rows.append({"criterion": "u_sup/u_mf", "value": u_sup / u_mf, "limit": float("nan"), "unit": "-",
                 "status": "info", "note": f"u_sup/u_mf,theor = {u_sup / u_mf_theor:.2f}"
                 + (f", u_sup/u_mf,exp = {u_sup / setup.u_mf_exp:.2f}" if setup.u_mf_exp else "")})
    if setup.q_tot and setup.u_sup:
        a_eff = setup.q_tot / setup.u_sup
        if abs(a_eff / setup.area - 1) > 0.05:
            flags.append(Flag("setup", "setup", f"q_tot/u_sup = {a_eff:.4g} m² differs by more than 5 % from the "
                              f"column area {setup.area:.4g} m²", level="warning"))
    derived = {"v_t_m_s": vt, "u_sup_m_s": u_sup, "u_mf_theor_m_s": u_mf_theor, "u_mf_exp_m_s": setup.u_mf_exp,
               "tdh_m": tdh, "tdh_eq519_m": tdh_calc, "freeboard_m": free, "rho_gas_kg_m3": rho, "mu_gas_Pa_s": mu,
               "Q_tot_m3_s": setup.total_flow()}
    return pd.DataFrame(rows), flags, derived


