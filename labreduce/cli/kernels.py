"""``labreduce kernels``: export, show, check and evaluate kernel files (docs/kernels.md).

- ``labreduce kernels export CAMPAIGN_DIR -o kernels.json`` reduces the campaign and writes its kernels;
  ``labreduce kernels export --thesis -o FILE`` writes the built-in thesis set; without ``-o`` the kernel file
  goes to standard output (``labreduce kernels export --thesis > thesis.json``).
- ``labreduce kernels show FILE`` prints a readable table (``--thesis``: the built-in set); ``--json`` the
  parameters in SI.
- ``labreduce kernels check FILE`` checks format, schema version, units, dimensions, covariance and ranges
  (exit 2 on an error; with ``--strict`` also on a warning).
- ``labreduce kernels eval FILE KERNEL u_jet=55 d_or="5 mm"`` evaluates one kernel (``--strict``: outside the
  validity range is an error).
"""
from __future__ import annotations

import sys
import warnings
from pathlib import Path

from labreduce import kinds
from labreduce.cli.main import CommandError, emit, existing_path, parse_set_options, progress
from labreduce.core.errors import InputError
from labreduce.core.lazy import LazyModule

# the kernel modules (pint, numpy) and the campaign load when an action runs, not for `kernels --help`
K = LazyModule("labreduce.kernels")
KCHECK = LazyModule("labreduce.kernels.check")
KEVAL = LazyModule("labreduce.kernels.evaluate")
KFORMAT = LazyModule("labreduce.kernels.format")
KUNITS = LazyModule("labreduce.kernels.units")
UNITS = LazyModule("labreduce.core.units")
IO = LazyModule("labreduce.core.io")
CAMPAIGN_KERNELS = LazyModule("labreduce.campaign.kernels")

EXIT_OK, EXIT_INPUT = 0, 2


def _settings_for(args):
    """Reduction settings from ``--set KEY=VALUE``, each kind getting the ones it knows (the kinds' own options
    belong to ``labreduce reduce``)."""
    return kinds.route_settings(parse_set_options(getattr(args, "set", None)))


def cmd_export(args) -> int:
    if args.thesis and args.campaign:
        raise CommandError("give either CAMPAIGN_DIR or --thesis, not both")
    if not args.thesis and not args.campaign:
        raise CommandError("give CAMPAIGN_DIR (a campaign to reduce) or --thesis (the built-in thesis set)")
    if args.thesis:
        ks = _thesis_set(args)
    else:
        ks = CAMPAIGN_KERNELS.export_campaign(existing_path(args.campaign, "campaign folder"),
                                              settings_for=_settings_for(args), progress=progress)
    skipped = ks.provenance.get("skipped", [])
    for s in skipped:
        print(f"labreduce: warning: kernel {s['name']} of {s['experiment']} not exported: {s['error']}",
              file=sys.stderr)
    if args.output is None or args.output == "-":  # the kernel file itself on stdout, the note on stderr
        doc = ks.to_dict()
        errs = [p for p in KCHECK.check(doc) if p.level == "error"]
        if errs:
            raise errs[0].to_error("<stdout>")
        sys.stdout.write(IO.dumps_json(doc) + "\n")
        print(f"labreduce: wrote {len(ks)} kernel(s) to standard output: " + (", ".join(ks.names) or "(none)"),
              file=sys.stderr)
        return EXIT_OK
    out = K.dump(ks, Path(args.output))
    text = f"wrote {len(ks)} kernel(s) to {out}: " + (", ".join(ks.names) or "(none)")
    emit(args, {"path": str(out), "n": len(ks), "names": ks.names, "skipped": skipped}, text)
    return EXIT_OK


def _thesis_set(args):
    """The built-in thesis kernels of ``--case`` (with ``--with-eclc`` the E-CLC single-particle kernel too)."""
    return K.thesis_kernels(getattr(args, "case", "simulation"),
                            materials=("F-CLC", "E-CLC") if getattr(args, "with_eclc", False) else ("F-CLC",))


def _fmt(v) -> str:
    if v is None:
        return ""
    return f"{v:.6g}"


