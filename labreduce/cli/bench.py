"""``labreduce bench``: what each numerical and statistical choice costs and buys (issue 8).

    labreduce bench pbm [--quick] [--days D] [--cases fb-2,cfb-3] [--out DIR] [--report] [--json]
    labreduce bench pbm --from-table [FILE] --report      (charts and PDF of the packaged 10-day sweep)
    labreduce bench grid TOLERANCE [--metrics bed|all] [--case NAME] [--json]
    labreduce bench fits | steady | selection | cyclone-line [--quick] [--repeats N] [--out DIR] [--json]
                                          (run the repository scripts benchmarks/fit_estimators_jet_cyclone.py,
                                           steady_state_detection.py, model_selection.py, cyclone_unification.py)

``bench pbm`` runs the work-precision sweep of :mod:`labreduce.pbm.grid` (error in bed d32, d43, mass lost and
make-up times against the sweep's finest run, against wall time) and writes its JSON, CSV and charts to ``--out``
(default ``bench_out``), with ``--report`` also a PDF. ``bench grid`` reads the packaged table and names the
cheapest (classes, Δt, scheme) that meets a requested relative error. The four Monte Carlo scripts print their
summary table (``--json``: one JSON document, the table as records with the meaning and unit of each column, the
settings and the paths written; the human text and the progress bar go to stderr) and write their CSV/chart into
``--out`` (default benchmarks/results of the repository). The small helpers below are what the scripts share.
"""
from __future__ import annotations

import argparse
import importlib.util
import runpy
import sys
from pathlib import Path

from labreduce.cli.main import CommandError, emit, progress
from labreduce.core.io import dumps_json
from labreduce.core.lazy import LazyModule
from labreduce.reports import render_result_report

# the PBM (numba, scipy) loads when a PBM benchmark runs, not for `bench --help` or a benchmark script's --help
pbm_grid = LazyModule("labreduce.pbm.grid")

# ------------------------------------------------------------------------------------------------ script helpers
# used by the benchmarks/*.py scripts so that each prints one JSON document on stdout with --json


def script_arguments(argv, description: str, full: int, quick: int, unit: str, out_default, outputs: str = "CSV and chart"):
    """The options every Monte Carlo script takes, parsed: ``--repeats`` (``full`` by default, ``quick`` with
    ``--quick``; an explicit value wins), ``--quick``, ``--out`` (``out_default``) and ``--json``. Returns
    ``(parser, args)`` with ``args.repeats`` resolved (usage error, exit 2, below 1)."""
    ap = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=None,
                    help=f"{unit} (default {full}; overrides --quick)")
    ap.add_argument("--quick", action="store_true", help=f"{quick} repeats")
    ap.add_argument("--out", default=str(out_default), help=f"folder for the {outputs}")
    ap.add_argument("--json", action="store_true", help="one JSON document on stdout; human text to stderr")
    a = ap.parse_args(argv)
    a.repeats = a.repeats if a.repeats is not None else (quick if a.quick else full)
    if a.repeats < 1:
        ap.error("--repeats must be at least 1")
    return ap, a


