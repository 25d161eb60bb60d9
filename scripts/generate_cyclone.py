#!/usr/bin/env python
"""Generate the example cyclone campaign raw_data/cyclone/ (thesis Table 4-1 test matrix).

Mean extent per pass from the cyclone correlation with the Table 6-4 constants (c_cyc = 1.67e-6 kg s/m²,
b_cyc = 4.95e-5, αH/K_c² = 2.69e-5 m²/J; exponents u³ d_p⁻¹ μ^−0.2 of Eq 4-3), a linear decline over 20
passes, handling losses, filter gain, and masses rounded to the 1e-4 g balance; the 12 m/s tests at the balance
resolution as the thesis observed. Fixed seed, so reruns give the same numbers. See :func:`synthetic_campaign`
for the model (tests and benchmarks load this file with ``labreduce.cli.bench.load_generator("cyclone")``).

    python scripts/generate_cyclone.py [--out raw_data/cyclone] [--seed 4] [--model line|power]
                                       [--c-cyc 1.67e-6] [--b-cyc 4.95e-5]

--b-cyc 0 generates a campaign from the line through the origin (the nested model of the unification line's
intercept test; benchmarks/cyclone_unification.py draws such campaigns in memory).
"""
import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce.core.io import write_csv
from labreduce.readers.workbook import write_workbook  # the file writer only: no truth comes from labreduce

# The truth is computed by the short functions below, written from the thesis and not imported from labreduce's
# reductions or physics, so a bug in the code under test cannot cancel out in the round trip (issue 22).

#: the Stairmand cyclone of Table 6-4 [m]
TABLE_6_4_GEOMETRY = {"a_cyc_m": 0.02, "b_cyc_m": 0.01, "d_cyc_m": 0.04, "d_rec_m": 0.01, "d_VF_m": 0.02,
                      "h_body_m": 0.08, "h_VF_m": 0.03, "h_tot_m": 0.16, "L_inlet_m": 0.35}
#: the experimental power indices of Table 4-2 (u, μ, d_p)
THESIS_EXPONENTS = {"u": 2.75, "mu": -0.21, "d": -0.87}
#: cut-off sieve of each feed cut's lower size [µm] (Table 3-1: two DIN sieves below the cut)
CUTOFF_UM = {355: 300.0, 300: 250.0, 250: 212.0, 212: 180.0, 180: 150.0}


def gas_density(T_K, P_Pa):
    """Ideal-gas density of air, ρ = P M/(R T) [kg/m³], M = 0.0289647 kg/mol, R = 8.314462618 J/(mol K)."""
    return np.asarray(P_Pa, float) * 0.0289647 / (8.314462618 * np.asarray(T_K, float))


def representative_size(lo_um, hi_um):
    """Arithmetic mean of a sieve cut [µm]."""
    return 0.5 * (float(lo_um) + float(hi_um))


def cutoff_sieve(lo_um):
    """Cut-off sieve of a feed cut [µm] (Table 3-1)."""
    return CUTOFF_UM[lo_um]


def lumped_group(u, d_p, mu, breakability):
    """X = αH/K_c² u³/(d_p μ^0.2) [m²/(kg s)] (Eq 4-3, Fig 4-13; SI, d_p in m)."""
    return breakability * np.asarray(u, float) ** 3 / (np.asarray(d_p, float) * np.asarray(mu, float) ** 0.2)


TABLE_4_1 = {
    "velocity_loading": {"cut": (355, 400), "u": (12, 16, 20, 24), "mu": (0.1, 0.3, 0.6, 1.0)},
    "size": {"cuts": ((300, 355), (250, 280), (212, 250), (180, 212)), "u": 20, "mu": 0.1},
}