def show_text(ks) -> str:
    lines = [f"kernel file: schema v{ks.schema_version}, labreduce {ks.labreduce_version}, created {ks.created or 'unstamped (reproducible; SOURCE_DATE_EPOCH stamps it)'}",
             f"provenance: {ks.provenance.get('source', '?')}"
             + (f", campaign {ks.provenance['campaign']}" if ks.provenance.get("campaign") else "")
             + (f", {len(ks.provenance.get('raw_files', []))} raw file(s)" if ks.provenance.get("raw_files")
                else "")]
    for k in ks:
        lines.append("")
        lines.append(f"{k.name}  [{k.type}, {k.material}, {k.equation}, source: {k.source}]")
        rows = [("parameter", "value", "± stderr", "unit", "SI value", "source")]
        se = k.standard_errors()
        for n, p in k.parameters.items():
            rows.append((n, _fmt(p.value), _fmt(se.get(n)), p.unit or "dimensionless", _fmt(p.si), p.source or ""))
        w = [max(len(r[i]) for r in rows) for i in range(5)]
        for r in rows:
            lines.append("  " + "  ".join(r[i].ljust(w[i]) for i in range(5)) + ("  " + r[5] if r[5] else ""))
        if k.covariance:
            lines.append(f"  covariance over {', '.join(k.covariance['names'])}")
        for q, r in k.validity.items():
            lines.append(f"  valid: {q} {r.get('min')} .. {r.get('max')} {r.get('unit')}")
        rf = k.provenance.get("raw_files") or []
        if rf:
            lines.append(f"  from {len(rf)} raw file(s) of {k.provenance.get('experiment', '?')}: "
                         + ", ".join(Path(f['path']).name for f in rf[:4]) + (" ..." if len(rf) > 4 else ""))
        if k.notes:
            lines.append(f"  notes: {k.notes}")
    return "\n".join(lines)


def cmd_show(args) -> int:
    if args.thesis == (args.file is not None):
        raise CommandError("give either FILE or --thesis (the built-in thesis set), not both" if args.thesis
                           else "give a kernel FILE, or --thesis for the built-in thesis set")
    ks = _thesis_set(args) if args.thesis else K.load(existing_path(args.file, "kernel file"))
    doc = {"file": "thesis" if args.thesis else str(args.file), "schema_version": ks.schema_version, "created": ks.created,
           "kernels": [{"name": k.name, "type": k.type, "material": k.material, "equation": k.equation,
                        "source": k.source, "params_si": k.params_si,
                        "stderr_si": {n: (None if v is None else v * KUNITS.unit_factor(k.parameters[n].unit))
                                      for n, v in k.standard_errors().items()},
                        "validity_si": {q: list(r) for q, r in k.validity_si.items()}} for k in ks]}
    emit(args, doc, show_text(ks))
    return EXIT_OK


def cmd_check(args) -> int:
    doc = KFORMAT.read_document(existing_path(args.file, "kernel file"))
    problems = KCHECK.check(doc)
    if not [p for p in problems if p.level == "error"]:
        problems += KCHECK.schema_problems(doc)  # the shipped schema must agree with the checks
    errs = [p for p in problems if p.level == "error"]
    warns = [p for p in problems if p.level == "warning"]
    failed = bool(errs) or (args.strict and bool(warns))
    n = len(doc.get("kernels") or []) if isinstance(doc, dict) else 0
    lines = [f"{args.file}: " + ("FAILED" if failed else "OK") + f" ({n} kernel(s), {len(errs)} error(s), "
             f"{len(warns)} warning(s))"] + [f"  {p}" for p in problems]
    emit(args, {"file": str(args.file), "ok": not failed, "n_kernels": n,
                "problems": [p.to_dict() for p in problems]}, "\n".join(lines))
    if failed:
        first = (errs or warns)[0]
        print(f"labreduce: error: file {args.file}, field '{first.field}': {first.message}", file=sys.stderr)
        return EXIT_INPUT
    return EXIT_OK


def _parse_input(text: str):
    if "=" not in text:
        raise InputError("an input is NAME=VALUE (e.g. u_jet=55 or d_or='5 mm')", field=text)
    name, value = (s.strip() for s in text.split("=", 1))
    try:
        return name, float(value)
    except ValueError:
        pass
    try:
        return name, UNITS.Q_(*UNITS.check_quantity_string(value.strip("'\""), what=name))
    except Exception:
        raise InputError(f"cannot read the value of {name}", field=name, expected="a number (SI) or "
                         "'number unit'", got=value) from None


def _transition_velocity(k, inputs: dict, strict: bool):
    """The kernel type's transition velocity at ``inputs`` less the velocity itself; None when the type has none
    or the other inputs are not enough."""
    kt = k.kind
    if kt.threshold is None:
        return None
    try:
        return KEVAL.threshold(k, strict=strict, **{n: v for n, v in inputs.items() if n not in kt.velocity_inputs})
    except Exception:  # the transition velocity is extra information: a missing input just leaves it out
        return None


