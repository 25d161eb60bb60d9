"""``labreduce pbm``: run the population balance model (cases or TOML flowsheets), list the named cases; the
study commands (predict, sweep, validate) are added from :mod:`labreduce.cli.studies`."""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

from labreduce import kernels as kmod
from labreduce import pbm
from labreduce.cli import studies
from labreduce.cli.main import CommandError, emit, progress
from labreduce.core.errors import Flag, InputError
from labreduce.core.io import save_figure, write_csv, write_json
from labreduce.kernels import check_validity
from labreduce.pbm import cases
from labreduce.pbm import numerics, sensitivity
from labreduce.pbm.grid import choose_grid
from labreduce.pbm.kernels import from_kernel_set
from labreduce.pbm.model import build, run, run_with_error_estimate
from labreduce.reports import render_result_report


def _kernels(args, material: str | None = None):
    """(AttritionKernels or None, kernel set or None, source text) from ``--kernels FILE`` (the kernels of
    ``material`` where the file holds several materials)."""
    if not getattr(args, "kernels", None):
        return None, kmod.thesis_kernels(), None
    ks = kmod.load(Path(args.kernels))
    k, _ = from_kernel_set(ks, material=material)
    return k, ks, f"file {args.kernels}"


def _check_validity(ks, result_or_segments, strict: bool, cfg) -> list[str]:
    """Check the operating conditions against the kernels' validity ranges (InputError under --strict)."""
    if ks is None:
        return []
    msgs = []
    by_type = {}
    for k in ks:
        by_type.setdefault(k.type, k)
    segs = result_or_segments
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for s in segs:
            if "jet" in by_type and s.seg.u_jet > 0:
                msgs += check_validity(by_type["jet"], {"u_jet": s.seg.u_jet, "d_or": s.seg.d_or,
                                                        "n_or": cfg.bed["n_or"]}, strict=strict)
            if "bubbling_bed" in by_type:
                msgs += check_validity(by_type["bubbling_bed"], {"u_sup": s.u_sup}, strict=strict)
            if "cyclone" in by_type and s.u_cyc_in:
                msgs += check_validity(by_type["cyclone"], {"u_cyc_in": s.u_cyc_in}, strict=strict)
    return msgs


def _config(args):
    if bool(args.case) == bool(args.config):
        raise CommandError("give exactly one of --case NAME or --config FILE.toml")
    if args.case:
        raw = pbm.get_case(args.case)
        cfg = pbm.parse(raw)
    else:
        cfg = pbm.load_config(args.config)
    if getattr(args, "initial_psd", None):  # an explicit option: the file is read wherever it is
        cfg.initial_psd.update(kind="file", path=str(args.initial_psd))
        cfg.explicit_paths = tuple(cfg.explicit_paths) + ("initial_psd.path",)
    return cfg


def cmd_run(args) -> int:
    cfg = _config(args)
    try:
        return _run(args, cfg)
    except InputError as e:  # errors found while running a file's flowsheet name the file too
        raise e.located(file=cfg.source) if cfg.source else e


DEFAULT_ACCURACY = 0.005  # the work-precision choice (issue 8): fastest setting within 0.5 % on every metric
NUMERICS_KEYS = ("n_classes", "dt_s", "scheme", "edges_um", "grid", "numerics")


def _numerics(args, cfg) -> None:
    """Choose the numerics: ``--numerics``, else ``--accuracy TOL`` (the work-precision table), else the
    converged preset for named cases and for flowsheet files that set none of the numerics (a file's own
    ``simulation.numerics``, class count, Δt or scheme is kept). --classes, --dt and --scheme override."""
    sim_raw = (cfg.raw or {}).get("simulation", {}) if isinstance(cfg.raw, dict) else {}
    explicit = any(v is not None for v in (args.classes, args.dt, args.scheme))
    preset = args.numerics
    if preset is None and args.accuracy is None:
        if args.case or not any(k in sim_raw for k in NUMERICS_KEYS):
            preset = "converged" if not explicit else "thesis"
    numerics.apply(cfg, preset)
    if args.accuracy is None:
        return
    n, dt, scheme = choose_grid(args.accuracy, metrics="all")
    if args.scheme is None or args.scheme == scheme:
        args.dt = dt if args.dt is None else args.dt
    args.scheme = args.scheme or scheme
    args.classes = n if args.classes is None else args.classes
    cfg.simulation["grid"] = "uniform"
    cfg.simulation["numerics_from"] = f"accuracy {100 * args.accuracy:g} % (work-precision table)"


