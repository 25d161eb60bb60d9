"""``labreduce pbm predict | sweep | validate``: PBM studies on dask.distributed (labreduce.studies).

Added to the ``pbm`` command group by :mod:`labreduce.cli.pbm` (``add_commands``); this module defines no
``register`` of its own, so the top-level discovery of :mod:`labreduce.cli.main` leaves it alone.
"""
from __future__ import annotations

import sys
from pathlib import Path

from labreduce import pbm
from labreduce.cli.main import CommandError, emit, progress
from labreduce.core.errors import InputError
from labreduce.pbm.config import load_toml
from labreduce.studies import sampling
from labreduce.studies.predict import DEFAULT_ACCURACY, numerics, predict, with_absolute_paths
from labreduce.studies.sweep import load_sweep, run_sweep
from labreduce.studies.validate import validate_exp1
from labreduce.kinds.jet.validation import history_material


def _raw_config(args) -> tuple[dict, str | None]:
    """The flowsheet mapping of ``--case NAME`` or ``--config FILE`` (validated), and the file."""
    if bool(getattr(args, "case", None)) == bool(getattr(args, "config", None)):
        raise CommandError("give exactly one of --case NAME or --config FILE.toml")
    if args.case:
        raw = pbm.get_case(args.case)
        pbm.parse(raw)
        return raw, None
    raw = load_toml(args.config)
    pbm.parse(raw, source=str(args.config))
    return with_absolute_paths(raw, args.config), str(args.config)


def _distribution(args, raw: dict):
    material = (raw.get("material") or {}).get("name", "F-CLC")
    kernel_set = raw.get("kernel_set", "table6-4")
    if not args.kernels:
        return sampling.distribution(None, kernel_set=kernel_set)
    ks = sampling.load_kernel_file(args.kernels)
    return sampling.distribution(ks, material, kernel_set=kernel_set, source=f"file {args.kernels}")


