"""Generate the synthetic CFD-DEM example exports of ``raw_data/dem/`` (fixed seed).

Seven cyclone simulations of the thesis's CFD-DEM matrix (§4.3.8.6: 16/20/24 m/s at μ = 0.1, μ = 0.3 and 1 at
20 m/s, 265 and 196 µm at 20 m/s, μ = 0.1; 377.5 µm otherwise), in the seven regions of Figure 4-16 (boundaries
invented, the thesis gives them only in a figure). Every stream has a *known discrete distribution*: the impact
velocities of each region and collision type take a few levels (fractions of the inlet-pipe particle velocity of
Eq 4-59) at fixed angles with fixed counts, particles in a region all move at one speed, wall contacts carry one
normal force. The regional extents are therefore known exactly from :data:`SIMULATIONS` and :func:`design`
(``tests/test_dem_*.py`` recompute them analytically). Before the steady state (t < 0.5 s) the particle number
ramps up linearly and extra, faster collisions occur: they must be left out by the steady-state window.

The feed rate is a sampled particle number rate (150 particles/s), far below the real Ṅ_p,in of the rig, to keep
the committed files small; the extents per pass do not depend on it (counts scale with it).

Run: ``python scripts/generate_dem.py [DEST]`` (default ``raw_data/dem``).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def inlet_pipe_particle_velocity(u_gas, d_p_um, L, L_max=1.0):
    """v_p = u A_p (L/L_max)/(B_p + L/L_max), A_p = 1.134 d^−0.136, B_p = 1.186e-4 d^1.181 (d in µm; Eqs 4-59 to
    4-61), written here from the thesis so the truth does not come from labreduce's physics (issue 22)."""
    lam = float(L) / L_max
    d = float(d_p_um)
    return float(u_gas) * (1.134 * d ** -0.136) * lam / (1.186e-4 * d ** 1.181 + lam)


SEED = 12
RHO_P = 3300.0  # Table 4-3
BREAKABILITY, B_SP = 2.69e-5, 2.32e-5  # Table 3-3
FEED_RATE = 150.0  # sampled particle number rate [1/s]
T_END, T_SS, DT_SAMPLE = 1.5, 0.5, 0.1  # record end, steady from, write-out interval [s]
LIGGGHTS_DT = 2.5e-6  # DEM time step of the thesis [s]

REGIONS_TOML = """\
# Seven regions of the Stairmand cyclone (thesis Figure 4-16; boundaries chosen for the synthetic example).
# Cylindrical coordinates about the cyclone axis z; z = 0 at the cone apex, roof at z = 0.16 m; phi = 0 is the
# wall opposite the inlet. Intervals are half-open [lo, hi).
coordinates = "cylindrical"
axis = "z"
origin = [0.0, 0.0, 0.0]
length_unit = "m"
# the wall (Stairmand, Table 6-4): cylinder r = 0.02 m above z = 0.08 m, cone down to r = 0.005 m at the apex
wall_radius = [[0.0, 0.005], [0.08, 0.02], [0.16, 0.02]]

[[region]]
name = "1"
description = "entrance, wall opposite the inlet"
mechanisms = ["chipping"]
z = [0.12, 0.16]
phi = [0, 90]
r = [0, 0.02]

[[region]]
name = "2"
description = "rest of the entrance ring"
mechanisms = ["chipping"]
z = [0.12, 0.16]
phi = [90, 360]
r = [0, 0.02]

[[region]]
name = "3"
mechanisms = ["wear"]
z = [0.10, 0.12]
r = [0, 0.02]

[[region]]
name = "4"
mechanisms = ["wear"]
z = [0.08, 0.10]
r = [0, 0.02]

[[region]]
name = "5"
mechanisms = ["wear"]
z = [0.055, 0.08]
r = [0, 0.02]

[[region]]
name = "6"
mechanisms = ["wear"]
z = [0.03, 0.055]
r = [0, 0.02]

[[region]]
name = "7"
mechanisms = ["wear"]
z = [0.0, 0.03]
r = [0, 0.02]
"""