def model_mean_R(u, d_p, mu, model="line", c_cyc=1.67e-6, b_cyc=4.95e-5, breakability=2.69e-5,
                 exponents=None):
    """Mean extent per pass the synthetic campaign is generated from.

    ``model="line"``: R = c_cyc X − b_cyc (Eq 4-3 with its fitted constant term, Table 6-4 values).
    ``model="power"``: R = R_ref (u/20)^e_u (μ/0.1)^e_μ (d_p/377.5 µm)^e_d with the Table 4-2 indices, anchored to
    the line model at 20 m/s, μ = 0.1, 377.5 µm. SI inputs (d_p in m).
    """
    line = lambda uu, dd, mm: c_cyc * lumped_group(uu, dd, mm, breakability) - b_cyc  # noqa: E731
    if model == "line":
        return line(np.asarray(u, float), np.asarray(d_p, float), np.asarray(mu, float))
    if model == "power":
        e = dict(THESIS_EXPONENTS, **(exponents or {}))
        ref = line(20.0, 377.5e-6, 0.1)
        return (ref * (np.asarray(u, float) / 20.0) ** e["u"] * (np.asarray(mu, float) / 0.1) ** e["mu"]
                * (np.asarray(d_p, float) / 377.5e-6) ** e["d"])
    raise ValueError(f"unknown model '{model}' (line, power)")


