"""Generate the example jet-attrition campaign raw_data/jet/ (an EXP 1-like history, thesis Chapter 5).

67 days of twice-daily sleeve-filter weighings of a 3.2 kg F-CLC bed in the COLD pilot: a porous-base-only start,
then the six jet conditions of Table 5-3 (30, 42.5, 48.75, 55 m/s at 5 mm; 55 m/s at 4 and 3 mm) with porous-base
conditioning in between. One conditioning phase is deliberately only one day long (two weighings): too short for
the 15 % criterion, so the reduction must report it as not steady.

Truth (published parameters): Ṙ_bb = 2.9e-9 s⁻¹ (Table 5-5); Ṙ_jet = αH/K_c² c_jet ρ_p u_jet² d_or^1.7 − b_jet with
αH/K_c² = 2.69e-5 m²/J, ρ_p = 3300 kg/m³, c_jet = 5.53e-7 m^-0.7/s, b_jet = 1.10e-9 s⁻¹ (Tables 6-2/6-4; u_jet,0 =
13.5 m/s at 5 mm). On top of the steady rates: the decay from pre-existing fines at the start (≈ 12 days to within
5 % of Ṙ_bb, §5.4.1 "10-15 days") and after each jet start (≈ 2 days, "2-3 days"), released erratically
(log-normal scatter of the excess, σ = 0.5), and a balance/handling scatter of 0.02 g on every filter reading
(§5.3.2: the 15 % threshold was "chosen ... considering the fluctuations of the measurement").

Run:  python scripts/generate_jet.py [--out raw_data/jet] [--seed 5]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd


SEED = 5
ALPHA = 2.69e-5  # m2/J, F-CLC washed (Table 3-3)
RHO_P = 3300.0  # kg/m3 (Table 2-4)
C_JET = 5.53e-7  # m^-0.7 s^-1 (Table 6-4)
B_JET = 1.10e-9  # s^-1 (Table 6-4)
X_EXP, Y_EXP = 2.0, 1.7  # Table 5-5
R_BB = 2.9e-9  # s^-1 (Table 5-5)
M_BED0 = 3.2  # kg
SIGMA_WEIGH_G = 0.01  # g per filter reading (balance readability and handling)
SIGMA_BURST = 0.5  # log-normal scatter of the transient excess
STEADY_EXCESS = 0.05  # the generator's own definition of "steady": transient excess below 5 % of the rate

# (phase, u_jet m/s, d_or mm, days); the sum is 67 days
SCHEDULE = [
    ("porous", 0.0, None, 16),
    ("jet", 30.0, 5.0, 6),
    ("porous", 0.0, None, 3),
    ("jet", 42.5, 5.0, 5),
    ("porous", 0.0, None, 3),
    ("jet", 48.75, 5.0, 5),
    ("porous", 0.0, None, 1),  # deliberately too short to settle
    ("jet", 55.0, 5.0, 5),
    ("porous", 0.0, None, 3),
    ("jet", 55.0, 4.0, 5),
    ("porous", 0.0, None, 3),
    ("jet", 55.0, 3.0, 6),
    ("porous", 0.0, None, 6),
]
FILTER_CHANGES_DAY = (40,)  # the sleeve is replaced after the morning weighing of these days


# The truth is computed here from the thesis's equations, not by labreduce's physics (issue 22), so a bug in the
# code under test cannot cancel out in the round trip.

def jet_rate(u_jet: float, d_or_m: float) -> float:
    """Ṙ_jet = αH/K_c² c_jet ρ_p u_jet^x d_or^y − b_jet [s⁻¹] (Eq 5-25 with its intercept; one orifice)."""
    return float(ALPHA * C_JET * RHO_P * u_jet ** X_EXP * d_or_m ** Y_EXP - B_JET)


def jet_transition_velocity(d_or_m: float) -> float:
    """u_jet,0 = (b_jet / (c_jet αH/K_c² ρ_p d_or^y))^(1/x) [m s⁻¹], where the line of Eq 5-25 crosses zero."""
    return float((B_JET / (C_JET * (ALPHA * RHO_P * d_or_m ** Y_EXP))) ** (1.0 / X_EXP))


def steady_rate(phase: str, u: float, d_mm) -> float:
    return R_BB + (jet_rate(u, d_mm * 1e-3) if phase == "jet" else 0.0)


def transient(seg_index: int, phase: str, rate: float) -> tuple[float, float]:
    """(initial excess rate [1/s], decay time [s]) of a segment's transient."""
    day = 86400.0
    if seg_index == 0:
        return 12.0 * rate, 2.2 * day  # pre-existing fines and fresh asperities (10-15 days)
    if phase == "jet":
        return 1.5 * rate, 0.4 * day  # fines freed by the jet (2-3 days)
    return 1.0 * rate, 0.35 * day  # fines left over from the jet