WALL_PROFILE = np.array([[0.0, 0.005], [0.08, 0.02], [0.16, 0.02]])  # (z, r_wall) [m]

REGION_BOXES = {  # (z_lo, z_hi, phi_lo, phi_hi) for placing points; r in [0, 0.0195]
    "1": (0.12, 0.16, 0.0, 90.0), "2": (0.12, 0.16, 90.0, 360.0), "3": (0.10, 0.12, 0, 360),
    "4": (0.08, 0.10, 0, 360), "5": (0.055, 0.08, 0, 360), "6": (0.03, 0.055, 0, 360), "7": (0.0, 0.03, 0, 360)}

SIMULATIONS = [
    {"name": "u16_mu0.1_d377", "u": 16.0, "mu": 0.1, "d_um": 377.5},
    {"name": "u20_mu0.1_d377", "u": 20.0, "mu": 0.1, "d_um": 377.5},
    {"name": "u24_mu0.1_d377", "u": 24.0, "mu": 0.1, "d_um": 377.5, "format": "liggghts"},
    {"name": "u20_mu0.3_d377", "u": 20.0, "mu": 0.3, "d_um": 377.5},
    {"name": "u20_mu1_d377", "u": 20.0, "mu": 1.0, "d_um": 377.5},
    {"name": "u20_mu0.1_d265", "u": 20.0, "mu": 0.1, "d_um": 265.0},
    {"name": "u20_mu0.1_d196", "u": 20.0, "mu": 0.1, "d_um": 196.0, "length_unit": "mm"},
]

# velocity levels: (fraction of the entrance velocity, angle to the wall [deg], fraction of the collisions)
LEVELS = {
    ("1", "pw"): [(0.05, 60.0, 0.1), (0.6, 30.0, 0.3), (1.0, 45.0, 0.4), (1.2, 70.0, 0.2)],
    ("1", "pp"): [(0.03, 50.0, 0.5), (0.4, 40.0, 0.3), (0.8, 60.0, 0.2)],
    ("2", "pw"): [(0.05, 30.0, 0.6), (0.3, 60.0, 0.4)],
    ("2", "pp"): [(0.02, 45.0, 0.7), (0.25, 45.0, 0.3)],
}
WEAR = {  # region: (residence time τ_k [s] at μ = 0.1, wall fraction y_k, speed / v_in, F_n [N] at 20 m/s, 377.5 µm)
    "1": (0.02, 0.3, 0.9, 4e-5), "2": (0.04, 0.4, 0.7, 3e-5), "3": (0.06, 0.6, 0.5, 5e-5),
    "4": (0.06, 0.6, 0.45, 5.5e-5), "5": (0.08, 0.5, 0.4, 6e-5), "6": (0.08, 0.5, 0.35, 6.5e-5),
    "7": (0.10, 0.4, 0.3, 7e-5)}


def entrance_velocity(sim: dict) -> float:
    """Impact velocity scale: the particle velocity at the end of the 0.33 m inlet pipe (Eq 4-59), damped by
    loading as (μ/0.1)^−0.15 and raised for small particles as (d_p/377.5 µm)^−0.7 (the thesis's entrance effect,
    §4.3.9.4). These invented factors make the synthetic runs land near the CFD-DEM power indices of Table 4-4."""
    return (float(inlet_pipe_particle_velocity(sim["u"], sim["d_um"], 0.33)) * (sim["mu"] / 0.1) ** -0.15
            * (sim["d_um"] / 377.5) ** -0.7)


def collision_counts(sim: dict) -> dict:
    """Collisions per particle design: P-W rises with u^1.2, P-P with μ^0.5; times the sampled feed and 1 s."""
    u, mu = sim["u"], sim["mu"]
    ncp = {("1", "pw"): 1.2 * (u / 20) ** 1.2, ("1", "pp"): 0.3 * (mu / 0.1) ** 0.5,
           ("2", "pw"): 0.8, ("2", "pp"): 0.1 * (mu / 0.1) ** 0.5}
    for r in ("3", "4", "5", "6", "7"):
        ncp[(r, "pw")] = 0.1
    T = T_END - T_SS
    return {k: int(round(v * FEED_RATE * T)) for k, v in ncp.items()}


