"""Benchmark: large inputs are read in seconds and in bounded memory.

Generates, in a temporary folder,

* a 10-year twice-daily jet weighing log (``weighings`` sheet of ~7300 rows, the EXP1 set-up sheets) as an .xlsx
  and as a folder of sheet CSVs;
* a 10 000-record Mastersizer 2000 wide CSV (the layout of paddy-r/PSD-Analyser example1, one record per line);
* a ~50 MB PSD "CSV" of random bytes, and with ``--huge-sheet`` a ~50 MB data-entry CSV sheet (impact ``runs``),

then reads each one (and reduces the weighing log) and prints wall seconds and the tracemalloc peak in MB.

    python benchmarks/large_inputs.py [--years 10] [--records 10000] [--huge-mb 50] [--huge-sheet] [--keep DIR]

The generators are imported by tests/test_large_inputs.py, which asserts (loose) memory bounds only.
"""
from __future__ import annotations

import argparse
import csv
import shutil
import tempfile
import time
import tracemalloc
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
import openpyxl

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
JET_SRC = ROOT / "raw_data" / "jet" / "EXP1_F-CLC.xlsx"
MASTERSIZER_SRC = SHARED / "psd_exports" / "paddy-r__PSD-Analyser__example1.csv"
IMPACT_SRC = ROOT / "raw_data" / "impact" / "impact_F-CLC_washed.xlsx"