def load_generator(name: str):
    """The repository's example-data generator ``scripts/generate_<name>.py`` as a module (the Monte Carlo
    benchmarks draw their synthetic campaigns with it)."""
    path = Path(__file__).resolve().parents[2] / "scripts" / f"generate_{name}.py"
    spec = importlib.util.spec_from_file_location(f"generate_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def say_for(as_json: bool):
    """``print`` for the scripts' human text: to stderr when stdout carries the JSON document."""
    def say(*a, **k):
        print(*a, file=sys.stderr if as_json else sys.stdout, **k)
    return say


def out_dir(parser, out) -> Path:
    """Create the ``--out`` folder; a path that cannot be a folder is a usage error (argparse: exit 2)."""
    d = Path(out)
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        parser.error(f"--out {out}: cannot create the output folder ({e.strerror or e})")
    return d


def table_doc(df, columns: dict) -> dict:
    """A summary table as ``{"columns": {name: meaning with unit}, "records": [...]}``.

    Every column of ``df`` must be described (a KeyError here means a new column without its meaning).
    """
    return {"columns": {c: columns[c] for c in df.columns}, "records": df.to_dict("records")}


def print_doc(doc: dict) -> None:
    """The one JSON document on stdout (NaN/inf as null, numpy scalars as numbers)."""
    sys.stdout.write(dumps_json(doc) + "\n")
    sys.stdout.flush()


def _pbm_speed(args) -> int:
    """``bench pbm --speed``: benchmarks/pbm_speed.py (thesis scheme and fast converged scheme on cfb-3, steps/s,
    ratio to the thesis's 150 steps/s; ``--against REV`` side by side with an earlier implementation)."""
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "pbm_speed.py"
    if not path.is_file():
        raise CommandError(f"pbm_speed.py is a repository benchmark (not installed): {path} not found")
    argv = ["--skip-reference"] + (["--days", str(args.days)] if args.days else [])
    argv += (["--against", args.against] if args.against else []) + (["--json"] if args.json else [])
    old = sys.argv
    try:
        sys.argv = [str(path)] + argv
        runpy.run_path(str(path), run_name="__main__")
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        sys.argv = old
    return 0


def cmd_pbm(args) -> int:
    if args.speed or args.against:
        return _pbm_speed(args)
    import matplotlib  # heavy: loaded only by the charting command

    matplotlib.use("Agg")

    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    results = []
    if args.from_table:
        # charts, tables and report of a sweep already run (the packaged table by default), no simulation
        src = None if args.from_table == "packaged" else args.from_table
        results = [c for c in pbm_grid.load_table(src)["cases"] if c["case"] in cases] or \
            pbm_grid.load_table(src)["cases"]
    for c in ([] if args.from_table else cases):
        plan = pbm_grid.quick_plan(c) if args.quick else pbm_grid.full_plan(c)
        if args.days:
            plan.t_days = float(args.days)
        results.append(pbm_grid.sweep(plan, progress=progress))
    out = Path(args.out)
    written = [str(p) for p in pbm_grid.write_outputs(results, out)]
    if args.report:
        written.append(str(render_result_report(pbm_grid.make_result(results), out / "work_precision_report.pdf",
                                                title="PBM work-precision")))
    doc = {"summary": pbm_grid.summarise(results), "class_count_sentence": pbm_grid.class_count_sentence(results),
           "written": written}
    emit(args, doc, pbm_grid.summary_text(results) + "\n  written: " + ", ".join(written))
    return 0


def cmd_grid(args) -> int:
    n, dt, scheme = pbm_grid.choose_grid(args.tolerance, metrics=args.metrics, case=args.case)
    doc = {"tolerance": args.tolerance, "metrics": args.metrics, "n_classes": n, "dt_s": dt, "scheme": scheme}
    emit(args, doc, f"within {100 * args.tolerance:g} % ({args.metrics}): {scheme} scheme, dt {dt:g} s, {n} classes")
    return 0


def _script(name: str):
    def run(args) -> int:
        path = Path(__file__).resolve().parents[2] / "benchmarks" / name
        if not path.is_file():
            raise CommandError(f"{name} is a repository benchmark (not installed): {path} not found")
        if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
            raise CommandError(f"--out {args.out} exists and is not a folder")
        if args.repeats is not None and args.repeats < 1:
            raise CommandError(f"--repeats must be at least 1 (got {args.repeats})")
        script_argv = (["--quick"] if args.quick else []) + (["--json"] if args.json else [])
        script_argv += (["--repeats", str(args.repeats)] if args.repeats is not None else [])
        script_argv += (["--out", str(args.out)] if args.out is not None else [])
        argv = sys.argv
        try:
            sys.argv = [str(path)] + script_argv
            runpy.run_path(str(path), run_name="__main__")
        except SystemExit as e:  # argparse's usage errors are 2; a message instead of a code is a failure
            return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
        finally:
            sys.argv = argv
        return 0
    return run


def register(subparsers) -> None:
    p = subparsers.add_parser("bench", help="work-precision and estimator benchmarks (speed against accuracy)",
                              description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="bench_command", metavar="SUBCOMMAND")
    sub.required = True
    s = sub.add_parser("pbm", help="PBM work-precision sweep (scheme, dt, classes) for fb-2 and cfb-3")
    s.add_argument("--quick", action="store_true", help="0.05 simulated days per run (about a minute)")
    s.add_argument("--days", type=float, default=None, help="simulated days per run (default: quick 0.05, full 10)")
    s.add_argument("--cases", default="fb-2,cfb-3", help="comma-separated PBM cases (default fb-2,cfb-3)")
    s.add_argument("--out", default="bench_out", help="output folder (default bench_out)")
    s.add_argument("--report", action="store_true", help="also write work_precision_report.pdf")
    s.add_argument("--from-table", nargs="?", const="packaged", default=None, metavar="FILE",
                   help="no simulation: chart and report a sweep already run (default: the packaged table)")
    s.add_argument("--speed", action="store_true",
                   help="speed instead: thesis scheme (490 classes, dt 0.5 s) and the fast converged scheme on cfb-3 "
                        "(default 10 days), steps/s and the ratio to the thesis's 150 steps/s")
    s.add_argument("--against", metavar="REV", help="with --speed: side by side with git revision REV")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_pbm)
    g = sub.add_parser("grid", help="cheapest PBM classes/dt/scheme for a relative error, from the packaged table")
    g.add_argument("tolerance", type=float, help="relative error, e.g. 0.005 for 0.5 %%")
    g.add_argument("--metrics", default="bed", choices=["bed", "all"],
                   help="bed: d32 and d43 (default); all: also mass lost and make-up times")
    g.add_argument("--case", default=None, help="one case of the table instead of all")
    g.add_argument("--json", action="store_true", help="print JSON")
    g.set_defaults(func=cmd_grid)
    for name, script, what, counts in (
            ("fits", "fit_estimators_jet_cyclone.py", "jet/cyclone power-law estimators (Monte Carlo)",
             "campaigns per scenario: 300, --quick 60"),
            ("steady", "steady_state_detection.py", "steady-state criterion false/missed rates",
             "segments per cell: 400, --quick 100"),
            ("selection", "model_selection.py",
             "nested-model choice (impact intercept): false alarms, power, prediction error",
             "campaigns per b_sp: 200, --quick 40"),
            ("cyclone-line", "cyclone_unification.py",
             "cyclone unification-line estimators: bias, coverage, intercept-test rates",
             "campaigns per b_cyc: 300, --quick 40")):
        b = sub.add_parser(name, help=what, description=f"{what}: runs benchmarks/{script} of the repository "
                           "(not installed with the package). Exit 0 ok, 2 bad input (e.g. an --out that is a file).")
        b.add_argument("--quick", action="store_true",
                       help=f"fewer Monte Carlo repeats ({counts})")
        b.add_argument("--repeats", type=int, default=None, metavar="N",
                       help=f"Monte Carlo repeats (overrides --quick; {counts})")
        b.add_argument("--out", default=None, metavar="DIR",
                       help="folder for the CSV and chart (created; default benchmarks/results of the repository)")
        b.add_argument("--json", action="store_true",
                       help="print one JSON document on stdout: the summary table as records with each column's "
                            "meaning and unit, the settings (repeats, seed) and the paths written; human text "
                            "and progress go to stderr")
        b.set_defaults(func=_script(script))