def _run(args, cfg) -> int:
    _numerics(args, cfg)
    if args.classes is not None:
        if args.classes < 2:
            raise InputError("need at least 2 classes", field="simulation.n_classes", got=args.classes)
        cfg.simulation["edges_um"] = None
    k, ks, src = _kernels(args, material=cfg.material.get("name"))
    model = build(cfg, k, n_classes=args.classes, kernel_source=src)
    # the operating conditions against the kernels' validity ranges, at the initial state (flagged, --strict: 3)
    segs = [model.segment_setup(s, model.d32_of(model.x0), cfg.initial_psd["mass_kg"]) for s in cfg.schedule]
    pre = _check_validity(ks, segs, False, cfg)
    psd_days = None
    if args.psd_days:
        try:
            psd_days = [float(x) for x in args.psd_days.split(",") if x.strip()]
        except ValueError:
            raise InputError("--psd-days expects comma-separated days", field="simulation.psd_times_days",
                             got=args.psd_days) from None
    kw = dict(scheme=args.scheme, dt=args.dt, t_days=args.days, progress=progress, psd_times_days=psd_days)
    res = run(model, **kw) if args.no_error_estimate else run_with_error_estimate(model, **kw)
    msgs = pre + _check_validity(ks, res.segments, False, cfg)
    for m in dict.fromkeys(msgs):
        res.flags.append(Flag("kernel_validity", "kernels", m, "warning"))
    if args.out:
        res.write(Path(args.out), figures=not args.no_figures, report=args.report)
    if args.json:  # the JSON keeps the documented keys; its warnings go to stderr, as in text mode's report
        for f in res.flags:
            print(f"labreduce: warning: [{f.kind}] {f.where}: {f.message}", file=sys.stderr)
    emit(args, res.to_json(), res.report())
    if args.strict and any(f.kind in STRICT_FLAGS for f in res.flags):
        return 3
    return 0


#: flags that make ``pbm run --strict`` exit 3: a method used outside its validity or accuracy
STRICT_FLAGS = ("kernel_validity", "discretisation_error", "subcycles_capped")


def cmd_sensitivity(args) -> int:
    if args.case not in cases.case_names():
        raise InputError("unknown case", field="case", got=args.case, expected=", ".join(cases.case_names()))
    res = sensitivity.run(args.case, t_days=args.days, numerics_name=args.numerics, n_classes=args.classes,
                          progress=progress)
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "sensitivity.json", res.to_json())
        write_csv(out / "sensitivity.csv", res.table())
        save_figure(res.figure(), out / "sensitivity_tornado.png")
        if args.report:
            render_result_report(sensitivity.SensitivityReport(res), out / "sensitivity_report.pdf",
                                 title="PBM sensitivity to the open modelling choices")
    emit(args, res.to_json(), res.report())
    return 0


def cmd_cases(args) -> int:
    names = cases.case_names()
    emit(args, {"cases": names}, "\n".join(cases.describe(n) for n in names))
    return 0


