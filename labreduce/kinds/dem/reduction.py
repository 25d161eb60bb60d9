"""CFD-DEM attrition post-processing of a cyclone (thesis Chapter 4, §4.3.7, Eqs 4-44 to 4-55).

Per region k of the cyclone, over an observation window at steady state:

* collisional attrition (chipping, Ghadiri & Zhang form of Chapter 3) from the impacts above the transition
  velocity, particle-wall (P-W) and particle-particle (P-P)::

      R_chip   = α H/K_c² ρ_p d_p ⟨v_p²⟩ sin⟨θ⟩               (4-45),  v_p > v_p0
      v_p0     = sqrt(b_sp / (α H/K_c² ρ_p d_p sin θ))         (4-46)
      θ        = arcsin(v_p^n / v_p)                           (4-48)
      N_col/p  = Ṅ_col / Ṅ_p,in,  Ṅ_col = N_col / Δt           (4-49, 4-50)
      η_col    = N_col(v_p > v_p0) / N_col                     (4-51)
      R_chip,k = R_pw N_col/p,pw η_pw + 2 R_pp N_col/p,pp η_pp (4-47)

* surface wear (Archard 1953, Eq 3-2 divided by the particle volume)::

      R_wear,k = α_wear F_k^n Δs_k y_k / H                      (4-52)
      y_k = N_p,w,k / N_p,k,  Δs_k = τ_k v_p,k,  τ_k = N_p,k / Ṅ_p,in   (4-53 .. 4-55)

* the overall extent per pass R = 1 − Π (1 − R_k) ≈ Σ R_k (4-44).

Collision streams are reduced chunk by chunk into sufficient statistics (counts, sums of v², θ and v² sin θ above
threshold, fixed-bin histograms), so a 10⁷-event export needs memory for one chunk only and gives the same answer
as reading it whole. Choices the thesis leaves open (A18 of the spec and others) are in ``docs/decisions.md``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.errors import Flag, InputError
from labreduce.fits.powerlaw import fit_power_law_loglinear
from labreduce.kernels.thesis import thesis_kernels
from labreduce.kinds.dem.result import DEMSimulation
from labreduce.kinds.dem.schema import (aggregate_contacts, aggregate_particles, read_coupling, region_index,
                                        regions_from_exports)
from labreduce.readers import dem as P
from labreduce.physics.impact import transition_velocity as impact_transition_velocity

_SINGLE_PARTICLE = thesis_kernels()["single_particle"].params_si  # washed F-CLC, Table 3-3

#: Washed F-CLC constants used by the thesis's CFD-DEM post-processing.
THESIS_MATERIAL = {
    "breakability": _SINGLE_PARTICLE["alpha_H_Kc2"],  # α H/K_c² [m²/J], Table 3-3
    "b_sp": _SINGLE_PARTICLE["b_sp"],  # [-], Table 3-3
    "hardness": 5.2e9,  # H [Pa], thesis l.1490, Table 2-5
    "alpha_wear": 5.38e10,  # α_wear [1/m³], thesis l.1490 (calibrated at 20 m/s, μ 0.1, 355-400 µm)
}
MATERIAL_SOURCE = {"breakability": "Table 3-3", "b_sp": "Table 3-3", "hardness": "Ch.4 l.1490 / Table 2-5",
                   "alpha_wear": "Ch.4 l.1490"}

PW, PP = 0, 1
TYPE_NAMES = ("pw", "pp")


# ------------------------------------------------------------------------------------------------ equations

def impact_angle(v_normal, v_impact):
    """Impact angle to the target plane, θ = arcsin(|v_p^n| / v_p) [rad] (Eq 4-48); 0 where v_p = 0."""
    vn = np.abs(np.asarray(v_normal, float))
    v = np.asarray(v_impact, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(v > 0, np.clip(vn / np.where(v > 0, v, 1.0), 0.0, 1.0), 0.0)
    return np.arcsin(s)


def transition_velocity(d_p, theta, rho_p, breakability, b_sp):
    """Transition (incipient chipping) velocity v_p0 = sqrt(b_sp / (αH/K_c² ρ_p d_p sin θ)) [m/s] (Eq 4-46).

    ``theta`` in rad; infinite for θ = 0 (a grazing contact never chips). SI inputs.
    """
    return impact_transition_velocity(breakability, b_sp, rho_p, d_p, np.asarray(theta, float))


def chipping_extent(v_sq, theta, d_p, rho_p, breakability, b_sp=0.0):
    """Single-collision chipping extent R_chip = αH/K_c² ρ_p d_p v_p² sin θ (− b_sp) (Eq 4-45) [-].

    ``v_sq`` is the (mean) squared impact velocity [m²/s²]. Eq 4-45 as printed has no intercept (``b_sp = 0``);
    with ``b_sp`` the Chapter 3 line R = slope·X − b_sp is used, floored at 0.
    """
    r = breakability * rho_p * d_p * np.asarray(v_sq, float) * np.sin(theta) - b_sp
    return np.maximum(r, 0.0)


def collision_frequency(n_col, duration):
    """Ṅ_col = N_col / Δt [1/s] (Eq 4-50; Δt is the observation window, see decisions)."""
    return np.asarray(n_col, float) / duration


def collisions_per_particle(n_col, duration, feed_rate):
    """N_col/p = Ṅ_col / Ṅ_p,in [-] (Eq 4-49), with Ṅ_p,in the particle number feed rate [1/s]."""
    return collision_frequency(n_col, duration) / feed_rate


def collision_efficiency(n_above, n_col):
    """η_col = N_col(v_p > v_p0) / N_col [-] (Eq 4-51); NaN without collisions."""
    n_col = np.asarray(n_col, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n_col > 0, np.asarray(n_above, float) / np.where(n_col > 0, n_col, 1.0), np.nan)


def chipping_terms(R_pw, Ncp_pw, eta_pw, R_pp, Ncp_pp, eta_pp):
    """The two terms of R_chip,k = R_pw N_col/p,pw η_pw + 2 R_pp N_col/p,pp η_pp (Eq 4-47), returned as
    (P-W term, P-P term); the regional extent is their sum (:func:`_region_row`).

    The 2 counts both partners of a P-P collision (one P-P event chips two particles); terms with no collision
    above threshold contribute 0.
    """
    t_pw = np.nan_to_num(R_pw * Ncp_pw * eta_pw)
    t_pp = np.nan_to_num(2.0 * R_pp * Ncp_pp * eta_pp)
    return t_pw, t_pp


def wall_fraction(n_wall, n_particles):
    """y_k = N_p,w,k / N_p,k [-] (Eq 4-53)."""
    return np.asarray(n_wall, float) / np.asarray(n_particles, float)


def residence_time(n_particles, feed_rate):
    """τ_k = N_p,k / Ṅ_p,in [s] (Eq 4-55; printed without the dot, defined in the text as a number flow rate)."""
    return np.asarray(n_particles, float) / feed_rate


def sliding_distance(tau, v_particle):
    """Δs_k = τ_k v_p,k [m] (Eq 4-54)."""
    return np.asarray(tau, float) * np.asarray(v_particle, float)


def wear_extent(F_n, delta_s, y, hardness, alpha_wear):
    """Archard wear extent R_wear,k = α_wear F^n Δs y / H [-] (Eq 4-52; Eq 3-2 per particle volume).

    ``F_n`` [N], ``delta_s`` [m], ``hardness`` [Pa], ``alpha_wear`` [1/m³].
    """
    return alpha_wear * np.asarray(F_n, float) * np.asarray(delta_s, float) * np.asarray(y, float) / hardness


def overall_extent(R_k):
    """R = 1 − Π (1 − R_k) (Eq 4-44): regions act in series on a particle's pass."""
    R_k = np.asarray(R_k, float)
    return float(1.0 - np.prod(1.0 - R_k))


