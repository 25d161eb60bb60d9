#!/usr/bin/env python
"""Generate the example impact campaign in raw_data/impact/ from the thesis's published fits.

The thesis prints no raw masses, so these workbooks are synthetic: true extents follow the chipping line
R = αH/K_c²·ρ_p d_p v_p² sin θ − b_sp (Eqs 3-13/3-14) with the published parameters (Table 3-3 washed F-CLC,
Table 3-4 washed E-CLC; non-washed F-CLC adds a dust offset so b_sp < 0), run-to-run scatter, handling losses
split between debris and mothers (error bands up to about 25 %, thesis Figs 3-12/3-16/3-25) and weighing
noise of a 1e-4 g balance. Fixed seed: rerunning gives byte-identical files.

    python scripts/generate_impact.py [--out raw_data/impact]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.readers.workbook import write_workbook  # the file writer only: no truth comes from labreduce

SEED = 20190301
MATERIALS = {"F-CLC": 3300.0, "E-CLC": 3000.0}
TRUE = {  # (material, washed) -> (slope m2/J, b_sp, dust offset)
    ("F-CLC", True): (2.69e-5, 2.32e-5, 0.0),
    ("E-CLC", True): (1.05e-4, 1.30e-4, 0.0),
    ("F-CLC", False): (2.69e-5, 2.32e-5, 1.5e-3),  # dust: R > 0 at X = 0
}
F_CUTS = [(355, 400), (300, 355), (250, 280), (212, 250), (180, 212)]
E_CUTS = [(212, 250), (160, 180), (125, 140)]
SPIT_V = [2, 8, 14, 20, 26]
ANGLES = [30, 45, 60]
ANGLE_V = [8, 14, 20]
SIT_P = [0.5, 1.0, 2.0, 3.0, 4.0]
BALANCE_SD_G = 5e-5  # weighing repeatability of a 0.1 mg balance
SCATTER = 0.04  # relative run-to-run scatter of the true extent
# cut-off sieve of each feed cut's lower size [µm], as printed in Tables 3-1 (F-CLC) and 3-2 (E-CLC)
CUTOFF_UM = {355: 300.0, 300: 250.0, 250: 212.0, 212: 180.0, 180: 150.0, 160: 140.0, 125: 106.0}


# The truth is computed by these short functions written from the thesis, not by labreduce's reductions, so a bug
# in the code under test cannot cancel out in the round trip (issue 22).

def representative_size(lo_um, hi_um):
    """Geometric mean of a sieve cut [µm] (the representative size that reproduces Table 3-3)."""
    return np.sqrt(float(lo_um) * float(hi_um))


def cutoff_sieve(lo_um):
    """Cut-off sieve of a feed cut: the thesis's tables (two DIN sieves below the cut's lower size, Section 3.3)."""
    return CUTOFF_UM[lo_um]


def chipping_extent(slope, b_sp, rho_p, d_p, v_p, theta):
    """R = αH/K_c² ρ_p d_p v_p² sin θ − b_sp, zero below the transition velocity (Eqs 3-13, 3-14, 4-45)."""
    return max(slope * (rho_p * d_p * v_p ** 2 * np.sin(theta)) - b_sp, 0.0)


def sit_calibration(cuts, rho):
    """A smooth pressure -> velocity calibration per cut spanning the thesis's 18-59 m/s (Fig 3-10 shape)."""
    rows = []
    for lo, hi in cuts:
        d = np.sqrt(lo * hi)
        size_factor = (377.5 / d) ** 0.15  # finer particles are accelerated more
        for p in (0.1, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0):
            v = (18.0 + 41.0 * np.sqrt((p - 0.1) / 3.9)) * size_factor
            rows.append({"feed_lo_um": lo, "feed_hi_um": hi, "pressure_barg": p, "velocity_m_s": round(float(v), 2)})
    return pd.DataFrame(rows)


def one_run(rng, run_id, mat, washed, tester, lo, hi, v, angle, impact_no, m_feed, pressure=None, dust=None):
    slope, b_sp, dust0 = TRUE[(mat, washed)]
    if dust is None:
        dust = dust0
    d = float(representative_size(lo, hi)) * 1e-6
    r_true = float(chipping_extent(slope, b_sp, MATERIALS[mat], d, v, np.deg2rad(angle))) + dust
    r_true *= max(0.0, 1 + SCATTER * rng.standard_normal())
    m_de_true = r_true * m_feed
    a, b = rng.uniform(0, 0.11, 2)  # handling losses of debris and of mothers (fractions of the debris mass)
    while True:  # a real balance never shows a gain beyond its resolution: redraw such weighings
        m_debris = round(max(m_de_true * (1 - a) + BALANCE_SD_G * rng.standard_normal(), 0.0), 4)
        m_mother = round(m_feed - m_de_true - b * m_de_true + BALANCE_SD_G * rng.standard_normal(), 4)
        if m_debris + m_mother - m_feed <= 0.9e-4:
            break
    return {"run_id": run_id, "material": mat, "washed": washed, "tester": tester, "feed_lo_um": lo,
            "feed_hi_um": hi, "cutoff_um": cutoff_sieve(lo) if tester == "SPIT" else None,
            "velocity_m_s": v if tester == "SPIT" else None, "pressure_barg": pressure,
            "angle_deg": angle, "impact_no": impact_no, "m_feed_g": round(m_feed, 4),
            "m_mother_g": m_mother, "m_debris_g": m_debris}