def design(sim: dict) -> dict:
    """Exact design of one simulation's steady state.

    Returns ``{"v_in", "d_p", "collisions": {(region, type): [(v, theta_deg, count)]}, "wear": {region: (N_p,
    N_p_w, speed, F_n)}}``; regions 3-7 collide far below the transition velocity (0.02 v_in at 20°).
    """
    v_in = entrance_velocity(sim)
    d_p = sim["d_um"] * 1e-6
    counts = collision_counts(sim)
    cols = {}
    for key, n in counts.items():
        levels = LEVELS.get(key, [(0.02, 20.0, 1.0)])
        ns = [int(round(f * n)) for _, _, f in levels]
        ns[-1] = n - sum(ns[:-1])
        lv = []
        for (fv, th, _), k in zip(levels, ns):
            v = round(fv * v_in, 6)
            v0 = math.sqrt(B_SP / (BREAKABILITY * RHO_P * d_p * math.sin(math.radians(th))))
            assert abs(v / v0 - 1) > 0.02, f"level {v} m/s too close to v_p0 {v0} in {sim['name']} {key}"
            lv.append((v, th, k))
        cols[key] = lv
    wear = {}
    scale_F = (sim["d_um"] / 377.5) ** 2 * (sim["u"] / 20.0)
    for r, (tau, y, fs, F) in WEAR.items():
        Np = int(round(FEED_RATE * tau * (sim["mu"] / 0.1) ** -0.1))
        Npw = int(round(y * (sim["mu"] / 0.1) ** -0.1 * Np))
        wear[r] = (Np, Npw, round(fs * v_in, 6), float(f"{F * scale_F:.6g}"))
    return {"v_in": v_in, "d_p": d_p, "collisions": cols, "wear": wear}


def wall_radius(z):
    """Stairmand wall radius r_wall(z) (Table 6-4: d_cyc 0.04 m, cone 0.08 m down to d_rec 0.01 m)."""
    return np.interp(z, WALL_PROFILE[:, 0], WALL_PROFILE[:, 1])


def _points(rng, region: str, n: int, d_p: float = 377.5e-6, at_wall: int = 0):
    """n points inside ``region`` and the cyclone; the first ``at_wall`` sit half a particle size from the wall,
    the others at least 1.5 sizes inside it (so both wall-contact definitions agree)."""
    z0, z1, p0, p1 = REGION_BOXES[region]
    phi = np.radians(rng.uniform(p0 + 0.5, p1 - 0.5, n))
    z = rng.uniform(z0 + 1e-4, z1 - 1e-4, n)
    rw = wall_radius(z)
    r = rng.uniform(0.0, 1.0, n) * (rw - 1.5 * d_p - 0.001) + 0.001
    r[:at_wall] = rw[:at_wall] - 0.5 * d_p
    return r * np.cos(phi), r * np.sin(phi), z


def collision_table(sim: dict, des: dict, rng) -> pd.DataFrame:
    """Collision events (steady window, ramp and a few outside every region), time-sorted, SI."""
    rows = []
    pid = 1000
    for (region, typ), levels in des["collisions"].items():
        for v, th, k in levels:
            t = rng.uniform(T_SS + 1e-3, T_END - 1e-3, k)
            x, y, z = _points(rng, region, k, des["d_p"])
            rows.append(pd.DataFrame({"time": t, "type": typ, "vn": v * math.sin(math.radians(th)),
                                      "vt": v * math.cos(math.radians(th)), "x": x, "y": y, "z": z,
                                      "id1": pid + rng.integers(0, 500, k),
                                      "id2": np.where(typ == "pp", pid + 500 + rng.integers(0, 500, k), -1)}))
    # before steady state: faster impacts in region 1, excluded by the window
    k = 40
    t = rng.uniform(0.05, T_SS - 0.05, k)
    x, y, z = _points(rng, "1", k, des["d_p"])
    v = 2.0 * des["v_in"]
    rows.append(pd.DataFrame({"time": t, "type": "pw", "vn": v * math.sin(math.radians(80)),
                              "vt": v * math.cos(math.radians(80)), "x": x, "y": y, "z": z,
                              "id1": pid + rng.integers(0, 500, k), "id2": -1}))
    # in the inlet pipe (above the roof): outside every region
    k = 5
    t = rng.uniform(T_SS + 1e-3, T_END - 1e-3, k)
    rows.append(pd.DataFrame({"time": t, "type": "pw", "vn": 3.0, "vt": 4.0, "x": 0.03, "y": 0.015, "z": 0.17,
                              "id1": pid, "id2": -1}))
    df = pd.concat(rows, ignore_index=True).sort_values("time", kind="stable").reset_index(drop=True)
    return df