def particle_feed_rate(u_gas, solids_loading, d_p, rho_p, rho_gas=1.225, inlet_area=2e-4):
    """Number flow rate of particles entering the cyclone, Ṅ_p,in = μ ρ_g u A / (ρ_p π d_p³/6) [1/s].

    From Eq 4-2 (μ = ṁ_s/ṁ_g) with ṁ_g = ρ_g u A through the inlet slot (a·b = 0.02 × 0.01 m², Table 6-4).
    """
    m_p = rho_p * math.pi * d_p ** 3 / 6.0
    return solids_loading * rho_gas * u_gas * inlet_area / m_p


def detect_steady_state(t, series, tol=0.05, tail_fraction=0.25):
    """First time after which a monitored series stays within ±``tol`` of its plateau.

    The plateau is the mean over the last ``tail_fraction`` of the record. Returns ``(t_ss, plateau)``, or
    ``(None, plateau)`` when the series never settles. The thesis judges steady state by eye from the particle
    number, pressure drop and coupling force (§4.3.9.2); this criterion is labreduce's (docs/decisions.md).
    """
    t = np.asarray(t, float)
    y = np.asarray(series, float)
    if len(t) < 3:
        return None, float("nan")
    o = np.argsort(t, kind="stable")
    t, y = t[o], y[o]
    t_tail = t[-1] - tail_fraction * (t[-1] - t[0])
    plateau = float(np.mean(y[t >= t_tail]))
    inside = np.abs(y - plateau) <= tol * abs(plateau)
    settled = np.flip(np.logical_and.accumulate(np.flip(inside)))
    if not settled.any():
        return None, plateau
    return float(t[int(np.argmax(settled))]), plateau


