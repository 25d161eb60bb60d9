"""Work-precision of the PBM and the choice of its class grid and time step from a requested accuracy (issue 8).

:func:`sweep` runs a case over schemes, time steps Δt (up to and past Δt_max, Eq 6-26) and class counts, timing
each run and measuring its relative error against the finest run of the sweep (the reference) in

* bed Sauter diameter d32 and mass-mean d43 at the end,
* mass lost (elutriated past the last cyclone or out of the column),
* make-up times (each make-up's time; a different number of make-ups counts as an infinite error).

:func:`summarise` names the cheapest setting meeting each tolerance; ``benchmarks/work_precision.py`` writes the
table to ``labreduce/data/work_precision.json``, which :func:`choose_grid` reads:

    from labreduce.pbm.grid import choose_grid
    n_classes, dt_s, scheme = choose_grid(0.005)   # cheapest setting within 0.5 % on the table's cases

The error is the largest of the four relative errors. The reference is the sweep's finest setting (smallest Δt of
the thesis scheme, most classes); how close it is to the converged answer is bounded by the difference between it
and the next-finest runs, which the table records as ``reference_check``.
"""
from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from labreduce import pbm
from labreduce.core.errors import InputError
from labreduce.core.io import atomic_path, safe_table, save_figure, write_json
from labreduce.core.result import ReductionResult
from labreduce.reports import Figure, Paragraph, Section, Table

TABLE_NAME = "work_precision.json"
METRICS = ("bed_d32_um", "bed_d43_um", "mass_lost", "makeup_times")
TOLERANCES = (0.001, 0.005, 0.02)
MIN_STEPS = 20  # a run of fewer steps says nothing about its scheme