def sample_times():
    return np.round(np.arange(0.0, T_END + 1e-9, DT_SAMPLE), 10)


def particle_table(sim: dict, des: dict, rng) -> pd.DataFrame:
    rows = []
    for t in sample_times():
        frac = min(1.0, t / T_SS)
        pid = 1
        for region, (Np, Npw, speed, F) in des["wear"].items():
            n = int(math.floor(Np * frac + 1e-9))
            if n == 0:
                continue
            nw = Npw if frac >= 1.0 else int(math.floor(0.5 * n))  # the particles in wall contact
            x, y, z = _points(rng, region, n, des["d_p"], at_wall=nw)
            a = rng.uniform(0, 2 * math.pi, n)
            rows.append(pd.DataFrame({"time": t, "id": np.arange(pid, pid + n), "x": x, "y": y, "z": z,
                                      "vx": speed * np.cos(a), "vy": speed * np.sin(a), "vz": 0.0}))
            pid += 1000
    return pd.concat(rows, ignore_index=True)


def contact_table(sim: dict, des: dict, rng) -> pd.DataFrame:
    rows = []
    for t in sample_times():
        frac = min(1.0, t / T_SS)
        pid = 1
        for region, (Np, Npw, speed, F) in des["wear"].items():
            n = int(math.floor(Np * frac + 1e-9))
            nw = Npw if frac >= 1.0 else int(math.floor(0.5 * n))
            if nw:
                x, y, z = _points(rng, region, nw, des["d_p"], at_wall=nw)
                Fn = F if frac >= 1.0 else 3 * F  # transient loads differ: the window must exclude them
                rows.append(pd.DataFrame({"time": t, "id": np.arange(pid, pid + nw), "type": "pw", "fn": Fn,
                                          "vt": speed, "x": x, "y": y, "z": z}))
            if n >= 2:  # a particle-particle contact: not a wall load, must be dropped
                x, y, z = _points(rng, region, 1, des["d_p"])
                rows.append(pd.DataFrame({"time": [t], "id": [pid], "type": "pp", "fn": 10 * F, "vt": speed,
                                          "x": x, "y": y, "z": z}))
            pid += 1000
    return pd.concat(rows, ignore_index=True)


EDEM_COLLISION_HEADERS = {"time": "Time [s]", "id1": "Particle 1 ID", "id2": "Particle 2 ID", "type": "Type",
                          "vn": "Normal Relative Velocity [m/s]", "vt": "Tangential Relative Velocity [m/s]",
                          "x": "Position X [{L}]", "y": "Position Y [{L}]", "z": "Position Z [{L}]"}


def _scale_positions(df: pd.DataFrame, unit: str) -> pd.DataFrame:
    if unit == "mm":
        df = df.copy()
        for c in ("x", "y", "z"):
            df[c] = df[c] * 1e3
    return df


def write_edem_collisions(df: pd.DataFrame, dest: Path, length_unit: str = "m") -> Path:
    out = _scale_positions(df, length_unit)
    out = out.assign(id2=np.where(out["type"] == "pp", out["id2"].astype(str), ""))
    out = out[list(EDEM_COLLISION_HEADERS)].rename(
        columns={k: v.format(L=length_unit) for k, v in EDEM_COLLISION_HEADERS.items()})
    out.to_csv(dest, index=False, float_format="%.10g")
    return dest