# ------------------------------------------------------------------------------------------------ settings

@dataclass
class DEMSettings:
    """Reduction settings (all optional; ``--set key=value`` on the command line)."""

    chunksize: int = P.DEFAULT_CHUNK_ROWS
    window: tuple[float, float] | None = None  # observation window [s]; None: simulation.toml or detected
    steady_tol: float = 0.05  # relative band for steady-state detection
    steady_tail: float = 0.25  # fraction of the record whose mean is the plateau
    averaging: str = "region"  # "region": Eq 4-47 with ⟨v²⟩, sin⟨θ⟩ (thesis); "collision": Σ v² sin θ per impact
    intercept: bool = False  # subtract b_sp in Eq 4-45 (thesis: no)
    dedup_pp: bool = True  # drop mirrored (j, i) rows of a P-P collision at the same time
    wall_contact: str = "contacts"  # N_p,w from wall contacts, or "geometry": centre within d_p of the wall
    v_bin: float = 0.5  # impact-velocity histogram bin [m/s]
    v_max: float = 50.0  # last velocity bin edge [m/s] (more goes to overflow)
    angle_bin_deg: float = 5.0
    material: dict = field(default_factory=dict)

    @classmethod
    def from_dict(cls, d: dict) -> "DEMSettings":
        s = cls()
        for k, v in (d or {}).items():
            if k in ("window_start", "window_end"):
                continue
            if not hasattr(s, k):
                raise InputError("unknown dem setting", field=k,
                                 expected=", ".join(f for f in cls.__dataclass_fields__))
            setattr(s, k, v)
        if "window_start" in (d or {}) or "window_end" in (d or {}):
            if not ("window_start" in d and "window_end" in d):
                raise InputError("give both window_start and window_end", field="window")
            s.window = (float(d["window_start"]), float(d["window_end"]))
        if s.window is not None:
            a, b = (float(x) for x in s.window)
            if not a < b:
                raise InputError("window start not before end", field="window", got=s.window)
            s.window = (a, b)
        if s.wall_contact not in ("contacts", "geometry"):
            raise InputError("unknown wall_contact", field="wall_contact", expected="contacts or geometry",
                             got=s.wall_contact)
        if s.averaging not in ("region", "collision"):
            raise InputError("unknown averaging", field="averaging", expected="region or collision", got=s.averaging)
        s.chunksize = int(s.chunksize)
        if s.chunksize < 1:
            raise InputError("chunksize must be positive", field="chunksize", got=s.chunksize)
        return s


# ------------------------------------------------------------------------------------------------ accumulators

