"""The ``labreduce`` command.

Exit codes: 0 success, 1 internal error (a bug: the traceback is printed), 2 bad input (one line naming file,
sheet, row and column), 3 completed with method-validity flags when ``--strict`` is given.

Sub-commands are assembled from two places: the experiment registry (``reduce KIND``, ``template KIND``) and
every module of :mod:`labreduce.cli` that defines ``register(subparsers)`` (``psd``, ``kernels``, ``pbm``, ...).
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import pkgutil
import sys
import traceback
from pathlib import Path

from tqdm import tqdm

import labreduce.cli as cli_pkg
from labreduce import __version__, kinds
from labreduce.campaign.run import run_campaign, write_kind_outputs
from labreduce.core.errors import InputError
from labreduce.core.io import dumps_json
from labreduce.readers.workbook import write_template

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT = 0, 1, 2


class CommandError(Exception):
    """A usage problem found after argument parsing (exit code 2)."""


def _print_json(doc) -> None:
    sys.stdout.write(dumps_json(doc) + "\n")


def emit(args, doc, text: str | None = None) -> None:
    """Print ``doc`` as JSON when ``--json`` was given, else ``text`` (or a readable dump)."""
    if getattr(args, "json", False):
        _print_json(doc)
    else:
        print(text if text is not None else json.dumps(doc, indent=2, default=str))


def progress(iterable=None, **kw):
    """A progress bar on stderr (quiet when stderr is not a terminal or with LABREDUCE_NO_PROGRESS)."""
    disable = os.environ.get("LABREDUCE_NO_PROGRESS") == "1" or kw.pop("disable", None)
    if disable is None:
        disable = not sys.stderr.isatty()
    return tqdm(iterable, file=sys.stderr, disable=disable, leave=False, dynamic_ncols=True, **kw)


# ------------------------------------------------------------------------------------------------ run / reduce

def parse_set_options(items) -> dict:
    """Settings from repeated ``--set KEY=VALUE`` (values read as JSON where they parse, else as text)."""
    s = {}
    for item in items or []:
        if "=" not in item:
            raise CommandError(f"--set expects KEY=VALUE, got '{item}'")
        k, v = item.split("=", 1)
        try:
            v = json.loads(v)
        except json.JSONDecodeError:
            pass
        s[k.strip()] = v
    return s


def _settings_from(kind, args) -> dict:
    s = parse_set_options(getattr(args, "set", None))
    if kind.settings_from_args is not None:
        s.update(kind.settings_from_args(args))
    return s


def campaign_settings(args):
    """Settings of a whole-campaign command: ``--set`` routed to the kinds that know each one."""
    route = kinds.route_settings(parse_set_options(getattr(args, "set", None)))

    def settings_for(kind) -> dict:
        s = route(kind)
        if kind.settings_from_args is not None:
            s.update(kind.settings_from_args(args))
        return s
    return settings_for


def cmd_reduce(args) -> int:
    kind = kinds.get(args.kind)
    result = kind.reduce(Path(args.path), **_settings_from(kind, args))
    if args.out:
        write_kind_outputs(kind, result, Path(args.out), report=not args.no_report)
    if args.json:
        _print_json(result.to_json())
    else:
        print(result.report())
    if args.strict and any(f.level == "error" for f in result.flags):
        return 3
    return EXIT_OK


def cmd_run(args) -> int:
    summary = run_campaign(Path(args.campaign), Path(args.out), settings_for=campaign_settings(args),
                           report=not args.no_report, progress=progress)
    if args.json:
        _print_json(summary)
    else:
        print(f"labreduce {__version__}: reduced {len(summary['experiments'])} experiment type(s) from "
              f"{args.campaign} into {args.out}")
        for e in summary["experiments"]:
            print(f"  {e['kind']:<16} {e['n_files']:>3} file(s)  {e['n_flags']:>3} flag(s)  -> "
                  f"{Path(args.out) / e['outputs']}")
        if not summary["experiments"]:
            print("  (no experiment folder recognised)")
    return EXIT_OK


def cmd_template(args) -> int:
    kind = kinds.get(args.kind)
    if kind.schema is None:
        raise CommandError(f"experiment kind '{kind.name}' has no data-entry workbook")
    out = Path(args.output or f"{kind.name}_template.xlsx")
    write_template(out, kind.schema)
    emit(args, {"template": kind.name, "path": str(out)}, f"wrote {out}")
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="labreduce",
        description="Reduce particle-attrition lab records (impact, cyclone, jet, PSD) to validated numbers, "
                    "kernels, figures and PDF reports.",
        epilog="Exit codes: 0 success, 1 internal error, 2 bad input (file/sheet/row/column named), "
               "3 flags raised with --strict.")
    p.add_argument("--version", action="version", version=f"labreduce {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    registered = kinds.discover()

    r = sub.add_parser("run", help="reduce every recognised experiment folder of a campaign and write reports",
                       description="Reduce every experiment folder found in CAMPAIGN_DIR (" + ", ".join(
                           k.dirname + "/" for k in registered.values()) + ") and write tables (CSV), figures, a JSON "
                       "summary and a PDF report per experiment type into --out.")
    r.add_argument("campaign", nargs="?", default="raw_data", metavar="CAMPAIGN_DIR",
                   help="campaign folder (default: raw_data)")
    r.add_argument("--out", default="reports", metavar="DIR", help="output folder (default: reports)")
    r.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    r.add_argument("--no-report", action="store_true", help="skip the PDF reports")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="a reduction setting (repeatable)")
    r.set_defaults(func=cmd_run)

    red = sub.add_parser("reduce", help="reduce one experiment type", description="Reduce one experiment type.")
    rsub = red.add_subparsers(dest="kind", metavar="KIND")
    rsub.required = True
    for k in registered.values():
        kp = rsub.add_parser(k.name, help=k.title, description=k.help or k.title)
        kp.add_argument("path", metavar="PATH", help=k.extra.get(
            "path_help", "a workbook, a folder of sheet CSVs, or a folder of workbooks"))
        kp.add_argument("--json", action="store_true", help="print the result as one JSON document")
        kp.add_argument("--out", metavar="DIR", help="also write tables, figures and the PDF report here")
        kp.add_argument("--no-report", action="store_true", help="with --out: skip the PDF report")
        kp.add_argument("--strict", action="store_true", help="exit 3 when a method-validity flag is raised")
        kp.add_argument("--set", action="append", metavar="KEY=VALUE", help="a reduction setting (repeatable)")
        if k.add_arguments:
            k.add_arguments(kp)
        kp.set_defaults(func=cmd_reduce, kind=k.name)

    t = sub.add_parser("template", help="write a blank data-entry workbook",
                       description="Write the blank data-entry workbook of an experiment type.")
    tsub = t.add_subparsers(dest="kind", metavar="KIND")
    tsub.required = True
    for k in registered.values():
        if k.schema is None:
            continue
        tp = tsub.add_parser(k.name, help=f"workbook for {k.title}", description=f"Workbook for {k.title}.")
        tp.add_argument("-o", "--output", metavar="FILE.xlsx", help=f"output (default {k.name}_template.xlsx)")
        tp.add_argument("--json", action="store_true", help="print the written path as JSON")
        tp.set_defaults(func=cmd_template, kind=k.name)

    # other command modules register themselves
    for m in sorted(pkgutil.iter_modules(cli_pkg.__path__), key=lambda m: m.name):
        if m.name == "main":
            continue
        mod = importlib.import_module(f"labreduce.cli.{m.name}")
        if hasattr(mod, "register"):
            mod.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return EXIT_OK
        return int(args.func(args) or 0)
    except InputError as e:
        if argv is not None and "--json" in argv or (argv is None and "--json" in sys.argv):
            _print_json(e.to_dict())
        print(f"labreduce: error: {e}", file=sys.stderr)
        return EXIT_INPUT
    except CommandError as e:
        print(f"labreduce: error: {e}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt:
        print("labreduce: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return EXIT_OK
    except Exception:
        traceback.print_exc()
        print("labreduce: internal error (a bug; please report it with the traceback above)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
