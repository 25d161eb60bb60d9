"""``labreduce psd``: statistics, model fits, deconvolution and plots of PSD files (any supported format).

    labreduce psd stats FILE... [--json] [--interpolation auto|linear|log|pchip] [--replicates]
    labreduce psd fit FILE [--model ggs|rr|lognormal|auto] [--record N] [--json]
    labreduce psd deconvolve FILE [--kind lognormal|beta] [--max-components K] [--d-max UM] [--json]
    labreduce psd plot FILE... -o PNG
"""
from __future__ import annotations

import math
from pathlib import Path

from labreduce.core.errors import InputError


def _read(path):
    from labreduce.readers.psd import read_psd

    return read_psd(Path(path))


def _interp(args, data) -> str:
    from labreduce.psd.stats import native_interpolation

    return native_interpolation(data.meta.get("format")) if args.interpolation == "auto" else args.interpolation


def _volume(p):
    from labreduce.psd.stats import convert_basis

    return p if p.basis == "q3" else convert_basis(p, "q3")


def _f(x):
    return None if x is None or (isinstance(x, float) and not math.isfinite(x)) else x


def sample_stats(path, interpolation="auto", centre="geometric", flags: list | None = None) -> list[dict]:
    """The ``samples`` entries of ``psd stats --json`` for one file (the reader's flags are appended to
    ``flags`` as dicts with the file name)."""
    from labreduce.psd import stats as S

    data = _read(path)
    if flags is not None:
        flags.extend({"file": str(path), **f.to_dict()} for f in data.flags)
    interp = S.native_interpolation(data.meta.get("format")) if interpolation == "auto" else interpolation
    out = []
    dists = {p.record: p for p in data.distributions("q3" if (not data.table.empty and "q3" in
                                                              set(data.table["basis"])) else None)}
    for rec in data.records:
        r = rec["record"]
        base = {"file": str(path), "format": data.meta.get("format"), "name": rec.get("name", ""), "record": r}
        p = dists.get(r)
        if p is None:
            base.update({"basis": None, "interpolation": None, "dv10_um": None, "dv50_um": None, "dv90_um": None,
                         "d32_um": None, "d43_um": None, "span": None, "reported": rec.get("reported", {})})
            out.append(base)
            continue
        v = _volume(p)
        s = S.summary(v, interp, centre)
        base.update({"basis": "q3", "source_basis": p.basis, "interpolation": interp, "centre": centre,
                     "dv10_um": s["d10_um"], "dv50_um": s["d50_um"], "dv90_um": s["d90_um"],
                     "d32_um": s["d32_um"], "d43_um": s["d43_um"], "span": s["span"],
                     "d10_mean_um": s["d10_mean_um"], "uniformity": s["uniformity"], "modes_um": s["modes_um"],
                     "vssa_m2_m3": s["vssa_m2_m3"], "mean_um": s["mean_um"], "sd_um": s["sd_um"],
                     "skewness": _f(s["skewness"]), "kurtosis": _f(s["kurtosis"]),
                     "folk_ward": {k[3:]: _f(s[k]) for k in s if k.startswith("fw_")},
                     "size_range_um": [s["size_min_um"], s["size_max_um"]], "n_classes": s["n_classes"],
                     "reported": rec.get("reported", {})})
        out.append(base)
    return out


def cmd_stats(args) -> int:
    from labreduce.cli.main import emit

    samples, flags = [], []
    for f in args.files:
        samples.extend(sample_stats(f, args.interpolation, args.centre, flags))
    doc = {"samples": samples, "flags": flags}
    if args.replicates:
        from labreduce.readers.psd import read_psd
        from labreduce.psd.replicates import replicate_table

        ps = []
        for f in args.files:
            d = read_psd(Path(f))
            ps.extend(_volume(p) for p in d.distributions())
        interp = args.interpolation if args.interpolation != "auto" else "linear"
        tab = replicate_table(ps, interpolation=interp, centre=args.centre)
        doc["replicates"] = tab.to_dict(orient="records")
    lines = [f"{'file':<40} {'rec':>4} {'name':<28} {'Dv10':>9} {'Dv50':>9} {'Dv90':>9} {'D[3,2]':>9} "
             f"{'D[4,3]':>9} {'span':>6}  (µm)"]
    for s in samples:
        if s["dv50_um"] is None:
            rep = s["reported"]
            dx = " ".join(f"{k}={v}" for k, v in rep.items() if k.startswith("dx"))
            lines.append(f"{Path(s['file']).name[:40]:<40} {s['record']:>4} {str(s['name'])[:28]:<28} "
                         f"(statistics only) {dx}")
            continue
        lines.append(f"{Path(s['file']).name[:40]:<40} {s['record']:>4} {str(s['name'])[:28]:<28} "
                     f"{s['dv10_um']:9.4g} {s['dv50_um']:9.4g} {s['dv90_um']:9.4g} {s['d32_um']:9.4g} "
                     f"{s['d43_um']:9.4g} {s['span']:6.3f}")
    for fl in flags:
        lines.append(f"[{fl['kind']}] {Path(fl['file']).name}: {fl['where']}: {fl['message']}")
    if "replicates" in doc:
        lines.append("replicates (Table 2-3 format): " + "; ".join(f"{r['label']} {r['table']}"
                                                                   for r in doc["replicates"]))
    emit(args, doc, "\n".join(lines))
    return 0


