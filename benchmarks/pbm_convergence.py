"""Class-count convergence of the PBM per grid (thesis future work, item 1; issue 20).

For each case, runs the fast scheme (Δt 600 s and 120 s, 10 days) on the uniform grid of Table 6-4 ([0, 735 µm] in N equal
classes) and on the geometric grid of the converged preset (a first class [0, 0.2 µm], N − 1 geometric classes to
735 µm), N doubling, and measures the relative error of bed d32, d43, mass lost and the make-up times against a
Richardson-extrapolated reference: from the three finest geometric runs at Δt 120 s (N/4, N/2, N) the observed order
p = log2(|q_N/4 − q_N/2| / |q_N/2 − q_N|) (clipped to [1, 4]) and q_ref = q_N + (q_N − q_N/2)/(2^p − 1).

    python benchmarks/pbm_convergence.py [--quick] [--out labreduce/pbm/data/convergence.json]
                                         [--figure docs/pbm_convergence.png]

Writes the table (JSON) and the chart (classes against error, per grid and case). Not a test: minutes of CPU.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from labreduce import pbm
from labreduce.pbm import numerics

ROOT = Path(__file__).resolve().parents[1]
SCALARS = ("bed_d32_um", "bed_d43_um", "mass_lost_kg")


def run_one(case: str, grid: str, n: int, days: float, dt: float = 600.0) -> dict:
    cfg = pbm.build_case(case)
    numerics.apply(cfg, "converged")
    cfg.simulation["grid"] = grid
    t = time.process_time()
    r = pbm.run_config(cfg, n_classes=n, t_days=days, dt=dt)
    out = numerics.metrics(r)
    out.update(case=case, grid=grid, n_classes=n, dt_s=dt, cpu_s=time.process_time() - t, steps=r.steps,
               mass_balance=r.mass_balance_rel_error)
    print(f"{case} {grid:9s} dt {dt:5g} N={n:5d} d32 {out['bed_d32_um']:.4f} d43 {out['bed_d43_um']:.4f} lost "
          f"{out['mass_lost_kg']:.6g} makeups {[round(x / 86400, 4) for x in out['makeup_times']]} "
          f"cpu {out['cpu_s']:.1f} s", flush=True)
    return out


def richardson(runs: list[dict]) -> tuple[dict, dict]:
    """Reference values and observed orders from the three finest runs (same grid, N doubling)."""
    a, b, c = runs[-3:]
    ref, order = {}, {}
    for k in SCALARS:
        d1, d2 = abs(a[k] - b[k]), abs(b[k] - c[k])
        p = math.log2(d1 / d2) if d1 > 0 and d2 > 0 else 2.0
        p = min(max(p, 1.0), 4.0)
        order[k] = p
        ref[k] = c[k] + (c[k] - b[k]) / (2 ** p - 1)
    if len(b["makeup_times"]) == len(c["makeup_times"]):
        p = 2.0
        ref["makeup_times"] = [y + (y - x) / (2 ** p - 1) for x, y in zip(b["makeup_times"], c["makeup_times"])]
    else:
        ref["makeup_times"] = c["makeup_times"]
    return ref, order


def errors(run: dict, ref: dict) -> dict:
    e = {k: abs(run[k] - ref[k]) / abs(ref[k]) for k in SCALARS}
    ta, tb = run["makeup_times"], ref["makeup_times"]
    e["makeup_times"] = (math.inf if len(ta) != len(tb) else
                         max((abs(x - y) / y for x, y in zip(ta, tb)), default=0.0))
    e["worst"] = max(e.values())
    return e


def figure(table: dict, dest: Path) -> None:
    import matplotlib  # heavy: only for the chart
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = list(table["cases"])
    fig, axes = plt.subplots(1, len(cases), figsize=(5.2 * len(cases), 4.0), squeeze=False)
    for ax, case in zip(axes[0], cases):
        for grid, dt, style in (("uniform", 600.0, "o--"), ("geometric", 600.0, "s-"), ("geometric", 120.0, "^-")):
            rows = [r for r in table["cases"][case]["runs"] if r["grid"] == grid and r["dt_s"] == dt]
            n = [r["n_classes"] for r in rows]
            worst = [min(r["error"]["worst"], 1.0) * 100 for r in rows]
            ax.loglog(n, worst, style, label=f"{grid}, dt {dt:g} s: worst of d32, d43, loss, make-up times")
            ax.loglog(n, [max(r["error"]["bed_d32_um"], 1e-6) * 100 for r in rows], style, alpha=0.35,
                      label=f"{grid}, dt {dt:g} s: bed d32")
        ax.axhline(0.5, color="grey", lw=0.8)
        ax.axhline(0.1, color="grey", lw=0.8, ls=":")
        ax.axvline(490, color="k", lw=0.6, ls=":")
        ax.set_xlabel("size classes N [-]")
        ax.set_ylabel("relative error against the Richardson reference [%]")
        ax.set_title(f"{case}, fast scheme, {table['days']:g} days")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(dest, dpi=110, metadata={"Software": None})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="cfb-3 only, 2 days, coarser ladder")
    ap.add_argument("--out", default=str(ROOT / "labreduce" / "pbm" / "data" / "convergence.json"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "pbm_convergence.png"))
    a = ap.parse_args(argv)
    cases, days = (["cfb-3"], 2.0) if a.quick else (["cfb-3", "fb-2"], 10.0)
    ladders = [("geometric", 600.0, [25, 50, 100, 200, 400, 800]), ("geometric", 120.0, [50, 100, 200, 400]),
               ("uniform", 600.0, [61, 122, 245, 490, 980, 1960])]
    if a.quick:
        ladders = [(g, dt, n[:4]) for g, dt, n in ladders]
    table = {"days": days, "scheme": "fast", "cases": {}}
    for case in cases:
        runs = {(g, dt): [run_one(case, g, n, days, dt) for n in ns] for g, dt, ns in ladders}
        ref, order = richardson(runs[("geometric", 120.0)])
        rows = []
        for (g, dt), rs in runs.items():
            rows += [{**r, "dt_s": dt, "error": errors(r, ref)} for r in rs]
        table["cases"][case] = {"reference": ref, "observed_order": order, "runs": rows}
        for g, dt, _ in ladders:
            sel = [r for r in rows if r["grid"] == g and r["dt_s"] == dt]
            ok5 = [r["n_classes"] for r in sel if r["error"]["worst"] <= 0.005]
            ok1 = [r["n_classes"] for r in sel if r["error"]["worst"] <= 0.001]
            print(f"{case} {g} dt {dt:g} s: 0.5 % from N = {min(ok5) if ok5 else None}, 0.1 % from N = "
                  f"{min(ok1) if ok1 else None}; observed orders {order}", flush=True)
    Path(a.out).write_text(json.dumps(table, indent=1, default=lambda x: None if x == math.inf else x) + "\n")
    figure(table, Path(a.figure))
    print(f"wrote {a.out} and {a.figure}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
