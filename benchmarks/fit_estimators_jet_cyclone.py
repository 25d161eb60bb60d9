#!/usr/bin/env python
"""Monte Carlo comparison of the power-law estimators for the jet (Eq 5-15 ff.) and cyclone (Table 4-2) fits.

Estimators (all in labreduce): log-log OLS (``fit_power_law_loglinear``, the thesis's method and the jet/cyclone
default), nonlinear least squares on the original scale (``fit_power_law_nls``), NLS weighted by 1/σ of each
rate, and for the jet the offset law Ṙ = A u^x d^y − b (``reductions.jet.fit_offset_power_law``, lmfit).

Campaigns (a few hundred per scenario), with the example generators' parameters:

* jet, "offset truth": the six Table 5-3 conditions, Ṙ_jet = αH/K_c² c_jet ρ_p u² d_or^1.7 − b_jet (Table 6-4, as
  scripts/generate_jet.py), scatter 5 % relative + 0.1e-9 s⁻¹ absolute per condition (a steady window's SE);
* jet, "pure power truth": the same without b_jet;
* cyclone: the Table 4-1 tests above 14 m/s, R = R_ref (u/20)^2.75 (μ/0.1)^−0.21 (d/377.5 µm)^−0.87 (Table 4-2 via
  model_mean_R "power" of scripts/generate_cyclone.py), log-normal scatter 6.3 % per test mean (condition scatter
  6 % and 20 passes of 8 %).

Printed per estimator: bias and spread of each exponent, coverage of the 95 % intervals, failures, and the time
per fit as a ratio to log-log OLS in the same process. Also, for the jet, how often labreduce.fits.modelselect keeps
the threshold term. CSV and chart: fit_estimators_jet_cyclone.{csv,png} in --out (default benchmarks/results).
With --json, stdout is one JSON document (the table as records with each column's meaning, the settings, the
threshold-keeping rates, the paths written); the table for people and the progress bar go to stderr.

    python benchmarks/fit_estimators_jet_cyclone.py [--repeats 300] [--quick] [--out DIR] [--json]
                                                                     (or: labreduce bench fits)
"""
from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from labreduce.core.errors import InputError  # noqa: E402
from labreduce.fits.powerlaw import fit_power_law_loglinear, fit_power_law_nls  # noqa: E402

ALPHA, RHO_P, C_JET, B_JET = 2.69e-5, 3300.0, 5.53e-7, 1.10e-9  # Tables 3-3, 2-4, 6-4
U = np.array([30.0, 42.5, 48.75, 55.0, 55.0, 55.0])
D = np.array([5.0, 5.0, 5.0, 5.0, 4.0, 3.0]) * 1e-3
TRUE_JET = {"u_jet": 2.0, "d_or": 1.7}
REL, ABS = 0.05, 0.1e-9
SEED = 8

#: meaning and unit of each column of the summary (one row per scenario, exponent and estimator)
COLUMNS = {
    "scenario": "synthetic campaign family (jet offset truth | jet pure power truth | cyclone Table 4-2 power law)",
    "exponent": "the exponent fitted (u_jet, d_or for the jet; u, mu, d for the cyclone)",
    "estimator": "log-log OLS (thesis) | NLS | weighted NLS | offset NLS (weighted; jet only)",
    "bias": "mean of fitted - generating exponent [-] (absolute)",
    "sd": "standard deviation of fitted - generating exponent [-]",
    "rmse": "RMS of fitted - generating exponent [-]",
    "coverage": "fraction of 95 % intervals containing the generating exponent (non-finite counts as miss) [-]",
    "finite_ci": "fraction of fits with a finite 95 % interval [-]",
    "failure_rate": "fraction of campaigns where the estimator failed (no fit) [-]",
    "time_ratio_to_loglog_ols": "mean time per fit over that of log-log OLS in the same scenario and process [-]",
}


def jet_truth(b: float) -> np.ndarray:
    return ALPHA * C_JET * RHO_P * U ** 2 * D ** 1.7 - b


def cyclone_design():
    from labreduce.cli.bench import load_generator
    from labreduce.physics.breakage import representative_size

    TABLE_4_1 = load_generator("cyclone").TABLE_4_1

    rows = []
    lo, hi = TABLE_4_1["velocity_loading"]["cut"]
    for u in TABLE_4_1["velocity_loading"]["u"]:
        for mu in TABLE_4_1["velocity_loading"]["mu"]:
            rows.append((float(u), float(mu), float(representative_size(lo, hi, "arithmetic")) * 1e-6))
    for lo, hi in TABLE_4_1["size"]["cuts"]:
        rows.append((20.0, 0.1, float(representative_size(lo, hi, "arithmetic")) * 1e-6))
    a = np.array([r for r in rows if r[0] >= 14.0])
    return a[:, 0], a[:, 1], a[:, 2]