class CollisionAccumulator:
    """Sufficient statistics of the collisions per (region, P-W/P-P), updated chunk by chunk.

    Region index K (one past the last region) collects collisions outside every region.
    """

    def __init__(self, n_regions: int, window, settings: DEMSettings, material: dict, rho_p: float,
                 d_default: float | None):
        self.K, self.window, self.s = n_regions, window, settings
        self.mat, self.rho_p, self.d_default = material, rho_p, d_default
        shape = (self.K + 1, 2)
        self.n = np.zeros(shape, np.int64)
        self.n_above = np.zeros(shape, np.int64)
        self.sum_v2 = np.zeros(shape)
        self.sum_theta = np.zeros(shape)
        self.sum_v2sin = np.zeros(shape)
        self.sum_d = np.zeros(shape)  # Σ d_p over collisions above threshold (size used in Eq 4-45)
        self.sum_Rchip = np.zeros(shape)  # Σ per-collision R_chip (averaging = "collision")
        self.nvb = int(round(settings.v_max / settings.v_bin))
        self.nab = int(round(90.0 / settings.angle_bin_deg))
        self.hist_v = np.zeros((self.K + 1, 2, self.nvb + 1), np.int64)
        self.hist_a = np.zeros((self.K + 1, 2, self.nab), np.int64)
        self.n_read = 0
        self.n_outside_window = 0
        self.n_mirrored = 0

    def update(self, c: pd.DataFrame, region_idx: np.ndarray, is_pw: np.ndarray, file) -> None:
        self.n_read += len(c)
        t = c["time"].to_numpy()
        a, b = self.window
        keep = (t >= a) & (t < b)
        if self.s.dedup_pp and "id1" in c and "id2" in c:
            pp = ~is_pw
            if pp.any():
                i1 = c["id1"].fillna("").to_numpy(dtype=object)
                i2 = c["id2"].fillna("").to_numpy(dtype=object)
                lo = np.where(i1 <= i2, i1, i2)
                hi = np.where(i1 <= i2, i2, i1)
                key = pd.DataFrame({"t": t, "lo": lo, "hi": hi})
                dup = key.duplicated().to_numpy() & pp
                if dup.any():
                    self.n_mirrored += int((dup & keep).sum())
                    keep &= ~dup
        self.n_outside_window += int((~keep).sum())
        if not keep.any():
            return
        c = c[keep]
        region_idx = region_idx[keep]
        typ = np.where(is_pw[keep], PW, PP)
        if "vn" in c and "vt" in c:
            vn, vt = c["vn"].to_numpy(), c["vt"].to_numpy()
            v = np.hypot(vn, vt)
            theta = impact_angle(vn, v)
        else:
            v = np.abs(c["v"].to_numpy())
            theta = c["angle"].to_numpy()
            bad = (theta < 0) | (theta > math.pi / 2 + 1e-12)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise InputError("impact angle outside 0..90°", file=file, row=int(c["_row"].iloc[i]),
                                 column="angle", expected="an angle to the target plane in [0, 90] degrees",
                                 got=float(np.degrees(theta[i])))
        if "diameter" in c:
            d = c["diameter"].to_numpy()
            if self.d_default is not None:
                d = np.where(np.isnan(d), self.d_default, d)
            elif np.isnan(d).any():
                i = int(np.flatnonzero(np.isnan(d))[0])
                raise InputError("particle size blank and no particle_diameter in simulation.toml", file=file,
                                 row=int(c["_row"].iloc[i]), column="diameter", expected="a size")
        elif self.d_default is not None:
            d = np.full(len(c), self.d_default)
        else:
            raise InputError("no particle size: neither a diameter column nor particle_diameter in simulation.toml",
                             file=file, row=1, column="diameter", expected="a diameter column or "
                             "particle_diameter = \"377.5 um\"")
        if (d <= 0).any():
            i = int(np.flatnonzero(d <= 0)[0])
            raise InputError("particle size not positive", file=file, row=int(c["_row"].iloc[i]), column="diameter")
        m = self.mat
        v0 = transition_velocity(d, theta, self.rho_p, m["breakability"], m["b_sp"])
        above = v > v0
        ridx = np.where(region_idx < 0, self.K, region_idx)
        key = ridx * 2 + typ
        nk = (self.K + 1) * 2
        self.n += np.bincount(key, minlength=nk).reshape(self.n.shape)
        ka = key[above]
        va, ta, da = v[above], theta[above], d[above]
        self.n_above += np.bincount(ka, minlength=nk).reshape(self.n.shape)
        self.sum_v2 += np.bincount(ka, va ** 2, minlength=nk).reshape(self.n.shape)
        self.sum_theta += np.bincount(ka, ta, minlength=nk).reshape(self.n.shape)
        self.sum_v2sin += np.bincount(ka, va ** 2 * np.sin(ta), minlength=nk).reshape(self.n.shape)
        self.sum_d += np.bincount(ka, da, minlength=nk).reshape(self.n.shape)
        rc = chipping_extent(va ** 2, ta, da, self.rho_p, m["breakability"], m["b_sp"] if self.s.intercept else 0.0)
        self.sum_Rchip += np.bincount(ka, rc, minlength=nk).reshape(self.n.shape)
        vb = np.minimum((v / self.s.v_bin).astype(np.int64), self.nvb)
        self.hist_v += np.bincount(key * (self.nvb + 1) + vb, minlength=nk * (self.nvb + 1)).reshape(
            self.hist_v.shape)
        ab = np.minimum((np.degrees(theta) / self.s.angle_bin_deg).astype(np.int64), self.nab - 1)
        self.hist_a += np.bincount(key * self.nab + ab, minlength=nk * self.nab).reshape(self.hist_a.shape)