def write_liggghts_collisions(df: pd.DataFrame, dest: Path, dt: float = LIGGGHTS_DT) -> Path:
    """LIGGGHTS ``dump local`` blocks, one per time step; columns c_col[1..7] = id1 id2 vn vt x y z (mapped in
    simulation.toml); a wall partner has id2 = -1."""
    steps = np.round(df["time"].to_numpy() / dt).astype(np.int64)
    lines = []
    for s in np.unique(steps):
        idx = np.flatnonzero(steps == s)
        lines += ["ITEM: TIMESTEP", str(int(s)), "ITEM: NUMBER OF ENTRIES", str(len(idx)),
                  "ITEM: BOX BOUNDS ff ff ff", "-0.03 0.03", "-0.03 0.03", "0 0.2",
                  "ITEM: ENTRIES c_col[1] c_col[2] c_col[3] c_col[4] c_col[5] c_col[6] c_col[7]"]
        for i in idx:
            r = df.iloc[i]
            lines.append(f"{int(r['id1'])} {int(r['id2'])} {r['vn']:.10g} {r['vt']:.10g} {r['x']:.10g} "
                         f"{r['y']:.10g} {r['z']:.10g}")
    dest.write_text("\n".join(lines) + "\n")
    return dest


LIGGGHTS_TOML = """
[liggghts]
dt = 2.5e-6
[liggghts.columns]
"c_col[1]" = "id1"
"c_col[2]" = "id2"
"c_col[3]" = "vn"
"c_col[4]" = "vt"
"c_col[5]" = "x"
"c_col[6]" = "y"
"c_col[7]" = "z"
"""


def write_simulation(sim: dict, dest: Path, rng) -> list[Path]:
    dest.mkdir(parents=True, exist_ok=True)
    des = design(sim)
    L = sim.get("length_unit", "m")
    toml = (f'name = "{sim["name"]}"\nsoftware = "synthetic (scripts/generate_dem.py)"\n'
            f'gas_velocity = "{sim["u"]:g} m/s"\nsolids_loading = {sim["mu"]:g}\n'
            f'particle_diameter = "{sim["d_um"]:g} um"\nparticle_density = "{RHO_P:g} kg/m^3"\n'
            f'feed_rate = "{FEED_RATE:g} 1/s"\n')
    written = []
    coll = collision_table(sim, des, rng)
    if sim.get("format") == "liggghts":
        written.append(write_liggghts_collisions(coll, dest / "collisions.dump"))
        toml += LIGGGHTS_TOML
    else:
        written.append(write_edem_collisions(coll, dest / "collisions.csv", L))
    part = _scale_positions(particle_table(sim, des, rng), L).rename(
        columns={"time": "Time [s]", "id": "ID", "x": f"Position X [{L}]", "y": f"Position Y [{L}]",
                 "z": f"Position Z [{L}]", "vx": "Velocity X [m/s]", "vy": "Velocity Y [m/s]",
                 "vz": "Velocity Z [m/s]"})
    part.to_csv(dest / "particles.csv", index=False, float_format="%.10g")
    written.append(dest / "particles.csv")
    cont = _scale_positions(contact_table(sim, des, rng), L).rename(
        columns={"time": "Time [s]", "id": "Particle ID", "type": "Type", "fn": "Normal Force [N]",
                 "vt": "Tangential Relative Velocity [m/s]", "x": f"Position X [{L}]", "y": f"Position Y [{L}]",
                 "z": f"Position Z [{L}]"})
    cont.to_csv(dest / "contacts.csv", index=False, float_format="%.10g")
    written.append(dest / "contacts.csv")
    (dest / "simulation.toml").write_text(toml)
    written.append(dest / "simulation.toml")
    return written


def write_campaign(dest: Path, seed: int = SEED, simulations=None) -> list[Path]:
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    (dest / "regions.toml").write_text(REGIONS_TOML)
    out = [dest / "regions.toml"]
    for sim in simulations or SIMULATIONS:
        out += write_simulation(sim, dest / sim["name"], rng)
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "raw_data" / "dem"
    files = write_campaign(target)
    size = sum(p.stat().st_size for p in files)
    print(f"wrote {len(files)} files, {size / 1e6:.2f} MB, to {target}")