def weighing_times(rng: np.random.Generator, start: pd.Timestamp, days: int) -> list[pd.Timestamp]:
    """Morning (≈08:30) and evening (≈18:00) weighings, each ±30 min."""
    out = []
    for k in range(days + 1):
        base = start + pd.Timedelta(days=k)
        for hh, mm in ((8, 30), (18, 0)):
            if k == days and hh == 18:
                break
            jitter = int(rng.integers(-30, 31))
            out.append(base + pd.Timedelta(hours=hh, minutes=mm + jitter))
    return out


def simulate(seed: int = SEED):
    """Return (weighings DataFrame, truth dict) of the example campaign."""
    rng = np.random.default_rng(seed)
    start = pd.Timestamp("2019-02-04")
    total_days = sum(s[3] for s in SCHEDULE)
    times = weighing_times(rng, start, total_days)  # morning of day D is times[2 D]
    switch, day = [], 0
    for s in SCHEDULE:
        switch.append(times[2 * day])  # conditions change right after a morning weighing
        day += s[3]
    events = [(t, False) for t in times]
    for d in FILTER_CHANGES_DAY:  # new sleeve 10 min after the morning weighing, rig stopped meanwhile
        events.insert(events.index((times[2 * d], False)) + 1, (times[2 * d] + pd.Timedelta(minutes=10), True))
    rows = [{"timestamp": times[0], "filter_mass_g": 412.37, "phase": "porous", "u_jet_m_s": None, "d_or_mm": None,
             "filter_replaced": False, "note": "start, fresh 3.2 kg F-CLC (full PSD)"}]
    m_bed, tare, gain = M_BED0, 412.37, 0.0
    for k in range(1, len(events)):
        (t_prev, _), (t, replaced) = events[k - 1], events[k]
        si = max(i for i, sw in enumerate(switch) if sw <= t_prev)  # the segment running during the interval
        phase, u, dmm, _ = SCHEDULE[si]
        cond = {"phase": phase, "u_jet_m_s": u if phase == "jet" else None, "d_or_mm": dmm if phase == "jet" else None}
        if replaced:
            tare, gain = 405.81, 0.0
            rows.append({"timestamp": t, "filter_mass_g": round(tare + rng.normal(0.0, SIGMA_WEIGH_G), 2), **cond,
                         "filter_replaced": True, "note": "sleeve filter replaced (rig stopped 10 min)"})
            continue
        rate = steady_rate(phase, u, dmm)
        e0, tau = transient(si, phase, rate)
        t0 = (t_prev - switch[si]).total_seconds()
        t1 = (t - switch[si]).total_seconds()
        dt = t1 - t0
        excess_mean = e0 * tau * (np.exp(-t0 / tau) - np.exp(-t1 / tau)) / dt  # interval mean of the decay
        excess = excess_mean * float(np.exp(rng.normal(0.0, SIGMA_BURST) - 0.5 * SIGMA_BURST ** 2))
        r_true = rate + excess
        dm = r_true * m_bed * dt / (1.0 + r_true * dt)  # Eq 5-12 with the bed mass at the weighing (Eq 5-13)
        m_bed -= dm
        gain += dm * 1e3
        rows.append({"timestamp": t, "filter_mass_g": round(tare + gain + rng.normal(0.0, SIGMA_WEIGH_G), 2), **cond,
                     "filter_replaced": False, "note": ""})
    df = pd.DataFrame(rows)
    truth_segments = []
    for si, (phase, u, dmm, days) in enumerate(SCHEDULE):
        rate = steady_rate(phase, u, dmm)
        e0, tau = transient(si, phase, rate)
        t_steady = tau * np.log(e0 / (STEADY_EXCESS * rate))  # s after the segment start
        end = switch[si + 1] if si + 1 < len(switch) else times[-1]
        n_after = sum(1 for t in times if switch[si] + pd.Timedelta(seconds=t_steady) < t <= end)
        # steady in truth when at least 3 weighings (the criterion's minimum of 3 rates) follow the settling time
        truth_segments.append({"segment": si, "phase": phase, "u_jet_m_s": u, "d_or_mm": dmm, "days": days,
                               "steady": n_after >= 3, "steady_after_days": t_steady / 86400.0,
                               "steady_after": switch[si] + pd.Timedelta(seconds=t_steady),
                               "rate_per_s": rate, "start": switch[si], "end": end})
    truth = {"R_bb_per_s": R_BB, "c_jet": C_JET, "b_jet_per_s": B_JET, "x": X_EXP, "y": Y_EXP,
             "alpha_H_Kc2": ALPHA, "rho_p": RHO_P, "segments": truth_segments,
             "R_jet": {(u, dmm): jet_rate(u, dmm * 1e-3) for ph, u, dmm, _ in SCHEDULE if ph == "jet"},
             "u_jet0_5mm": jet_transition_velocity(0.005)}
    return df, truth