def fatigue_series(rng, prefix, mat, washed, lo, hi, velocities, n=6):
    """Six repeated impacts; only mothers of the previous impact are re-fed. Non-washed material sheds dust over
    the first impacts (thesis Section 3.4.1)."""
    rows = []
    for v in velocities:
        m = 6.0
        for k in range(1, n + 1):
            dust = TRUE[(mat, washed)][2] * (0.45 ** (k - 1)) if not washed else 0.0
            r = one_run(rng, f"{prefix}-v{v:02d}-i{k}", mat, washed, "SPIT", lo, hi, v, 90, k, m, dust=dust)
            rows.append(r)
            m = r["m_mother_g"]
    return rows


def campaign(rng, mat, washed, cuts, with_angles, with_sit, with_fatigue, fatigue_cut):
    tag = f"{'F' if mat == 'F-CLC' else 'E'}-{'W' if washed else 'NW'}"
    rows = []
    for lo, hi in cuts:
        for v in SPIT_V:
            for rep in (1, 2):
                rows.append(one_run(rng, f"{tag}-{lo}-v{v:02d}-r{rep}", mat, washed, "SPIT", lo, hi, v, 90, 1, 6.0))
    if with_angles:
        lo, hi = cuts[0]
        for ang in ANGLES:
            for v in ANGLE_V:
                rows.append(one_run(rng, f"{tag}-{lo}-v{v:02d}-a{ang}", mat, washed, "SPIT", lo, hi, v, ang, 1, 6.0))
    calib = None
    if with_sit:
        sit_cuts = [cuts[0], cuts[-1]]
        calib = sit_calibration(sit_cuts, MATERIALS[mat])
        for lo, hi in sit_cuts:
            for p in SIT_P:
                v = float(np.interp(p, calib[calib.feed_lo_um == lo].pressure_barg,
                                    calib[calib.feed_lo_um == lo].velocity_m_s))
                for rep in (1, 2, 3):  # three batches of 3 g per condition (thesis Section 3.3.2)
                    r = one_run(rng, f"{tag}-{lo}-SIT-p{p:g}-b{rep}", mat, washed, "SIT", lo, hi, v, 90, 1, 3.0,
                                pressure=p)
                    rows.append(r)
    if with_fatigue:
        lo, hi = fatigue_cut
        rows += fatigue_series(rng, f"{tag}-{lo}-fat", mat, washed, lo, hi, SPIT_V)
    sheets = {"runs": pd.DataFrame(rows),
              "materials": pd.DataFrame([{"material": mat, "density_kg_m3": MATERIALS[mat]}])}
    if calib is not None:
        sheets["sit_calibration"] = calib
    return sheets


def schumann_sieving(rng, run):
    """A full post-test sieving of one run: debris spread log-normally below the cut-off (Schumann plot data)."""
    lo = run["feed_lo_um"]
    sieves = [s for s in (400, 355, 300, 250, 212, 180, 150, 125, 106, 90, 75, 63, 53, 45, 38) if s <= run["feed_hi_um"]]
    m_de = run["m_debris_g"]
    rows = [{"run_id": run["run_id"], "sieve_um": float(lo), "retained_g": run["m_mother_g"]}]
    finer = [s for s in sieves if s < lo]
    # debris mass between consecutive sieves ~ (d/d_f)^2 (Schumann slope about 2 for chipping)
    edges = np.array(finer + [0.0])
    w = np.diff(-(edges / lo) ** 2.0)
    w = w / w.sum()
    for s, f in zip(edges, np.r_[w]):
        rows.append({"run_id": run["run_id"], "sieve_um": float(s), "retained_g": round(float(m_de * f), 5)})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "raw_data" / "impact"))
    a = ap.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(SEED)
    books = {
        "impact_F-CLC_washed.xlsx": campaign(rng, "F-CLC", True, F_CUTS, True, True, True, (355, 400)),
        "impact_E-CLC_washed.xlsx": campaign(rng, "E-CLC", True, E_CUTS, True, False, True, (212, 250)),
        "impact_F-CLC_nonwashed.xlsx": campaign(rng, "F-CLC", False, [F_CUTS[0], F_CUTS[2], F_CUTS[4]], False,
                                                False, True, (355, 400)),
    }
    # full sievings of a few washed F-CLC runs for the Schumann plot
    fr = books["impact_F-CLC_washed.xlsx"]["runs"]
    picks = fr[(fr.feed_lo_um == 355) & (fr.angle_deg == 90) & (fr.impact_no == 1) & fr.run_id.str.endswith("r1")]
    books["impact_F-CLC_washed.xlsx"]["sieve_analysis"] = pd.DataFrame(
        [row for _, r in picks.iterrows() for row in schumann_sieving(rng, r)])
    for name, sheets in books.items():
        write_workbook(out / name, sheets)
        print(f"wrote {out / name}: {len(sheets['runs'])} runs")


if __name__ == "__main__":
    main()