def _pick(data, record):
    from labreduce.psd.stats import require_distribution

    ds = require_distribution(data)
    if record is None:
        return _volume(ds[0])
    for p in ds:
        if p.record == record:
            return _volume(p)
    raise InputError("no such record", file=data.meta.get("file"), field="record",
                     expected=f"one of {[p.record for p in ds][:20]}", got=record)


def cmd_fit(args) -> int:
    from labreduce.cli.main import emit
    from labreduce.fits.psd_models import MODELS, fit_model, fit_psd_models

    data = _read(args.file)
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
    from labreduce.cli.main import emit
    from labreduce.fits.mixture import deconvolve

    data = _read(args.file)
    p = _pick(data, args.record)
    sel = deconvolve(p, args.kind, args.max_components, args.criterion, args.d_max, weighting=args.weighting)
    doc = {"file": str(args.file), "name": p.name, "record": p.record, **sel.to_dict()}
    if sel.best.kind == "beta" and sel.best.n_components == 2:
        from labreduce.psd.debris import debris_kernel_entry

        doc["kernel"] = debris_kernel_entry(sel.best, material=args.material, notes=f"two-beta deconvolution of {Path(args.file).name} "
                                                            f"record {p.record} (labreduce psd deconvolve)")
    emit(args, doc, sel.report())
    return 0


def psd_figure(paths):
    """Overlaid q3* (volume density per ln x, left) and Q3 (cumulative undersize, right) of every record."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    n = 0
    for path in paths:
        data = _read(path)
        for p in data.distributions():
            v = _volume(p)
            e = v.edges_um
            lo = np.where(e[:-1] > 0, e[:-1], e[1] / 2)
            label = f"{Path(path).name[:30]} #{v.record} {v.name}"[:60]
            a1.step(np.append(lo, e[-1]), np.append(v.log_density(), 0) * 100, where="post", label=label)
            a2.plot(np.append(lo[0], e[1:]), np.concatenate([[0], v.cumulative()]) * 100, label=label)
            n += 1
    if n == 0:
        raise InputError("nothing to plot: no size distribution in the given files", expected="distributions")
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_xlabel("particle size x [µm]")
        a.grid(True, which="both", alpha=0.3)
    a1.set_ylabel("q3* = ΔQ3 / Δln x [%]")
    a2.set_ylabel("Q3, cumulative undersize [%]")
    a2.set_ylim(0, 100)
    if n <= 12:
        a2.legend(fontsize=7, loc="lower right")
    return fig


def cmd_plot(args) -> int:
    from labreduce.cli.main import emit
    from labreduce.core.io import save_figure

    fig = psd_figure(args.files)
    out = save_figure(fig, Path(args.output))
    emit(args, {"figure": str(out)}, f"wrote {out}")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("psd", help="PSD statistics, fits, deconvolution and plots of instrument exports",
                              description="Read laser-diffraction, electrical-zone, image-analysis and sieve "
                                          "files (format sniffed from the content) and compute ISO 9276 "
                                          "statistics, model fits and mixture deconvolutions.")
    sub = p.add_subparsers(dest="psd_command", metavar="SUBCOMMAND")
    sub.required = True

    s = sub.add_parser("stats", help="statistics of every record of the files",
                       description="D10/D50/D90 (volume), D[3,2], D[4,3], span, modes, Folk & Ward ... per record, "
                                   "with the statistics the file itself reports under 'reported'.")
    s.add_argument("files", nargs="+", metavar="FILE")
    s.add_argument("--interpolation", default="auto", choices=["auto", "linear", "log", "pchip"],
                   help="percentile interpolation (auto: the instrument family's own convention)")
    s.add_argument("--centre", default="geometric", choices=["geometric", "arithmetic", "e799"],
                   help="representative class size for moment means (default geometric)")
    s.add_argument("--replicates", action="store_true",
                   help="also give mean and CV over all records (thesis Table 2-3 format)")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(func=cmd_stats)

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

    pl = sub.add_parser("plot", help="overlaid q3 and Q3 curves", description="Plot q3* and Q3 of all records.")
    pl.add_argument("files", nargs="+", metavar="FILE")
    pl.add_argument("-o", "--output", required=True, metavar="PNG")
    pl.add_argument("--json", action="store_true")
    pl.set_defaults(func=cmd_plot)
