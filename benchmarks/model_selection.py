#!/usr/bin/env python
"""What the nested-model choice costs and buys: the impact line with or without its intercept b_sp (issue 8).

Synthetic washed F-CLC campaigns (the example generator: Table 3-3 slope, 4 % relative scatter, 0.05 mg balance
noise, normal impacts only) are drawn with b_sp at 0, ½, 1, 2 and 3 times Table 3-3's 2.32e-5, a few hundred
times each. Every campaign is fitted once (FGLS, HC3 errors) and the intercept is tested three ways: the HC3 Wald
F-test (labreduce's default), the classical RSS F-test, and AICc (lower by more than 2). Printed per b_sp: how
often each keeps the intercept (at b_sp = 0 this is the false-alarm rate, ideally α = 5 %; above it, the power),
and the error of the predicted extent at a low impact energy (355-400 µm, 4 m/s, where the intercept matters most)
under the "simplest" policy against always keeping the intercept ("full"). The time of the selection is given as
a ratio to the fit alone, measured in the same process. A chart goes to model_selection.png in --out (default
benchmarks/results). With --json, stdout is one JSON document (the table as records with each column's meaning,
the settings, the paths written); the table for people and the progress bar go to stderr.

    python benchmarks/model_selection.py [--repeats 200 | --quick] [--out DIR] [--json]
                                                                     (or: labreduce bench selection)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SEED = 11
SLOPE, B_THESIS, RHO = 2.69e-5, 2.32e-5, 3300.0
MULTIPLES = (0.0, 0.5, 1.0, 2.0, 3.0)


def campaign_xr(gen, rng, b_sp):
    from labreduce.kinds.impact.reduction import reduce_impact_tables

    gen.TRUE[("F-CLC", True)] = (SLOPE, b_sp, 0.0)
    sheets = gen.campaign(rng, "F-CLC", True, gen.F_CUTS, False, False, False, None)
    runs = sheets["runs"].copy()
    runs["_row"] = np.arange(2, len(runs) + 2)
    res = reduce_impact_tables(runs, sheets["materials"], None, None, {"model_selection": "full"})
    r = res.runs[res.runs["in_fit"]]
    return r["X_J_m2"].to_numpy(), r["R"].to_numpy(), 1e-4 / r["m_feed_g"].to_numpy()


#: meaning and unit of each column of the JSON summary (one record per true b_sp)
COLUMNS = {
    "b_multiple": "true b_sp as a multiple of Table 3-3's 2.32e-5 [-]",
    "b_sp": "true intercept b_sp of R = slope X - b_sp [-]",
    "keep_hc3": "fraction of campaigns keeping the intercept, HC3 Wald F-test, alpha 0.05 (labreduce default) [-]",
    "keep_classical": "fraction keeping the intercept, classical RSS F-test, alpha 0.05 [-]",
    "keep_aicc": "fraction keeping the intercept, AICc lower by more than 2 [-]",
    "rms_rel_err_simplest": "RMS relative error of the predicted R at 4 m/s, 355-400 um, policy 'simplest' [-] "
                            "(null at b_sp where the true R is 0)",
    "rms_rel_err_full": "RMS relative error of the predicted R at 4 m/s, 355-400 um, always the intercept "
                        "('full') [-] (null where the true R is 0)",
    "n": "synthetic campaigns drawn at this b_sp [-]",
}


def main(argv=None):
    from labreduce.cli.bench import script_arguments

    ap, a = script_arguments(argv, __doc__, 200, 40, "campaigns per b_sp", ROOT / "benchmarks" / "results",
                             "chart")
    from labreduce.cli.bench import out_dir, print_doc, say_for, table_doc
    from labreduce.cli.main import progress
    from labreduce.fits.modelselect import SelectionPolicy, compare_intercept
    from labreduce.kinds.impact.reduction import breakability_line, select_breakability_line
    from labreduce.physics.impact import impact_group

    from labreduce.cli.bench import load_generator

    gen = load_generator("impact")
    saved = dict(gen.TRUE)
    say = say_for(a.json)
    dest = out_dir(ap, a.out)
    rng = np.random.default_rng(SEED)
    x_low = float(impact_group(RHO, np.sqrt(355e-6 * 400e-6), 4.0))
    rows, t_fit, t_sel = [], 0.0, 0.0
    bar = progress(total=len(MULTIPLES) * a.repeats, desc="campaigns", unit="campaign")
    try:
        for m in MULTIPLES:
            b = m * B_THESIS
            r_true = max(SLOPE * x_low - b, 0.0)
            for _ in range(a.repeats):
                bar.update(1)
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
        bar.close()
        gen.TRUE.clear()
        gen.TRUE.update(saved)
    df = pd.DataFrame(rows)
    g = df.groupby("b_multiple")
    out = pd.DataFrame({
        "keep intercept, HC3 Wald F": g["keep_hc3"].mean(), "keep, classical F": g["keep_classical"].mean(),
        "keep, AICc": g["keep_aicc"].mean(),
        "RMS rel. error R(4 m/s), simplest": g["err_simplest"].apply(lambda s: np.sqrt(np.mean(s ** 2))),
        "RMS rel. error R(4 m/s), full": g["err_full"].apply(lambda s: np.sqrt(np.mean(s ** 2)))})
    records = pd.DataFrame({"b_multiple": out.index.to_numpy(dtype=float)})
    records["b_sp"] = records["b_multiple"] * B_THESIS
    for col, src in (("keep_hc3", 0), ("keep_classical", 1), ("keep_aicc", 2), ("rms_rel_err_simplest", 3),
                     ("rms_rel_err_full", 4)):
        records[col] = out.iloc[:, src].to_numpy()
    records["n"] = g.size().to_numpy()
    out.index = [f"{m:g} × 2.32e-5" for m in out.index]
    pd.set_option("display.width", 160)
    say(out.round(3).to_string())
    say(f"selection time / fit time: {t_sel / t_fit:.2f} (same process, {len(df)} campaigns)")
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
    fig.savefig(dest / "model_selection.png", dpi=120)
    plt.close(fig)
    say(f"chart: {dest / 'model_selection.png'}")
    if a.json:
        print_doc({"benchmark": "selection", "script": "benchmarks/model_selection.py",
                   "description": __doc__.splitlines()[0],
                   "settings": {"repeats": a.repeats, "quick": a.quick, "seed": SEED, "alpha": 0.05,
                                "slope": SLOPE, "b_sp_table_3_3": B_THESIS, "rho_p_kg_m3": RHO,
                                "low_energy_point": {"size_um": [355, 400], "u_m_s": 4.0, "X_J_m2": x_low}},
                   "summary": table_doc(records, COLUMNS),
                   "selection_time_per_fit_time": t_sel / t_fit,
                   "written": [str(dest / "model_selection.png")]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
