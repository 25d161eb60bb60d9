"""The ``labreduce`` command.

Exit codes: 0 success, 1 internal error (a bug: the traceback is printed), 2 bad input (one line naming file,
sheet, row and column), 3 completed with method-validity flags when ``--strict`` is given.

Sub-commands are assembled from two places: the experiment registry (``reduce KIND``, ``template KIND``) and the
other modules of :mod:`labreduce.cli` (``psd``, ``kernels``, ``pbm``, ...), each defining ``register(subparsers)``.
Both load lazily, so that ``labreduce --help`` starts in a fraction of a second: the parser is built from the
registry's names, titles and references, and only the command (and the kind) being run imports its module --
through ``importlib`` on a string reference, the registry pattern (``docs/architecture.md``).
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

import labreduce.cli as cli_pkg
from labreduce import __version__, kinds
from labreduce.core.errors import InputError
from labreduce.core.lazy import resolve

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_FLAGS = 0, 1, 2, 3

# The other command modules of labreduce.cli, with the one-line help `labreduce --help` lists; a module is
# imported only when its command is run (tests/test_cli_start.py checks this table against the modules).
COMMAND_GROUPS = {
    "bench": "work-precision and estimator benchmarks (speed against accuracy)",
    "kernels": "export, show, check and evaluate attrition kernel files",
    "pbm": "population balance model of attrition in FB/CFB (thesis Ch. 6)",
    "psd": "PSD statistics, fits, deconvolution and plots of instrument exports",
    "report": "reduce a campaign and write its PDF reports only",
}

# What the commands of this module use, by reference (resolved on use: none of it is needed to parse arguments)
RUN_CAMPAIGN = "labreduce.campaign.run:run_campaign"
WRITE_KIND_OUTPUTS = "labreduce.campaign.run:write_kind_outputs"
PATHS_RELATIVE_TO = "labreduce.core.io:paths_relative_to"
WRITE_TEMPLATE = "labreduce.readers.template:write_template"
DUMPS_JSON = "labreduce.core.io:dumps_json"


class CommandError(Exception):
    """A usage problem found after argument parsing (exit code 2)."""


def _print_json(doc) -> None:
    sys.stdout.write(resolve(DUMPS_JSON)(doc) + "\n")


def emit(args, doc, text: str | None = None) -> None:
    """Print ``doc`` as JSON when ``--json`` was given, else ``text`` (or a readable dump)."""
    if getattr(args, "json", False):
        _print_json(doc)
    else:
        print(text if text is not None else json.dumps(doc, indent=2, default=str))


def progress(iterable=None, **kw):
    """A progress bar on stderr (quiet when stderr is not a terminal or with LABREDUCE_NO_PROGRESS)."""
    from tqdm import tqdm  # third-party, lazy: only long commands draw a bar, --help never does

    disable = os.environ.get("LABREDUCE_NO_PROGRESS") == "1" or kw.pop("disable", None)
    if disable is None:
        disable = not sys.stderr.isatty()
    return tqdm(iterable, file=sys.stderr, disable=disable, leave=False, dynamic_ncols=True, **kw)


def existing_path(path: str | Path, what: str = "path") -> Path:
    """``path`` as a Path, or InputError (exit 2) saying that it does not exist."""
    p = Path(path)
    if not p.exists():
        raise InputError(f"{what} does not exist", file=p, expected="an existing file or folder "
                         f"(relative paths start at {Path.cwd()})")
    return p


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


def validity_flags(flags) -> list:
    """The method-validity flags (level ``error``) among ``flags`` (Flag objects or their dicts)."""
    return [f for f in flags if (f.get("level") if isinstance(f, dict) else f.level) == "error"]


def cmd_reduce(args) -> int:
    kind = kinds.get(args.kind)
    result = kind.reduce(existing_path(args.path), **_settings_from(kind, args))
    if args.out:
        # input paths recorded relative to the folder given (the same data give the same files from anywhere)
        src = Path(args.path)
        with resolve(PATHS_RELATIVE_TO)(src if src.is_dir() else src.parent):
            resolve(WRITE_KIND_OUTPUTS)(kind, result, Path(args.out), report=not args.no_report)
    if args.json:
        _print_json(result.to_json())
    else:
        print(result.report())
    if args.strict and validity_flags(result.flags):
        return EXIT_FLAGS
    return EXIT_OK


def campaign_flags(summary: dict, out: Path) -> list[dict]:
    """Every flag of a finished run, as written in each kind's ``summary.json`` (with the kind added)."""
    flags = []
    for e in summary["experiments"]:
        doc = json.loads((out / e["outputs"] / "summary.json").read_text(encoding="utf-8"))
        flags += [{"experiment": e["kind"], **f} for f in doc.get("flags", [])]
    return flags