def synthetic_campaign(seed: int = 4, model: str = "line", n_passes: int = 20, m_charge_g: float = 15.0,
                       resolution_g: float = 1e-4, sigma_condition: float = 0.06, sigma_pass: float = 0.08,
                       undetectable_below_m_s: float = 14.0, noise: bool = True, extension: bool = True,
                       c_cyc: float = 1.67e-6, b_cyc: float = 4.95e-5) -> dict:
    """The Table 4-1 cyclone campaign, generated from known parameters.

    Parameters
    ----------
    seed : int
        Seed of the random generator (numpy PCG64).
    model : str
        "line" (Eq 4-3 with c_cyc = 1.67e-6, b_cyc = 4.95e-5, αH/K_c² = 2.69e-5) or "power" (Table 4-2 indices).
    n_passes, m_charge_g, resolution_g
        20 passes of a 15 g charge, balance resolution 1e-4 g (thesis §4.2.3).
    sigma_condition, sigma_pass : float
        Log-normal scatter of a test's mean R about the model, and of each pass about the test's trend line.
    undetectable_below_m_s : float
        Tests below this gas velocity get debris at the balance resolution, as the thesis observed at 12 m/s
        (Eq 4-3 with the Table 6-4 constants would predict R ≈ 3e-4 there; see docs/decisions.md).
    noise : bool
        False gives the exact model means (no scatter, no rounding): the oracle of the round-trip tests.
    extension : bool
        Run 355-400 µm at 20 m/s, μ 0.1 to 40 passes with the walls cleaned before pass 21 (thesis Fig 4-8).
    c_cyc, b_cyc : float
        Slope [kg s/m²] and intercept magnitude [-] of the generating line (Table 6-4 values by default, which
        the example campaign uses); ``b_cyc=0`` generates the nested line through the origin (model-selection
        tests).

    Returns
    -------
    dict
        ``{"workbooks": {name: {sheet: DataFrame}}, "truth": DataFrame}``; truth has per test the model mean R,
        the realised mean R (before weighing) and the true trend per pass.

    Notes
    -----
    Per pass n the extent follows a linear decline over passes, R_n = R_c (1 + k (n̄ − n)/(n̄ − 1)) with k rising
    with velocity and loading (thesis §4.2.4.1 and Ch.7), times log-normal scatter. A handling loss of 30-90 % of
    the pass's attrition is split evenly between mother and debris sides, so that (R⁻ + R⁺)/2 is the model R and
    R⁻, R⁺ differ widely, as the thesis found; 10-30 % of the debris is on the filter. Every mass is rounded to
    the balance resolution, and each pass is fed the previous pass's mother mass.
    """
    rng = np.random.default_rng(seed)
    tests = []
    lo, hi = TABLE_4_1["velocity_loading"]["cut"]
    for u in TABLE_4_1["velocity_loading"]["u"]:
        for mu in TABLE_4_1["velocity_loading"]["mu"]:
            tests.append(("velocity_loading_355-400", lo, hi, float(u), float(mu)))
    for lo2, hi2 in TABLE_4_1["size"]["cuts"]:
        tests.append(("size_series_20ms", lo2, hi2, float(TABLE_4_1["size"]["u"]), float(TABLE_4_1["size"]["mu"])))
    a, b = TABLE_6_4_GEOMETRY["a_cyc_m"], TABLE_6_4_GEOMETRY["b_cyc_m"]
    books: dict[str, dict[str, list]] = {}
    truth = []
    nbar = (n_passes + 1) / 2
    for book, lo, hi, u, mu in tests:
        tid = f"F-{lo}-{hi}-u{u:g}-mu{mu:g}"
        d = float(representative_size(lo, hi)) * 1e-6
        T_C = float(np.round(rng.uniform(18.5, 22.5), 1)) if noise else 20.0
        rho = float(gas_density(T_C + 273.15, 101325.0))
        Q = u * a * b
        ms = mu * rho * Q * 1e3  # g/s
        Rm = float(model_mean_R(u, d, mu, model, c_cyc=c_cyc, b_cyc=b_cyc))
        detectable = u >= undetectable_below_m_s
        Rc = Rm * (float(np.exp(rng.normal(0, sigma_condition))) if noise else 1.0)
        k = 0.2 + 0.1 * (u - 16) / 8 + 0.05 * (mu - 0.1) / 0.9 + (rng.uniform(-0.03, 0.03) if noise else 0.0)
        rows = []
        mf = float(np.round(m_charge_g + (rng.uniform(-0.002, 0.002) if noise else 0.0), 4))
        Rs = []
        # the thesis's extension test (Fig 4-8): 355-400 µm at 20 m/s, μ 0.1 run to 40 passes, the walls cleaned
        # of fines before pass 21, after which the decline repeats
        extended = extension and book.startswith("velocity_loading") and u == 20.0 and mu == 0.1
        for n in range(1, (2 if extended else 1) * n_passes + 1):
            n_seg = (n - 1) % n_passes + 1
            Rn = Rc * (1 + k * (nbar - n_seg) / (nbar - 1))
            if noise:
                Rn *= float(np.exp(rng.normal(0, sigma_pass)))
            if detectable:
                loss = (rng.uniform(0.3, 0.9) if noise else 0.6) * Rn * mf
                deb = Rn * mf - loss / 2
                mother = mf * (1 - Rn) - loss / 2
            else:
                deb = float(rng.choice([0.0, resolution_g])) if noise else resolution_g
                loss = float(rng.uniform(5, 20) * resolution_g) if noise else 10 * resolution_g
                mother = mf - deb - loss
            ffrac = rng.uniform(0.1, 0.3) if noise else 0.2
            filt, sieve = deb * ffrac, deb * (1 - ffrac)
            if noise:
                mother, sieve, filt = (float(np.round(x / resolution_g) * resolution_g) for x in (mother, sieve, filt))
                mother, sieve, filt = round(mother, 4), round(sieve, 4), round(filt, 4)
            rows.append({"test_id": tid, "pass_no": n, "m_feed_g": mf, "m_mother_g": mother, "m_debris_g": sieve,
                         "filter_gain_g": filt, "wall_cleaned": n_seg == 1 and n > 1})
            Rs.append(Rn)
            mf = mother
        bk = books.setdefault(book, {"conditions": [], "passes": []})
        cond = {"test_id": tid, "material": "F-CLC", "feed_lo_um": lo, "feed_hi_um": hi,
                "cutoff_um": cutoff_sieve(lo), "gas_velocity_m_s": u, "solids_loading": mu,
                "gas_flow_m3_s": float(f"{Q:.4g}"), "solids_rate_g_s": float(f"{ms:.4g}"), "T_C": T_C,
                "P_Pa": 101325.0}
        if book == "size_series_20ms":  # the lab records flows; let the reduction compute u and μ here
            cond["gas_velocity_m_s"] = None
            cond["solids_loading"] = None
        bk["conditions"].append(cond)
        bk["passes"] += rows
        truth.append({"test_id": tid, "d_um": d * 1e6, "gas_velocity_m_s": u, "solids_loading": mu,
                      "R_model": Rm, "R_condition": Rc, "R_realised_mean": float(np.mean(Rs)),
                      "trend_per_pass": -k * Rc / (nbar - 1), "detectable": detectable})
    out = {}
    for name, bk in books.items():
        sheets = {"conditions": pd.DataFrame(bk["conditions"]), "passes": pd.DataFrame(bk["passes"]),
                  "cyclone": pd.DataFrame([TABLE_6_4_GEOMETRY]),
                  "settings": pd.DataFrame([{"setting": "balance_resolution_g", "value": str(resolution_g)}])}
        out[name] = sheets
    # Schumann data (illustrative; the thesis shows Fig 4-10 only): Gates-Gaudin-Schuhmann debris below the
    # cut-off, slopes 1.0 (cyclone) and 1.1 (single particle), scaled by the extent, on the sieve series.
    sizes = [300, 250, 212, 180, 150, 106, 75, 53, 38, 25]
    sch = []
    r_cyc = float(model_mean_R(24.0, 377.5e-6, 0.1, model, c_cyc=c_cyc, b_cyc=b_cyc))
    r_sp = 2.69e-5 * 3300 * 377.5e-6 * 26.0 ** 2 - 2.32e-5  # Eq 3-13, normal impact at 26 m/s
    for series, source, r, m in (("cyclone 355-400 µm, 24 m/s, μ 0.1", "cyclone", r_cyc, 1.0),
                                 ("single particle 355-400 µm, 26 m/s normal", "single_particle", r_sp, 1.1)):
        for s in sizes:
            F = 100 * r * (s / 300.0) ** m * (float(np.exp(rng.normal(0, 0.03))) if noise else 1.0)
            sch.append({"series": series, "source": source, "d_um": s, "cum_undersize_pct": float(f"{F:.4g}"),
                        "d_feed_um": 355})
    out["velocity_loading_355-400"]["schumann"] = pd.DataFrame(sch)
    return {"workbooks": out, "truth": pd.DataFrame(truth)}