def cmd_eval(args) -> int:
    ks = K.load(existing_path(args.file, "kernel file"))
    k = ks.get(args.kernel) if args.kernel in ks.names else ks.find(args.kernel)
    inputs = dict(_parse_input(t) for t in args.inputs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", KEVAL.KernelValidityWarning)
        value = KEVAL.evaluate(k, strict=args.strict, **inputs)
        _, se = KEVAL.uncertainty(k, **inputs)
        th = _transition_velocity(k, inputs, args.strict)
    for w in caught:
        print(f"labreduce: warning: {w.message}", file=sys.stderr)
    out = k.kind.output
    b_name = k.kind.intercept
    # a zero (e.g. model-selected) intercept: no transition velocity, not "0 m/s"
    no_threshold = b_name is not None and b_name in k.params_si and k.params_si[b_name] <= 0
    if no_threshold:
        th = None
    doc = {"kernel": k.name, "type": k.type, out: value, "stderr": se, "unit": k.kind.output_unit,
           "transition_velocity_m_s": th, "warnings": [str(w.message) for w in caught]}
    if no_threshold:
        doc["transition_velocity"] = f"none: {b_name} = {k.params_si[b_name]:g}, attrition at any velocity"
    text = f"{k.name}: {out} = {_fmt(value) if isinstance(value, float) else value}"
    if isinstance(se, float) and se == se:
        text += f" ± {_fmt(se)}"
    text += f" {k.kind.output_unit}"
    if no_threshold:
        text += f"  (no transition velocity: {b_name} = {k.params_si[b_name]:g}, attrition at any velocity)"
    elif th is not None:
        text += f"  (transition velocity {_fmt(th) if isinstance(th, float) else th} m/s)"
    emit(args, doc, text)
    return EXIT_OK


def _add_export(actions) -> None:
    e = actions.add_parser("export", help="write the kernels of a campaign (or of the thesis) to a file",
                           description="Reduce CAMPAIGN_DIR and write every fitted kernel with provenance, or write "
                                       "the built-in thesis set with --thesis.")
    e.add_argument("campaign", nargs="?", metavar="CAMPAIGN_DIR", help="campaign folder (impact/, cyclone/, jet/ ...)")
    e.add_argument("--thesis", action="store_true", help="write the built-in thesis kernels (Tables 6-2/6-4)")
    e.add_argument("--case", choices=["simulation", "validation"], default="simulation",
                   help="with --thesis: Table 6-4 (simulation, default) or Table 6-2 (validation)")
    e.add_argument("--with-eclc", action="store_true",
                   help="with --thesis: add the E-CLC single-particle kernel (Table 3-4)")
    e.add_argument("-o", "--output", metavar="FILE", help="kernel file to write (JSON; default: standard output)")
    e.add_argument("--set", action="append", metavar="KEY=VALUE", help="a reduction setting (repeatable)")
    e.add_argument("--json", action="store_true", help="print the result as JSON")
    e.set_defaults(func=cmd_export)


#: the actions that read one kernel file: name, function, help, description, further arguments, --json help
_FILE_ACTIONS = (
    ("show", cmd_show, "print a kernel file (or, with --thesis, the thesis set) as a readable table",
     "Print every kernel with its parameters (value, stderr, unit, SI value), validity and provenance.",
     (), "print the kernels with SI parameter values as JSON"),
    ("check", cmd_check, "check a kernel file (schema, units, dimensions, ranges)",
     "Check a kernel file; exit 2 when it has an error (with --strict, also a warning).",
     (("--strict", {"action": "store_true", "help": "warnings fail the check too"}),),
     "print the problems as JSON"),
    ("eval", cmd_eval, "evaluate one kernel at given conditions",
     "Evaluate KERNEL (a name, or a type when the file has one of it) at NAME=VALUE inputs; values are SI numbers "
     "or 'number unit' strings.",
     (("kernel", {"metavar": "KERNEL"}), ("inputs", {"nargs": "*", "metavar": "NAME=VALUE"}),
      ("--strict", {"action": "store_true", "help": "outside the validity range is an error (exit 2)"})),
     "print the result as JSON"),
)


def register(sub) -> None:
    p = sub.add_parser("kernels", help="export, show, check and evaluate attrition kernel files",
                       description="Kernel files: the fitted attrition kernels with units, uncertainty, validity "
                                   "and provenance (format: docs/kernels.md).")
    actions = p.add_subparsers(dest="kernels_command", metavar="ACTION", required=True)
    _add_export(actions)
    for name, func, help_text, description, arguments, json_help in _FILE_ACTIONS:
        a = actions.add_parser(name, help=help_text, description=description)
        if name == "show":  # show also prints the built-in thesis set
            a.add_argument("file", nargs="?", metavar="FILE")
            a.add_argument("--thesis", action="store_true", help="show the built-in thesis kernels (Tables 6-2/6-4)")
            a.add_argument("--case", choices=["simulation", "validation"], default="simulation",
                           help="with --thesis: Table 6-4 (simulation, default) or Table 6-2 (validation)")
            a.add_argument("--with-eclc", action="store_true",
                           help="with --thesis: add the E-CLC single-particle kernel (Table 3-4)")
        else:
            a.add_argument("file", metavar="FILE")
        for flag, kw in arguments:
            a.add_argument(flag, **kw)
        a.add_argument("--json", action="store_true", help=json_help)
        a.set_defaults(func=func)
