#!/usr/bin/env python
"""Render the example reports of the bundled campaign into reports/examples/ (committed, so a newcomer sees the
output before installing).

    python scripts/render_examples.py            # raw_data -> reports/examples
    python scripts/render_examples.py --check    # exit 1 if the committed PDFs are not what the code renders now

The creation date is fixed (SOURCE_DATE_EPOCH, default 2020-01-01), so rerunning on one machine gives the same
bytes; the PDFs are also text-identical on any machine (raw-file paths are printed relative to the campaign).
Rerun it whenever a reduction, a template or the renderer changes.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from labreduce import kinds  # noqa: E402
from labreduce.campaign.report import render_campaign_reports  # noqa: E402
from labreduce.reports.checks import blank_pages, pdf_text  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def render(campaign: Path, out: Path) -> list[Path]:
    results = [(kind, kind.reduce(folder)) for kind, folder in kinds.find_in_campaign(campaign)]
    return render_campaign_reports(campaign, results, out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--campaign", type=Path, default=REPO / "raw_data")
    p.add_argument("--out", type=Path, default=REPO / "reports" / "examples")
    p.add_argument("--check", action="store_true", help="compare with the committed PDFs instead of writing")
    a = p.parse_args(argv)
    os.environ.setdefault("SOURCE_DATE_EPOCH", "1577836800")
    os.environ.setdefault("LABREDUCE_NO_PROGRESS", "1")
    if a.check:
        with tempfile.TemporaryDirectory() as tmp:
            new = render(a.campaign, Path(tmp))
            stale = [q.name for q in new
                     if not (a.out / q.name).is_file() or pdf_text(a.out / q.name) != pdf_text(q)]
            extra = sorted({q.name for q in a.out.glob("*.pdf")} - {q.name for q in new})
        if stale or extra:
            print("reports/examples is stale: " + ", ".join(stale + [f"{e} (no longer rendered)" for e in extra]))
            return 1
        print(f"reports/examples is current ({len(new)} PDFs)")
        return 0
    a.out.mkdir(parents=True, exist_ok=True)
    written = render(a.campaign, a.out)
    keep = {q.name for q in written}
    for old in a.out.glob("*.pdf"):
        if old.name not in keep:
            old.unlink()  # a kind that no longer exists
    for q in written:
        text = pdf_text(q)
        problems = text.count("names no unit") + text.count("has no label")
        note = f"  blank pages {blank_pages(q)}" if blank_pages(q) else ""
        note += f"  {problems} figure axis problem(s) on the flags page" if problems else ""
        print(f"wrote {q.relative_to(REPO) if q.is_relative_to(REPO) else q}{note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