def _window_for(meta, settings, psamp: pd.DataFrame, coupling, flags) -> tuple[tuple[float, float], str, dict]:
    """The observation window and how it was chosen (given in settings, in simulation.toml, or detected)."""
    info = {}
    if settings.window is not None:
        return settings.window, "given (setting)", info
    if meta.window is not None:
        return meta.window, "given (simulation.toml)", info
    if psamp.empty:
        raise InputError("cannot detect the steady state without a particles export; give the window",
                         file=meta.folder, field="window", expected="[window] start/end in simulation.toml or "
                         "--set window_start=... --set window_end=...")
    tot = psamp.groupby("time")["n"].sum()
    t_end = float(tot.index.max())
    t_ss, plateau = detect_steady_state(tot.index.to_numpy(), tot.to_numpy(), settings.steady_tol,
                                        settings.steady_tail)
    info["particle_number_plateau"] = plateau
    info["t_ss_particles"] = t_ss
    method = "detected (particle number"
    if coupling is not None and len(coupling) >= 3:
        t_c, pc = detect_steady_state(coupling["time"], coupling["force"], settings.steady_tol, settings.steady_tail)
        info["t_ss_coupling"], info["coupling_force_plateau"] = t_c, pc
        method += ", coupling force"
        if t_c is None:
            t_ss = None
        elif t_ss is not None:
            t_ss = max(t_ss, t_c)
    method += f" within ±{settings.steady_tol:.0%})"
    if t_ss is None or t_ss >= t_end:
        raise InputError("no steady state found in the record", file=meta.folder, field="window",
                         expected=f"particle number (and coupling force) settling within ±{settings.steady_tol:.0%}"
                         "; or give the window")
    t0 = float(tot.index.min())
    if (t_end - t_ss) < 0.2 * (t_end - t0):
        flags.append(Flag("steady_state", meta.name, f"the steady window {t_ss:g}–{t_end:g} s is under 20 % of "
                          "the record; the averages rest on few samples"))
    return (t_ss, t_end), method, info


def _material(meta, settings: DEMSettings) -> dict:
    """The material constants: the thesis's, then simulation.toml's [material], then the ``material`` setting."""
    material = dict(THESIS_MATERIAL)
    material.update(meta.material)
    material.update(settings.material or {})
    return material


def _feed_rate(meta, rho_p: float, folder: Path) -> tuple[float, str]:
    """Ṅ_p,in [1/s] and where it came from: simulation.toml, else μ ρ_g u A / m_p (Eq 4-2)."""
    if meta.feed_rate is not None:
        return meta.feed_rate, "simulation.toml feed_rate"
    if None not in (meta.gas_velocity, meta.solids_loading, meta.particle_diameter):
        feed = particle_feed_rate(meta.gas_velocity, meta.solids_loading, meta.particle_diameter, rho_p,
                                  meta.gas_density, meta.inlet_area)
        return feed, "μ ρ_g u A / m_p (Eq 4-2)"
    raise InputError("the particle feed rate Ṅ_p,in is unknown", file=meta.file or folder, field="feed_rate",
                     expected="feed_rate (1/s), or gas_velocity, solids_loading and particle_diameter")


