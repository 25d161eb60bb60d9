"""PBM speed benchmark on the CFB default case cfb-3 (Table 6-6: 490 classes, 10 days, make-up at 0.5 % loss).

Prints steps/s, wall time and the ratio to the thesis's Matlab code (150 steps/s, 3.2 h for this case), for
  1. the thesis scheme at dt = 0.5 s on 490 equal classes (issue 20's bar: <= 3 s on one core),
  2. the thesis scheme at dt = 0.1 s (a finer-step comparison on the same grid),
  3. the fast scheme at the converged preset (geometric grid, 200 classes, dt 600 s; issue 20's bar: <= 0.3 s).

    python benchmarks/pbm_speed.py [--days 10] [--fast-dt 60] [--skip-reference] [--json]
    python benchmarks/pbm_speed.py --against REV [--days 0.5] [--fast-days D] [--repeats 3] [--json]

Numba compilation is done (and cached) by a short warm-up run before timing. Wall and CPU (process) time are
both printed: on a shared machine the CPU time is the one-core figure.

``--against REV`` times this tree against the package of git revision REV side by side: REV is extracted with
``git archive`` into a temporary folder and each run (thesis scheme Δt 0.5 s, fast scheme Δt ``--fast-dt``) is
timed in a fresh subprocess with PYTHONPATH on one tree or the other, alternating old/new ``--repeats`` times;
the best CPU time of each is compared (ratio new/old; 1.10 is the 10 % regression limit).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from labreduce import pbm  # noqa: E402
from labreduce.pbm import model as pbm_model  # noqa: E402
from labreduce.pbm import numerics as pbm_numerics  # noqa: E402

THESIS_STEPS_PER_S = 150.0


def run_cfb3(scheme, dt, days):
    """cfb-3 with the thesis numerics (490 equal classes) for the thesis scheme and the converged preset
    (geometric grid, within 0.5 %) for the fast scheme; a tree before issue 20 has no ``numerics`` and runs its
    own defaults (490 equal classes for both)."""
    try:
        return pbm.run_case("cfb-3", numerics="thesis" if scheme == "thesis" else "converged", scheme=scheme, dt=dt,
                            t_days=days)
    except TypeError:
        return pbm.run_case("cfb-3", scheme=scheme, dt=dt, t_days=days)


def run_cfb3_single_pass(dt, days):
    """cfb-3 at the converged preset with the circulation loop in one quasi-steady pass per step
    (``simulation.loop = "single_pass"``, opt-in; docs/pbm.md "Speed")."""
    cfg = pbm.build_case("cfb-3")
    pbm_numerics.apply(cfg, "converged")
    cfg.simulation["loop"] = "single_pass"
    return pbm_model.run(pbm_model.build(cfg), scheme="fast", dt=dt, t_days=days)


def timed(scheme, dt, days):
    t, c = time.perf_counter(), time.process_time()
    res = run_cfb3_single_pass(dt, days) if scheme == "single_pass" else run_cfb3(scheme, dt, days)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    res.cpu_s = cpu
    return res, wall


def row(label, res, wall):
    sps = res.steps / wall
    # the thesis's Matlab code needs (simulated time / 0.5 s) / 150 s for the same simulated time
    matlab_s = res.t_end_s / 0.5 / THESIS_STEPS_PER_S
    return {"run": label, "scheme": res.scheme, "dt_s": res.dt, "steps": res.steps, "wall_s": round(wall, 3),
            "cpu_s": round(res.cpu_s, 3), "steps_per_cpu_s": round(res.steps / res.cpu_s, 1),
            "steps_per_s": round(sps, 1), "ratio_to_150_steps_per_s": round(sps / THESIS_STEPS_PER_S, 1),
            "speedup_vs_thesis_matlab_same_simulated_time": round(matlab_s / wall, 1),
            "bed_d32_um": res.bed_d32_um, "bed_d43_um": res.bed_d43_um, "mass_lost_kg": res.mass_lost,
            "makeups": res.n_makeups, "mass_balance_rel_error": res.mass_balance_rel_error}


REPO = Path(__file__).resolve().parents[1]


def worker(scheme: str, dt: float, days: float) -> dict:
    """One timed run of cfb-3 in this process (after a warm-up that loads the numba cache)."""
    run_cfb3(scheme, dt, min(days, 0.001 if scheme == "thesis" else 0.01))
    res, wall = timed(scheme, dt, days)
    return {"wall_s": wall, "cpu_s": res.cpu_s, "steps": res.steps, "bed_d32_um": res.bed_d32_um,
            "mass_lost": res.mass_lost, "package": pbm.__file__}


def extract(rev: str, dest: Path) -> Path:
    """The ``labreduce`` package of git revision ``rev`` extracted into ``dest`` (``git archive``)."""
    tar = dest / "rev.tar"
    with open(tar, "wb") as f:
        subprocess.run(["git", "-C", str(REPO), "archive", rev, "labreduce"], stdout=f, check=True)
    with tarfile.open(tar) as t:
        t.extractall(dest, filter="data")
    return dest


def _timed_in(tree: Path, scheme: str, dt: float, days: float) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), NUMBA_NUM_THREADS="1", LABREDUCE_NO_PROGRESS="1")
    out = subprocess.run([sys.executable, __file__, "--worker", scheme, str(dt), str(days)], env=env, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def against(rev: str, days: float, fast_dt: float, repeats: int, as_json: bool, fast_days: float | None = None) -> int:
    """Time this tree against revision ``rev`` side by side (alternating subprocesses); print both and the ratio."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="pbm_speed_") as tmp:
        old = extract(rev, Path(tmp))
        for label, scheme, dt, days in (("thesis dt=0.5 s", "thesis", 0.5, days),
                                        (f"fast dt={fast_dt:g} s", "fast", fast_dt, fast_days or days)):
            runs = {"old": [], "new": []}
            for _ in range(repeats):
                runs["old"].append(_timed_in(old, scheme, dt, days))
                runs["new"].append(_timed_in(REPO, scheme, dt, days))
            best = {k: min(v, key=lambda r: r["cpu_s"]) for k, v in runs.items()}
            same = all(best["old"][k] == best["new"][k] for k in ("steps", "bed_d32_um", "mass_lost"))
            rows.append({"run": label, "days": days, "steps": best["new"]["steps"], "repeats": repeats,
                         "old_cpu_s": best["old"]["cpu_s"], "new_cpu_s": best["new"]["cpu_s"],
                         "old_wall_s": min(r["wall_s"] for r in runs["old"]),
                         "new_wall_s": min(r["wall_s"] for r in runs["new"]),
                         "ratio_cpu_new_over_old": best["new"]["cpu_s"] / best["old"]["cpu_s"],
                         "identical_results": same})
    if as_json:
        print(json.dumps({"against": rev, "rows": rows}, indent=2))
        return 0
    print(f"cfb-3, 490 classes: this tree against {rev} (best CPU time of {repeats}, alternating)")
    for r in rows:
        print(f"  {r['run']:<18} {r['days']:>5g} days {r['steps']:>8} steps  old {r['old_cpu_s']:7.2f} s CPU "
              f"({r['old_wall_s']:.2f} s wall)"
              f"  new {r['new_cpu_s']:7.2f} s CPU ({r['new_wall_s']:.2f} s wall)  ratio new/old "
              f"{r['ratio_cpu_new_over_old']:.3f}  results identical: {r['identical_results']}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=float, default=None, help="simulated days (default 10; 0.5 with --against)")
    ap.add_argument("--fast-dt", type=float, default=600.0, help="fast scheme step [s] (default: the converged "
                    "preset's 600 s)")
    ap.add_argument("--skip-reference", action="store_true", help="skip the dt = 0.1 s thesis run")
    ap.add_argument("--against", metavar="REV", help="time this tree against git revision REV side by side")
    ap.add_argument("--repeats", type=int, default=3, help="with --against: runs of each tree (alternating)")
    ap.add_argument("--fast-days", type=float, default=None,
                    help="with --against: days of the fast run (default --days)")
    ap.add_argument("--worker", nargs=3, metavar=("SCHEME", "DT", "DAYS"), help=argparse.SUPPRESS)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.worker:
        print(json.dumps(worker(a.worker[0], float(a.worker[1]), float(a.worker[2]))))
        return 0
    if a.against:
        return against(a.against, a.days or 0.5, a.fast_dt, a.repeats, a.json, a.fast_days)
    a.days = a.days or 10.0
    run_cfb3("thesis", 0.5, 0.001)  # compile / load the numba cache
    run_cfb3("fast", a.fast_dt, 0.01)
    rows = []
    res, wall = timed("thesis", 0.5, a.days)
    rows.append(row("thesis dt=0.5 s", res, wall))
    ref = None
    if not a.skip_reference:
        ref, wall = timed("thesis", 0.1, a.days)
        rows.append(row("thesis dt=0.1 s (reference)", ref, wall))
    fres, wall = timed("fast", a.fast_dt, a.days)
    rows.append(row(f"fast dt={a.fast_dt:g} s", fres, wall))
    run_cfb3_single_pass(a.fast_dt, 0.01)
    sres, wall = timed("single_pass", a.fast_dt, a.days)
    rows.append(row(f"fast dt={a.fast_dt:g} s single-pass loop", sres, wall))
    base = ref or res
    cmp = {k: abs(getattr(fres, k) - getattr(base, k)) / abs(getattr(base, k)) * 100
           for k in ("bed_d32_um", "bed_d43_um", "mass_lost")}
    cmp["makeups_fast"] = fres.n_makeups
    cmp["makeups_reference"] = base.n_makeups
    if a.json:
        print(json.dumps({"rows": rows, "fast_vs_reference_percent": cmp}, indent=2))
        return 0
    print(f"cfb-3, {a.days:g} days; thesis scheme on 490 equal classes, fast scheme at the converged preset; "
          f"thesis Matlab: {THESIS_STEPS_PER_S:g} steps/s")
    for r in rows:
        print(f"  {r['run']:<30} {r['steps']:>9} steps  {r['wall_s']:>8.2f} s wall ({r['cpu_s']:.2f} s CPU)  {r['steps_per_s']:>10.0f} steps/s "
              f"(x{r['ratio_to_150_steps_per_s']:g}; {r['speedup_vs_thesis_matlab_same_simulated_time']:g}x faster than "
              f"the 3.2 h Matlab run)  d32 {r['bed_d32_um']:.3f}  d43 {r['bed_d43_um']:.3f}  "
              f"lost {r['mass_lost_kg'] * 1e3:.4f} g  make-ups {r['makeups']}  balance {r['mass_balance_rel_error']:.1e}")
    print(f"  fast vs {'thesis dt=0.1 s' if ref else 'thesis dt=0.5 s'}: d32 {cmp['bed_d32_um']:.3f} %, "
          f"d43 {cmp['bed_d43_um']:.3f} %, mass lost {cmp['mass_lost']:.3f} %, make-ups {cmp['makeups_fast']} vs "
          f"{cmp['makeups_reference']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
