"""The main job: reduce a campaign folder and write every output atomically into one output folder.

``raw_data/`` (the campaign) is only ever read. Every output goes into ``out``: per kind a folder with CSV tables,
PNG figures and ``summary.json``, plus ``<kind>_report.pdf``; at the top ``summary.json`` for the campaign.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from labreduce import __version__  # noqa: E402
from labreduce import kinds  # noqa: E402
from labreduce.campaign.hooks import all_hooks  # noqa: E402
from labreduce.core.errors import InputError  # noqa: E402
from labreduce.core.io import remove_partials, safe_name, save_figure, sha256, write_csv, write_json  # noqa: E402
from labreduce.reports import render_kind_report  # noqa: E402


def write_kind_outputs(kind, result, out: Path, report: bool = True) -> dict:
    """Write tables, figures, the JSON summary and (optionally) the PDF report of one reduced kind."""
    d = Path(out) / kind.dirname
    d.mkdir(parents=True, exist_ok=True)
    written = []
    for name, df in result.tables().items():
        written.append(write_csv(d / f"{safe_name(name)}.csv", df))
    for name, fig in result.figures().items():
        written.append(save_figure(fig, d / f"{safe_name(name)}.png"))
        plt.close(fig)
    written.append(write_json(d / "summary.json", result.to_json()))
    if report:
        written.append(render_kind_report(kind, result, Path(out) / f"{kind.name}_report.pdf"))
    # paths relative to the output folder, so the summary is the same wherever the outputs are written
    return {"kind": kind.name, "n_files": len(result.files), "n_flags": len(result.flags),
            "outputs": d.relative_to(out).as_posix(),
            "written": [Path(p).relative_to(out).as_posix() for p in written]}


def check_output_folder(out: Path, found) -> None:
    """Refuse an output folder that is, or is inside, an experiment folder of the campaign, or whose kind folders
    (``out/<kind>/``) would land on one. The output may be inside the campaign folder, beside its experiment
    folders: ``labreduce run .`` in a campaign writes ``./reports``. Raw data is never written."""
    o = Path(out).resolve()
    kind_folders = [(o / k.dirname).resolve() for k, _ in found]  # resolved: a kind folder may be a symlink
    for d in (Path(folder).resolve() for _, folder in found):
        if any(w == d or d in w.parents for w in [o, *kind_folders]) or any(w in d.parents for w in kind_folders):
            raise InputError("the output folder would write into an experiment folder of the campaign (raw data "
                             "is never written)", file=out, expected=f"a folder outside {d} (e.g. ./reports "
                             "beside the experiment folders)")


def run_campaign(campaign: Path, out: Path, settings_for: Callable = lambda k: {}, report: bool = True,
                 progress=None) -> dict:
    """Reduce every experiment folder of ``campaign`` that a registered kind recognises, write each kind's
    outputs, then run the campaign hooks (:mod:`labreduce.campaign.hooks`) and write ``summary.json``."""
    campaign = Path(campaign)
    if not campaign.is_dir():
        raise InputError("campaign folder not found", file=campaign, expected="a folder with impact/, cyclone/, "
                         "jet/ ... sub-folders")
    out = Path(out)
    found = kinds.find_in_campaign(campaign)
    check_output_folder(out, found)
    remove_partials(out)  # leftovers of a killed run; finished outputs are only ever replaced whole
    if not found:
        raise InputError("no experiment folder recognised in the campaign", file=campaign,
                         expected="one of the sub-folders " + ", ".join(
                             sorted({k.dirname + "/" for k in kinds.discover().values()})))
    results = []
    entries = []
    it = progress(found, desc="reducing", unit="kind") if progress else found
    for kind, folder in it:
        if hasattr(it, "set_description_str"):  # the bar names the experiment being reduced
            it.set_description_str(f"reducing {kind.name} ({kind.dirname}/)")
        res = kind.reduce(folder, **settings_for(kind))
        results.append((kind, res))
        entries.append(write_kind_outputs(kind, res, out, report=report))
    summary = {"labreduce_version": __version__, "campaign": str(campaign),
               "experiments": entries,
               "files": {str(p): sha256(p) for _, r in results for p in r.files if Path(p).is_file()}}
    for hook in all_hooks():
        extra = hook(campaign, out, results, report=report)
        if extra:
            summary.update(extra)
    write_json(out / "summary.json", summary)
    return summary