def written_reports(summary: dict, out: Path) -> list[Path]:
    """The PDF reports a run wrote: each kind's, then the campaign's (the summary hook's ``campaign_report``); a PDF
    left in ``out`` by an earlier run is not listed."""
    paths = [out / p for e in summary["experiments"] for p in e.get("written", []) if p.endswith(".pdf")]
    if summary.get("campaign_report"):
        paths.append(out / summary["campaign_report"])
    return paths


def run_report(summary: dict, out: Path, campaign: str) -> tuple[dict, list[str]]:
    """What ``labreduce run`` prints at the end: reports written, flags counted by level and the warnings and
    validity flags themselves (``info`` flags are counted only)."""
    flags = campaign_flags(summary, out)
    reports = written_reports(summary, out)
    by_level: dict[str, int] = {}
    for f in flags:
        by_level[f.get("level", "warning")] = by_level.get(f.get("level", "warning"), 0) + 1
    lines = [f"labreduce {__version__}: reduced {len(summary['experiments'])} experiment type(s) from "
             f"{campaign} into {out}"]
    for e in summary["experiments"]:
        lines.append(f"  {e['kind']:<16} {e['n_files']:>3} file(s)  {e['n_flags']:>3} flag(s)  -> "
                     f"{out / e['outputs']}")
    lines.append(f"reports written ({len(reports)}):" if reports else "reports: none (--no-report)")
    lines += [f"  {p}" for p in reports]
    counts = ", ".join(f"{by_level[lv]} {lv}" for lv in ("error", "warning", "info") if lv in by_level)
    lines.append(f"flags: {counts or 'none'}")
    shown = [f for f in flags if f.get("level", "warning") in ("error", "warning")]
    for f in sorted(shown, key=lambda f: f.get("level") != "error"):  # validity flags first, order kept
        lines.append(f"  {f.get('level', 'warning')}: {f['experiment']}: [{f.get('kind')}] {f.get('where')}: "
                     f"{f.get('message')}")
    extra = {"reports": [str(p) for p in reports], "flags_by_level": by_level,
             "flags": flags}
    return extra, lines


def cmd_run(args) -> int:
    campaign = existing_path(args.campaign, "campaign folder")
    if not campaign.is_dir():
        raise InputError("the campaign is not a folder", file=campaign,
                         expected="a folder with impact/, cyclone/, jet/ ... sub-folders (one experiment: "
                                  "`labreduce reduce KIND PATH`)")
    out = Path(args.out)
    summary = resolve(RUN_CAMPAIGN)(campaign, out, settings_for=campaign_settings(args),
                                    report=not args.no_report, progress=progress)
    extra, lines = run_report(summary, out, args.campaign)
    if args.json:
        _print_json({**summary, **extra})
    else:
        print("\n".join(lines))
    if args.strict and validity_flags(extra["flags"]):
        print(f"labreduce: {len(validity_flags(extra['flags']))} method-validity flag(s) raised (--strict)",
              file=sys.stderr)
        return EXIT_FLAGS
    return EXIT_OK


def cmd_template(args) -> int:
    kind = kinds.get(args.kind)
    if not kind.has_schema:
        raise CommandError(f"experiment kind '{kind.name}' has no data-entry workbook")
    out = Path(args.output or f"{kind.name}_template.xlsx")
    resolve(WRITE_TEMPLATE)(out, kind.schema)
    emit(args, {"template": kind.name, "path": str(out)}, f"wrote {out}")
    return EXIT_OK


# ------------------------------------------------------------------------------------------------ the parser

def _invoked(argv: list[str] | None) -> tuple[str | None, str | None] | None:
    """The command and sub-command named on the command line (the first two positional words), or None to
    build every parser in full (``build_parser()`` without argv)."""
    if argv is None:
        return None
    words = [a for a in argv if not a.startswith("-")]
    return (words[0] if words else None), (words[1] if len(words) > 1 else None)