def setup_sheet() -> pd.DataFrame:
    return pd.DataFrame([{
        "material": "F-CLC", "m_bed0_kg": M_BED0, "d_bed_m": 0.1, "h_tot_m": 0.986, "h_bed_m": 0.243, "T_C": 20.0,
        "P_Pa": 101325.0, "gas": "air", "u_sup_m_s": 0.243, "q_tot_m3_s": 0.00189, "d_p_inf_um": 53.0,
        "d_p_saut_um": 262.0, "d_exp_m": None, "tdh_m": 0.260, "n_or": 1,
        "note": "EXP 1, COLD pilot; TDH as tabulated (Table 5-3): Eq 5-19 needs the expansion-section geometry"}])


def materials_sheet() -> pd.DataFrame:
    return pd.DataFrame([{"material": "F-CLC", "density_kg_m3": RHO_P, "alpha_H_Kc2_m2_J": ALPHA}])


def fluidisation_curve(rng: np.random.Generator) -> pd.DataFrame:
    """Porous-base-only ΔP₂ against u: a fixed-bed line up to u_mf,exp = 0.081 m/s (Table 5-2), then the bed weight."""
    g = 9.81
    area = np.pi * 0.1 ** 2 / 4
    dp_bed = M_BED0 * g / area
    u = np.round(np.concatenate([np.linspace(0.01, 0.075, 8), np.linspace(0.09, 0.24, 8)]), 4)
    dp = np.where(u < 0.081, dp_bed * u / 0.081, dp_bed + 150 * (u - 0.081))
    return pd.DataFrame({"u_m_s": u, "dp_Pa": np.round(dp + rng.normal(0, 25, len(u)), 0)})


def write(out: Path, seed: int = SEED) -> list[Path]:
    from labreduce.readers.workbook import write_workbook

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    df, _ = simulate(seed)
    w = df.copy()
    w["timestamp"] = w["timestamp"].dt.strftime("%Y-%m-%d %H:%M")
    rng = np.random.default_rng(seed + 1000)
    dest = out / "EXP1_F-CLC.xlsx"
    write_workbook(dest, {"weighings": w, "setup": setup_sheet(), "materials": materials_sheet(),
                          "fluidisation_curve": fluidisation_curve(rng)})
    return [dest]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "raw_data" / "jet"))
    ap.add_argument("--seed", type=int, default=SEED)
    a = ap.parse_args(argv)
    for p in write(Path(a.out), a.seed):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