def _timed(f, *a, **k):
    t = time.perf_counter()
    try:
        out = f(*a, **k)
    except (InputError, ValueError) as e:
        return None, time.perf_counter() - t, str(e)
    return out, time.perf_counter() - t, ""


def fit_all_jet(R, sigma):
    from labreduce.kinds.jet.fits import fit_offset_power_law

    xs = {"u_jet": U, "d_or": D}
    res = {}
    ll, t, err = _timed(fit_power_law_loglinear, R, xs)
    res["log-log OLS"] = (ll.exponents if ll else None, ll.exponents_ci if ll else None, t, err)
    nl, t, err = _timed(fit_power_law_nls, R, xs, start=ll)
    res["NLS"] = (nl.exponents if nl else None, nl.exponents_ci if nl else None, t, err)
    wn, t, err = _timed(fit_power_law_nls, R, xs, weights=1.0 / sigma, start=ll)
    res["weighted NLS"] = (wn.exponents if wn else None, wn.exponents_ci if wn else None, t, err)
    of, t, err = _timed(fit_offset_power_law, R, U, D, 55.0, 0.005, sigma=np.diag(sigma ** 2))
    if of is not None:
        res["offset NLS (weighted)"] = ({"u_jet": of.x, "d_or": of.y}, {"u_jet": of.ci["x"], "d_or": of.ci["y"]}, t, "")
    else:
        res["offset NLS (weighted)"] = (None, None, t, err)
    return res


def fit_all_cyclone(R, u, mu, d, sigma):
    xs = {"u": u, "mu": mu, "d": d}
    res = {}
    ll, t, err = _timed(fit_power_law_loglinear, R, xs)
    res["log-log OLS"] = (ll.exponents if ll else None, ll.exponents_ci if ll else None, t, err)
    nl, t, err = _timed(fit_power_law_nls, R, xs, start=ll)
    res["NLS"] = (nl.exponents if nl else None, nl.exponents_ci if nl else None, t, err)
    wn, t, err = _timed(fit_power_law_nls, R, xs, weights=1.0 / sigma, start=ll)
    res["weighted NLS"] = (wn.exponents if wn else None, wn.exponents_ci if wn else None, t, err)
    return res


def rows_from(scenario, res, truth, rep):
    out = []
    for est, (ex, ci, t, err) in res.items():
        for k, v in truth.items():
            if ex is None:
                out.append({"scenario": scenario, "estimator": est, "exponent": k, "rep": rep, "failed": True,
                            "time_s": t, "error": err})
                continue
            lo, hi = ci[k]
            out.append({"scenario": scenario, "estimator": est, "exponent": k, "rep": rep, "failed": False,
                        "value": ex[k], "err": ex[k] - v, "covered": bool(lo <= v <= hi) if np.isfinite(lo) else False,
                        "ci_finite": bool(np.isfinite(lo) and np.isfinite(hi)), "time_s": t, "error": ""})
    return out