def _wanted(invoked, command: str, sub: str | None = None) -> bool:
    if invoked is None:
        return True
    return invoked[0] == command and (sub is None or invoked[1] == sub)


def _add_run(sub, registered) -> None:
    r = sub.add_parser("run", help="reduce every recognised experiment folder of a campaign and write reports",
                       description="Reduce every experiment folder found in CAMPAIGN_DIR (" + ", ".join(
                           k.dirname + "/" for k in registered.values()) + ") and write tables (CSV), figures, a JSON "
                       "summary and a PDF report per experiment type into --out. At the end it lists the reports "
                       "written, the flags by level and every warning.",
                       epilog="`labreduce run .` inside a campaign folder writes ./reports beside its experiment "
                              "folders; an output folder inside an experiment folder is refused.")
    r.add_argument("campaign", nargs="?", default="raw_data", metavar="CAMPAIGN_DIR",
                   help="campaign folder (default: raw_data)")
    r.add_argument("--out", default="reports", metavar="DIR", help="output folder (default: reports)")
    r.add_argument("--json", action="store_true", help="print a JSON summary on stdout")
    r.add_argument("--no-report", action="store_true", help="skip the PDF reports")
    r.add_argument("--strict", action="store_true", help="exit 3 when a method-validity flag is raised")
    r.add_argument("--set", action="append", metavar="KEY=VALUE", help="a reduction setting (repeatable)")
    r.set_defaults(func=cmd_run)


def _add_reduce(sub, registered, invoked) -> None:
    red = sub.add_parser("reduce", help="reduce one experiment type", description="Reduce one experiment type.")
    rsub = red.add_subparsers(dest="kind", metavar="KIND")
    rsub.required = True
    for k in registered.values():
        if not _wanted(invoked, "reduce", k.name):  # listed only: its options load when it is the one run
            rsub.add_parser(k.name, help=k.title, add_help=False)
            continue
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


def _add_template(sub, registered) -> None:
    t = sub.add_parser("template", help="write a blank data-entry workbook",
                       description="Write the blank data-entry workbook of an experiment type.")
    tsub = t.add_subparsers(dest="kind", metavar="KIND")
    tsub.required = True
    for k in registered.values():
        if not k.has_schema:
            continue
        tp = tsub.add_parser(k.name, help=f"workbook for {k.title}", description=f"Workbook for {k.title}.")
        tp.add_argument("-o", "--output", metavar="FILE.xlsx", help=f"output (default {k.name}_template.xlsx)")
        tp.add_argument("--json", action="store_true", help="print the written path as JSON")
        tp.set_defaults(func=cmd_template, kind=k.name)


# modules of labreduce.cli that are not command groups: this one, and those another group's module loads itself
# (``studies`` adds predict/sweep/validate to ``pbm``); importing them for every command would load the PBM
SUBCOMMAND_MODULES = ("main", "studies")


def command_modules() -> list[str]:
    """The names of the other command modules of :mod:`labreduce.cli` (found without importing them)."""
    return sorted(m.name for m in pkgutil.iter_modules(cli_pkg.__path__) if m.name not in SUBCOMMAND_MODULES)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser. With ``argv``, only the command (and kind) it names is built in full: every other
    command is listed with its help line and its module is not imported."""
    p = argparse.ArgumentParser(
        prog="labreduce",
        description="Reduce particle-attrition lab records (impact, cyclone, jet, PSD) to validated numbers, "
                    "kernels, figures and PDF reports.",
        epilog="Exit codes: 0 success, 1 internal error, 2 bad input (file/sheet/row/column named), "
               "3 flags raised with --strict.")
    p.add_argument("--version", action="version", version=f"labreduce {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    invoked = _invoked(argv)
    registered = kinds.discover()
    _add_run(sub, registered)
    _add_reduce(sub, registered, invoked)
    _add_template(sub, registered)
    for name in command_modules():
        if name in COMMAND_GROUPS and not _wanted(invoked, name):
            sub.add_parser(name, help=COMMAND_GROUPS[name], add_help=False)
            continue
        mod = importlib.import_module(f"labreduce.cli.{name}")  # a module missing from the table loads here
        if hasattr(mod, "register"):
            mod.register(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    try:
        words = list(sys.argv[1:] if argv is None else argv)
        parser = build_parser(words)
        args = parser.parse_args(words)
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
