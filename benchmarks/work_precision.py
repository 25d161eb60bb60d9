#!/usr/bin/env python
"""PBM work-precision: error against wall time for fb-2 and cfb-3 over scheme, Δt and class count.

    python benchmarks/work_precision.py --quick        # 0.05 simulated days per run, ~1 min
    python benchmarks/work_precision.py                # 10 days (make-ups included), long; writes the package
                                                       # table labreduce/data/work_precision.json

Writes benchmarks/results/work_precision[_quick].json, .png (error vs wall time) and class_count[_quick].png;
``--table`` also writes the package table (default for the full sweep). The same sweep is
``labreduce bench pbm [--quick]``. Numba compilation is done before timing.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")

from labreduce.pbm import grid as pbm_grid  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--days", type=float, default=None, help="simulated days per run (quick 0.05, full 10)")
    ap.add_argument("--cases", default="fb-2,cfb-3")
    ap.add_argument("--table", action="store_true", help="also write labreduce/data/work_precision.json")
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results"))
    a = ap.parse_args(argv)
    results = run(a.cases.split(","), a.quick, a.days)
    write(results, Path(a.out), "_quick" if a.quick else "", a.table or not a.quick)
    print(pbm_grid.summary_text(results))
    return 0


def run(cases, quick: bool, days=None, progress=None):
    out = []
    for c in cases:
        plan = pbm_grid.quick_plan(c) if quick else pbm_grid.full_plan(c)
        if days:
            plan.t_days = days
        out.append(pbm_grid.sweep(plan, progress=progress))
    return out


def write(results, out: Path, suffix: str, table: bool):
    pbm_grid.write_outputs(results, out, suffix)
    if table:
        pbm_grid.write_table(results, pbm_grid.default_table_path())


if __name__ == "__main__":
    raise SystemExit(main())