def _engine_args(p) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="Dask workers of the local cluster (default: one per "
                                                            "core; 0: in this process, without Dask)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="use an existing Dask cluster (e.g. tcp://host:8786)")
    p.add_argument("--threads", action="store_true", help="local cluster of threads in this process instead of "
                                                          "worker processes (small runs, tests)")


def _numerics_args(p) -> None:
    p.add_argument("--accuracy", type=float, metavar="TOL", default=DEFAULT_ACCURACY,
                   help="numerics from the work-precision table at this accuracy (default %(default)g = 0.5 %%)")
    p.add_argument("--scheme", choices=("thesis", "fast"), help="numerical scheme (overrides --accuracy)")
    p.add_argument("--dt", type=float, metavar="S", help="time step [s] (overrides --accuracy)")
    p.add_argument("--classes", type=int, metavar="N", help="equal size classes on [0, d_max] (overrides --accuracy)")
    p.add_argument("--days", type=float, metavar="D", help="simulated time [days] (default: the case's)")


def _numerics_of(args, raw) -> dict:
    return numerics(raw, accuracy=args.accuracy if args.accuracy and args.accuracy > 0 else None,
                    scheme=args.scheme, dt=args.dt, classes=args.classes, days=args.days)


def cmd_predict(args) -> int:
    if args.samples < 1:
        raise InputError("the number of samples must be a positive integer", field="--samples", got=args.samples,
                         expected="an integer >= 1")
    raw, source = _raw_config(args)
    dist = _distribution(args, raw)
    if dist.fixed:
        print("labreduce: note: run at their fitted values (no covariance in the kernel file): "
              + "; ".join(f"{n} ({r})" for n, r in dist.fixed), file=sys.stderr)
    try:
        res = predict(raw, dist, samples=args.samples, seed=args.seed, numerics_=_numerics_of(args, raw),
                      workers=args.workers, scheduler=args.scheduler, processes=not args.threads,
                      progress=progress)
    except InputError as e:
        raise e.located(file=source) if source else e
    if args.out:
        res.write(Path(args.out))
    emit(args, res.to_json(), res.report())
    return 0


def cmd_sweep(args) -> int:
    spec = load_sweep(args.config)
    kfile = args.kernels or spec.kernels_path
    kernels, src = None, f"thesis {spec.base.get('kernel_set', 'table6-4')}"
    if kfile:
        ks = sampling.load_kernel_file(kfile)
        dist = sampling.distribution(ks, (spec.base.get("material") or {}).get("name", "F-CLC"),
                                     kernel_set=spec.base.get("kernel_set", "table6-4"))
        kernels, src = dist.central, f"file {kfile} (central values)"
    res = run_sweep(spec, kernels, kernel_source=src, workers=args.workers, scheduler=args.scheduler,
                    processes=not args.threads, progress=progress)
    if args.out:
        res.write(Path(args.out))
    emit(args, res.to_json(), res.report())
    return 0


def cmd_validate(args) -> int:
    material = history_material(args.history)
    if args.kernels:
        ks = sampling.load_kernel_file(args.kernels)
        dist = sampling.distribution(ks, material, kernel_set="table6-2", source=f"file {args.kernels}")
    else:
        dist = sampling.distribution(None, kernel_set="table6-2", source="thesis Table 6-2")
    synthetic = True if args.synthetic else None
    v = validate_exp1(args.history, dist, initial_psd=args.initial_psd, final_psd=args.final_psd,
                      samples=args.samples, seed=args.seed, scheme=args.scheme, dt=args.dt, synthetic=synthetic,
                      workers=args.workers, scheduler=args.scheduler, processes=not args.threads, progress=progress)
    if v.synthetic_final:
        print("labreduce: note: the final PSD is SYNTHETIC (model output plus noise): a pipeline check, not a "
              "validation", file=sys.stderr)
    if args.out:
        v.write(Path(args.out))
    emit(args, v.to_json(), v.report())
    return 0


def add_commands(ps) -> None:
    """Add ``predict`` (and the other study commands) to the ``pbm`` sub-command parser ``ps``."""
    p = ps.add_parser("predict", help="prediction with uncertainty bands from the kernel covariance (Dask)",
                      description="Draw the kernel parameters from their fitted joint distribution (multivariate "
                                  "normal per kernel, log scale for positive parameters), run the PBM per draw on "
                                  "dask.distributed and report median and 5-95 %% bands of the final bed PSD (Q3), "
                                  "bed d32/d43, mass lost, make-up count and times, attrition shares and loss d32. "
                                  "The same --seed gives the same numbers whatever the number of workers. Exit 2: "
                                  "bad configuration, --samples < 1, a covariance that is not positive "
                                  "semi-definite (the kernel is named).")
    p.add_argument("--case", metavar="NAME", help="fb-1..fb-10, cfb-1..cfb-12, validation")
    p.add_argument("--config", metavar="FILE.toml", help="a flowsheet file")
    p.add_argument("--kernels", metavar="FILE", help="kernel file with covariances (labreduce kernels export); "
                                                     "default: the thesis set, which has none (all fixed)")
    p.add_argument("--samples", type=int, required=True, metavar="N", help="number of kernel draws (PBM runs)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed (default 0)")
    _numerics_args(p)
    _engine_args(p)
    p.add_argument("--out", metavar="DIR", help="write prediction.json, prediction_samples.csv, "
                                                "prediction_bed_q3.csv, prediction_bands.png")
    p.add_argument("--json", action="store_true", help="print the JSON result")
    p.set_defaults(func=cmd_predict)
    s = ps.add_parser("sweep", help="parameter sweep over any flowsheet fields (Dask)",
                      description="Run the PBM over a grid (or zip) of values of any flowsheet fields given in a "
                                  "sweep TOML file (u_jet, d_or, breakability, inventory, cyclone geometry, "
                                  "simulation and model options; see labreduce.studies.sweep) and write one tidy "
                                  "table (CSV; Parquet too when pyarrow is installed) and a figure per outcome. "
                                  "Exit 2 for a field that does not exist (named) or a value it cannot take.")
    s.add_argument("--config", required=True, metavar="SWEEP.toml", help="the sweep file")
    s.add_argument("--kernels", metavar="FILE", help="kernel file (central values; overrides the sweep file's)")
    _engine_args(s)
    s.add_argument("--out", metavar="DIR", help="write sweep.csv, sweep_wide.csv, sweep.json, sweep_*.png")
    s.add_argument("--json", action="store_true", help="print the JSON result")
    s.set_defaults(func=cmd_sweep)
    v = ps.add_parser("validate", help="PBM against EXP 1: loss-rate history (Fig 6-11), final bed sizes with "
                                       "bands, Eq 6-77 against a final PSD",
                      description="Run the FB model (validation case, Table 6-2) over a jet campaign's history and "
                                  "compare the loss rate of every weighing interval with the weighings reduced by "
                                  "the jet kind (thesis Fig 6-11); report the predicted final bed d_av and d_Saut "
                                  "with 5-95 %% bands from the kernel covariance (--kernels, --samples) and the Eq "
                                  "6-77 errors against --final-psd. A final PSD marked SYNTHETIC in its header (or "
                                  "--synthetic) is reported as a pipeline check, never as a validation.")
    v.add_argument("--history", required=True, metavar="JET_WORKBOOK", help="jet campaign workbook (weighings, "
                                                                            "set-up)")
    v.add_argument("--initial-psd", metavar="FILE", help="CSV size_um,volume_percent (default: the validation "
                                                         "case's reconstructed EXP 1 bed)")
    v.add_argument("--final-psd", metavar="FILE", help="measured final bed PSD, CSV size_um,volume_percent")
    v.add_argument("--synthetic", action="store_true", help="label the final PSD synthetic whatever its header")
    v.add_argument("--kernels", metavar="K", help="kernel file (default: thesis Table 6-2 set, no covariance)")
    v.add_argument("--samples", type=int, default=0, metavar="N", help="kernel draws for the bands (default 0)")
    v.add_argument("--seed", type=int, default=0, metavar="S")
    v.add_argument("--scheme", choices=("thesis", "fast"), default="fast")
    v.add_argument("--dt", type=float, default=60.0, metavar="S", help="time step [s] (default 60)")
    _engine_args(v)
    v.add_argument("--out", metavar="DIR")
    v.add_argument("--json", action="store_true")
    v.set_defaults(func=cmd_validate)