def _collisional_terms(acc: CollisionAccumulator, T: float, feed: float, material: dict, rho_p: float,
                       settings: DEMSettings) -> dict:
    """Per (region, type) means above threshold and the chipping terms of Eq 4-47 (Eqs 4-45 to 4-51)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        v2 = acc.sum_v2 / acc.n_above
        theta = acc.sum_theta / acc.n_above
        d_mean = acc.sum_d / acc.n_above
    Ncp = collisions_per_particle(acc.n, T, feed)
    eta = collision_efficiency(acc.n_above, acc.n)
    b_sp = material["b_sp"] if settings.intercept else 0.0
    R_single = chipping_extent(v2, theta, d_mean, rho_p, material["breakability"], b_sp)
    if settings.averaging == "region":  # Eq 4-47 on the regional means (the one implementation of its terms)
        term_pw, term_pp = chipping_terms(R_single[:, PW], Ncp[:, PW], eta[:, PW], R_single[:, PP], Ncp[:, PP],
                                          eta[:, PP])
    else:
        term = acc.sum_Rchip / (T * feed)  # Σ_collisions R_chip / (Δt Ṅ_p,in), per type
        term_pw, term_pp = term[:, PW], 2.0 * term[:, PP]  # the P-P factor 2 of Eq 4-47
    return {"v2": v2, "theta": theta, "Ncp": Ncp, "eta": eta, "R_single": R_single,
            "term_pw": term_pw, "term_pp": term_pp}


def _wear_inputs(ps: pd.DataFrame, cs: pd.DataFrame, contacts: bool, n_grid: int, wall_contact: str) -> dict:
    """Mean particle number N_p, wall particles N_p,w, wall normal force F^n and particle speed v_p of one region
    over the sample grid (inputs of Eqs 4-52 to 4-55)."""
    Np = ps["n"].sum() / n_grid if n_grid else np.nan
    if wall_contact == "geometry":
        Npw = ps["n_wall_geom"].sum() / n_grid if n_grid else np.nan
    else:
        Npw = cs["n_wall"].sum() / n_grid if n_grid and contacts else np.nan
    Fn = cs["sum_fn"].sum() / cs["n_wall"].sum() if contacts and cs["n_wall"].sum() > 0 else np.nan
    if ps["n_speed"].sum() > 0:
        vp, vsrc = ps["sum_speed"].sum() / ps["n_speed"].sum(), "particles"
    elif contacts and cs["n_vt"].sum() > 0:
        vp, vsrc = cs["sum_vt"].sum() / cs["n_vt"].sum(), "contact sliding velocity"
    else:
        vp, vsrc = np.nan, ""
    return {"Np": Np, "Npw": Npw, "Fn": Fn, "vp": vp, "vsrc": vsrc}


def _region_row(k: int, acc: CollisionAccumulator, T: float, c: dict, w: dict, feed: float, material: dict,
                name: str, mech: tuple) -> dict:
    """One row of the regional breakdown: collision counts and terms (Eq 4-47) and wear (Eqs 4-52 to 4-55)."""
    v2, theta, Ncp, eta = c["v2"], c["theta"], c["Ncp"], c["eta"]
    Np = w["Np"]
    y = wall_fraction(w["Npw"], Np) if Np and Np > 0 else np.nan
    tau = residence_time(Np, feed)
    ds = sliding_distance(tau, w["vp"])
    Rw = wear_extent(w["Fn"], ds, y, material["hardness"], material["alpha_wear"])
    Rchip_k = float(c["term_pw"][k] + c["term_pp"][k])
    Rw_k = float(Rw) if np.isfinite(Rw) else 0.0
    R_k = (Rchip_k if "chipping" in mech else 0.0) + (Rw_k if "wear" in mech else 0.0)
    return {
        "region": name, "mechanisms": "+".join(mech),
        "n_col_pw": int(acc.n[k, PW]), "n_col_pp": int(acc.n[k, PP]),
        "n_above_pw": int(acc.n_above[k, PW]), "n_above_pp": int(acc.n_above[k, PP]),
        "freq_pw_1_s": float(acc.n[k, PW] / T), "freq_pp_1_s": float(acc.n[k, PP] / T),
        "N_col_p_pw": float(Ncp[k, PW]), "N_col_p_pp": float(Ncp[k, PP]),
        "eta_pw": float(eta[k, PW]), "eta_pp": float(eta[k, PP]),
        "v2_above_pw_m2_s2": float(v2[k, PW]), "v2_above_pp_m2_s2": float(v2[k, PP]),
        "theta_above_pw_deg": float(np.degrees(theta[k, PW])),
        "theta_above_pp_deg": float(np.degrees(theta[k, PP])),
        "v2sin_pw_m2_s2": float(v2[k, PW] * np.sin(theta[k, PW])),
        "v2sin_pp_m2_s2": float(v2[k, PP] * np.sin(theta[k, PP])),
        "R_chip_single_pw": float(c["R_single"][k, PW]), "R_chip_single_pp": float(c["R_single"][k, PP]),
        "R_chip_pw": float(c["term_pw"][k]), "R_chip_pp": float(c["term_pp"][k]), "R_chip": Rchip_k,
        "N_p": float(Np), "N_p_w": float(w["Npw"]), "y": float(y), "F_n_N": float(w["Fn"]),
        "v_p_m_s": float(w["vp"]), "v_p_source": w["vsrc"], "tau_s": float(tau), "delta_s_m": float(ds),
        "R_wear": Rw_k, "wear_defined": bool(np.isfinite(Rw)), "R_k": R_k,
    }


def _regional_table(acc, regions, T, c, psamp, csamp, grid, feed, material, settings) -> pd.DataFrame:
    """The regional breakdown, one row per region and a last one for collisions outside every region."""
    K = len(regions.regions)
    rows = []
    for k in range(K + 1):
        ridx = k if k < K else -1
        ps = psamp[(psamp["region"] == ridx) & psamp["time"].isin(grid)]
        cs = csamp[(csamp["region"] == ridx) & csamp["time"].isin(grid)] if not csamp.empty else csamp
        w = _wear_inputs(ps, cs, not csamp.empty, len(grid), settings.wall_contact)
        name = regions.regions[k].name if k < K else "(outside)"
        mech = regions.regions[k].mechanisms if k < K else ()
        rows.append(_region_row(k, acc, T, c, w, feed, material, name, mech))
    return pd.DataFrame(rows)


def _overall(regional: pd.DataFrame, regions) -> dict:
    """R (Eq 4-44) over the mechanisms each region has, Σ R_k, R of chipping and of wear alone, and the shares
    of P-W, P-P chipping and wear."""
    inside = regional.iloc[:len(regions.regions)]
    chip_on = np.array(["chipping" in r.mechanisms for r in regions.regions])
    wear_on = np.array(["wear" in r.mechanisms for r in regions.regions])
    pw_sum = float(inside["R_chip_pw"].to_numpy()[chip_on].sum())
    pp_sum = float(inside["R_chip_pp"].to_numpy()[chip_on].sum())
    wear_sum = float(inside["R_wear"].to_numpy()[wear_on].sum())
    tot = pw_sum + pp_sum + wear_sum
    contributions = {"pw": pw_sum, "pp": pp_sum, "wear": wear_sum,
                     "pw_share": pw_sum / tot if tot > 0 else np.nan,
                     "pp_share": pp_sum / tot if tot > 0 else np.nan,
                     "wear_share": wear_sum / tot if tot > 0 else np.nan}
    return {"R": overall_extent(inside["R_k"].to_numpy()), "R_sum": float(inside["R_k"].sum()),
            "R_chip": overall_extent(np.where(chip_on, inside["R_chip"].to_numpy(), 0.0)),
            "R_wear": overall_extent(np.where(wear_on, inside["R_wear"].to_numpy(), 0.0)),
            "contributions": contributions}


def _simulation_flags(meta, acc, regional: pd.DataFrame, regions, has_contacts: bool) -> list[Flag]:
    K = len(regions.regions)
    flags = []
    n_out = int(regional.iloc[K]["n_col_pw"] + regional.iloc[K]["n_col_pp"])
    if n_out:
        flags.append(Flag("outside_regions", meta.name, f"{n_out} collision(s) in the window lie outside every "
                          "region and are not counted", level="info"))
    if acc.n_mirrored:
        flags.append(Flag("pp_mirrored", meta.name, f"{acc.n_mirrored} mirrored particle-particle row(s) (j, i) "
                          "dropped: one P-P collision is one event, the factor 2 of Eq 4-47 counts both partners",
                          level="info"))
    if not has_contacts:
        flags.append(Flag("no_contacts", meta.name, "no contacts export: wear (Eqs 4-52..4-55) not evaluated"))
    for k, r in enumerate(regions.regions):
        if "wear" in r.mechanisms and not regional.iloc[k]["wear_defined"] and has_contacts:
            flags.append(Flag("wear_undefined", f"{meta.name} region {r.name}", "wear not defined (no particles, "
                              "wall contacts or velocity in the window); counted as 0"))
    return flags


def _histogram_table(acc: CollisionAccumulator, regions, settings: DEMSettings) -> pd.DataFrame:
    """Impact velocity and angle histograms per region and type, long format (empty bins left out)."""
    K = len(regions.regions)
    vedges = np.arange(acc.nvb + 1) * settings.v_bin
    aedges = np.arange(acc.nab + 1) * settings.angle_bin_deg
    hrows = []
    for k in range(K + 1):
        name = regions.regions[k].name if k < K else "(outside)"
        for ty in (PW, PP):
            if acc.n[k, ty] == 0:
                continue
            for i in range(acc.nvb + 1):
                if acc.hist_v[k, ty, i]:
                    hrows.append({"region": name, "type": TYPE_NAMES[ty], "quantity": "impact_velocity_m_s",
                                  "lo": float(vedges[i]), "hi": float(vedges[i + 1]) if i < acc.nvb else math.inf,
                                  "count": int(acc.hist_v[k, ty, i])})
            for i in range(acc.nab):
                if acc.hist_a[k, ty, i]:
                    hrows.append({"region": name, "type": TYPE_NAMES[ty], "quantity": "impact_angle_deg",
                                  "lo": float(aedges[i]), "hi": float(aedges[i + 1]),
                                  "count": int(acc.hist_a[k, ty, i])})
    return pd.DataFrame(hrows, columns=["region", "type", "quantity", "lo", "hi", "count"])


def _series(psamp: pd.DataFrame, coupling) -> pd.DataFrame:
    """Particle number (and coupling force) against time: the record the steady state is judged on."""
    series = psamp.groupby("time", as_index=False)["n"].sum().rename(columns={"n": "n_particles"}) \
        if not psamp.empty else pd.DataFrame(columns=["time", "n_particles"])
    if coupling is not None:
        series = series.merge(coupling.rename(columns={"force": "coupling_force_N"}), on="time", how="outer")
    return series


def reduce_simulation(folder: Path, regions: P.RegionSet | None, settings: DEMSettings) -> DEMSimulation:
    """Reduce one simulation folder (``simulation.toml`` + collisions/contacts/particles/coupling exports)."""
    folder = Path(folder)
    meta = P.load_simulation_meta(folder)
    files = P.stream_files(folder)
    flags: list[Flag] = []
    if not files["collisions"]:
        raise InputError("no collisions export in the simulation folder", file=folder,
                         expected="collisions*.csv or collisions*.dump")
    material = _material(meta, settings)
    rho_p = meta.particle_density
    if regions is None:
        regions = regions_from_exports(files, meta, settings.chunksize)
    K = len(regions.regions)

    psamp = aggregate_particles(files["particles"], meta, regions, settings)
    coupling = read_coupling(files["coupling"], meta, settings)
    window, wmethod, winfo = _window_for(meta, settings, psamp, coupling, flags)
    a, b = window
    T = b - a
    feed, feed_src = _feed_rate(meta, rho_p, folder)

    acc = CollisionAccumulator(K, window, settings, material, rho_p, meta.particle_diameter)
    for f in files["collisions"]:
        for c in P.iter_stream(f, "collisions", meta, settings.chunksize, need_position=regions.file is not None):
            acc.update(c, region_index(c, regions, f), P.collision_is_pw(c, f), f)
    terms = _collisional_terms(acc, T, feed, material, rho_p, settings)

    # wear terms (Eqs 4-52..4-55) on the particle sample grid inside the window
    csamp = aggregate_contacts(files["contacts"], meta, regions, settings)
    grid = np.sort(psamp["time"].unique()) if not psamp.empty else np.array([])
    grid = grid[(grid >= a) & (grid <= b)]
    regional = _regional_table(acc, regions, T, terms, psamp, csamp, grid, feed, material, settings)
    overall = _overall(regional, regions)
    flags += _simulation_flags(meta, acc, regional, regions, bool(files["contacts"]))

    counts = {"collisions_read": acc.n_read, "collisions_outside_window": acc.n_outside_window,
              "collisions_in_window": int(acc.n.sum()), "pp_mirrored_dropped": acc.n_mirrored,
              "particle_samples_in_window": len(grid), **{k: v for k, v in winfo.items()}}
    used = [p for lst in files.values() for p in lst] + ([Path(meta.file)] if meta.file else [])
    return DEMSimulation(meta=meta, region_names=regions.names, window=window, window_method=wmethod,
                         feed_rate=float(feed), feed_rate_source=feed_src, regional=regional, **overall,
                         histograms=_histogram_table(acc, regions, settings), series=_series(psamp, coupling),
                         counts=counts, material=material, files=used, flags=flags)


# ------------------------------------------------------------------------------------------------ across runs

FIT_VARIABLES = {"u_gas": "gas_velocity", "mu": "solids_loading", "d_p": "particle_diameter"}


def fit_across(sims: list[DEMSimulation], quantity: str = "R"):
    """Power law R = A u^a μ^b d_p^c across simulations (joint log-linear OLS), as Table 4-4.

    Variables that take one value only are left out (noted). Returns ``(fit or None, note)``.
    """
    y = np.array([getattr(s, quantity) for s in sims], float)
    xs, notes = {}, []
    for key, attr in FIT_VARIABLES.items():
        vals = [getattr(s.meta, attr) for s in sims]
        if any(v is None for v in vals):
            notes.append(f"{key} not given for every simulation")
            continue
        arr = np.asarray(vals, float)
        if np.ptp(np.log(arr)) < 1e-12:
            notes.append(f"{key} takes one value")
            continue
        xs[key] = arr
    if not xs:
        return None, "; ".join(notes) or "no variable varies"
    if len(y) <= len(xs) + 1 or (y <= 0).any():
        return None, f"{len(y)} simulation(s) with positive {quantity} for {len(xs) + 1} parameters"
    try:
        fit = fit_power_law_loglinear(y, xs, what=f"power law of {quantity} across simulations")
    except InputError as e:
        return None, e.message
    fit.notes.extend(notes)
    return fit, "; ".join(notes)

