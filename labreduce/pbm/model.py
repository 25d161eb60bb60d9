"""Driver of the PBM: builds the size grid, initial state and per-segment constants from a validated flowsheet,
checks the time step against Δt_max (Eq 6-26), fills every unit's parameters (:mod:`labreduce.pbm.flowsheet`) and
advances the compiled solver (:mod:`labreduce.pbm.solver`) in chunks.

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
from labreduce.pbm import flowsheet, hydro, ledger, numerics, solver
from labreduce.pbm.config import BOUNDS, FlowsheetConfig, Segment
from labreduce.pbm.kernels import AttritionKernels, kernels_from_mapping, thesis_kernels
from labreduce.pbm.results import PBMResult
from labreduce.pbm.units import classes, deadtime, freeboard
from labreduce.physics import fluidisation as fl
from labreduce.physics.entrainment import bed_height_ratio
from labreduce.physics.fluidisation import G_PBM
from labreduce.physics.separation import muschelknautz_constants
from labreduce.readers.psd import bed_psd_classes


# ------------------------------------------------------------------------------------------------ grid and PSD

def class_edges(cfg: FlowsheetConfig, n_classes: int | None = None) -> np.ndarray:
    """Class edges [m]: explicit ``edges_um``, N equal classes on [0, d_max] (``grid = "uniform"``, Table 6-4:
    490 × 1.5 µm) or a first class [0, d_min] and N − 1 geometric classes from d_min to d_max
    (``grid = "geometric"``, the converged numerics)."""
    sim = cfg.simulation
    if sim["edges_um"] is not None and n_classes is None:
        return np.asarray(sim["edges_um"], float) * 1e-6
    n = int(n_classes or sim["n_classes"])
    lo, hi = BOUNDS["simulation.n_classes"]
    if not lo <= n <= hi:
        raise InputError("class count outside the supported range", field="simulation.n_classes", got=n,
                         expected=f"{lo} to {hi}")
    if sim.get("grid", "uniform") == "geometric":
        return np.concatenate([[0.0], np.geomspace(sim["d_min_um"], sim["d_max_um"], n)]) * 1e-6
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
        src_e, src_f = bed_psd_classes(config_input_path(cfg, psd["path"], "initial_psd.path"))
    return rebin_fractions(src_e, src_f / src_f.sum(), e_um)


def config_input_path(cfg: FlowsheetConfig, name: str, fld: str) -> Path:
    """The file a configuration names: resolved inside the configuration's folder (a path leaving it, absolute
    or through ``..`` or a link, is refused) unless the path was given explicitly by the user
    (``cfg.explicit_paths``, e.g. ``pbm run --initial-psd FILE``)."""
    path = Path(name)
    if fld in cfg.explicit_paths or not cfg.source:  # explicit option, or a mapping built in code (a case)
        return path
    base = Path(cfg.source).parent
    full = (base / path).resolve()
    try:
        full.relative_to(base.resolve())
    except ValueError:
        raise InputError("a file named in a configuration must lie inside the configuration's folder (pass it "
                         "with an explicit option, e.g. --initial-psd, to read it from elsewhere)", field=fld,
                         got=name) from None
    if not full.is_file():
        raise InputError("file named in the configuration not found", field=fld, got=name)
    return full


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
        u_sup = Q / A * (U_SUP_PRINTED_FACTOR if cfg.model["u_sup"] == "printed" else 1.0)
        if u_sup <= 0:
            raise InputError("no fluidising gas (u_jet and q_pb are zero)", field="schedule.u_jet")
        u_mf = cfg.simulation["u_mf_m_s"] or fl.u_mf_baeyens_geldart(d32, rho_p, self.rho_g, self.mu_g, g=G_PBM)
        eps = bed["eps_mf"] or hydro.eps_mf_ergun(d32, rho_p, self.rho_g, self.mu_g, u_mf)
        rho_bmf = rho_p * (1 - eps) + self.rho_g * eps  # Eq 6-35
        h_mf = mass / (A * rho_bmf)  # Eq 6-34 with the current inventory
        h_bed = h_mf / bed_height_ratio(u_mf, u_sup)
        h_jet = fl.merry_jet_height(seg.d_or, seg.u_jet, self.rho_g, rho_p, d32, g=G_PBM) if seg.u_jet > 0 else 0.0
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
            mus.append(muschelknautz_constants(c, Q, self.rho_g, self.mu_g, rho_p, c["lambda_0"], c["K_main"]))
        dt_max = min([tau_fb] + tcy + trec)
        d_max_elut = self.d_max_elutriated(u_sup)
        return SegmentSetup(seg, u_sup, Q, R_jet, u_jet0, d_min_jet, dmc, u_in, tau_fb, tcy, trec, dt_max,
                            d_max_elut, h_bed, h_jet, X_jet, u_mf, eps, mus)

    def d_max_elutriated(self, u_sup: float) -> float:
        """Size whose terminal velocity (Eqs 5-16..5-18) equals u_sup [m] (Table 6-2: 53 µm at 0.243 m/s)."""
        rho_p = self.cfg.material["rho_p"]

        def f(d):
            return fl.terminal_velocity(d, rho_p, self.rho_g, self.mu_g, g=G_PBM) - u_sup

        hi = 1e-2
        if f(hi) < 0:
            return hi
        return float(optimize.brentq(f, 1e-8, hi, xtol=1e-14))


def check_debris(k: AttritionKernels, edges: np.ndarray) -> None:
    """Refuse debris PSDs the method cannot represent: beta shapes that are not integrable densities
    (e_a, e_b ≤ −1), mixture weights outside [0, 1] (β = 1 − c X_jet for any X_jet in [0, 1], Eq 6-62, and the
    cyclone's β), and debris as large as the largest mother (d_max^de at or above the grid's top edge)."""
    for name in ("ea1", "eb1", "ea2", "eb2"):
        v = getattr(k, name)
        if not v > -1.0 or v > 1e3:
            raise InputError("debris beta exponent makes the PSD non-integrable (Beta(e+1) needs e > -1)",
                             field=f"kernels.{name}", got=v, expected="-1 < e <= 1000")
    if not 0.0 <= k.c_beta <= 1.0:
        raise InputError("debris mixture weight beta = 1 - c X_jet leaves [0, 1] (negative debris)",
                         field="kernels.c_beta", got=k.c_beta, expected="0 <= c_beta <= 1")
    if not 0.0 <= k.beta_cyc <= 1.0:
        raise InputError("cyclone debris mixture weight outside [0, 1] (negative debris)", field="kernels.beta_cyc",
                         got=k.beta_cyc, expected="0 <= beta_cyc <= 1")
    if not k.d_max_debris < edges[-1]:
        raise InputError("debris larger than its mother: the maximum debris size reaches the largest class",
                         field="kernels.d_max_debris", got=k.d_max_debris,
                         expected=f"< {edges[-1]:.4g} m (simulation.d_max_um)")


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
    check_debris(k, edges)
    x0 = initial_fractions(cfg, edges)
    return Model(cfg, k, edges, x0, rho, mu, kernel_source=kernel_source or f"thesis {cfg.kernel_set}")


# ------------------------------------------------------------------------------------------------ run

def _finite_in(v, fld: str, what: str) -> float:
    """A user-given number (a CLI option or API argument) inside ``BOUNDS[fld]``: 0, negative, inf, NaN refused."""
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number", field=fld, got=v) from None
    lo, hi = BOUNDS[fld]
    if not (math.isfinite(v) and v > 0 and lo <= v <= hi):
        raise InputError(f"{what} must be a finite positive number", field=fld, got=v, expected=f"{lo:g} to {hi:g}")
    return v


def _scheme_and_step(sim: dict, scheme: str | None, dt: float | None) -> tuple[str, float]:
    scheme = scheme or sim["scheme"]
    if scheme not in ("thesis", "fast"):
        raise InputError("unknown scheme", field="simulation.scheme", got=scheme, expected="thesis or fast")
    dt = _finite_in(sim["dt_s"] if dt is None else dt, "simulation.dt_s", "time step")
    return scheme, dt


def _segments_until(schedule: list, t_days: float | None) -> tuple[list, float]:
    """The schedule cut (or its last condition continued) to ``t_days``, and the end time [s]."""
    if t_days is None:
        return schedule, schedule[-1].t_end_s
    t_end = _finite_in(t_days, "simulation.t_days", "simulated time [days]") * 86400.0
    kept = []
    for s in schedule:
        if s.t_start_s < t_end:
            kept.append(Segment(s.t_start_s, min(s.t_end_s, t_end), s.u_jet, s.d_or, s.q_pb))
    if kept[-1].t_end_s < t_end:  # a longer run continues the last operating condition
        last = kept[-1]
        kept[-1] = Segment(last.t_start_s, t_end, last.u_jet, last.d_or, last.q_pb)
    return kept, t_end


def _check_step(scheme: str, dt: float, s: SegmentSetup, where: str = "") -> None:
    """The thesis scheme refuses Δt > Δt_max (Eq 6-26): the modules would be by-passed."""
    if scheme != "thesis" or dt <= s.dt_max * (1 + 1e-12):
        return
    if where:
        raise InputError(f"time step {dt:g} s exceeds dt_max = {s.dt_max:.4g} s (Eq 6-26) in {where}",
                         field="simulation.dt_s", got=dt, expected=f"<= {s.dt_max:.4g}")
    raise InputError(
        f"time step {dt:g} s exceeds dt_max = {s.dt_max:.4g} s (Eq 6-26: min of tau_freeboard "
        f"{s.tau_freeboard:.4g} s, tau_cyc {[round(x, 4) for x in s.tau_cyc]} s, tau_rec "
        f"{[round(x, 4) for x in s.tau_rec]} s); the modules would be by-passed. Use a smaller --dt or "
        f"--scheme fast", field="simulation.dt_s", got=dt, expected=f"<= {s.dt_max:.4g}")


def factorial_area(ea: float, eb: float) -> float:
    """Area of Eq 6-60 as printed: (⌊a⌋+⌊b⌋+1)!/(⌊a⌋!⌊b⌋!) with the real exponents, i.e. that prefactor times
    B(a+1, b+1) (1 for integer exponents)."""
    ia, ib = math.floor(ea), math.floor(eb)
    log_pref = math.lgamma(ia + ib + 2) - math.lgamma(ia + 1) - math.lgamma(ib + 1)
    log_beta = math.lgamma(ea + 1) + math.lgamma(eb + 1) - math.lgamma(ea + eb + 2)
    return math.exp(log_pref + log_beta)


def debris_cdfs(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """The two beta CDFs of the debris PSD (Eq 6-60) at the class edges, each normalised to 1 at the last edge
    (``model.debris_beta_norm = "gamma"``) or to the area of Eq 6-60 as printed (``"factorial"``: the mixture
    weights β, 1 − β then act on unequal areas; the mixture is renormalised to the debris mass)."""
    k = model.kernels
    z = np.clip(model.edges / k.d_max_debris, 0, 1)
    cdf1 = stats.beta.cdf(z, k.ea1 + 1, k.eb1 + 1)
    cdf2 = stats.beta.cdf(z, k.ea2 + 1, k.eb2 + 1)
    cdf1[0] = cdf2[0] = 0.0
    cdf1 = cdf1 / cdf1[-1] if cdf1[-1] > 0 else cdf1
    cdf2 = cdf2 / cdf2[-1] if cdf2[-1] > 0 else cdf2
    if model.cfg.model["debris_beta_norm"] == "factorial":
        cdf1 = cdf1 * factorial_area(k.ea1, k.eb1)
        cdf2 = cdf2 * factorial_area(k.ea2, k.eb2)
    return cdf1, cdf2


#: ``model.u_sup = "printed"``: Table 6-4's 0.139 m/s against Q/A = 0.1375 m/s at its 55 m/s, 5 mm jet
U_SUP_PRINTED_FACTOR = 0.139 / (fl.orifice_flow(55.0, 0.005, 1) / fl.column_area(0.1))

#: most class updates (steps × classes, plus loop sub-cycles × entrained classes) a run may take: a few tens of
#: seconds of compiled arithmetic; more is refused before the run starts (bounded work for any input)
MAX_CLASS_UPDATES = 3e10


def _check_work(model: Model, scheme: str, dt: float, total_steps: int, st: SegmentSetup, ne: int,
                m_ref: float) -> None:
    """Refuse a run whose work is unbounded in practice: too many steps × classes, or (fast scheme) a loop
    sub-cycled ∝ 1/inventory (a tiny bed), estimated at the initial state."""
    work = float(total_steps) * model.N
    if work > MAX_CLASS_UPDATES:
        raise InputError(f"the run would take {work:.3g} class updates (steps x classes; limit "
                         f"{MAX_CLASS_UPDATES:.0e}): a larger time step, fewer days or fewer classes",
                         field="simulation.dt_s", got=dt)
    if scheme == "fast" and model.cfg.cyclones and model.cfg.simulation.get("loop", "subcycled") == "subcycled":
        k_max = float(freeboard.entrainment_coefficients(model, st, ne).max(initial=0.0))
        passes = max(float(total_steps), total_steps * dt * k_max / m_ref)
        if passes > ledger.MAX_LOOP_PASSES:
            raise InputError(f"the inventory is so small that the fast scheme's circulation loop would need "
                             f"{passes:.3g} passes (limit {ledger.MAX_LOOP_PASSES:.0e}; sub-cycles grow as "
                             "1/inventory): a larger inventory, a shorter run or the thesis scheme",
                             field="initial_psd.mass_kg", got=m_ref)


def _check_mass_balance(out, dt: float) -> None:
    """Exit 2 (InputError) when a step broke the mass balance by more than ``ledger.MB_TOL``, naming the unit."""
    unit = int(out.flags[ledger.FL_MB_UNIT])
    if unit:
        k = int(out.flags[ledger.FL_MB_STEP])
        raise InputError(f"mass balance broken by more than {ledger.MB_TOL:g} (relative) in the "
                         f"{ledger.MB_UNITS[unit]} at step {k} (t = {k * dt:.6g} s): the inputs drive the method "
                         "outside what it can represent", field="mass_balance")


def _psd_times(sim: dict, psd_times_days, t_end: float) -> list:
    """Snapshot times [days] within the run (the middle of a shortened run if the case's lie beyond it)."""
    psd_times = sorted(float(t) for t in (psd_times_days if psd_times_days is not None else
                                          (sim["psd_times_days"] or [])) if 0 < float(t) * 86400.0 <= t_end)
    if not psd_times and psd_times_days is None and sim["psd_times_days"]:
        psd_times = [t_end / 2 / 86400.0]  # the case's times lie beyond a shortened run: take its middle
    return psd_times


def _guard_flags(counts: np.ndarray, substep_limit: float) -> list:
    """Warnings for the guards that fired during the run."""
    flags = []
    if counts[ledger.FL_SUBSTEP]:
        flags.append(Flag("substep", "bed", f"R_i dt exceeded {substep_limit:g} in {int(counts[0])} class "
                          f"updates; those were sub-stepped (1 - R dt/k)^k", "warning"))
    if counts[ledger.FL_ENTR_CLIP]:
        flags.append(Flag("entrainment_clipped", "freeboard", f"entrainment would remove more than a class holds "
                          f"in {int(counts[1])} class updates; clipped to the class mass (simulation.loop = single_pass: "
                          "the class was pushed below zero, then skipped)", "warning"))
    if counts[ledger.FL_CYC_CLIP]:
        flags.append(Flag("cyclone_extent_clipped", "cyclone", f"cyclone extent per pass reached 1 in "
                          f"{int(counts[2])} class updates; clipped to 1", "warning"))
    if counts[ledger.FL_SUBCYCLE_CAP]:
        flags.append(Flag("subcycles_capped", "circulation loop", f"the fast scheme's loop sub-cycles were capped at "
                          f"{ledger.MAX_SUBCYCLES} in {int(counts[ledger.FL_SUBCYCLE_CAP])} steps (a tiny bed "
                          "inventory): entrainment is less accurate there", "warning"))
    if counts[ledger.FL_XJET_CLIP]:
        flags.append(Flag("jet_exceeds_bed", "bed", "jet height exceeded the bed height; X_jet clipped to 1",
                          "warning"))
    return flags


@dataclass
class _Run:
    """Mutable state of one run between compiled chunks."""

    bed_m: np.ndarray
    bed_n: np.ndarray
    rfrac: np.ndarray
    lines: deadtime.DelayLines
    out: solver.Outputs
    psd_snaps: dict


def _advance_segment(model: Model, r: _Run, units, settings, grid, nseg: int, psd_times: list, chunk: int, bar):
    """Advance ``nseg`` steps in compiled chunks, stopping at the requested PSD snapshot times."""
    dt = settings.dt
    acc = r.out.acc
    done = 0
    while done < nseg:
        t_now = acc[ledger.AC_T]
        nxt = nseg - done
        for tp in psd_times:
            ts = tp * 86400.0
            if ts > t_now + 0.5 * dt:
                nxt = min(nxt, max(1, int(round((ts - t_now) / dt))))
                break
        n = min(chunk, nxt)
        solver.run_steps(n, r.bed_m, r.bed_n, r.rfrac, r.lines, units, settings, grid, r.out)
        done += n
        if bar is not None:
            bar.update(n)
        t_now = acc[ledger.AC_T]
        for tp in psd_times:
            if abs(tp * 86400.0 - t_now) <= 0.5 * dt and tp not in r.psd_snaps:
                r.psd_snaps[tp] = r.bed_m.copy()


def run(model: Model, *, scheme: str | None = None, dt: float | None = None, t_days: float | None = None,
        progress=None, psd_times_days=None, chunk_steps: int | None = None) -> PBMResult:
    """Run the PBM and return a :class:`~labreduce.pbm.results.PBMResult`.

    Raises InputError (field ``simulation.dt_s``) when the thesis scheme is asked for Δt > Δt_max (Eq 6-26).
    """
    cfg = model.cfg
    sim = cfg.simulation
    scheme, dt = _scheme_and_step(sim, scheme, dt)
    segs, t_end = _segments_until(cfg.schedule, t_days)
    mid = model.mid
    m_ref = cfg.initial_psd["mass_kg"]
    bed_m = model.x0 * m_ref
    bed_n = np.where(bed_m > 0, bed_m / mid ** 3, 0.0)
    ncyc = len(cfg.cyclones)
    # pre-processing of every segment at the initial state to size the stream arrays and check dt
    s0 = [model.segment_setup(s, model.d32_of(bed_m), m_ref) for s in segs]
    ne = int(np.searchsorted(mid, max(s.d_max_elut for s in s0), side="left"))
    ne = max(1, min(ne + 1, model.N))
    for s in s0:
        _check_step(scheme, dt, s)
    nlag_max = max(int(math.floor(max([s.tau_freeboard] + s.tau_cyc + s.tau_rec) / dt)) for s in s0)
    slots = int(nlag_max * 1.5) + 4  # room for dead times that grow as the bed changes (h_bed in tau_freeboard)
    save_every = max(1, int(round(sim["save_dt_s"] / dt)))
    total_steps = sum(int(round((s.t_end_s - s.t_start_s) / dt)) for s in segs)
    _check_work(model, scheme, dt, total_steps, s0[0], ne, m_ref)
    out = solver.Outputs(np.zeros(ledger.N_AC), np.zeros(ledger.N_FL, np.int64),
                         np.full((total_steps // save_every + 2, ledger.N_SERIES), np.nan), np.zeros(100000),
                         np.zeros(100000))
    r = _Run(bed_m, bed_n, np.zeros(ne), deadtime.delay_lines(flowsheet.n_lines(ncyc), slots, ne), out,
             {0.0: bed_m.copy()})  # rfrac: return fraction of the circulation loop per class (fast scheme)
    grid = classes.size_grid(model.edges, *debris_cdfs(model), renormalise=cfg.model["debris_beta_norm"] != "gamma")
    settings = solver.Settings(dt, ne, ncyc, save_every)
    psd_times = _psd_times(sim, psd_times_days, t_end)
    u_mf_coef = fl.u_mf_coefficient(cfg.material["rho_p"], model.rho_g, model.mu_g, g=G_PBM)
    seg_info = []
    t0 = time.perf_counter()
    bar = progress(total=total_steps, desc=f"pbm {cfg.name}", unit="step") if progress else None
    for si, seg in enumerate(segs):
        st = model.segment_setup(seg, model.d32_of(r.bed_m), r.bed_m.sum())
        _check_step(scheme, dt, st, f"schedule segment {si}")
        seg_info.append(st)
        taus = flowsheet.delay_times(st)
        # fast scheme: once any hold-up is shorter than the step, the whole circulation loop is quasi-steady
        deadtime.retime(r.lines, taus, dt, first=(si == 0), all_quasi_steady=(scheme == "fast" and dt > min(taus)))
        units = flowsheet.unit_parameters(model, st, scheme, ne, u_mf_coef)
        nseg = int(round((seg.t_end_s - seg.t_start_s) / dt))
        _advance_segment(model, r, units, settings, grid, nseg, psd_times, chunk_steps or max(1, min(nseg, 20000)),
                         bar)
    if bar is not None:
        bar.close()
    _check_mass_balance(r.out, dt)
    return _result(model, r, scheme, dt, time.perf_counter() - t0, seg_info, m_ref, ne)


def _result(model: Model, r: _Run, scheme: str, dt: float, wall: float, seg_info: list, m_ref: float,
            ne: int) -> PBMResult:
    acc, counts = r.out.acc, r.out.flags
    r.psd_snaps[acc[ledger.AC_T] / 86400.0] = r.bed_m.copy()
    nsave = int(acc[ledger.AC_NSAVE])
    nmk = int(acc[ledger.AC_NMAKEUP])
    makeup_t, makeup_m = r.out.makeup_t, r.out.makeup_m
    return PBMResult(model=model, scheme=scheme, dt=dt, steps=int(acc[ledger.AC_STEP]), wall_s=wall,
                     t_end_s=float(acc[ledger.AC_T]), series=r.out.series[:nsave].copy(), segments=seg_info,
                     psds=r.psd_snaps, bed_m=r.bed_m.copy(), bed_n=r.bed_n.copy(),
                     holdups=flowsheet.holdups(model.cfg, r.bed_m, r.lines), mass_initial=m_ref,
                     mass_makeup=float(acc[ledger.AC_MAKEUP]), mass_lost=float(acc[ledger.AC_LOST]),
                     attrition={"jet": float(acc[ledger.AC_ATT_JET]), "bubbling_bed": float(acc[ledger.AC_ATT_BB]),
                                "cyclone": float(acc[ledger.AC_ATT_CYC])},
                     makeups=list(zip(makeup_t[:min(nmk, len(makeup_t))].tolist(),
                                      makeup_m[:min(nmk, len(makeup_m))].tolist())),
                     n_makeups=nmk, flags=_guard_flags(counts, model.cfg.simulation["substep_limit"]),
                     guard_counts={"substeps": int(counts[0]), "entrainment_clipped": int(counts[1]),
                                   "cyclone_clipped": int(counts[2]), "x_jet_clipped": int(counts[3])},
                     ne=ne)


def companion(model: Model) -> Model:
    """The same model on every other class edge (half the classes), for the discretisation-error estimate."""
    edges = numerics.coarse_edges(model.edges)
    return Model(model.cfg, model.kernels, edges, initial_fractions(model.cfg, edges), model.rho_g, model.mu_g,
                 kernel_source=model.kernel_source)


def run_with_error_estimate(model: Model, **kw) -> PBMResult:
    """:func:`run`, plus the companion run on half the classes; the result's ``discretisation`` holds the
    estimated relative error per metric and a ``discretisation_error`` flag when it exceeds 0.5 %."""
    res = run(model, **kw)
    kw = {k: v for k, v in kw.items() if k != "progress"}
    coarse = run(companion(model), **kw)
    errs = numerics.relative_errors(numerics.metrics(res), numerics.metrics(coarse))
    res.discretisation = numerics.summary(errs, model.N, coarse.model.N)
    res.discretisation["numerics"] = model.cfg.simulation.get("numerics") or "thesis"
    f = numerics.flag(res.discretisation)
    if f is not None:
        res.flags.append(f)
    return res