@dataclass
class SweepPlan:
    """Settings of one work-precision sweep of one case.

    Runs whose cost (steps × classes) exceeds ``max_class_steps`` are skipped (recorded as skipped). The
    reference is the fast scheme (exact erosion; at Δt ≤ every τ the thesis scheme with exact erosion) at
    ``ref_dt`` with ``ref_classes``: the sweep shows that Δt hardly matters and the class count does, so the
    reference spends its cost on classes; its own error is estimated from a run with half its classes
    (``reference_check``: with first-order convergence in 1/N that difference is the reference's error).
    """

    case: str
    t_days: float
    thesis_dt: tuple = (0.05, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
    fast_dt: tuple = (0.5, 5.0, 30.0, 60.0, 300.0, 600.0)
    classes: tuple = (80, 160, 245, 490, 1000, 2000, 4000, 8000, 16000)
    ref_dt: float = 5.0
    ref_classes: int = 32000
    ref_scheme: str = "fast"
    max_class_steps: float = 1e8


def quick_plan(case: str) -> SweepPlan:
    """A plan for ``labreduce bench pbm --quick``: 0.05 simulated days (~1 h of bed time) per run."""
    return SweepPlan(case, 0.05)


def full_plan(case: str, t_days: float = 10.0) -> SweepPlan:
    """The full sweep: the case's 10 days (make-ups included); the costliest thesis-scheme runs are skipped."""
    return SweepPlan(case, t_days, thesis_dt=(0.5, 1.0, 2.0, 5.0, 10.0), fast_dt=(5.0, 60.0, 300.0, 600.0),
                     classes=(80, 245, 490, 1000, 2000, 4000), ref_dt=10.0, ref_classes=16000,
                     max_class_steps=1e9)


def _run(case: str, scheme: str, dt: float, n_classes: int, t_days: float) -> dict:
    cfg = pbm.build_case(case)
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res = pbm.run_config(cfg, scheme=scheme, dt=dt, t_days=t_days, n_classes=n_classes)
    except InputError as e:
        return {"scheme": scheme, "dt_s": dt, "n_classes": n_classes, "refused": True, "reason": e.message}
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return {"scheme": scheme, "dt_s": dt, "n_classes": n_classes, "refused": False, "wall_s": wall, "cpu_s": cpu,
            "steps": res.steps, "dt_max_s": res.dt_max_s, "bed_d32_um": res.bed_d32_um, "bed_d43_um": res.bed_d43_um,
            "mass_lost": res.mass_lost, "makeup_times": [t for t, _ in res.makeups], "n_makeups": res.n_makeups,
            "substeps": res.guard_counts.get("substeps", 0), "mass_balance_rel_error": res.mass_balance_rel_error}


def relative_errors(run: dict, ref: dict) -> dict:
    """Relative errors of ``run`` against ``ref`` in the four metrics and their maximum (``error``)."""
    out = {}
    for k in ("bed_d32_um", "bed_d43_um", "mass_lost"):
        out[f"err_{k}"] = abs(run[k] - ref[k]) / abs(ref[k]) if ref[k] else math.inf
    a, b = run["makeup_times"], ref["makeup_times"]
    if len(a) != len(b):
        out["err_makeup_times"] = math.inf
    elif not b:
        out["err_makeup_times"] = 0.0
    else:
        out["err_makeup_times"] = max(abs(x - y) / y for x, y in zip(a, b))
    out["error"] = max(out.values())
    return out


def sweep(plan: SweepPlan, progress=None) -> dict:
    """Run a plan; returns ``{"case", "t_days", "reference", "reference_check", "runs": [...]}``.

    Runs: the thesis scheme over ``thesis_dt`` × ``classes``, the fast scheme over ``fast_dt`` × ``classes``;
    Δt above Δt_max is refused by the thesis scheme and recorded as refused.
    """
    pbm.run_case(plan.case, scheme="thesis", dt=0.5, t_days=0.0005)  # numba compile/load before timing
    pbm.run_case(plan.case, scheme="fast", dt=5.0, t_days=0.0005)
    ref = _run(plan.case, plan.ref_scheme, plan.ref_dt, plan.ref_classes, plan.t_days)
    if ref["refused"]:
        raise InputError(f"reference run refused: {ref['reason']}")
    combos = [("thesis", dt, n) for dt in plan.thesis_dt for n in plan.classes]
    combos += [("fast", dt, n) for dt in plan.fast_dt for n in plan.classes]
    t_s = plan.t_days * 86400.0
    it = progress(combos, desc=f"work-precision {plan.case}") if progress else combos
    runs = []
    for scheme, dt, n in it:
        if t_s / dt < MIN_STEPS:
            runs.append({"scheme": scheme, "dt_s": dt, "n_classes": n, "refused": True, "skipped": True,
                         "reason": f"skipped: fewer than {MIN_STEPS} steps in {t_s:g} s"})
            continue
        if t_s / dt * n > plan.max_class_steps:
            runs.append({"scheme": scheme, "dt_s": dt, "n_classes": n, "refused": True, "skipped": True,
                         "reason": f"skipped: {t_s / dt * n:.2g} class-steps exceed the plan's budget"})
            continue
        r = _run(plan.case, scheme, dt, n, plan.t_days)
        if not r["refused"]:
            r.update(relative_errors(r, ref))
        runs.append(r)
    half = _run(plan.case, plan.ref_scheme, plan.ref_dt, plan.ref_classes // 2, plan.t_days)
    check = {"half_the_classes": {"scheme": plan.ref_scheme, "dt_s": plan.ref_dt, "n_classes": plan.ref_classes // 2,
                                  **relative_errors(half, ref)}}
    return {"case": plan.case, "t_days": plan.t_days, "reference": ref, "reference_check": check, "runs": runs}


METRIC_SETS = {"all": METRICS, "bed": ("bed_d32_um", "bed_d43_um")}


def _metrics(metrics) -> tuple:
    if isinstance(metrics, str):
        if metrics not in METRIC_SETS:
            raise InputError("unknown metric set", field="metrics", got=metrics, expected=" or ".join(METRIC_SETS))
        return METRIC_SETS[metrics]
    bad = [m for m in metrics if m not in METRICS]
    if bad:
        raise InputError("unknown metric", field="metrics", got=bad, expected=", ".join(METRICS))
    return tuple(metrics)


def _num(v) -> float:
    """An error read back from JSON: null stands for an infinite (or undefined) error."""
    return math.inf if v is None else float(v)


def run_error(r: dict, metrics="all") -> float:
    """Largest relative error of a run over ``metrics`` ("all", "bed" = d32 and d43, or a tuple of names)."""
    return max(_num(r[f"err_{m}"]) for m in _metrics(metrics))


def cheapest(runs: list[dict], tolerance: float, metrics="all") -> dict | None:
    """The run with the least wall time whose error over ``metrics`` is within ``tolerance`` (None if none)."""
    ok = [r for r in runs if not r.get("refused") and run_error(r, metrics) <= tolerance]
    best = min(ok, key=lambda r: r["wall_s"]) if ok else None
    return None if best is None else {**best, "error": run_error(best, metrics)}


def summarise(results: list[dict], tolerances=TOLERANCES) -> dict:
    """Cheapest settings meeting each tolerance, per case and over all cases, for each metric set.

    The "all cases" choice is the (scheme, Δt, classes) whose worst error over the cases meets the tolerance
    with the least total wall time. ``grid`` lists every setting run on all cases with its worst errors.
    """
    key = lambda r: (r["scheme"], r["dt_s"], r["n_classes"])  # noqa: E731
    combined: dict[tuple, dict] = {}
    for res in results:
        for r in res["runs"]:
            if r.get("refused"):
                combined[key(r)] = {"refused": True}
                continue
            c = combined.setdefault(key(r), {"scheme": r["scheme"], "dt_s": r["dt_s"], "n_classes": r["n_classes"],
                                             "wall_s": 0.0, "cases": 0, **{f"err_{m}": 0.0 for m in METRICS}})
            if c.get("refused"):
                continue
            for m in METRICS:
                c[f"err_{m}"] = max(c[f"err_{m}"], _num(r[f"err_{m}"]))
            c["wall_s"] += r["wall_s"]
            c["cases"] += 1
    grid = sorted((c for c in combined.values() if not c.get("refused") and c["cases"] == len(results)),
                  key=lambda c: c["wall_s"])
    for c in grid:
        c["error"] = run_error(c)
    out = {"grid": grid}
    for name in METRIC_SETS:
        out[name] = {"metrics": list(METRIC_SETS[name]),
                     "per_case": {res["case"]: {f"{t:g}": _setting(cheapest(res["runs"], t, name)) for t in tolerances}
                                  for res in results},
                     "all_cases": {f"{t:g}": _setting(cheapest(grid, t, name)) for t in tolerances}}
    return out


def _setting(r: dict | None) -> dict | None:
    if r is None:
        return None
    return {"scheme": r["scheme"], "dt_s": r["dt_s"], "n_classes": r["n_classes"], "error": r["error"],
            "wall_s": r["wall_s"]}


def class_count_sensitivity(res: dict, scheme: str | None = None) -> list[dict]:
    """Errors against the number of classes at the (scheme, Δt) that ran the most class counts (ties: the
    smallest Δt), from a sweep result."""
    runs = [r for r in res["runs"] if not r.get("refused") and (scheme is None or r["scheme"] == scheme)]
    if not runs:
        return []
    groups: dict[tuple, list] = {}
    for r in runs:
        groups.setdefault((r["scheme"], r["dt_s"]), []).append(r)
    (sch, dt), rows = max(groups.items(), key=lambda kv: (len(kv[1]), -kv[0][1]))
    return sorted(({"n_classes": r["n_classes"], "scheme": sch, "dt_s": dt,
                    **{k: _num(r[k]) for k in r if k.startswith("err")}, "bed_d32_um": r["bed_d32_um"], "mass_lost": r["mass_lost"]} for r in rows),
                  key=lambda r: r["n_classes"])


def dt_sensitivity(res: dict, n_classes: int = 490) -> dict | None:
    """Spread of the bed d32 and mass lost over every Δt and scheme run with ``n_classes`` (relative to the
    reference), i.e. how much the time step matters at the thesis's class count."""
    rs = [r for r in res["runs"] if not r.get("refused") and r["n_classes"] == n_classes]
    if len(rs) < 2:
        return None
    d = [r["bed_d32_um"] for r in rs]
    m = [r["mass_lost"] for r in rs]
    ref = res["reference"]
    return {"n_classes": n_classes, "dt_min_s": min(r["dt_s"] for r in rs), "dt_max_s": max(r["dt_s"] for r in rs),
            "d32_spread": (max(d) - min(d)) / ref["bed_d32_um"],
            "mass_lost_spread": (max(m) - min(m)) / ref["mass_lost"]}


def _worst(row: dict) -> float:
    return max(_num(v) for k, v in row.items() if k.startswith("err_"))


def _pct(x: float) -> str:
    """A relative error as a short percentage: 2 significant digits, whole numbers from 100 %."""
    v = 100 * float(x)
    return f"{v:.0f}" if abs(v) >= 99.5 and math.isfinite(v) else f"{v:.2g}"


def class_count_sentence(results: list[dict]) -> str:
    """One sentence answering the thesis's future-work item 1 (sensitivity to the number of classes)."""
    parts = []
    for res in results:
        rows = class_count_sensitivity(res)
        if not rows:
            continue
        d32 = {r["n_classes"]: r["err_bed_d32_um"] for r in rows}
        ml = {r["n_classes"]: r["err_mass_lost"] for r in rows}
        lo, hi = min(d32), max(d32)
        txt = (f"{res['case']} ({res['t_days']:g} days, {rows[0]['scheme']} dt {rows[0]['dt_s']:g} s): bed d32 off by "
               f"{_pct(d32[lo])} % with {lo} classes, {_pct(d32.get(490, float('nan')))} % with the thesis's "
               f"490 and {_pct(d32[hi])} % with {hi}; mass lost off by {_pct(ml[lo])} %, "
               f"{_pct(ml.get(490, float('nan')))} % and {_pct(ml[hi])} %")
        dts = dt_sensitivity(res)
        if dts:
            txt += (f"; at 490 classes every dt from {dts['dt_min_s']:g} to {dts['dt_max_s']:g} s moves d32 by at "
                    f"most {_pct(dts['d32_spread'])} % and mass lost by {_pct(dts['mass_lost_spread'])} %")
        parts.append(txt)
    ref = results[0]["reference"] if results else {"n_classes": 0, "scheme": "", "dt_s": 0}
    return (f"Against a reference of {ref['n_classes']} classes ({ref['scheme']} scheme, dt {ref['dt_s']:g} s), the "
            "class count, not the time step, sets the accuracy: " + "; ".join(parts) + ".")


def write_table(results: list[dict], dest: str | Path) -> Path:
    """Write the summary table (and the runs) as JSON (NaN/inf as null)."""
    doc = {"generated_by": "benchmarks/work_precision.py", "metrics": list(METRICS),
           "error": "largest relative error of bed d32, bed d43, mass lost and make-up times against the reference",
           "summary": summarise(results), "class_count_sentence": class_count_sentence(results),
           "cases": results}
    write_json(dest, doc)
    return Path(dest)


def write_outputs(results: list[dict], out: str | Path, suffix: str = "") -> list[Path]:
    """Write a sweep's JSON table, CSV of runs and the two charts into ``out`` (names end in ``suffix``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [write_table(results, out / f"work_precision{suffix}.json")]
    with atomic_path(out / f"work_precision{suffix}.csv") as tmp:  # full precision, atomic, cells made safe
        safe_table(results_table(results)).to_csv(tmp, index=False, lineterminator="\n")
    paths.append(out / f"work_precision{suffix}.csv")
    paths.append(save_figure(figure_work_precision(results), out / f"work_precision{suffix}.png"))
    paths.append(save_figure(figure_class_count(results), out / f"class_count{suffix}.png"))
    return paths


def load_table(path: str | Path | None = None) -> dict:
    """The packaged work-precision table (or ``path``)."""
    if path is not None:
        return json.loads(Path(path).read_text())
    f = resources.files("labreduce") / "data" / TABLE_NAME
    if not f.is_file():
        raise InputError("no work-precision table: run benchmarks/work_precision.py", file=str(f))
    return json.loads(f.read_text())


def choose_grid(tolerance: float, metrics="bed", case: str | None = None, table: dict | None = None
                ) -> tuple[int, float, str]:
    """Cheapest (n_classes, Δt [s], scheme) whose error is within ``tolerance`` (relative, 0.005 = 0.5 %).

    Uses the work-precision table: the setting that meets the tolerance on every case of the table (or on
    ``case``) with the least wall time. ``metrics``: ``"bed"`` (default: bed d32 and d43), ``"all"`` (also mass
    lost and make-up times, which converge much more slowly with the class count), or a tuple of
    :data:`METRICS`. Raises InputError when the tolerance is not positive or tighter than any setting in the
    table reached.
    """
    tol = float(tolerance)
    if not tol > 0 or not math.isfinite(tol):
        raise InputError("accuracy must be a positive relative error", field="tolerance", got=tolerance,
                         expected="e.g. 0.005 for 0.5 %")
    t = table or load_table()
    cases = t["cases"]
    if case is not None:
        cases = [c for c in cases if c["case"] == case]
        if not cases:
            raise InputError("case not in the work-precision table", field="case", got=case,
                             expected=", ".join(c["case"] for c in t["cases"]))
    grid = summarise(cases)["grid"]
    best = cheapest(grid, tol, metrics)
    if best is None:
        finest = min((run_error(c, metrics) for c in grid), default=math.inf)
        raise InputError(f"no setting in the work-precision table reaches {100 * tol:g} % in "
                         f"{', '.join(_metrics(metrics))} (best {100 * finest:.3g} %)", field="tolerance", got=tolerance, expected=f">= {finest:.3g}")
    return int(best["n_classes"]), float(best["dt_s"]), str(best["scheme"])


def default_table_path() -> Path:
    return Path(os.path.dirname(__file__)) / "data" / TABLE_NAME


# ------------------------------------------------------------------------------------------- charts and report

_FLOOR = 1e-7  # errors below this are drawn on the floor of the log axis


def figure_work_precision(results: list[dict]):
    """Error against wall time (log-log), one panel per case, one line per scheme through its cheapest points
    (the Pareto front), every run a marker labelled Δt/classes; tolerance lines at 0.1, 0.5 and 2 %."""
    import matplotlib.pyplot as plt  # heavy: loaded only when charts are drawn

    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 4.2), squeeze=False)
    for ax, res in zip(axes[0], results):
        for scheme, c in (("thesis", "C0"), ("fast", "C1")):
            rs = [r for r in res["runs"] if r["scheme"] == scheme and not r.get("refused")]
            if not rs:
                continue
            w = np.array([r["wall_s"] for r in rs])
            e = np.array([min(max(_num(r["error"]), _FLOOR), 10.0) for r in rs])
            ax.scatter(w, e, s=12, color=c, alpha=0.6)
            for r, wi, ei in zip(rs, w, e):
                ax.annotate(f"{r['dt_s']:g}/{r['n_classes']}", (wi, ei), fontsize=4.5, color=c, alpha=0.8,
                            xytext=(2, 1), textcoords="offset points")
            order = np.argsort(w)
            front_w, front_e, best = [], [], np.inf
            for i in order:
                if e[i] < best:
                    best = e[i]
                    front_w.append(w[i])
                    front_e.append(e[i])
            ax.plot(front_w, front_e, "-", color=c, label=f"{scheme} scheme (cheapest front)")
        refused = [r for r in res["runs"] if r.get("refused") and not r.get("skipped")]
        for tol in TOLERANCES:
            ax.axhline(tol, color="0.6", lw=0.6, ls=":")
            ax.text(0.01, tol, f" {100 * tol:g} %", fontsize=6, va="bottom",
                    color="0.4", transform=ax.get_yaxis_transform())
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per run [s]")
        ax.set_ylabel("largest relative error [-]")
        ax.set_title(f"{res['case']}, {res['t_days']:g} days (labels: Δt [s]/classes)"
                     + (f"; {len(refused)} thesis runs refused (Δt > Δt_max)" if refused else ""), fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def figure_class_count(results: list[dict]):
    """Relative error of each metric against the number of classes at the smallest thesis Δt (log-log)."""
    import matplotlib.pyplot as plt  # heavy: loaded only when charts are drawn

    fig, axes = plt.subplots(1, len(results), figsize=(5.2 * len(results), 3.8), squeeze=False)
    labels = {"err_bed_d32_um": "bed d32", "err_bed_d43_um": "bed d43", "err_mass_lost": "mass lost",
              "err_makeup_times": "make-up times"}
    for ax, res in zip(axes[0], results):
        rows = class_count_sensitivity(res)
        for k, lab in labels.items():
            ys = [min(max(r[k], _FLOOR), 10.0) for r in rows]
            if k == "err_makeup_times" and all(r[k] == 0 for r in rows):
                continue  # no make-up in this case
            ax.plot([r["n_classes"] for r in rows], ys, "o-", ms=3, label=lab)
        for tol in TOLERANCES:
            ax.axhline(tol, color="0.6", lw=0.6, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("number of size classes [-]")
        ax.set_ylabel("relative error [-]")
        dt = rows[0]["dt_s"] if rows else float("nan")
        sch = rows[0]["scheme"] if rows else ""
        ax.set_title(f"{res['case']}, {res['t_days']:g} days, {sch} scheme Δt = {dt:g} s; reference "
                     f"{res['reference']['n_classes']} classes", fontsize=8)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def results_table(results: list[dict]):
    """One row per run: case, scheme, Δt, classes, wall time, errors (refused runs say so)."""
    rows = []
    for res in results:
        for r in res["runs"]:
            row = {"case": res["case"], "scheme": r["scheme"], "dt_s": r["dt_s"], "n_classes": r["n_classes"]}
            if r.get("refused"):
                row["note"] = r["reason"] if r.get("skipped") else "refused: dt > dt_max"
            else:
                row.update(wall_s=r["wall_s"], **{k: r[k] for k in r if k.startswith("err")}, n_makeups=r["n_makeups"])
            rows.append(row)
    return pd.DataFrame(rows)


def cheapest_table(results: list[dict]):
    """The cheapest settings of :func:`summarise` as a table (one row per metric set, case and tolerance)."""
    s = summarise(results)
    rows = []
    for name in METRIC_SETS:
        per = dict(s[name]["per_case"])
        per["every case"] = s[name]["all_cases"]
        for case, by_tol in per.items():
            for tol, st in by_tol.items():
                rows.append({"metrics": name, "case": case, "tolerance_percent": 100 * float(tol),
                             "scheme": st["scheme"] if st else "none in the sweep",
                             "dt_s": st["dt_s"] if st else None, "n_classes": st["n_classes"] if st else None,
                             "error_percent": 100 * st["error"] if st else None})
    return pd.DataFrame(rows)


def summary_text(results: list[dict]) -> str:
    s = summarise(results)
    lines = ["PBM work-precision: relative error against the reference in bed d32, d43, mass lost, make-up times"]
    for res in results:
        ref = res["reference"]
        lines.append(f"  {res['case']}, {res['t_days']:g} days; reference {ref['scheme']} dt {ref['dt_s']:g} s, "
                     f"{ref['n_classes']} classes ({ref['wall_s']:.2f} s): d32 {ref['bed_d32_um']:.3f} um, d43 "
                     f"{ref['bed_d43_um']:.3f} um, lost {1e3 * ref['mass_lost']:.4g} g, make-ups {ref['n_makeups']}; "
                     f"its own error (vs half its classes) ~"
                     f"{100 * res['reference_check']['half_the_classes']['error']:.2g} %")
    for name, label in (("all", "all four metrics"), ("bed", "bed d32 and d43 only")):
        lines.append(f"  cheapest settings, {label}:")
        for res in results:
            for tol, st in s[name]["per_case"][res["case"]].items():
                lines.append(f"    {res['case']} within {100 * float(tol):g} %: " + (
                    f"{st['scheme']} dt {st['dt_s']:g} s, {st['n_classes']} classes ({st['wall_s']:.3f} s, error "
                    f"{100 * st['error']:.3g} %)" if st else "none in the sweep"))
        for tol, st in s[name]["all_cases"].items():
            lines.append(f"    every case within {100 * float(tol):g} %: " + (
                f"{st['scheme']} dt {st['dt_s']:g} s, {st['n_classes']} classes" if st else "none in the sweep"))
    lines.append("  " + class_count_sentence(results))
    return "\n".join(lines)


class WorkPrecisionResult(ReductionResult):
    """The work-precision sweep as a result (JSON, tables, figures, report sections) for the PDF report."""

    def __init__(self, results: list[dict]):
        super().__init__(kind="work_precision")
        self.results = results

    def to_json(self):
        return {"summary": summarise(self.results), "class_count_sentence": class_count_sentence(self.results),
                "cases": self.results}

    def tables(self):
        return {"work_precision_runs": results_table(self.results)}

    def figures(self):
        return {"work_precision": figure_work_precision(self.results),
                "class_count": figure_class_count(self.results)}

    def report_sections(self):
        results = self.results
        f = self.figures()
        refs = "; ".join(
            f"{r['case']}: {r['reference']['scheme']} scheme, dt {r['reference']['dt_s']:g} s, "
            f"{r['reference']['n_classes']} classes, {r['t_days']:g} days (its own error, against half its "
            f"classes, about {100 * r['reference_check']['half_the_classes']['error']:.2g} %)" for r in results)
        return [Section("Work-precision of the PBM", [
            Paragraph("Relative error of bed d32, bed d43, mass lost and make-up times against a reference "
                      f"run, against wall time. References: {refs}."),
            Table("Cheapest setting meeting each tolerance (all four metrics, or the bed statistics only)",
                  cheapest_table(results)),
            Figure("Largest relative error against wall time; one line per scheme through its cheapest runs, "
                   "labels Δt [s]/classes", f["work_precision"]),
            Paragraph(class_count_sentence(results)),
            Figure("Class-count sensitivity (thesis future work, item 1)", f["class_count"]),
            Table("Every run of the sweep", results_table(results))])]

    def report(self):
        return summary_text(self.results)


def make_result(results: list[dict]) -> WorkPrecisionResult:
    """A :class:`WorkPrecisionResult` of the sweep for the PDF report (render_result_report)."""
    return WorkPrecisionResult(results)
