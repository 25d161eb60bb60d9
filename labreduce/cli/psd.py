"""``labreduce psd``: statistics, model fits, deconvolution and plots of PSD files (any supported format).

    labreduce psd stats FILE|FOLDER... [--json] [--basis volume|number] [--interpolation auto|linear|log|pchip]
                        [--replicates]
    labreduce psd fit FILE [--model ggs|rr|lognormal|auto] [--record N] [--json]
    labreduce psd deconvolve FILE [--kind lognormal|beta] [--max-components K] [--d-max UM] [--json]
    labreduce psd plot FILE... -o PNG
"""
from __future__ import annotations

from pathlib import Path

from labreduce.cli.main import emit, progress
from labreduce.core.errors import InputError
from labreduce.core.io import save_figure
from labreduce.fits.mixture import deconvolve
from labreduce.fits.psd_models import MODELS, fit_model, fit_psd_models
from labreduce.psd.debris import debris_kernel_entry
from labreduce.psd.figures import curve_label, overlay_figure
from labreduce.psd.replicates import replicate_table
from labreduce.psd.samples import record_stats, volume_basis
from labreduce.psd.stats import require_distribution
from labreduce.readers.psd import read_psd


def sample_stats(path, interpolation="auto", centre="geometric", flags: list | None = None,
                 basis: str = "volume") -> list[dict]:
    """The ``samples`` entries of ``psd stats --json`` for one file (the reader's flags are appended to
    ``flags`` as dicts with the file name)."""
    data = read_psd(Path(path))
    if flags is not None:
        flags.extend({"file": str(path), **f.to_dict()} for f in data.flags)
    return record_stats(data, str(path), interpolation, centre, basis)


def expand_inputs(paths) -> list[tuple[Path, bool]]:
    """(file, from a folder) for every argument: a file as given, a folder as its files (sorted, not hidden,
    not recursive). A file given by name that fails is an error; one found in a folder is skipped and listed."""
    out = []
    for a in paths:
        p = Path(a)
        if p.is_dir():
            out.extend((f, True) for f in sorted(p.iterdir()) if f.is_file() and not f.name.startswith("."))
        else:
            out.append((p, False))
    return out


def _stats_line(s, pre: str) -> str:
    head = f"{Path(s['file']).name[:40]:<40} {s['record']:>4} {str(s['name'])[:28]:<28} "
    if s.get(f"{pre}50_um") is None:
        dx = " ".join(f"{k}={v}" for k, v in s["reported"].items() if k.startswith("dx"))
        return head + f"(statistics only) {dx}"
    return head + (f"{s[f'{pre}10_um']:9.4g} {s[f'{pre}50_um']:9.4g} {s[f'{pre}90_um']:9.4g} {s['d32_um']:9.4g} "
                   f"{s['d43_um']:9.4g} {s['span']:6.3f}")


def psd_figure(paths):
    """Overlaid q3* and Q3 of every record of the files ``paths``."""
    curves = []
    for path in paths:
        for p in read_psd(Path(path)).distributions():
            v = volume_basis(p)
            curves.append((curve_label(Path(path).name, v), v))
    return overlay_figure(curves)


def cmd_stats(args) -> int:
    samples, flags, skipped = [], [], []
    inputs = expand_inputs(args.files)
    for f, in_folder in progress(inputs, desc="reading", unit="file"):
        try:
            samples.extend(sample_stats(f, args.interpolation, args.centre, flags, args.basis))
        except InputError as e:
            if not in_folder:
                raise
            skipped.append({"file": str(f), "message": str(e)})
    if not samples and skipped:
        raise InputError("no file in the folder could be read as a PSD export", file=args.files[0],
                         expected="instrument exports or sieve tables", got=f"{len(skipped)} files skipped")
    doc = {"basis": args.basis, "samples": samples, "flags": flags, "skipped": skipped}
    if args.replicates:
        ps = []
        for f in dict.fromkeys(s["file"] for s in samples):
            d = read_psd(Path(f))
            ps.extend(volume_basis(p) for p in d.distributions())
        interp = args.interpolation if args.interpolation != "auto" else "linear"
        tab = replicate_table(ps, interpolation=interp, centre=args.centre)
        doc["replicates"] = tab.to_dict(orient="records")
    pre = "dn" if args.basis == "number" else "dv"
    P = pre.capitalize()
    lines = [f"{'file':<40} {'rec':>4} {'name':<28} {P + '10':>9} {P + '50':>9} {P + '90':>9} {'D[3,2]':>9} "
             f"{'D[4,3]':>9} {'span':>6}  (µm, {args.basis} basis)"]
    lines += [_stats_line(s, pre) for s in samples]
    lines += [f"[skipped] {Path(k['file']).name}: {k['message'][:150]}" for k in skipped]
    for fl in flags:
        lines.append(f"[{fl['kind']}] {Path(fl['file']).name}: {fl['where']}: {fl['message']}")
    if "replicates" in doc:
        lines.append("replicates (Table 2-3 format): " + "; ".join(f"{r['label']} {r['table']}"
                                                                   for r in doc["replicates"]))
    emit(args, doc, "\n".join(lines))
    return 0


def _pick(data, record):
    ds = require_distribution(data)
    if record is None:
        return volume_basis(ds[0])
    for p in ds:
        if p.record == record:
            return volume_basis(p)
    raise InputError("no such record", file=data.meta.get("file"), field="record",
                     expected=f"one of {[p.record for p in ds][:20]}", got=record)


