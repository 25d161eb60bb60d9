#!/usr/bin/env python
"""Which estimator should fit the cyclone unification line R = c_cyc X − b_cyc (Eq 4-3, Fig 4-13)?

Synthetic campaigns of the Table 4-1 matrix (``synthetic_campaign`` of ``scripts/generate_cyclone.py``, the generator of
raw_data/cyclone/: c_cyc = 1.67e-6 kg s/m², 6 % log-normal scatter per test, 8 % per pass about a linear decline,
masses rounded to 1e-4 g, the 12 m/s tests at the balance resolution) are drawn with b_cyc = 0, the generating
4.95e-5 (Table 6-4) and twice it, a few hundred times each, and reduced to the per-test means R_mean and their SEs
with the reduction's own functions (``pass_extents``, ``summarise_conditions``). Every campaign's 16 means are then
fitted by each estimator of ``labreduce.kinds.cyclone.reduction.unification_line``:

* ``ols`` (the thesis; textbook errors, or HC3),
* ``passes``: WLS with weights 1/SE² of each test's mean over its passes (textbook or HC3 errors),
* ``relative``: FGLS for var(R) = s₀² + c²R̂² (``labreduce.fits.linear.fgls_relative_scatter``; HC3 or textbook).

Printed per estimator and b_cyc: bias of c_cyc and b_cyc (full line, % of the truth; b_cyc in units of 4.95e-5),
coverage of their 95 % intervals, how often the intercept test (``compare_intercept`` with the estimator's
weights and errors: the HC3 Wald F-test when robust) rejects b_cyc = 0 (size at b = 0, power above), the coverage
of c_cyc by the line the default ``model_selection=simplest`` policy keeps, and the time per fit + test as a ratio
to OLS in the same process. A CSV and a chart go to cyclone_unification.{csv,png} (``_quick`` with --quick) in
--out (default benchmarks/results). With --json, stdout is one JSON document (the table as records with each
column's meaning, the settings, the paths written); the table for people and the progress bar go to stderr.

    python benchmarks/cyclone_unification.py [--repeats 300 | --quick] [--out DIR] [--json]
                                                                     (or: labreduce bench cyclone-line)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

C_CYC, B_CYC, ALPHA_H = 1.67e-6, 4.95e-5, 2.69e-5
MULTIPLES = (0.0, 1.0, 2.0)
ESTIMATORS = (("ols", "nonrobust"), ("ols", "HC3"), ("passes", "nonrobust"), ("passes", "HC3"),
              ("relative", "nonrobust"), ("relative", "HC3"))


def campaign_means(seed: int, b_cyc: float) -> pd.DataFrame:
    """Per-test R_mean, R_mean_se, u, μ, d_p of one synthetic campaign, as the reduction computes them."""
    from labreduce.cli.bench import load_generator
    from labreduce.kinds.cyclone.reduction import pass_extents, summarise_conditions

    camp = load_generator("cyclone").synthetic_campaign(seed=seed, b_cyc=b_cyc)
    parts = []
    for sheets in camp["workbooks"].values():
        p = sheets["passes"].copy()
        e = pass_extents(p.m_feed_g, p.m_mother_g, p.m_debris_g, p.filter_gain_g, 1e-4)
        for k in ("R", "R_minus", "R_plus"):
            p[k] = e[k]
        p["excluded"] = e["at_resolution"]
        p["segment"] = p.groupby("test_id")["wall_cleaned"].cumsum().astype(int)
        parts.append(p)
    passes = pd.concat(parts, ignore_index=True)
    conds = camp["truth"][["test_id", "d_um", "gas_velocity_m_s", "solids_loading"]]
    summary, _ = summarise_conditions(passes, conds)
    return summary[summary["in_fits"]].reset_index(drop=True)


def fit_and_test(m: pd.DataFrame, weighting: str, cov_type: str, floor: float, policy):
    from labreduce.kinds.cyclone.reduction import select_unification, unification_fit

    full = unification_fit(m.R_mean, m.gas_velocity_m_s, m.d_um * 1e-6, m.solids_loading, ALPHA_H,
                           weighting=weighting, cov_type=cov_type, R_se=m.R_mean_se, r_floor=floor)
    kept = select_unification(full, policy)
    return full, kept


SEED0 = 10_000  # campaign i of every b_cyc is synthetic_campaign(seed=SEED0 + i)

#: meaning and unit of each column of the summary (one row per b_cyc and estimator)
COLUMNS = {
    "b_multiple": "true b_cyc as a multiple of the generating 4.95e-5 (Table 6-4) [-]",
    "estimator": "weighting/errors of the unification-line fit (ols | passes | relative) / (nonrobust | HC3)",
    "n": "synthetic campaigns [-]",
    "c_bias_pct": "bias of c_cyc of the full line, % of the true 1.67e-6 kg s/m^2 [%]",
    "c_rmse_pct": "RMS error of c_cyc of the full line, % of the truth [%]",
    "b_bias_per_Bthesis": "bias of b_cyc of the full line, in units of 4.95e-5 [-]",
    "b_rmse_per_Bthesis": "RMS error of b_cyc of the full line, in units of 4.95e-5 [-]",
    "c_coverage": "fraction of 95 % intervals of c_cyc (full line) containing the truth [-]",
    "b_coverage": "fraction of 95 % intervals of b_cyc (full line) containing the truth [-]",
    "reject_rate": "fraction rejecting b_cyc = 0, alpha 0.05 (size at b = 0, power above) [-]",
    "kept_c_bias_pct": "bias of c_cyc of the line the 'simplest' policy keeps, % of the truth [%]",
    "kept_c_coverage": "coverage of c_cyc by the kept line's 95 % interval [-]",
    "time_ratio_to_ols": "mean time per fit + intercept test over that of ols/nonrobust, same process [-]",
}


def run(repeats: int, seed0: int = SEED0, progress=None) -> pd.DataFrame:
    from labreduce.fits.modelselect import SelectionPolicy

    policy = SelectionPolicy()
    floor = 1e-4 / 15.0 / np.sqrt(20.0)  # balance resolution over the charge, over √(passes): the reduction's
    rows = []
    bar = progress(total=len(MULTIPLES) * repeats, desc="campaigns", unit="campaign") if progress else None
    for mult in MULTIPLES:
        b = mult * B_CYC
        for i in range(repeats):
            if bar is not None:
                bar.update(1)
            m = campaign_means(seed0 + i, b)
            for w, cov in ESTIMATORS:
                t = time.perf_counter()
                full, kept = fit_and_test(m, w, cov, floor, policy)
                dt = time.perf_counter() - t
                rows.append({"b_multiple": mult, "seed": seed0 + i, "estimator": f"{w}/{cov}", "time_s": dt,
                             "c": full.c_cyc, "b": full.b_cyc,
                             "c_cover": full.c_cyc_ci[0] <= C_CYC <= full.c_cyc_ci[1],
                             "b_cover": full.b_cyc_ci[0] <= b <= full.b_cyc_ci[1],
                             "reject": not kept.through_origin, "p": full.selection.p_value,
                             "kept_c": kept.c_cyc,
                             "kept_c_cover": kept.c_cyc_ci[0] <= C_CYC <= kept.c_cyc_ci[1]})
    if bar is not None:
        bar.close()
    return pd.DataFrame(rows)


def summarise(df: pd.DataFrame) -> pd.DataFrame:
    t_ols = df[df["estimator"] == "ols/nonrobust"]["time_s"].mean()
    out = []
    for (mult, est), g in df.groupby(["b_multiple", "estimator"], sort=False):
        b = mult * B_CYC
        n = len(g)
        out.append({"b_multiple": mult, "estimator": est, "n": n,
                    "c_bias_pct": 100 * (g["c"].mean() / C_CYC - 1),
                    "c_rmse_pct": 100 * np.sqrt(np.mean((g["c"] / C_CYC - 1) ** 2)),
                    "b_bias_per_Bthesis": (g["b"].mean() - b) / B_CYC,
                    "b_rmse_per_Bthesis": np.sqrt(np.mean((g["b"] - b) ** 2)) / B_CYC,
                    "c_coverage": g["c_cover"].mean(), "b_coverage": g["b_cover"].mean(),
                    "reject_rate": g["reject"].mean(),
                    "kept_c_bias_pct": 100 * (g["kept_c"].mean() / C_CYC - 1),
                    "kept_c_coverage": g["kept_c_cover"].mean(),
                    "time_ratio_to_ols": g["time_s"].mean() / t_ols})
    return pd.DataFrame(out)


def chart(s: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ests = list(dict.fromkeys(s["estimator"]))
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.8))
    panels = (("c_coverage", "coverage of c_cyc (full line)"), ("b_coverage", "coverage of b_cyc (full line)"),
              ("reject_rate", "rejection rate of b_cyc = 0"), ("kept_c_coverage", "coverage of c_cyc (kept line)"))
    width = 0.8 / len(ests)
    for ax, (col, title) in zip(axes, panels):
        for j, e in enumerate(ests):
            g = s[s["estimator"] == e]
            ax.bar(np.arange(len(MULTIPLES)) + (j - len(ests) / 2 + 0.5) * width, g[col], width, label=e)
        ax.axhline(0.95 if col != "reject_rate" else 0.05, color="k", lw=0.8, ls="--")
        ax.set_xticks(range(len(MULTIPLES)), [f"b = {m:g}×4.95e-5" for m in MULTIPLES], fontsize=7)
        ax.set_ylim(0, 1.02)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    axes[0].legend(fontsize=6.5, loc="lower left")
    fig.suptitle(f"Cyclone unification line: estimators over {int(s['n'].iloc[0])} synthetic campaigns per b_cyc "
                 "(dashed: nominal 95 % / α = 5 %)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None):
    from labreduce.cli.bench import script_arguments

    ap, a = script_arguments(argv, __doc__, 300, 40, "campaigns per b_cyc", ROOT / "benchmarks" / "results",
                             "CSV and chart")
    from labreduce.cli.bench import out_dir, print_doc, say_for, table_doc
    from labreduce.cli.main import progress

    say = say_for(a.json)
    out = out_dir(ap, a.out)
    t0 = time.perf_counter()
    df = run(a.repeats, progress=progress)
    s = summarise(df)
    tag = "_quick" if a.quick else ""
    written = [out / f"cyclone_unification{tag}.csv", out / f"cyclone_unification{tag}.png"]
    s.to_csv(written[0], index=False)
    chart(s, written[1])
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        say(s.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    say(f"{a.repeats} campaigns per b_cyc, {time.perf_counter() - t0:.0f} s; "
        f"wrote {written[0]} and .png")
    if a.json:
        print_doc({"benchmark": "cyclone-line", "script": "benchmarks/cyclone_unification.py",
                   "description": __doc__.splitlines()[0],
                   "settings": {"repeats": a.repeats, "quick": a.quick, "seed": SEED0,
                                "seeds": f"synthetic_campaign(seed={SEED0} + i), i < repeats, for every b_cyc",
                                "alpha": 0.05, "c_cyc_kg_s_m2": C_CYC, "b_cyc_table_6_4": B_CYC,
                                "b_multiples": list(MULTIPLES),
                                "estimators": [f"{w}/{c}" for w, c in ESTIMATORS]},
                   "summary": table_doc(s, COLUMNS),
                   "written": [str(p) for p in written]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