def register(sub) -> None:
    p = sub.add_parser("pbm", help="population balance model of attrition in FB/CFB (thesis Ch. 6)",
                       description="Population balance model of particle attrition in a fluidised bed (FB) or "
                                   "circulating fluidised bed (CFB): jet, bubbling bed, entrainment, cyclones, "
                                   "recycle and make-up.")
    ps = p.add_subparsers(dest="pbm_command", metavar="SUBCOMMAND")
    ps.required = True
    r = ps.add_parser("run", help="run a named case or a TOML flowsheet",
                      description="Run a named case (labreduce pbm cases) or a TOML flowsheet. Exit 2 for a bad "
                                  "configuration (the field is named), a time step above dt_max with the thesis "
                                  "scheme or a broken mass balance (the unit and step are named); exit 3 with "
                                  "--strict for kernels outside their validity or too few classes.")
    r.add_argument("--case", metavar="NAME", help="fb-1..fb-10, cfb-1..cfb-12, validation")
    r.add_argument("--config", metavar="FILE.toml", help="a flowsheet file")
    r.add_argument("--kernels", metavar="FILE", help="kernel file (labreduce kernels export) instead of the thesis set")
    r.add_argument("--scheme", choices=("thesis", "fast"), help="numerical scheme (default: the case's, thesis)")
    r.add_argument("--dt", type=float, metavar="S", help="time step [s]")
    r.add_argument("--days", type=float, metavar="D", help="simulated time [days] (default: the case's)")
    r.add_argument("--classes", type=int, metavar="N", help="number of equal size classes on [0, d_max]")
    r.add_argument("--numerics", choices=numerics.PRESETS,
                   help="converged (default for named cases and for files that set no numerics: geometric grid, "
                        "fast scheme, within 0.5 %% of a converged reference) or thesis (the configuration's own; "
                        "for the cases Table 6-4's 490 equal classes, explicit Euler, the case's dt)")
    r.add_argument("--accuracy", type=float, metavar="TOL",
                   help="choose scheme, dt and classes on the uniform grid as the cheapest setting within this "
                        "relative error of bed d32, d43, mass lost and make-up times (work-precision table; e.g. "
                        "0.005 = 0.5 %%)")
    r.add_argument("--no-error-estimate", action="store_true",
                   help="skip the companion run on half the classes that estimates the discretisation error")
    r.add_argument("--initial-psd", metavar="FILE",
                   help="initial bed PSD file (CSV size_um,volume_percent), read wherever it is; a path inside a "
                        "flowsheet file must lie in the file's folder")
    r.add_argument("--psd-days", metavar="D1,D2", help="also save the bed PSD at these times [days]")
    r.add_argument("--out", metavar="DIR", help="write time_series.csv, bed_psd.csv, summary.json and figures")
    r.add_argument("--no-figures", action="store_true", help="with --out: skip the PNG figures")
    r.add_argument("--report", action="store_true", help="with --out: also write pbm_report.pdf")
    r.add_argument("--json", action="store_true", help="print the JSON summary")
    r.add_argument("--strict", action="store_true", help="exit 3 when the run is flagged: operating conditions "
                                                         "outside the kernels' validity ranges, an estimated "
                                                         "discretisation error above 0.5 %%, capped sub-cycles")
    r.set_defaults(func=cmd_run)
    se = ps.add_parser("sensitivity", help="effect of each open modelling choice on a case (table, tornado chart)",
                       description="Run a named case once with its defaults and once per alternative of each open "
                                   "modelling choice ([model] table and the other choices the thesis leaves open), "
                                   "at the same numerics; report the change in mass lost, make-ups, bed and debris "
                                   "d32 and the attrition shares.")
    se.add_argument("--case", required=True, metavar="NAME")
    se.add_argument("--days", type=float, metavar="D", help="simulated time [days] (default: the case's)")
    se.add_argument("--numerics", choices=numerics.PRESETS, default="converged")
    se.add_argument("--classes", type=int, metavar="N", help="class count (default: the preset's)")
    se.add_argument("--out", metavar="DIR", help="write sensitivity.json, sensitivity.csv, sensitivity_tornado.png")
    se.add_argument("--report", action="store_true", help="with --out: also write sensitivity_report.pdf")
    se.add_argument("--json", action="store_true")
    se.set_defaults(func=cmd_sensitivity)
    c = ps.add_parser("cases", help="list the named cases")
    c.add_argument("--json", action="store_true")
    c.set_defaults(func=cmd_cases)
    studies.add_commands(ps)
