#!/usr/bin/env python
"""What the nested-model choice costs and buys: the impact line with or without its intercept b_sp (issue 8).

Synthetic washed F-CLC campaigns (the example generator: Table 3-3 slope, 4 % relative scatter, 0.05 mg balance
noise, normal impacts only) are drawn with b_sp at 0, ½, 1, 2 and 3 times Table 3-3's 2.32e-5, a few hundred
times each. Every campaign is fitted once (FGLS, HC3 errors) and the intercept is tested three ways: the HC3 Wald
F-test (labreduce's default), the classical RSS F-test, and AICc (lower by more than 2). Printed per b_sp: how
often each keeps the intercept (at b_sp = 0 this is the false-alarm rate, ideally α = 5 %; above it, the power),
and the error of the predicted extent at a low impact energy (355-400 µm, 4 m/s, where the intercept matters most)
under the "simplest" policy against always keeping the intercept ("full"). The time of the selection is given as
a ratio to the fit alone, measured in the same process. A chart goes to benchmarks/results/model_selection.png.

    python benchmarks/model_selection.py [--repeats 200 | --quick]     (or: labreduce bench selection)
"""
from __future__ import annotations

import argparse
import importlib.util
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
SLOPE, B_THESIS, RHO = 2.69e-5, 2.32e-5, 3300.0
MULTIPLES = (0.0, 0.5, 1.0, 2.0, 3.0)


def _generator():
    spec = importlib.util.spec_from_file_location("generate_impact", ROOT / "scripts" / "generate_impact.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def campaign_xr(gen, rng, b_sp):
    from labreduce.reductions.impact import reduce_impact_tables

    gen.TRUE[("F-CLC", True)] = (SLOPE, b_sp, 0.0)
    sheets = gen.campaign(rng, "F-CLC", True, gen.F_CUTS, False, False, False, None)
    runs = sheets["runs"].copy()
    runs["_row"] = np.arange(2, len(runs) + 2)
    res = reduce_impact_tables(runs, sheets["materials"], None, None, {"model_selection": "full"})
    r = res.runs[res.runs["in_fit"]]
    return r["X_J_m2"].to_numpy(), r["R"].to_numpy(), 1e-4 / r["m_feed_g"].to_numpy()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="40 repeats per b_sp")
    a = ap.parse_args(argv)
    if a.quick:
        a.repeats = 40
    from labreduce.modelselect import SelectionPolicy, compare_intercept
    from labreduce.reductions.impact import breakability_line, impact_group, select_breakability_line

    gen = _generator()
    saved = dict(gen.TRUE)
    rng = np.random.default_rng(11)
    x_low = float(impact_group(RHO, np.sqrt(355e-6 * 400e-6), 4.0))
    rows, t_fit, t_sel = [], 0.0, 0.0
    try:
        for m in MULTIPLES:
            b = m * B_THESIS
            r_true = max(SLOPE * x_low - b, 0.0)
            for _ in range(a.repeats):
                X, R, floor = campaign_xr(gen, rng, b)
                t0 = time.perf_counter()
                line = breakability_line(X, R, floor)
                t1 = time.perf_counter()
                used, full, cmp = select_breakability_line(line, SelectionPolicy())
                t2 = time.perf_counter()
                t_fit += t1 - t0
                t_sel += t2 - t1
                classical = compare_intercept(line.x, line.y, weights=line.weights)
                aicc = compare_intercept(line.x, line.y, weights=line.weights, criterion="aicc")
                rows.append({"b_multiple": m, "keep_hc3": not cmp.keeps_simple,
                             "keep_classical": not classical.keeps_simple, "keep_aicc": not aicc.keeps_simple,
                             "err_simplest": float(used.predict(x_low)) / r_true - 1 if r_true else np.nan,
                             "err_full": float(full.predict(x_low)) / r_true - 1 if r_true else np.nan})
    finally:
        gen.TRUE.clear()
        gen.TRUE.update(saved)
    df = pd.DataFrame(rows)
    g = df.groupby("b_multiple")
    out = pd.DataFrame({
        "keep intercept, HC3 Wald F": g["keep_hc3"].mean(), "keep, classical F": g["keep_classical"].mean(),
        "keep, AICc": g["keep_aicc"].mean(),
        "RMS rel. error R(4 m/s), simplest": g["err_simplest"].apply(lambda s: np.sqrt(np.mean(s ** 2))),
        "RMS rel. error R(4 m/s), full": g["err_full"].apply(lambda s: np.sqrt(np.mean(s ** 2)))})
    out.index = [f"{m:g} × 2.32e-5" for m in out.index]
    pd.set_option("display.width", 160)
    print(out.round(3).to_string())
    print(f"selection time / fit time: {t_sel / t_fit:.2f} (same process, {len(df)} campaigns)")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    xm = np.array(MULTIPLES)
    for col, lab in (("keep_hc3", "HC3 Wald F (default)"), ("keep_classical", "classical F"), ("keep_aicc", "AICc")):
        ax1.plot(xm, g[col].mean().to_numpy(), "o-", label=lab)
    ax1.axhline(0.05, color="grey", ls=":", label="α = 0.05")
    ax1.set_xlabel("true b_sp / Table 3-3 value")
    ax1.set_ylabel("fraction of campaigns keeping b_sp")
    ax1.legend()
    ax2.plot(xm[1:], out.iloc[1:, 3].to_numpy() * 100, "o-", label="simplest (default)")
    ax2.plot(xm[1:], out.iloc[1:, 4].to_numpy() * 100, "s--", label="always intercept (full)")
    ax2.set_xlabel("true b_sp / Table 3-3 value")
    ax2.set_ylabel("RMS error of R at 4 m/s, 355-400 µm [%]")
    ax2.legend()
    fig.tight_layout()
    dest = ROOT / "benchmarks" / "results"
    dest.mkdir(parents=True, exist_ok=True)
    fig.savefig(dest / "model_selection.png", dpi=120)
    print(f"chart: {dest / 'model_selection.png'}")


if __name__ == "__main__":
    main()