def weighing_log_rows(years: float = 10.0, seed: int = 7) -> list[list]:
    """Twice-daily filter weighings over ``years``: a slowly filling filter (a few g/day in porous operation, more
    with the jet), a new filter (tare) every 60 days, jet periods of 20 days every 50 days at 55/75 m/s."""
    rng = np.random.default_rng(seed)
    n = int(round(years * 365.25 * 2))
    t0 = datetime(2009, 1, 5, 8, 30)
    rows, mass, since_new = [], 412.0, 0
    for i in range(n):
        t = t0 + timedelta(days=i // 2, hours=0 if i % 2 == 0 else 9, minutes=int(rng.integers(0, 20)))
        day = i / 2
        jet = (day % 50) >= 30
        replaced = i > 0 and since_new >= 120
        if replaced:
            mass, since_new = 410.0 + float(rng.normal(0, 0.5)), 0
        else:
            mass += (1.2 if jet else 0.3) * (0.5 + rng.random())
            since_new += 1
        u = (55.0 if (day // 50) % 2 == 0 else 75.0) if jet else None
        rows.append([t.strftime("%Y-%m-%d %H:%M"), round(mass, 3), "jet" if jet else "porous", u,
                     5.0 if jet else None, bool(replaced), ""])
    return rows


def write_weighing_log(dest: Path, years: float = 10.0, fmt: str = "xlsx") -> Path:
    """The EXP1 jet workbook with its weighings replaced by a ``years``-long log (``fmt`` xlsx or csv folder)."""
    src = openpyxl.load_workbook(JET_SRC, data_only=True)
    sheets = {ws.title: [list(r) for r in ws.iter_rows(values_only=True)] for ws in src.worksheets}
    sheets["weighings"] = [sheets["weighings"][0]] + weighing_log_rows(years)
    if fmt == "csv":
        dest.mkdir(parents=True, exist_ok=True)
        for name, rows in sheets.items():
            with open(dest / f"{name}.csv", "w", encoding="utf-8", newline="") as f:
                csv.writer(f, lineterminator="\n").writerows([["" if v is None else v for v in r] for r in rows])
        return dest
    wb = openpyxl.Workbook(write_only=True)
    for name, rows in sheets.items():
        ws = wb.create_sheet(name)
        for r in rows:
            ws.append(r)
    dest.parent.mkdir(parents=True, exist_ok=True)
    wb.save(dest)
    return dest


def write_mastersizer_csv(dest: Path, records: int = 10_000, seed: int = 3) -> Path:
    """A Mastersizer 2000 wide CSV of ``records`` records: the example's header and size rows, then one line per
    record with its distribution shifted and scaled at random (values still summing to 100 %)."""
    rng = np.random.default_rng(seed)
    with open(MASTERSIZER_SRC, encoding="utf-8", newline="") as f:
        rows = list(csv.reader(f))
    header, sizes, rec = rows[0], rows[1], rows[2]
    j0 = next(j for j, v in enumerate(sizes) if v.strip())
    n_bins = sum(1 for v in sizes[j0:] if v.strip()) - 1
    k0 = j0 + 1   # the % in column j is the class between the edges of columns j-1 and j
    base = np.array([float(x or 0) for x in rec[k0:k0 + n_bins]])
    dest.parent.mkdir(parents=True, exist_ok=True)
    with open(dest, "w", encoding="utf-8", newline="") as f:
        w = csv.writer(f, lineterminator="\r\n")
        w.writerow(header)
        w.writerow(sizes)
        for i in range(records):
            v = np.roll(base, int(rng.integers(-3, 4))) * (1 + 0.05 * rng.random(n_bins))
            v = 100.0 * v / v.sum()
            out = list(rec)
            out[0] = f"sample {i + 1:05d}"
            out[k0:k0 + n_bins] = [f"{x:.6f}" for x in v]
            w.writerow(out)
    return dest


def write_random_bytes(dest: Path, mb: float = 50.0, seed: int = 5) -> Path:
    rng = np.random.default_rng(seed)
    with open(dest, "wb") as f:
        for _ in range(int(mb)):
            f.write(rng.integers(0, 256, 1 << 20, dtype=np.uint8).tobytes())
    return dest


def write_huge_runs_sheet(dest: Path, mb: float = 50.0) -> Path:
    """A folder whose ``runs.csv`` (the impact data-entry sheet) repeats the example rows to ~``mb`` MB, with
    unique run ids; the other sheets are the example's."""
    src = openpyxl.load_workbook(IMPACT_SRC, data_only=True)
    dest.mkdir(parents=True, exist_ok=True)
    for ws in src.worksheets:
        rows = [["" if v is None else v for v in r] for r in ws.iter_rows(values_only=True)]
        with open(dest / f"{ws.title}.csv", "w", encoding="utf-8", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(rows[0])
            if ws.title != "runs":
                w.writerows(rows[1:])
                continue
            body, k = rows[1:], 0
            while f.tell() < mb * 1e6:
                for r in body:
                    r = list(r)
                    if k:   # the first copy keeps the ids the other sheets refer to
                        r[0] = f"{r[0]}-{k}"
                    w.writerow(r)
                k += 1
    return dest


def measure(fn) -> tuple[float, float, object]:
    """(wall seconds, tracemalloc peak MB, return value or the exception) of ``fn()``: timed in one call without
    tracing (tracemalloc slows Python several-fold), the peak from a second, traced call."""
    def call():
        try:
            return fn()
        except Exception as e:  # an InputError is an outcome too (a refused huge file)
            return e

    t = time.perf_counter()
    out = call()
    dt = time.perf_counter() - t
    tracemalloc.start()
    call()
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return dt, peak, out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--years", type=float, default=10.0)
    ap.add_argument("--records", type=int, default=10_000)
    ap.add_argument("--huge-mb", type=float, default=50.0)
    ap.add_argument("--keep", type=Path, help="write the inputs here and keep them")
    ap.add_argument("--huge-sheet", action="store_true",
                    help="also reduce a --huge-mb impact runs.csv (minutes)")
    a = ap.parse_args(argv)

    from labreduce import kinds
    from labreduce.core.errors import InputError
    from labreduce.kinds.jet.schema import SCHEMA, validate_weighings
    from labreduce.readers.psd import read_psd
    from labreduce.readers.workbook import read_workbook

    tmp = Path(tempfile.mkdtemp(prefix="labreduce_large_"))
    d = a.keep or tmp
    d.mkdir(parents=True, exist_ok=True)
    try:
        rows = []
        for fmt in ("xlsx", "csv"):
            p = write_weighing_log(d / ("weighing_log.xlsx" if fmt == "xlsx" else "weighing_log_csv"), a.years, fmt)
            rows.append((f"jet weighing log {a.years:g} y ({fmt}), read", p,
                         lambda p=p: len(validate_weighings(read_workbook(p, SCHEMA)["weighings"]))))
            rows.append((f"jet weighing log {a.years:g} y ({fmt}), reduce", p,
                         lambda p=p: kinds.get("jet").reduce(p)))
        p = write_mastersizer_csv(d / "mastersizer_10k.csv", a.records)
        rows.append((f"Mastersizer wide CSV, {a.records} records, read", p, lambda p=p: len(read_psd(p).records)))
        rows.append((f"Mastersizer wide CSV, {a.records} records, psd stats", p, lambda p=p: _stats(p)))
        p = write_random_bytes(d / "noise.csv", a.huge_mb)
        rows.append((f"{a.huge_mb:g} MB random bytes as a PSD CSV", p, lambda p=p: read_psd(p)))
        if a.huge_sheet:
            p = write_huge_runs_sheet(d / "huge_runs", a.huge_mb)
            rows.append((f"{a.huge_mb:g} MB impact runs.csv, reduce", p, lambda p=p: kinds.get("impact").reduce(p)))
        print(f"{'input':58s} {'size MB':>8s} {'seconds':>8s} {'peak MB':>8s}  outcome", flush=True)
        for label, p, fn in rows:
            size = sum(f.stat().st_size for f in ([p] if p.is_file() else p.rglob("*"))) / 1e6
            dt, peak, out = measure(fn)
            if isinstance(out, InputError):
                outcome = f"refused (exit 2): {str(out)[-60:]}"
            elif isinstance(out, Exception):
                outcome = f"INTERNAL ERROR {type(out).__name__}: {str(out)[:50]}"
            else:
                outcome = f"{out}" if isinstance(out, int) else "ok"
            print(f"{label:58s} {size:8.1f} {dt:8.2f} {peak:8.1f}  {outcome}", flush=True)
    finally:
        if a.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


def _stats(p):
    from labreduce.cli.psd import sample_stats

    return len(sample_stats(p))


if __name__ == "__main__":
    main()
