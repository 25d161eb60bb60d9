"""Benchmark: stream a large DEM collision export (default 10⁷ events) through the dem reduction.

Writes a synthetic EDEM-style collisions.csv (7 regions, P-W and P-P, positions assigned by the regions file of
raw_data/dem) into a temporary folder, then reduces it in a child process and prints events per second and the
child's peak resident memory (which stays near one chunk's worth, not the file size).

    python benchmarks/dem_stream.py [--events 10000000] [--chunk-rows 500000] [--keep DIR]
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def write_export(folder: Path, n_events: int, seed: int = 1, block: int = 1_000_000) -> Path:
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    f = folder / "collisions.csv"
    t0 = 0.0
    with open(f, "w") as fh:
        fh.write("Time [s],Type,Normal Relative Velocity [m/s],Tangential Relative Velocity [m/s],"
                 "Position X [m],Position Y [m],Position Z [m]\n")
        done = 0
        while done < n_events:
            n = min(block, n_events - done)
            t = t0 + np.sort(rng.uniform(0, 1.0 / (n_events / n), n))
            t0 = t[-1]
            r = rng.uniform(0, 0.0195, n)
            phi = rng.uniform(0, 2 * np.pi, n)
            v = rng.rayleigh(3.0, n)
            th = rng.uniform(0, np.pi / 2, n)
            df = pd.DataFrame({"t": t, "type": np.where(rng.random(n) < 0.8, "pw", "pp"),
                               "vn": v * np.sin(th), "vt": v * np.cos(th), "x": r * np.cos(phi),
                               "y": r * np.sin(phi), "z": rng.uniform(0, 0.16, n)})
            df.to_csv(fh, header=False, index=False, float_format="%.6g")
            done += n
    (folder / "simulation.toml").write_text('particle_diameter = "377.5 um"\nfeed_rate = 5000\n'
                                            '[window]\nstart = 0.0\nend = 1.0\n')
    return f


CHILD = """
import sys, time, resource
from labreduce.kinds import dem
t = time.perf_counter()
res = dem.reduce(sys.argv[1], regions=sys.argv[2], chunksize=int(sys.argv[3]))
dt = time.perf_counter() - t
s = res.simulations[0]
print(s.counts["collisions_read"], dt, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, s.R)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--events", type=int, default=10_000_000)
    ap.add_argument("--chunk-rows", type=int, default=500_000)
    ap.add_argument("--keep", type=Path, help="write the export here and keep it (reused when already there)")
    a = ap.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="dem_bench_")) if a.keep is None else a.keep
    try:
        sim = tmp / "sim"
        f = sim / "collisions.csv"
        if a.keep is not None and f.is_file():
            print(f"reusing {f} ({f.stat().st_size / 1e6:.0f} MB)")
        else:
            t = time.perf_counter()
            f = write_export(sim, a.events)
            print(f"wrote {a.events:,} events ({f.stat().st_size / 1e6:.0f} MB) in {time.perf_counter() - t:.1f} s")
        out = subprocess.run([sys.executable, "-c", CHILD, str(sim), str(ROOT / "raw_data" / "dem" / "regions.toml"),
                              str(a.chunk_rows)], capture_output=True, text=True, check=True, cwd=ROOT)
        n, dt, rss_kb, R = out.stdout.split()
        n, dt = int(n), float(dt)
        print(f"streamed {n:,} events in {dt:.1f} s: {n / dt:,.0f} events/s; chunk {a.chunk_rows:,} rows; "
              f"peak RSS {int(rss_kb) / 1024:.0f} MiB (file {f.stat().st_size / 2**20:.0f} MiB); R = {float(R):.4g}")
    finally:
        if a.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