def cmd_fit(args) -> int:
    data = read_psd(Path(args.file))
    p = _pick(data, args.record)
    q_range = (args.q_min, args.q_max)
    skipped: list = []
    if args.model == "auto":
        fits = fit_psd_models(p, MODELS, q_range, args.target, skipped)
    else:
        fits = [fit_model(p, args.model, q_range, args.target)]
    doc = {"file": str(args.file), "name": p.name, "record": p.record, "basis": p.basis,
           "ranked_by": "aic", "best": fits[0].model, "fits": [f.to_dict() for f in fits], "skipped": skipped}
    emit(args, doc, f"{args.file} record {p.record} ({p.name})\n" + "\n".join(f.report() for f in fits))
    return 0


def cmd_deconvolve(args) -> int:
    data = read_psd(Path(args.file))
    p = _pick(data, args.record)
    sel = deconvolve(p, args.kind, args.max_components, args.criterion, args.d_max, weighting=args.weighting)
    doc = {"file": str(args.file), "name": p.name, "record": p.record, **sel.to_dict()}
    if sel.best.kind == "beta" and sel.best.n_components == 2:
        doc["kernel"] = debris_kernel_entry(sel.best, material=args.material, notes=f"two-beta deconvolution of {Path(args.file).name} "
                                                            f"record {p.record} (labreduce psd deconvolve)")
    emit(args, doc, sel.report())
    return 0


def cmd_plot(args) -> int:
    fig = psd_figure(args.files)
    out = save_figure(fig, Path(args.output))
    emit(args, {"figure": str(out)}, f"wrote {out}")
    return 0


def _add_stats(sub) -> None:
    s = sub.add_parser("stats", help="statistics of every record of the files",
                       description="D10/D50/D90 (volume), D[3,2], D[4,3], span, modes, Folk & Ward ... per record, "
                                   "with the statistics the file itself reports under 'reported'.")
    s.add_argument("files", nargs="+", metavar="FILE|FOLDER",
                   help="exports, or folders whose every file is read (files that are no PSD export are skipped "
                        "and listed)")
    s.add_argument("--basis", default="volume", choices=["volume", "number"],
                   help="basis of the statistics; a distribution on another basis is converted class by class "
                        "(ISO 9276-1), e.g. Multisizer counts to volume (default volume)")
    s.add_argument("--interpolation", default="auto", choices=["auto", "linear", "log", "pchip"],
                   help="percentile interpolation (auto: the instrument family's own convention)")
    s.add_argument("--centre", default="geometric", choices=["geometric", "arithmetic", "e799"],
                   help="representative class size for moment means (default geometric)")
    s.add_argument("--replicates", action="store_true",
                   help="also give mean and CV over all records (thesis Table 2-3 format)")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_stats)


def _add_fit(sub) -> None:
    f = sub.add_parser("fit", help="fit GGS, Rosin-Rammler, log-normal to the cumulative curve",
                       description="Fit a model to the cumulative volume distribution; --model auto fits all "
                                   "three and ranks them by AIC.")
    f.add_argument("file", metavar="FILE")
    f.add_argument("--model", default="auto", choices=["ggs", "rr", "lognormal", "auto"])
    f.add_argument("--record", type=int, help="record number (default: the first)")
    f.add_argument("--target", default="cumulative", choices=["cumulative", "fractions"],
                   help="fit the cumulative (default) or the class fractions (independent residuals)")
    f.add_argument("--q-min", type=float, default=0.005, help="lower end of the fitted range in Q (default 0.005)")
    f.add_argument("--q-max", type=float, default=0.995, help="upper end of the fitted range in Q (default 0.995)")
    f.add_argument("--json", action="store_true", help="print JSON")
    f.set_defaults(func=cmd_fit)


def _add_deconvolve(sub) -> None:
    d = sub.add_parser("deconvolve", help="mixture deconvolution (log-normal or beta components)",
                       description="Fit 1..K components and choose K by an information criterion.")
    d.add_argument("file", metavar="FILE")
    d.add_argument("--kind", default="lognormal", choices=["lognormal", "beta"])
    d.add_argument("--max-components", type=int, default=4)
    d.add_argument("--criterion", default="bic", choices=["bic", "aic"])
    d.add_argument("--d-max", type=float, default=None, metavar="UM", help="beta upper limit in µm (thesis 80)")
    d.add_argument("--weighting", default="none", choices=["none", "relative"],
                   help="relative: residuals divided by the class fraction (error proportional to signal)")
    d.add_argument("--record", type=int)
    d.add_argument("--material", default="unspecified", help="material named in the debris_psd kernel entry")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_deconvolve)


def _add_plot(sub) -> None:
    pl = sub.add_parser("plot", help="overlaid q3 and Q3 curves", description="Plot q3* and Q3 of all records.")
    pl.add_argument("files", nargs="+", metavar="FILE")
    pl.add_argument("-o", "--output", required=True, metavar="PNG")
    pl.add_argument("--json", action="store_true")
    pl.set_defaults(func=cmd_plot)


def register(subparsers) -> None:
    p = subparsers.add_parser("psd", help="PSD statistics, fits, deconvolution and plots of instrument exports",
                              description="Read laser-diffraction, electrical-zone, image-analysis and sieve "
                                          "files (format sniffed from the content) and compute ISO 9276 "
                                          "statistics, model fits and mixture deconvolutions.")
    sub = p.add_subparsers(dest="psd_command", metavar="SUBCOMMAND", required=True)
    for add in (_add_stats, _add_fit, _add_deconvolve, _add_plot):
        add(sub)
