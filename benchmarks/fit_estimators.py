#!/usr/bin/env python
"""Monte Carlo comparison of the breakability-line estimators: OLS against FGLS (the default).

Synthetic washed F-CLC and E-CLC campaigns are drawn with the example generator's noise model (4 % relative scatter,
handling losses, 0.1 mg balance), a few hundred times; each is fitted both ways. Printed per estimator: bias and
spread of slope and b_sp relative to the truth, coverage of the 95 % intervals, and the time per fit as a ratio to
OLS measured in the same process. A chart goes to benchmarks/results/fit_estimators.png.

    python benchmarks/fit_estimators.py [--repeats 300]
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
ESTIMATORS = {"ols": ("ols", "nonrobust"), "ols_hc3": ("ols", "HC3"), "relative": ("relative", "nonrobust"),
              "relative_hc3": ("relative", "HC3")}


def campaign_xr(gen, rng, mat):
    cuts = gen.F_CUTS if mat == "F-CLC" else gen.E_CUTS
    sheets = gen.campaign(rng, mat, True, cuts, True, mat == "F-CLC", False, cuts[0])
    from labreduce.kinds.impact.reduction import reduce_impact_tables

    runs = sheets["runs"].copy()
    runs["_row"] = np.arange(2, len(runs) + 2)
    runs["cutoff_um"] = runs["cutoff_um"].astype(float)
    for c in ("velocity_m_s", "pressure_barg"):
        runs[c] = pd.to_numeric(runs[c])
    res = reduce_impact_tables(runs, sheets["materials"], sheets.get("sit_calibration"), None,
                               {"fit_weighting": "ols"})
    r = res.runs[res.runs["in_fit"]]
    return r["X_J_m2"].to_numpy(), r["R"].to_numpy(), 1e-4 / r["m_feed_g"].to_numpy()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=300)
    a = ap.parse_args(argv)
    from labreduce.kinds.impact.reduction import breakability_line

    from labreduce.cli.bench import load_generator

    gen = load_generator("impact")
    rng = np.random.default_rng(7)
    rows = []
    for mat in ("F-CLC", "E-CLC"):
        slope, b_sp, _ = gen.TRUE[(mat, True)]
        for i in range(a.repeats):
            x, y, floor = campaign_xr(gen, rng, mat)
            for est, (w, cov) in ESTIMATORS.items():
                t0 = time.perf_counter()
                line = breakability_line(x, y, floor, w, cov_type=cov)
                dt = time.perf_counter() - t0
                lo, hi = line.intercept_ci
                rows.append({"material": mat, "estimator": est, "slope_rel_err": line.slope / slope - 1,
                             "b_sp_rel_err": -line.intercept / b_sp - 1,
                             "slope_covered": line.slope_ci[0] <= slope <= line.slope_ci[1],
                             "b_sp_covered": -hi <= b_sp <= -lo, "time_s": dt})
    df = pd.DataFrame(rows)
    base = df[df.estimator == "ols"].time_s.mean()
    summ = df.groupby(["material", "estimator"]).agg(
        slope_bias=("slope_rel_err", "mean"), slope_sd=("slope_rel_err", "std"),
        b_sp_median_err=("b_sp_rel_err", "median"),
        b_sp_iqr=("b_sp_rel_err", lambda e: e.quantile(0.75) - e.quantile(0.25)),
        slope_coverage=("slope_covered", "mean"), b_sp_coverage=("b_sp_covered", "mean"),
        time_ratio_to_ols=("time_s", lambda t: t.mean() / base))
    pd.set_option("display.width", 160)
    print(f"{a.repeats} synthetic campaigns per material; relative errors against the generating values")
    print(summ.round(4).to_string())
    out = ROOT / "benchmarks" / "results"
    out.mkdir(parents=True, exist_ok=True)
    summ.to_csv(out / "fit_estimators.csv")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, mat in zip(axes, ("F-CLC", "E-CLC")):
        for est, c in (("ols", "C1"), ("relative", "C0")):
            d = df[(df.material == mat) & (df.estimator == est)]
            ax.hist(d.b_sp_rel_err, bins=40, alpha=0.5, color=c, label=f"{est}: coverage {d.b_sp_covered.mean():.2f}")
        ax.set_xlabel("relative error of b_sp [-]")
        ax.set_ylabel("campaigns [-]")
        ax.set_title(mat)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fit_estimators.png", dpi=120)
    print(f"chart: {out / 'fit_estimators.png'}")


if __name__ == "__main__":
    main()
