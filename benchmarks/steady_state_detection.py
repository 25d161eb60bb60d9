#!/usr/bin/env python
"""Monte Carlo of the thesis's steady-state criterion (§5.3, Eq 5-14: e < 15 % for two consecutive values).

What does the arbitrary 15 % buy? Segments of a jet campaign are simulated with the example generator's model
(scripts/generate_jet.py): a steady rate Ṙ plus a decaying transient of fines (excess e0·exp(−t/τ), released
erratically: log-normal scatter σ = 0.5 of each interval's excess), weighed twice a day (intervals of ~9.5 h and
~14.5 h) with a reading scatter chosen so that the relative noise of one interval's rate is the swept level. The
truth: an interval is steady once the transient excess is below 5 % of Ṙ (the generator's own definition).

For each noise level and threshold (count = 2, the thesis reading), over many segments:

* false "steady": the criterion declares steady state at an interval still in the transient (excess > 5 %);
* missed: the segment has at least three steady intervals but the criterion never declares steady state;
* rate error: median relative error of the window-mean rate (from the declared start to the segment end).

    python benchmarks/steady_state_detection.py [--repeats 400] [--quick] [--out DIR] [--json]
                                                                     (or: labreduce bench steady)

Writes steady_state_detection.csv and .png into --out (default benchmarks/results); prints the table. With --json,
stdout is one JSON document (the table as records with each column's meaning, the settings, the verdict, the
paths written); the table for people and the progress bar go to stderr.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from labreduce.kinds.jet.steady import steady_state_window  # noqa: E402

DAY = 86400.0
R_SS = 5.0e-9  # s⁻¹, a mid-range jet rate of the example campaign (Ṙ_bb + Ṙ_jet at 42.5 m/s, 5 mm)
M_BED = 3.2  # kg
SIGMA_BURST = 0.5
STEADY_EXCESS = 0.05
#: (name, days, e0/Ṙ, τ [days]) of the generator's transients (jet start; porous-base conditioning after a jet)
SCENARIOS = [("jet segment", 5, 1.5, 0.4), ("conditioning", 3, 1.0, 0.35), ("first loading", 16, 12.0, 2.2)]
NOISE = (0.02, 0.05, 0.10, 0.15, 0.20, 0.30)
THRESHOLDS = (5.0, 10.0, 15.0, 20.0, 30.0)
DRIFT = 15.0  # labreduce's default drift limit of the jet kind (drift_limit_percent)
SEED = 2024

#: meaning and unit of each column of the summary (one row per scenario, noise level and rule)
COLUMNS = {
    "scenario": "transient simulated (jet segment | conditioning | first loading; e0/R and tau of the generator)",
    "noise_percent": "relative noise of one interval's rate [%]",
    "threshold_percent": "steady-state threshold on e (Eq 5-14), two consecutive values [%]",
    "rule": "thesis criterion alone, or with labreduce's drift limit",
    "declared_rate": "fraction of segments in which steady state is declared [-]",
    "false_steady_rate": "fraction of declared segments declared while the transient excess was above 5 % [-]",
    "missed_rate": "fraction of segments with at least three steady intervals where none is declared [-]",
    "median_rate_error_percent": "median relative error of the window-mean rate [%]",
    "rate_error_iqr_percent": "interquartile range of that relative error [%]",
    "repeats": "simulated segments in this cell [-]",
}


def interval_edges(rng, days: int) -> np.ndarray:
    """Weighing times [s] from the segment start: 08:30 and 18:00 each day, ±30 min (first at 0)."""
    t = [0.0]
    for k in range(days):
        for h in (9.5, 24.0):
            t.append(k * DAY + h * 3600.0 + (rng.uniform(-1800, 1800) if not (k == days - 1 and h == 24.0) else 0))
    return np.array(t)


def simulate_segment(rng, days: int, e0: float, tau_d: float, noise: float):
    """Rates of one segment and the truth per interval (steady or not)."""
    t = interval_edges(rng, days)
    t0, t1 = t[:-1], t[1:]
    dt = t1 - t0
    tau = tau_d * DAY
    excess = e0 * R_SS * tau * (np.exp(-t0 / tau) - np.exp(-t1 / tau)) / dt
    excess *= np.exp(rng.normal(0.0, SIGMA_BURST, len(dt)) - 0.5 * SIGMA_BURST ** 2)
    dm_true = (R_SS + excess) * M_BED * dt
    # reading scatter s per filter weighing; one interval's Δm has variance 2 s², so its rate scatter is noise·Ṙ
    s = noise * R_SS * M_BED * np.median(dt) / np.sqrt(2.0)
    readings = np.concatenate([[0.0], np.cumsum(dm_true)]) + rng.normal(0.0, s, len(t))
    dm = np.diff(readings)
    rates = dm / (M_BED * dt)
    truth_steady = e0 * np.exp(-t0 / tau) <= STEADY_EXCESS  # excess at the interval start below 5 % of Ṙ
    return t1, dm, dt, rates, truth_steady


def one(rng, scen, noise, thr, drift=None):
    _, days, e0, tau_d = scen
    t1, dm, dt, rates, truth = simulate_segment(rng, days, e0, tau_d, noise)
    w = steady_state_window(rates, threshold_percent=thr, count=2, t_s=t1, drift_limit_percent=drift)
    can = truth.sum() >= 3
    if not w.steady:
        return {"declared": False, "false_steady": False, "missed": bool(can), "steady_possible": bool(can),
                "rate_err": np.nan}
    j = w.start
    est = dm[j:].sum() / (M_BED * dt[j:].sum())
    return {"declared": True, "false_steady": bool(not truth[j]), "missed": False, "steady_possible": bool(can),
            "rate_err": est / R_SS - 1}


def main(argv=None):
    from labreduce.cli.bench import script_arguments

    ap, a = script_arguments(argv, __doc__.splitlines()[0], 400, 100, "segments per cell", ROOT / "benchmarks" / "results",
                             "CSV and chart")
    reps = a.repeats
    from labreduce.cli.bench import out_dir, print_doc, say_for, table_doc
    from labreduce.cli.main import progress

    say = say_for(a.json)
    d = out_dir(ap, a.out)
    rng = np.random.default_rng(SEED)
    rows = []
    rules = [(t, None) for t in THRESHOLDS] + [(15.0, DRIFT)]
    bar = progress(total=len(SCENARIOS) * len(NOISE) * len(rules), desc="cells", unit="cell")
    for scen in SCENARIOS:
        for noise in NOISE:
            for thr, drift in rules:
                bar.update(1)
                res = [one(rng, scen, noise, thr, drift) for _ in range(reps)]
                df = pd.DataFrame(res)
                poss = df[df.steady_possible]
                rows.append({"scenario": scen[0], "noise_percent": 100 * noise, "threshold_percent": thr,
                             "rule": "thesis" if drift is None else f"thesis + drift <= {drift:g} %",
                             "declared_rate": df.declared.mean(),
                             "false_steady_rate": df.false_steady.sum() / max(df.declared.sum(), 1),
                             "missed_rate": poss.missed.mean() if len(poss) else np.nan,
                             "median_rate_error_percent": 100 * df.rate_err.median(),
                             "rate_error_iqr_percent": 100 * (df.rate_err.quantile(0.75) - df.rate_err.quantile(0.25)),
                             "repeats": reps})
    bar.close()
    out = pd.DataFrame(rows)
    written = [d / "steady_state_detection.csv", d / "steady_state_detection.png"]
    out.to_csv(written[0], index=False)
    chart(out, written[1])
    pd.set_option("display.width", 180)
    say(f"{reps} simulated segments per cell; truth: transient excess below {100 * STEADY_EXCESS:g} % of the rate")
    say(out.round(3).to_string(index=False))
    text = verdict(out)
    say(text)
    if a.json:
        print_doc({"benchmark": "steady", "script": "benchmarks/steady_state_detection.py",
                   "description": __doc__.splitlines()[0],
                   "settings": {"repeats": reps, "quick": a.quick, "seed": SEED, "count": 2,
                                "steady_excess": STEADY_EXCESS, "rate_s-1": R_SS, "bed_mass_kg": M_BED,
                                "burst_log_sigma": SIGMA_BURST, "drift_limit_percent": DRIFT,
                                "scenarios": [{"name": n, "days": dd, "e0_over_R": e0, "tau_days": tau}
                                              for n, dd, e0, tau in SCENARIOS]},
                   "summary": table_doc(out, COLUMNS),
                   "verdict": text.splitlines(),
                   "written": [str(p) for p in written]})
    return 0


def verdict(out: pd.DataFrame) -> str:
    lines = []
    for scen in out.scenario.unique():
        for rule in out.rule.unique():
            s = out[(out.scenario == scen) & (out.threshold_percent == 15.0) & (out.rule == rule)]
            lo, hi = s[s.noise_percent == 5.0].iloc[0], s[s.noise_percent == 20.0].iloc[0]
            lines.append(f"{scen}, {rule}: at 15 % the criterion declares steady state too early in "
                         f"{100 * lo.false_steady_rate:.0f} % of segments at 5 % noise and "
                         f"{100 * hi.false_steady_rate:.0f} % at 20 % noise, and misses a steady window in "
                         f"{100 * lo.missed_rate:.0f} % and {100 * hi.missed_rate:.0f} %; median rate error "
                         f"{lo.median_rate_error_percent:+.1f} % and {hi.median_rate_error_percent:+.1f} %")
    return "\n".join(lines)


def chart(out: pd.DataFrame, dest: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from labreduce.core.io import save_figure

    scen = list(out.scenario.unique())
    fig, axes = plt.subplots(len(scen), 3, figsize=(12, 3.0 * len(scen)), squeeze=False)
    for r, sc in enumerate(scen):
        for c, (col, lab) in enumerate((("false_steady_rate", "false 'steady' (declared in the transient) [-]"),
                                        ("missed_rate", "missed steady window [-]"),
                                        ("median_rate_error_percent", "median error of the steady rate [%]"))):
            ax = axes[r, c]
            for thr in THRESHOLDS:
                s = out[(out.scenario == sc) & (out.threshold_percent == thr) & (out.rule == "thesis")]
                ax.plot(s.noise_percent, s[col], "o-", ms=3, lw=2.2 if thr == 15.0 else 1.0,
                        label=f"threshold {thr:g} %" + (" (thesis)" if thr == 15.0 else ""))
            s = out[(out.scenario == sc) & (out.rule != "thesis")]
            ax.plot(s.noise_percent, s[col], "k--", lw=1.2, label=f"15 % + drift <= {DRIFT:g} % (labreduce default)")
            ax.set_xlabel("relative noise of one interval's rate [%]")
            ax.set_ylabel(lab, fontsize=8)
            ax.set_title(sc, fontsize=9)
            if r == 0 and c == 0:
                ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, dest)


if __name__ == "__main__":
    raise SystemExit(main())
