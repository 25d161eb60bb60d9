"""Benchmark: ``labreduce psd stats`` on a folder of exports, and on a 500-sample Horiba LA-950 file (< 5 s).

Writes, in a temporary folder, a Horiba LA-950 export of ``--records`` samples (92 classes each, the layout of
the real LA-950 export in ../shared/data, written by tests/psd_layouts.py) and a folder holding one file of every
generated layout, then runs ``labreduce psd stats --json`` in this process on each and prints wall seconds. The
baseline is the same command on a 1-sample Horiba file, run first in the same process after one warm-up call, so the ratios say how the
time grows with the number of samples (and the fixed start-up cost is visible apart).

    python benchmarks/psd_folder_stats.py [--records 500] [--repeat 3]
"""
from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from labreduce.cli.main import main  # noqa: E402
from tests import psd_layouts as L  # noqa: E402


def _run(args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        with contextlib.redirect_stdout(io.StringIO()):
            rc = main(["psd", "stats", *args, "--json"])
        best = min(best, time.perf_counter() - t0)
        if rc != 0:
            raise SystemExit(f"psd stats {args} exited {rc}")
    return best


def main_bench(records: int, repeat: int) -> None:
    with tempfile.TemporaryDirectory() as td:
        d = Path(td)
        one = L.write_horiba(d / "horiba_1.txt", n_records=1)
        many = L.write_horiba(d / f"horiba_{records}.txt", n_records=records)
        folder = d / "folder"
        folder.mkdir()
        for name, write in L.WRITERS.items():
            write(folder / f"{name}.txt")
        _run([str(one)], 1)  # warm-up: the first call pays the lazy imports (scipy, the CLI's command modules)
        base = _run([str(one)], repeat)
        t_many = _run([str(many)], repeat)
        t_folder = _run([str(folder)], repeat)
        print(f"baseline: 1-sample Horiba file       {base:8.3f} s")
        print(f"{records}-sample Horiba file            {t_many:8.3f} s  ({t_many / base:6.1f} x baseline, "
              f"{'under' if t_many < 5 else 'OVER'} the 5 s target)")
        print(f"folder of {len(L.WRITERS)} layouts                {t_folder:8.3f} s  ({t_folder / base:6.1f} x baseline)")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--records", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    main_bench(a.records, a.repeat)
