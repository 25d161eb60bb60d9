"""``labreduce report CAMPAIGN_DIR [--out DIR] [--json]``: reduce a campaign and write only its PDF reports.

One ``<kind>_report.pdf`` per experiment type found in the campaign and ``campaign_summary.pdf`` (general
statistics across all experiments, exported kernels with validity ranges, every flag). No CSV, PNG or JSON
output is written; ``labreduce run`` writes those and the same reports. Wording, section order and logo come from
``templates/report/*.toml`` (``--templates DIR`` to use another folder).
"""
from __future__ import annotations

import sys
from pathlib import Path

from labreduce import __version__, kinds
from labreduce.cli.main import CommandError, campaign_settings, emit, existing_path, progress
from labreduce.core.errors import InputError
from labreduce.core.lazy import resolve

# resolved on use, so that `labreduce report --help` imports no reduction or PDF code
RENDER_CAMPAIGN_REPORTS = "labreduce.campaign.report:render_campaign_reports"
CHECK_OUTPUT_FOLDER = "labreduce.campaign.run:check_output_folder"


def cmd_report(args) -> int:
    campaign = existing_path(args.campaign, "campaign folder")
    if not campaign.is_dir():
        raise InputError("the campaign is not a folder", file=campaign, expected="a folder with impact/, cyclone/, "
                         "jet/ ... sub-folders")
    out = Path(args.out)
    found = kinds.find_in_campaign(campaign)
    resolve(CHECK_OUTPUT_FOLDER)(out, found)
    if args.templates and not Path(args.templates).is_dir():
        raise CommandError(f"templates folder not found: {args.templates}")
    settings_for = campaign_settings(args)
    results = [(kind, kind.reduce(folder, **settings_for(kind)))
               for kind, folder in progress(found, desc="reducing", unit="kind")]
    problems: dict = {}
    written = resolve(RENDER_CAMPAIGN_REPORTS)(campaign, results, out, templates=args.templates, problems=problems)
    for name, found in problems.items():
        for caption, msg in found:
            print(f"labreduce: warning: {name}: figure '{caption[:50]}': {msg}", file=sys.stderr)
    doc = {"labreduce_version": __version__, "campaign": str(campaign), "out": str(out),
           "reports": [str(p) for p in written],
           "figure_problems": {k: [{"figure": c, "problem": m} for c, m in v] for k, v in problems.items()},
           "experiments": [{"kind": k.name, "n_files": len(r.files), "n_flags": len(r.flags)} for k, r in results]}
    lines = [f"labreduce {__version__}: wrote {len(written)} report(s) from {campaign} into {out}"]
    lines += [f"  {p}" for p in written]
    if not results:
        lines.append("  (no experiment folder recognised: the summary is empty)")
    emit(args, doc, "\n".join(lines))
    return 0


def register(sub) -> None:
    p = sub.add_parser("report", help="reduce a campaign and write its PDF reports only",
                       description="Reduce every experiment folder of CAMPAIGN_DIR and write one PDF report per "
                                   "experiment type plus campaign_summary.pdf into --out (no CSV/PNG/JSON).")
    p.add_argument("campaign", nargs="?", default="raw_data", metavar="CAMPAIGN_DIR",
                   help="campaign folder (default: raw_data)")
    p.add_argument("--out", default="reports", metavar="DIR", help="output folder (default: reports)")
    p.add_argument("--templates", metavar="DIR", help="report templates folder (default: templates/ of the "
                   "checkout, or $LABREDUCE_TEMPLATES)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="a reduction setting (repeatable)")
    p.add_argument("--json", action="store_true", help="print the written paths as JSON")
    p.set_defaults(func=cmd_report)
