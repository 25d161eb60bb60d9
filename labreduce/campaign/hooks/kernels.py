"""Campaign hook: ``labreduce run`` writes ``<out>/kernels.json`` from every ``result.kernels()`` entry."""
from __future__ import annotations

import sys
from pathlib import Path

from labreduce.campaign.hooks import register
from labreduce.campaign.kernels import kernels_from_results
from labreduce.kernels.format import dump


@register(order=20)
def write_campaign_kernels(campaign, out, results, report: bool = True) -> dict:
    """Collect the kernels of the reduced experiments with provenance and write them atomically."""
    ks = kernels_from_results(results, campaign=campaign)
    path = dump(ks, Path(out) / "kernels.json")
    for s in ks.provenance.get("skipped", []):
        print(f"labreduce: warning: kernel {s['name']} of {s['experiment']} not exported: {s['error']}",
              file=sys.stderr)
    return {"kernels": {"path": Path(path).relative_to(out).as_posix(), "n": len(ks), "names": ks.names,
                        "skipped": len(ks.provenance.get("skipped", []))}}