def write_synthetic_campaign(dest: Path, fmt: str = "xlsx", **kw) -> list[Path]:
    """Write :func:`synthetic_campaign` into ``dest``: one ``.xlsx`` per workbook (``fmt="xlsx"``) or one folder of
    sheet CSVs per workbook (``fmt="csv"``)."""
    camp = synthetic_campaign(**kw)
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    if fmt == "xlsx":
        return [write_workbook(dest / f"{name}.xlsx", sheets) for name, sheets in camp["workbooks"].items()]
    if fmt == "csv":
        out = []
        for name, sheets in camp["workbooks"].items():
            for sheet, df in sheets.items():
                write_csv(dest / name / f"{sheet}.csv", df)
            out.append(dest / name)
        return out
    raise ValueError(f"unknown format '{fmt}' (xlsx, csv)")



def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "raw_data" / "cyclone"))
    p.add_argument("--seed", type=int, default=4)
    p.add_argument("--model", choices=("line", "power"), default="line")
    p.add_argument("--c-cyc", type=float, default=1.67e-6, help="slope of the generating line [kg s/m²] (Table 6-4)")
    p.add_argument("--b-cyc", type=float, default=4.95e-5, help="intercept magnitude of the generating line [-] "
                   "(Table 6-4; 0: the line through the origin)")
    a = p.parse_args()
    for f in write_synthetic_campaign(Path(a.out), seed=a.seed, model=a.model, c_cyc=a.c_cyc, b_cyc=a.b_cyc):
        print(f"wrote {f}")


if __name__ == "__main__":
    main()
