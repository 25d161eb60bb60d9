"""Driver of the PBM: builds the size grid, initial state and per-segment constants from a validated flowsheet,
checks the time step against Δt_max (Eq 6-26), and advances the compiled core (:mod:`labreduce.pbm.core`).

Schemes
-------
``thesis``
    The thesis's sequential-modular explicit Euler (Eqs 6-8, 6-16) at the user's Δt; Δt above
    Δt_max = min(τ_freeboard, τ_cyc, τ_rec) is refused with the reason. Where a class's R_i Δt exceeds the sub-step
    limit (0.1) the erosion of that class is sub-stepped, (1 − RΔt/k)^k, and the run reports how often.
``fast``
    Exact exponential erosion per step (m' = m e^(−RΔt), d' = d e^(−RΔt/3), the exact solution of Eqs 6-7 and
    6-11 at constant rate) and exponential entrainment. Once Δt exceeds a dead time, the whole circulation loop
    (freeboard, cyclones, legs) is quasi-steady (hold-up = τ × inflow rate) and is sub-cycled so that no class
    meets the freeboard more than once per sub-cycle; within a sub-cycle the entrained mass is the exact integral
    for the loop's return fraction r_i (measured in the previous sub-cycle): E = m q (1 − e^(−q(1−r)))/(q(1−r)).
    At Δt ≤ every τ it is the thesis scheme with exact erosion and entrainment.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, stats

from labreduce.core.errors import Flag, InputError
from labreduce.physics import fluidisation as fl
from labreduce.pbm import core, hydro
from labreduce.pbm.config import FlowsheetConfig, Segment
from labreduce.pbm.kernels import AttritionKernels, kernels_from_mapping, thesis_kernels
from labreduce.readers.psd import bed_psd_classes


# ------------------------------------------------------------------------------------------------ grid and PSD

def class_edges(cfg: FlowsheetConfig, n_classes: int | None = None) -> np.ndarray:
    """Class edges [m]: explicit ``edges_um`` or N equal classes on [0, d_max] (Table 6-4: 490 × 1.5 µm)."""
    sim = cfg.simulation
    if sim["edges_um"] is not None and n_classes is None:
        return np.asarray(sim["edges_um"], float) * 1e-6
    n = int(n_classes or sim["n_classes"])
    return np.linspace(0.0, sim["d_max_um"], n + 1) * 1e-6


def gaussian_parameters(mean_um: float, d32_um: float, edges_um: np.ndarray) -> tuple[float, float]:
    """Mean and σ of a Gaussian mass-fraction PSD on the classes whose mass mean Σx d and Sauter diameter
    1/Σ(x/d) equal the given values (the two statistics the thesis prints for Fig 6-13)."""
    mid = 0.5 * (edges_um[1:] + edges_um[:-1])

    def stats_of(p):
        mu, s = p
        w = np.diff(stats.norm.cdf(edges_um, mu, abs(s)))
        x = w / w.sum()
        return (x * mid).sum(), 1.0 / (x / mid).sum()

    def f(p):
        a, b = stats_of(p)
        return [a - mean_um, b - d32_um]

    if not edges_um[0] < d32_um <= mean_um < edges_um[-1]:
        raise InputError("the initial PSD does not fit the size grid", field="initial_psd.mean_um",
                         got=f"mean {mean_um:g} um, d32 {d32_um:g} um on classes {edges_um[0]:g}-{edges_um[-1]:g} um",
                         expected="d32 <= mean, both inside the grid (raise simulation.d_max_um)")
    sol, info, ier, msg = optimize.fsolve(f, [mean_um, max(mean_um - d32_um, 1.0) * 2.0], xtol=1e-12,
                                          full_output=True)
    if ier != 1 or max(abs(r) for r in f(sol)) > 1e-6 * mean_um:
        raise InputError("no Gaussian on this size grid has the requested mean and Sauter diameter",
                         field="initial_psd.d32_um", got=f"mean {mean_um:g} um, d32 {d32_um:g} um",
                         expected="a mean and d32 a Gaussian on the grid can have (or give sigma_um)")
    return float(sol[0]), float(abs(sol[1]))


def initial_fractions(cfg: FlowsheetConfig, edges_m: np.ndarray) -> np.ndarray:
    """Initial bed mass fractions on the classes (Gaussian of §6.3.2, a table, or a PSD file rebinned)."""
    psd = cfg.initial_psd
    e_um = edges_m * 1e6
    if psd["kind"] == "gaussian":
        if psd["sigma_um"] is not None:
            mu, s = psd["mean_um"], psd["sigma_um"]
        else:
            mu, s = gaussian_parameters(psd["mean_um"], psd["d32_um"], e_um)
        w = np.diff(stats.norm.cdf(e_um, mu, s))
        return w / w.sum()
    if psd["kind"] == "table":
        src_e = np.asarray(psd["edges_um"], float)
        src_f = np.asarray(psd["fractions"], float)
    else:
        path = Path(psd["path"])
        if not path.is_absolute() and cfg.source:
            path = Path(cfg.source).parent / path
        src_e, src_f = bed_psd_classes(path)
    return rebin_fractions(src_e, src_f / src_f.sum(), e_um)


def rebin_fractions(src_edges, src_frac, new_edges) -> np.ndarray:
    """Mass-conserving rebinning (linear cumulative interpolation); mass outside the new grid goes to its end
    classes so nothing leaves the grid."""
    cum = np.concatenate([[0.0], np.cumsum(src_frac)])
    q = np.interp(new_edges, src_edges, cum, left=0.0, right=1.0)
    q[0] = 0.0
    q[-1] = 1.0
    f = np.diff(q)
    f = np.maximum(f, 0.0)
    return f / f.sum()


# ------------------------------------------------------------------------------------------------ setup

@dataclass
class SegmentSetup:
    """Constants of one schedule segment (pre-processing of §6.2.3, §6.2.4)."""

    seg: Segment
    u_sup: float
    Q: float
    R_jet: float
    u_jet0: float
    d_min_jet: float
    d_min_cyc: list
    u_cyc_in: list
    tau_freeboard: float
    tau_cyc: list
    tau_rec: list
    dt_max: float
    d_max_elut: float
    h_bed: float
    h_jet: float
    X_jet: float
    u_mf: float
    eps_mf: float
    mus: list


@dataclass
class Model:
    """A PBM ready to run: configuration, kernels, grid and initial state."""

    cfg: FlowsheetConfig
    kernels: AttritionKernels
    edges: np.ndarray
    x0: np.ndarray
    rho_g: float
    mu_g: float
    flags: list = field(default_factory=list)
    kernel_source: str = "thesis"

    @property
    def N(self) -> int:
        return len(self.edges) - 1

    @property
    def mid(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @property
    def area(self) -> float:
        return fl.column_area(self.cfg.bed["d_bed"])

    def d32_of(self, m) -> float:
        m = np.asarray(m, float)
        return float(m.sum() / (m / self.mid).sum())

    def segment_setup(self, seg: Segment, d32: float, mass: float) -> SegmentSetup:
        """Per-segment constants at the bed state (Sauter d32 [m], mass [kg]) at the segment start."""
        cfg, k = self.cfg, self.kernels
        bed = cfg.bed
        rho_p = cfg.material["rho_p"]
        A = self.area
        Q = fl.orifice_flow(seg.u_jet, seg.d_or, bed["n_or"]) + seg.q_pb  # Eq 6-33 (jet + porous base)
        u_sup = Q / A
        if u_sup <= 0:
            raise InputError("no fluidising gas (u_jet and q_pb are zero)", field="schedule.u_jet")
        u_mf = cfg.simulation["u_mf_m_s"] or fl.u_mf_baeyens_geldart(d32, rho_p, self.rho_g, self.mu_g, g=hydro.G_PBM)
        eps = bed["eps_mf"] or hydro.eps_mf_ergun(d32, rho_p, self.rho_g, self.mu_g, u_mf)
        rho_bmf = rho_p * (1 - eps) + self.rho_g * eps  # Eq 6-35
        h_mf = mass / (A * rho_bmf)  # Eq 6-34 with the current inventory
        h_bed = h_mf / hydro.bed_height_ratio(u_mf, u_sup)
        h_jet = fl.merry_jet_height(seg.d_or, seg.u_jet, self.rho_g, rho_p, d32, g=hydro.G_PBM) if seg.u_jet > 0 else 0.0
        X_jet = min(h_jet / h_bed, 1.0) if h_bed > 0 else 0.0
        R_jet = hydro.jet_rate(k, rho_p, seg.u_jet, seg.d_or, bed["n_or"], cfg.simulation["subtract_intercepts"])
        u_jet0 = hydro.jet_transition_velocity(k, rho_p, seg.d_or, max(bed["n_or"], 1))
        d_min_jet = hydro.min_mother_size_jet(k, rho_p, seg.u_jet) if seg.u_jet > 0 else k.d_max_debris
        h_free = max(bed["h_tot"] - h_bed, 0.0)
        tau_fb = hydro.tau_freeboard(h_free, u_sup)
        u_in, dmc, tcy, trec, mus = [], [], [], [], []
        for c, r in zip(cfg.cyclones, cfg.recycles):
            ui = Q / (c["a_in"] * c["b_in"])
            u_in.append(ui)
            dmc.append(hydro.min_mother_size_cyclone(k, rho_p, ui) if c["attrition"] else math.inf)
            hc = c["h_tot"] if c["h_cyc_tau"] == "total" else c["h_body"]
            tcy.append(hydro.tau_cyclone(c["L_inlet"], hc, ui))
            trec.append(hydro.tau_recycle(r["h_rec"], u_sup))
            mus.append(hydro.muschelknautz_constants(c, Q, self.rho_g, self.mu_g, rho_p, c["lambda_0"], c["K_main"]))
        dt_max = min([tau_fb] + tcy + trec)
        d_max_elut = self.d_max_elutriated(u_sup)
        return SegmentSetup(seg, u_sup, Q, R_jet, u_jet0, d_min_jet, dmc, u_in, tau_fb, tcy, trec, dt_max,
                            d_max_elut, h_bed, h_jet, X_jet, u_mf, eps, mus)

    def d_max_elutriated(self, u_sup: float) -> float:
        """Size whose terminal velocity (Eqs 5-16..5-18) equals u_sup [m] (Table 6-2: 53 µm at 0.243 m/s)."""
        rho_p = self.cfg.material["rho_p"]

        def f(d):
            return fl.terminal_velocity(d, rho_p, self.rho_g, self.mu_g, g=hydro.G_PBM) - u_sup

        hi = 1e-2
        if f(hi) < 0:
            return hi
        return float(optimize.brentq(f, 1e-8, hi, xtol=1e-14))

    def entrainment_coefficients(self, s: SegmentSetup, ne: int) -> np.ndarray:
        """K*_i A [kg/s per unit mass fraction] at class midpoints; zero where v_t(d) ≥ u_sup."""
        bed = self.cfg.bed
        out = np.zeros(ne)
        if bed["entrainment"] == "none":
            return out
        rho_p = self.cfg.material["rho_p"]
        h_free = max(bed["h_tot"] - s.h_bed, 0.0)
        for i, d in enumerate(self.mid[:ne]):
            if d < s.d_max_elut and d > 0:
                out[i] = hydro.choi_entrainment_constant(d, s.u_sup, rho_p, self.rho_g, self.mu_g, h_free,
                                                         bed["choi_a"]) * self.area
        return out


def build(cfg: FlowsheetConfig, kernels: AttritionKernels | None = None, *, n_classes: int | None = None,
          kernel_source: str | None = None) -> Model:
    """Build a :class:`Model` from a validated flowsheet (kernels: thesis set of ``cfg.kernel_set`` by default)."""
    base = kernels or thesis_kernels(cfg.kernel_set)
    k = kernels_from_mapping(base, cfg.kernel_overrides).scaled(cfg.material["breakability"])
    g = cfg.gas
    rho, mu = fl.gas_properties(g["name"] if g["name"].lower() in ("air", "n2", "nitrogen") else "air",
                                g["T_K"], g["P_Pa"])
    rho = g["rho"] or rho
    mu = g["mu"] or mu
    edges = class_edges(cfg, n_classes)
    x0 = initial_fractions(cfg, edges)
    return Model(cfg, k, edges, x0, rho, mu, kernel_source=kernel_source or f"thesis {cfg.kernel_set}")


# ------------------------------------------------------------------------------------------------ run

def run(model: Model, *, scheme: str | None = None, dt: float | None = None, t_days: float | None = None,
        progress=None, psd_times_days=None, chunk_steps: int | None = None):
    """Run the PBM and return a :class:`~labreduce.pbm.results.PBMResult`.

    Raises InputError (field ``simulation.dt_s``) when the thesis scheme is asked for Δt > Δt_max (Eq 6-26).
    """
    from labreduce.pbm.results import PBMResult

    cfg = model.cfg
    sim = cfg.simulation
    scheme = scheme or sim["scheme"]
    if scheme not in ("thesis", "fast"):
        raise InputError("unknown scheme", field="simulation.scheme", got=scheme, expected="thesis or fast")
    dt = float(dt or sim["dt_s"])
    if not dt > 0:
        raise InputError("time step must be positive", field="simulation.dt_s", got=dt)
    segs = cfg.schedule
    if t_days is not None:
        t_end = float(t_days) * 86400.0
        if t_end <= 0:
            raise InputError("simulated time must be positive", field="simulation.t_days", got=t_days)
        kept = []
        for s in segs:
            if s.t_start_s < t_end:
                kept.append(Segment(s.t_start_s, min(s.t_end_s, t_end), s.u_jet, s.d_or, s.q_pb))
        if kept[-1].t_end_s < t_end:  # a longer run continues the last operating condition
            last = kept[-1]
            kept[-1] = Segment(last.t_start_s, t_end, last.u_jet, last.d_or, last.q_pb)
        segs = kept
    else:
        t_end = segs[-1].t_end_s
    N = model.N
    mid = model.mid
    m_ref = cfg.initial_psd["mass_kg"]
    bed_m = model.x0 * m_ref
    bed_n = np.where(bed_m > 0, bed_m / mid ** 3, 0.0)
    ncyc = len(cfg.cyclones)
    n_units = 1 + 3 * ncyc
    flags: list[Flag] = []
    # pre-processing of every segment at the initial state to size the stream arrays and check dt
    s0 = [model.segment_setup(s, model.d32_of(bed_m), m_ref) for s in segs]
    d_elut = max(s.d_max_elut for s in s0)
    ne = int(np.searchsorted(mid, d_elut, side="left"))
    ne = max(1, min(ne + 1, N))
    for i, s in enumerate(s0):
        if scheme == "thesis" and dt > s.dt_max * (1 + 1e-12):
            raise InputError(
                f"time step {dt:g} s exceeds dt_max = {s.dt_max:.4g} s (Eq 6-26: min of tau_freeboard "
                f"{s.tau_freeboard:.4g} s, tau_cyc {[round(x, 4) for x in s.tau_cyc]} s, tau_rec "
                f"{[round(x, 4) for x in s.tau_rec]} s); the modules would be by-passed. Use a smaller --dt or "
                f"--scheme fast", field="simulation.dt_s", got=dt, expected=f"<= {s.dt_max:.4g}")
    # arrays
    nlag_max = max(int(math.floor(max([s.tau_freeboard] + s.tau_cyc + s.tau_rec) / dt)) for s in s0)
    L = int(nlag_max * 1.5) + 4  # room for dead times that grow as the bed changes (h_bed in tau_freeboard)
    buf_m = np.zeros((n_units, L, ne))
    buf_n = np.zeros((n_units, L, ne))
    ui = np.zeros((n_units, 3), np.int64)
    uf = np.zeros((n_units, 2))
    hold = np.zeros(n_units)
    qs_m = np.zeros((n_units, ne))
    qs_n = np.zeros((n_units, ne))
    carry_m = np.zeros((n_units, ne))
    carry_n = np.zeros((n_units, ne))
    rfrac = np.zeros(ne)  # return fraction of the circulation loop per class (fast scheme)
    acc = np.zeros(core.N_AC)
    cflags = np.zeros(core.N_FL, np.int64)
    save_every = max(1, int(round(sim["save_dt_s"] / dt)))
    total_steps = sum(int(round((s.t_end_s - s.t_start_s) / dt)) for s in segs)
    series = np.full((total_steps // save_every + 2, core.N_SERIES), np.nan)
    makeup_t = np.zeros(100000)
    makeup_m = np.zeros(100000)
    e3 = model.edges ** 3
    k = model.kernels
    z = np.clip(model.edges / k.d_max_debris, 0, 1)
    cdf1 = stats.beta.cdf(z, k.ea1 + 1, k.eb1 + 1)
    cdf2 = stats.beta.cdf(z, k.ea2 + 1, k.eb2 + 1)
    cdf1[0] = cdf2[0] = 0.0
    cdf1 = cdf1 / cdf1[-1] if cdf1[-1] > 0 else cdf1
    cdf2 = cdf2 / cdf2[-1] if cdf2[-1] > 0 else cdf2
    psd_times = sorted(float(t) for t in (psd_times_days if psd_times_days is not None else
                                          (sim["psd_times_days"] or [])) if 0 < float(t) * 86400.0 <= t_end)
    if not psd_times and psd_times_days is None and sim["psd_times_days"]:
        psd_times = [t_end / 2 / 86400.0]  # the case's times lie beyond a shortened run: take its middle
    psd_snaps = {0.0: bed_m.copy()}
    seg_info = []
    t0 = time.perf_counter()
    bar = progress(total=total_steps, desc=f"pbm {cfg.name}", unit="step") if progress else None
    steps_done = 0
    rho_p = cfg.material["rho_p"]
    umf_factor = ((rho_p - model.rho_g) ** 0.934 * hydro.G_PBM ** 0.934) / (1110.0 * model.mu_g ** 0.87 *
                                                                          model.rho_g ** 0.066)
    for si, seg in enumerate(segs):
        mass_now = bed_m.sum()
        st = model.segment_setup(seg, model.d32_of(bed_m), mass_now)
        if scheme == "thesis" and dt > st.dt_max * (1 + 1e-12):
            raise InputError(f"time step {dt:g} s exceeds dt_max = {st.dt_max:.4g} s (Eq 6-26) in schedule segment "
                             f"{si}", field="simulation.dt_s", got=dt, expected=f"<= {st.dt_max:.4g}")
        seg_info.append(st)
        taus = [st.tau_freeboard]
        for c in range(ncyc):
            taus += [st.tau_cyc[c], st.tau_cyc[c], st.tau_rec[c]]
        # fast scheme: once any hold-up is shorter than the step, the whole circulation loop is quasi-steady
        _retime_delays(buf_m, buf_n, ui, uf, qs_m, qs_n, carry_m, carry_n, taus, dt, first=(si == 0),
                       all_quasi_steady=(scheme == "fast" and dt > min(taus)))
        fp = np.zeros(core.N_FP)
        fp[core.FP_DT] = dt
        fp[core.FP_RHO_P] = rho_p
        fp[core.FP_RHO_G] = model.rho_g
        fp[core.FP_MU_G] = model.mu_g
        fp[core.FP_G] = hydro.G_PBM
        fp[core.FP_A_BED] = model.area
        fp[core.FP_Q] = st.Q
        fp[core.FP_U_SUP] = st.u_sup
        fp[core.FP_RHO_BMF] = rho_p * (1 - st.eps_mf) + model.rho_g * st.eps_mf
        fp[core.FP_D_OR] = seg.d_or
        fp[core.FP_U_JET] = seg.u_jet
        fp[core.FP_N_OR] = cfg.bed["n_or"]
        fp[core.FP_R_JET] = st.R_jet
        fp[core.FP_SLOPE_BB] = k.alpha_H_Kc2 * k.c_bb
        fp[core.FP_U_MF_FIXED] = sim["u_mf_m_s"] or (st.u_mf if sim["hydrodynamics"] == "segment" else 0.0)
        fp[core.FP_X_JET_FIXED] = st.X_jet
        fp[core.FP_DMIN_JET] = st.d_min_jet
        fp[core.FP_C_BETA] = k.c_beta
        fp[core.FP_BETA_CYC] = k.beta_cyc
        fp[core.FP_M_REF] = m_ref
        fp[core.FP_TOL] = cfg.makeup["tolerance"]
        fp[core.FP_RSUB] = sim["substep_limit"]
        fp[core.FP_UMF_GB] = umf_factor
        ip = np.zeros(core.N_IP, np.int64)
        ip[core.IP_EXP] = 1 if scheme == "fast" else 0
        ip[core.IP_HYDRO] = 1 if sim["hydrodynamics"] == "step" else 0
        ip[core.IP_NE] = ne
        ip[core.IP_NCYC] = ncyc
        ip[core.IP_SUBTRACT] = 1 if sim["subtract_intercepts"] else 0
        ip[core.IP_SAVE_EVERY] = save_every
        ip[core.IP_MAKEUP] = 1 if cfg.makeup["tolerance"] < 1.0 else 0
        cp = np.zeros((max(ncyc, 1), core.N_CP))
        eta_v = np.zeros((max(ncyc, 1), ne))
        for c, cyc in enumerate(cfg.cyclones):
            cp[c, core.CP_SLOPE] = k.alpha_H_Kc2 * k.c_cyc * st.u_cyc_in[c] ** k.exp_u_cyc
            cp[c, core.CP_B] = k.b_cyc
            cp[c, core.CP_EXPD] = k.exp_d_cyc
            cp[c, core.CP_EXPMU] = k.exp_mu_cyc
            cp[c, core.CP_DMIN] = st.d_min_cyc[c] if cyc["attrition"] else 1.0
            cp[c, core.CP_GASFLOW] = model.rho_g * st.Q
            cp[c, core.CP_DSTAR_L] = st.mus[c]["d_star_l"]
            cp[c, core.CP_KMAIN] = cyc["K_main"]
            eta_v[c] = hydro.grade_efficiency(mid[:ne], st.mus[c]["d_star_v"], cyc["D_grade"])
        k_entr = model.entrainment_coefficients(st, ne)
        nseg = int(round((seg.t_end_s - seg.t_start_s) / dt))
        chunk = chunk_steps or max(1, min(nseg, 20000))
        done = 0
        while done < nseg:
            # stop at requested PSD snapshot times
            t_now = acc[core.AC_T]
            nxt = nseg - done
            for tp in psd_times:
                ts = tp * 86400.0
                if ts > t_now + 0.5 * dt:
                    nxt = min(nxt, max(1, int(round((ts - t_now) / dt))))
                    break
            n = min(chunk, nxt)
            core.run_steps(n, bed_m, bed_n, buf_m, buf_n, ui, uf, hold, qs_m, qs_n, carry_m, carry_n, rfrac, fp, ip, cp, e3, mid, cdf1, cdf2,
                           k_entr, eta_v, model.x0, acc, cflags, series, makeup_t, makeup_m)
            done += n
            steps_done += n
            if bar is not None:
                bar.update(n)
            t_now = acc[core.AC_T]
            for tp in psd_times:
                if abs(tp * 86400.0 - t_now) <= 0.5 * dt and tp not in psd_snaps:
                    psd_snaps[tp] = bed_m.copy()
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - t0
    psd_snaps[acc[core.AC_T] / 86400.0] = bed_m.copy()
    if cflags[core.FL_SUBSTEP]:
        flags.append(Flag("substep", "bed", f"R_i dt exceeded {sim['substep_limit']:g} in {int(cflags[0])} class "
                          f"updates; those were sub-stepped (1 - R dt/k)^k", "warning"))
    if cflags[core.FL_ENTR_CLIP]:
        flags.append(Flag("entrainment_clipped", "freeboard", f"entrainment would remove more than a class holds "
                          f"in {int(cflags[1])} class updates; clipped to the class mass", "warning"))
    if cflags[core.FL_CYC_CLIP]:
        flags.append(Flag("cyclone_extent_clipped", "cyclone", f"cyclone extent per pass reached 1 in "
                          f"{int(cflags[2])} class updates; clipped to 1", "warning"))
    if cflags[core.FL_XJET_CLIP]:
        flags.append(Flag("jet_exceeds_bed", "bed", "jet height exceeded the bed height; X_jet clipped to 1",
                          "warning"))
    nsave = int(acc[core.AC_NSAVE])
    nmk = int(acc[core.AC_NMAKEUP])
    holdups = {"bed": float(bed_m.sum()), "freeboard": _inventory(0, buf_m, ui, uf, qs_m, carry_m)}
    for c, cyc in enumerate(cfg.cyclones):
        holdups[cyc["name"]] = _inventory(1 + 3 * c, buf_m, ui, uf, qs_m, carry_m) + _inventory(2 + 3 * c, buf_m, ui, uf, qs_m, carry_m)
        holdups[cfg.recycles[c]["name"]] = _inventory(3 + 3 * c, buf_m, ui, uf, qs_m, carry_m)
    return PBMResult(model=model, scheme=scheme, dt=dt, steps=int(acc[core.AC_STEP]), wall_s=wall,
                     t_end_s=float(acc[core.AC_T]), series=series[:nsave].copy(), segments=seg_info,
                     psds=psd_snaps, bed_m=bed_m.copy(), bed_n=bed_n.copy(), holdups=holdups,
                     mass_initial=m_ref, mass_makeup=float(acc[core.AC_MAKEUP]), mass_lost=float(acc[core.AC_LOST]),
                     attrition={"jet": float(acc[core.AC_ATT_JET]), "bubbling_bed": float(acc[core.AC_ATT_BB]),
                                "cyclone": float(acc[core.AC_ATT_CYC])},
                     makeups=list(zip(makeup_t[:min(nmk, len(makeup_t))].tolist(),
                                      makeup_m[:min(nmk, len(makeup_m))].tolist())),
                     n_makeups=nmk, flags=flags, guard_counts={"substeps": int(cflags[0]),
                                                               "entrainment_clipped": int(cflags[1]),
                                                               "cyclone_clipped": int(cflags[2]),
                                                               "x_jet_clipped": int(cflags[3])},
                     ne=ne)


def _inventory(u, buf_m, ui, uf, qs_m, carry_m) -> float:
    """Mass held by delay unit ``u``: lags 0..n−1 in full, lag n by its fraction f (see core), plus its carry."""
    if ui[u, 2] == 1:
        return float(qs_m[u].sum() + carry_m[u].sum())
    L = buf_m.shape[1]
    n, p = int(ui[u, 0]), int(ui[u, 1])
    f = float(uf[u, 0])
    tot = 0.0
    for lag in range(n):
        tot += buf_m[u, (p - lag) % L].sum()
    tot += f * buf_m[u, (p - n) % L].sum()
    return float(tot + carry_m[u].sum())


def _pending(u, buf_m, buf_n, ui, uf, qs_m, qs_n):
    if ui[u, 2] == 1:
        return qs_m[u].copy(), qs_n[u].copy()
    L = buf_m.shape[1]
    n, p = int(ui[u, 0]), int(ui[u, 1])
    f = float(uf[u, 0])
    pm = np.zeros(buf_m.shape[2])
    pn = np.zeros(buf_m.shape[2])
    for lag in range(n):
        pm += buf_m[u, (p - lag) % L]
        pn += buf_n[u, (p - lag) % L]
    pm += f * buf_m[u, (p - n) % L]
    pn += f * buf_n[u, (p - n) % L]
    return pm, pn


def _retime_delays(buf_m, buf_n, ui, uf, qs_m, qs_n, carry_m, carry_n, taus, dt, first: bool,
                   all_quasi_steady: bool = False):
    """Set each delay unit's D = τ/Δt for a new segment. Content still in transit is moved to the unit's carry
    (released with its next outflow), so a schedule change conserves mass exactly; the timing of that content
    shifts by at most the old dead time, once per schedule change."""
    L = buf_m.shape[1]
    for u, tau in enumerate(taus):
        D = tau / dt
        if not first:
            pm, pn = _pending(u, buf_m, buf_n, ui, uf, qs_m, qs_n)
            carry_m[u] += pm
            carry_n[u] += pn
        buf_m[u] = 0.0
        buf_n[u] = 0.0
        qs_m[u] = 0.0
        qs_n[u] = 0.0
        if D < 1.0 or all_quasi_steady:
            ui[u, 0], ui[u, 2] = 0, 1
            uf[u, 0], uf[u, 1] = 0.0, D
        else:
            n = min(int(math.floor(D + 1e-12)), L - 2)
            f = min(max(D - n, 0.0), 1.0)
            if f < 1e-12:
                f = 0.0
            ui[u, 0], ui[u, 2] = n, 0
            uf[u, 0], uf[u, 1] = f, D
