"""Benchmark of ``labreduce pbm predict``: N-sample prediction of cfb-3 (Table 6-6) at the 0.5 % numerics of the
work-precision table, on a local Dask cluster of 1 and of 2 worker processes; prints wall time, samples/s and the
scaling efficiency E = t(1 worker) / (2 t(2 workers)). Target (issue 21): 200 samples in <= 60 s on 2 cores.

    python benchmarks/pbm_predict.py [--samples 200] [--days 10] [--kernels FILE] [--workers 1,2] [--json]

Kernels: ``--kernels FILE`` (a campaign's kernels.json), else the thesis Table 6-4 set with a benchmark
covariance (jet c_jet/b_jet 10 %/20 % relative, correlation 0.5; bubbling bed c_bb 10 %) so that the draws
differ; the numbers are for timing, not a prediction. Each cluster is started (and the numba cache of the
workers warmed by one short run) before the clock starts; the two runs must give identical bands (same seed),
which the benchmark checks.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from labreduce import kernels as kmod  # noqa: E402
from labreduce import pbm  # noqa: E402
from labreduce.studies import sampling  # noqa: E402
from labreduce.studies.engine import dask_client  # noqa: E402
from labreduce.studies.predict import numerics, predict  # noqa: E402


def benchmark_kernels(path: Path) -> Path:
    doc = kmod.thesis_kernels("simulation").to_dict()
    for k in doc["kernels"]:
        p = k["parameters"]
        if k["type"] == "jet":
            sc, sb = 0.1 * p["c_jet"]["value"], 0.2 * p["b_jet"]["value"]
            k["covariance"] = {"names": ["c_jet", "b_jet"], "matrix": [[sc * sc, 0.5 * sc * sb],
                                                                      [0.5 * sc * sb, sb * sb]]}
        if k["type"] == "bubbling_bed" and "c_bb" in p:
            s = 0.1 * p["c_bb"]["value"]
            k["covariance"] = {"names": ["c_bb"], "matrix": [[s * s]]}
    path.write_text(json.dumps(doc))
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--days", type=float, default=None, help="simulated days (default: the case's 10)")
    ap.add_argument("--kernels", type=Path)
    ap.add_argument("--workers", default="1,2", help="worker counts to time (comma-separated)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    raw = pbm.get_case("cfb-3")
    num = numerics(raw, days=a.days)
    with tempfile.TemporaryDirectory() as tmp:
        kfile = a.kernels or benchmark_kernels(Path(tmp) / "kernels.json")
        dist = sampling.distribution(sampling.load_kernel_file(kfile), "F-CLC", source=f"file {kfile}")
    rows, bands = [], {}
    for w in [int(x) for x in a.workers.split(",")]:
        with dask_client(workers=w) as client:
            predict(raw, dist, samples=w, seed=a.seed, numerics_={**num, "t_days": 0.05}, client=client)  # warm-up
            t0 = time.perf_counter()
            res = predict(raw, dist, samples=a.samples, seed=a.seed, numerics_=num, client=client)
            wall = time.perf_counter() - t0
        bands[w] = res.bands()
        rows.append({"workers": w, "samples": a.samples, "succeeded": res.n_ok, "wall_s": wall,
                     "samples_per_s": a.samples / wall})
    t = {r["workers"]: r["wall_s"] for r in rows}
    eff = t[1] / (2 * t[2]) if 1 in t and 2 in t else None
    same = len({json.dumps(b, sort_keys=True) for b in bands.values()}) == 1
    doc = {"case": "cfb-3", "numerics": num, "runs": rows, "scaling_efficiency_1_to_2": eff,
           "identical_bands_across_workers": same, "target_s": 60.0, "cores": os.cpu_count()}
    if a.json:
        print(json.dumps(doc, indent=2))
    else:
        print(f"pbm predict cfb-3, {a.samples} samples, numerics {num}")
        for r in rows:
            print(f"  {r['workers']} worker(s): {r['wall_s']:.1f} s, {r['samples_per_s']:.3g} samples/s "
                  f"({r['succeeded']} ok)")
        if eff is not None:
            print(f"  scaling efficiency 1 -> 2 workers: {eff:.2f}")
        print(f"  identical bands across worker counts: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
