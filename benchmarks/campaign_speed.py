"""Campaign speed: ``labreduce run raw_data`` stage by stage (issue 19: the whole campaign, PDFs included, in
under 10 s on an idle 2-core machine).

    python benchmarks/campaign_speed.py [CAMPAIGN] [--repeats 1] [--json]

Each experiment kind is timed in its stages: ``reduce`` (kind.reduce), ``tables`` (CSV), ``figures`` (drawing
and PNG files), ``json`` and ``report`` (the PDF), then every campaign hook (materials, kernels, PBM validation,
campaign summary PDF). Wall and CPU (process) time are both printed: on a shared machine the CPU time is the
one-core figure. A warm-up run first compiles the numba kernels (cached) and loads fonts and libraries, so the
timed run is what a user meets from the second run on.

Results are ratios against baselines run in the same process: each stage's share of the whole, and the whole run
with reports against the same run with ``--no-report`` (what the PDFs cost).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import matplotlib  # noqa: E402

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from labreduce import kinds  # noqa: E402
from labreduce.campaign.hooks import all_hooks  # noqa: E402
from labreduce.campaign.run import run_campaign  # noqa: E402
from labreduce.core.io import safe_name, save_figure, write_csv, write_json  # noqa: E402
from labreduce.reports import render_kind_report  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


class Clock:
    """Wall and CPU seconds per named stage."""

    def __init__(self):
        self.wall = defaultdict(float)
        self.cpu = defaultdict(float)

    def time(self, name, fn, *a, **kw):
        t, c = time.perf_counter(), time.process_time()
        out = fn(*a, **kw)
        self.wall[name] += time.perf_counter() - t
        self.cpu[name] += time.process_time() - c
        return out


def staged_run(campaign: Path, out: Path, report: bool = True) -> Clock:
    """The steps of :func:`labreduce.campaign.run.run_campaign`, each under the clock."""
    clock = Clock()
    results = []
    for kind, folder in kinds.find_in_campaign(campaign):
        res = clock.time(f"{kind.name}: reduce", kind.reduce, folder)
        results.append((kind, res))
        d = out / kind.dirname
        d.mkdir(parents=True, exist_ok=True)

        def tables(res=res, d=d):
            for name, df in res.tables().items():
                write_csv(d / f"{safe_name(name)}.csv", df)

        def figures(res=res, d=d):
            for name, fig in res.figures().items():
                save_figure(fig, d / f"{safe_name(name)}.png")
                plt.close(fig)

        clock.time(f"{kind.name}: tables", tables)
        clock.time(f"{kind.name}: figures", figures)
        clock.time(f"{kind.name}: json", lambda res=res, d=d: write_json(d / "summary.json", res.to_json()))
        if report:
            clock.time(f"{kind.name}: report", render_kind_report, kind, res, out / f"{kind.name}_report.pdf")
    for hook in all_hooks():
        name = hook.__module__.rsplit(".", 1)[-1]
        clock.time(f"hook {name}", hook, campaign, out, results, report=report)
    return clock


def whole(campaign: Path, out: Path, report: bool) -> tuple[float, float]:
    t, c = time.perf_counter(), time.process_time()
    run_campaign(campaign, out, report=report)
    return time.perf_counter() - t, time.process_time() - c


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("campaign", nargs="?", default=str(REPO / "raw_data"))
    p.add_argument("--repeats", type=int, default=1, help="timed runs of the whole campaign (best is kept)")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    campaign = Path(a.campaign)
    with tempfile.TemporaryDirectory(prefix="labreduce-bench-") as tmp:
        tmp = Path(tmp)
        whole(campaign, tmp / "warmup", report=True)  # numba compilation (cached), fonts, imports
        clock = staged_run(campaign, tmp / "staged")
        full = min((whole(campaign, tmp / f"full{i}", True) for i in range(a.repeats)), key=lambda r: r[1])
        bare = min((whole(campaign, tmp / f"bare{i}", False) for i in range(a.repeats)), key=lambda r: r[1])
    tot_wall, tot_cpu = sum(clock.wall.values()), sum(clock.cpu.values())
    by_stage = defaultdict(float)
    for k, v in clock.cpu.items():
        by_stage[k.split(": ")[-1] if ": " in k else "hooks"] += v
    doc = {"stages": [{"stage": k, "wall_s": round(clock.wall[k], 3), "cpu_s": round(clock.cpu[k], 3),
                       "share_of_cpu": round(clock.cpu[k] / tot_cpu, 3)} for k in clock.wall],
           "by_stage_cpu_s": {k: round(v, 3) for k, v in by_stage.items()},
           "staged_total": {"wall_s": round(tot_wall, 3), "cpu_s": round(tot_cpu, 3)},
           "run": {"wall_s": round(full[0], 3), "cpu_s": round(full[1], 3)},
           "run_no_report": {"wall_s": round(bare[0], 3), "cpu_s": round(bare[1], 3)},
           "ratio_run_to_no_report_cpu": round(full[1] / bare[1], 2) if bare[1] else None,
           "target_s": 10.0}
    if a.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{'stage':<34} {'wall s':>8} {'cpu s':>8} {'share':>7}")
    for s in doc["stages"]:
        print(f"{s['stage']:<34} {s['wall_s']:>8.3f} {s['cpu_s']:>8.3f} {s['share_of_cpu']:>7.1%}")
    print(f"{'(sum of stages)':<34} {tot_wall:>8.3f} {tot_cpu:>8.3f}")
    print("by stage (cpu s): " + ", ".join(f"{k} {v:.2f}" for k, v in doc["by_stage_cpu_s"].items()))
    print(f"labreduce run:             wall {full[0]:.2f} s, cpu {full[1]:.2f} s (target < 10 s on 2 idle cores)")
    print(f"labreduce run --no-report: wall {bare[0]:.2f} s, cpu {bare[1]:.2f} s; "
          f"reports cost x{doc['ratio_run_to_no_report_cpu']} of the bare run")
    return 0


if __name__ == "__main__":
    sys.exit(main())