def main(argv=None):
    from labreduce.cli.bench import script_arguments

    ap, a = script_arguments(argv, __doc__, 300, 60, "campaigns per scenario", ROOT / "benchmarks" / "results",
                             "CSV and chart")
    reps = a.repeats
    from labreduce.cli.bench import load_generator, out_dir, print_doc, say_for, table_doc
    from labreduce.cli.main import progress

    say = say_for(a.json)
    out = out_dir(ap, a.out)
    from labreduce.fits.modelselect import compare_threshold
    from labreduce.physics.cyclone import THESIS_EXPONENTS

    model_mean_R = load_generator("cyclone").model_mean_R

    rng = np.random.default_rng(SEED)
    rows, kept = [], {}
    warnings.simplefilter("ignore")
    u, mu, d = cyclone_design()
    fit_all_jet(jet_truth(B_JET), 0.05 * jet_truth(B_JET))  # imports and first-call costs outside the timings
    fit_all_cyclone(model_mean_R(u, d, mu, "power"), u, mu, d, 0.06 * model_mean_R(u, d, mu, "power"))
    bar = progress(total=3 * reps, desc="campaigns", unit="campaign")
    for scen, b in (("jet, offset truth", B_JET), ("jet, pure power truth", 0.0)):
        Rt = jet_truth(b)
        sigma = np.sqrt((REL * Rt) ** 2 + ABS ** 2)
        n_thr = 0
        for i in range(reps):
            bar.update(1)
            R = Rt + sigma * rng.standard_normal(len(Rt))
            rows += rows_from(scen, fit_all_jet(R, sigma), TRUE_JET, i)
            try:
                n_thr += not compare_threshold(R, {"u_jet": U, "d_or": D}, weights=1.0 / sigma,
                                               refs={"u_jet": 55.0, "d_or": 0.005}).keeps_simple
            except InputError:
                pass
        kept[scen] = n_thr / reps
    Rt = model_mean_R(u, d, mu, "power")
    s_log = np.hypot(0.06, 0.08 / np.sqrt(20))
    for i in range(reps):
        bar.update(1)
        R = Rt * np.exp(s_log * rng.standard_normal(len(Rt)))
        rows += rows_from("cyclone (Table 4-2 power law)", fit_all_cyclone(R, u, mu, d, s_log * R), THESIS_EXPONENTS, i)
    df = pd.DataFrame(rows)
    base = df[df.estimator == "log-log OLS"].groupby("scenario").time_s.mean()
    ok = df[~df.failed]
    summ = ok.groupby(["scenario", "exponent", "estimator"]).agg(
        bias=("err", "mean"), sd=("err", "std"), rmse=("err", lambda e: float(np.sqrt(np.mean(e ** 2)))),
        coverage=("covered", "mean"), finite_ci=("ci_finite", "mean"))
    fails = df.groupby(["scenario", "exponent", "estimator"]).failed.mean().rename("failure_rate")
    times = df.groupby(["scenario", "estimator"]).time_s.mean()
    summ = summ.join(fails)
    summ["time_ratio_to_loglog_ols"] = [times[(s, e)] / base[s] for s, _, e in summ.index]
    bar.close()
    pd.set_option("display.width", 180)
    say(f"{reps} synthetic campaigns per scenario; exponent errors are absolute (fitted - generating)")
    say(summ.round(4).to_string())
    for s, f in kept.items():
        say(f"modelselect keeps the threshold term (F-test, alpha 0.05) in {100 * f:.0f} % of '{s}' campaigns")
    written = [out / "fit_estimators_jet_cyclone.csv", out / "fit_estimators_jet_cyclone.png"]
    summ.to_csv(written[0])
    chart(ok, written[1])
    if a.json:
        print_doc({"benchmark": "fits", "script": "benchmarks/fit_estimators_jet_cyclone.py",
                   "description": __doc__.splitlines()[0],
                   "settings": {"repeats": reps, "quick": a.quick, "seed": SEED, "alpha": 0.05,
                                "jet": {"u_m_s": U, "d_or_m": D, "true_exponents": TRUE_JET, "b_jet_s-1": B_JET,
                                        "relative_scatter": REL, "absolute_scatter_s-1": ABS},
                                "cyclone": {"true_exponents": THESIS_EXPONENTS, "log_scatter": s_log}},
                   "summary": table_doc(summ.reset_index(), COLUMNS),
                   "threshold_kept_rate": kept,
                   "written": [str(p) for p in written]})
    return 0


def chart(ok: pd.DataFrame, dest: Path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from labreduce.core.io import save_figure

    panels = list(ok.groupby(["scenario", "exponent"]).groups)
    ncol = 4
    nrow = -(-len(panels) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 3.8 * nrow), squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    for ax, (scen, ex) in zip(axes.flat, panels):
        d = ok[(ok.scenario == scen) & (ok.exponent == ex)]
        ests = list(d.estimator.unique())
        ax.boxplot([d[d.estimator == e].err for e in ests], showfliers=False)
        ax.set_xticks(range(1, len(ests) + 1),
                      [f"{e}\ncov {d[d.estimator == e].covered.mean():.2f}" for e in ests], rotation=60, fontsize=6)
        ax.axhline(0, color="0.5", lw=0.7)
        ax.set_title(f"{scen}\nexponent of {ex}", fontsize=7)
        ax.set_ylabel("fitted − generating exponent [-]", fontsize=7)
    fig.tight_layout()
    save_figure(fig, dest)


if __name__ == "__main__":
    raise SystemExit(main())
