"""``labreduce bench``: what each numerical and statistical choice costs and buys (issue 8).

    labreduce bench pbm [--quick] [--days D] [--cases fb-2,cfb-3] [--out DIR] [--report] [--json]
    labreduce bench pbm --from-table [FILE] --report      (charts and PDF of the packaged 10-day sweep)
    labreduce bench grid TOLERANCE [--metrics bed|all] [--case NAME] [--json]
    labreduce bench fits | steady         (run benchmarks/fit_estimators_jet_cyclone.py / steady_state_detection.py)

``bench pbm`` runs the work-precision sweep of :mod:`labreduce.pbm_grid` (error in bed d32, d43, mass lost and
make-up times against the sweep's finest run, against wall time) and writes its JSON, CSV and charts to ``--out``
(default ``bench_out``), with ``--report`` also a PDF. ``bench grid`` reads the packaged table and names the
cheapest (classes, Δt, scheme) that meets a requested relative error.
"""
from __future__ import annotations

import runpy
import sys
from pathlib import Path


def cmd_pbm(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from labreduce import pbm_grid
    from labreduce.cli.main import emit, progress
    from labreduce.io import save_figure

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
    out.mkdir(parents=True, exist_ok=True)
    pbm_grid.write_table(results, out / "work_precision.json")
    pbm_grid.results_table(results).to_csv(out / "work_precision.csv", index=False)
    save_figure(pbm_grid.figure_work_precision(results), out / "work_precision.png")
    save_figure(pbm_grid.figure_class_count(results), out / "class_count.png")
    written = [str(out / n) for n in ("work_precision.json", "work_precision.csv", "work_precision.png",
                                      "class_count.png")]
    if args.report:
        from labreduce.reports import render_result_report

        written.append(str(render_result_report(pbm_grid.make_result(results), out / "work_precision_report.pdf",
                                                title="PBM work-precision")))
    doc = {"summary": pbm_grid.summarise(results), "class_count_sentence": pbm_grid.class_count_sentence(results),
           "written": written}
    emit(args, doc, pbm_grid.summary_text(results) + "\n  written: " + ", ".join(written))
    return 0


def cmd_grid(args) -> int:
    from labreduce import pbm_grid
    from labreduce.cli.main import emit

    n, dt, scheme = pbm_grid.choose_grid(args.tolerance, metrics=args.metrics, case=args.case)
    doc = {"tolerance": args.tolerance, "metrics": args.metrics, "n_classes": n, "dt_s": dt, "scheme": scheme}
    emit(args, doc, f"within {100 * args.tolerance:g} % ({args.metrics}): {scheme} scheme, dt {dt:g} s, {n} classes")
    return 0


def _script(name: str):
    def run(args) -> int:
        from labreduce.cli.main import CommandError

        path = Path(__file__).resolve().parents[2] / "benchmarks" / name
        if not path.is_file():
            raise CommandError(f"{name} is a repository benchmark (not installed): {path} not found")
        argv = sys.argv
        try:
            sys.argv = [str(path)] + (["--quick"] if args.quick else [])
            runpy.run_path(str(path), run_name="__main__")
        except SystemExit as e:
            return int(e.code or 0)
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
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_pbm)
    g = sub.add_parser("grid", help="cheapest PBM classes/dt/scheme for a relative error, from the packaged table")
    g.add_argument("tolerance", type=float, help="relative error, e.g. 0.005 for 0.5 %%")
    g.add_argument("--metrics", default="bed", choices=["bed", "all"],
                   help="bed: d32 and d43 (default); all: also mass lost and make-up times")
    g.add_argument("--case", default=None, help="one case of the table instead of all")
    g.add_argument("--json", action="store_true", help="print JSON")
    g.set_defaults(func=cmd_grid)
    for name, script, what in (("fits", "fit_estimators_jet_cyclone.py",
                                "jet/cyclone power-law estimators (Monte Carlo)"),
                               ("steady", "steady_state_detection.py", "steady-state criterion false/missed rates"),
                               ("selection", "model_selection.py",
                                "nested-model choice (impact intercept): false alarms, power, prediction error"),
                               ("cyclone-line", "cyclone_unification.py",
                                "cyclone unification-line estimators: bias, coverage, intercept-test rates")):
        b = sub.add_parser(name, help=what)
        b.add_argument("--quick", action="store_true", help="fewer repeats")
        b.set_defaults(func=_script(script))
