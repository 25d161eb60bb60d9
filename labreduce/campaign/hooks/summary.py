"""Campaign hook: ``labreduce run`` writes ``<out>/campaign_summary.pdf``.

One general-statistics table across every experiment (each result's ``summary_rows()``), the kernels exported
by the kernel hook (``<out>/kernels.json``, which runs before: order 20 against this hook's 90; without that file
the results' own ``kernels()`` are listed), and every flag of the campaign.
"""
from __future__ import annotations

from pathlib import Path

from labreduce.campaign.hooks import register
from labreduce.campaign.report import render_campaign_reports


@register(order=90)
def write_campaign_summary(campaign, out, results, report: bool = True) -> dict | None:
    if not report:
        return None
    written = render_campaign_reports(Path(campaign), results, Path(out), kinds_only=True)
    return {"campaign_report": Path(written[-1]).relative_to(out).as_posix()}  # relative: same summary anywhere
