"""Start time of the ``labreduce`` command (issue 19): CPU seconds of ``--help`` and of each command's ``--help``,
as ratios against a bare ``python -c pass`` run in the same process, so that a loaded machine still compares.

    python benchmarks/cli_start.py [--repeats 3]

Before issue 19 every command imported every kind (numpy, scipy, numba, pint, matplotlib): ``labreduce --help``
took about 8.6 s on an idle 2-core machine. Now the parser is built from the kind registrations and only the command
named on the command line loads its module.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS = (["--help"], ["run", "--help"], ["reduce", "--help"], ["template", "--help"], ["kernels", "--help"],
            ["report", "--help"], ["reduce", "impact", "--help"], ["psd", "--help"], ["pbm", "--help"],
            ["bench", "--help"])


def _cpu_and_wall(argv: list[str]) -> tuple[float, float]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "LABREDUCE_NO_PROGRESS": "1"}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *argv], cwd=ROOT, env=env, stdout=subprocess.DEVNULL, check=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per command; the fastest counts (default 3)")
    a = ap.parse_args()
    base = min(_cpu_and_wall(["-c", "pass"]) for _ in range(a.repeats))
    print(f"python -c pass: {base[0]:.2f} s CPU, {base[1]:.2f} s wall (the baseline)")
    print(f"{'command':<32} {'CPU s':>7} {'wall s':>7} {'CPU / baseline':>15}")
    for cmd in COMMANDS:
        cpu, wall = min(_cpu_and_wall(["-m", "labreduce", *cmd]) for _ in range(a.repeats))
        print(f"{'labreduce ' + ' '.join(cmd):<32} {cpu:>7.2f} {wall:>7.2f} {cpu / base[0]:>15.1f}")


if __name__ == "__main__":
    main()
