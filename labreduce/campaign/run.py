"""The main job: reduce a campaign folder and write every output atomically into one output folder.

``raw_data/`` (the campaign) is only ever read. Every output goes into ``out``: per kind a folder with CSV tables,
PNG figures and ``summary.json``, plus ``<kind>_report.pdf``; at the top ``summary.json`` for the campaign.
"""
from __future__ import annotations

import os
import signal
import threading
from pathlib import Path
from typing import Callable

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from labreduce import __version__  # noqa: E402
from labreduce import kinds  # noqa: E402
from labreduce.campaign.hooks import all_hooks  # noqa: E402
from labreduce.core.errors import InputError  # noqa: E402
from labreduce.core.io import (campaign_path, check_outside_inputs, folder_lock, is_output_folder,  # noqa: E402
                               paths_relative_to,
                               save_figure, sha256, staged_folder, unique_safe_names, write_csv, write_json)
from labreduce.reports import render_kind_report  # noqa: E402


def _is_math_text_error(e: Exception) -> bool:
    """matplotlib's math text parser (pyparsing) failing on a '$...$' that came from a name in an input file."""
    chain = [e, e.__cause__, e.__context__]
    return any(x is not None and (type(x).__module__.startswith("pyparsing") or "mathtext" in type(x).__module__)
               for x in chain) or (isinstance(e, ValueError) and "$" in str(e))


def _plain_text_retry(make):
    """``make()``; if a name breaks matplotlib's math text (``'$x^{2$'`` as a material), make it again with every
    text of the new figures shown as typed (``text.parse_math`` off while they are built)."""
    try:
        return make()
    except Exception as e:
        if not _is_math_text_error(e):
            raise
        plt.close("all")
        with matplotlib.rc_context({"text.parse_math": False}):
            return make()


def write_kind_outputs(kind, result, out: Path, report: bool = True) -> dict:
    """Write tables, figures, the JSON summary and (optionally) the PDF report of one reduced kind."""
    if Path(out).exists() and not Path(out).is_dir():
        raise InputError("--out is an existing file", file=out, expected="a folder")
    d = Path(out) / kind.dirname
    # never into raw data: not the folder of any file read, whatever the path or link (``reduce --out``)
    check_outside_inputs([out, d], list(getattr(result, "files", [])))
    d.mkdir(parents=True, exist_ok=True)
    written = []
    tables = result.tables()
    names = unique_safe_names(tables)  # 'a/b' and 'a_b' do not overwrite each other
    for name, df in tables.items():
        written.append(write_csv(d / f"{names[name]}.csv", df))
    figures = _plain_text_retry(result.figures)
    names = unique_safe_names(figures)
    for name, fig in figures.items():
        written.append(save_figure(fig, d / f"{names[name]}.png"))
        plt.close(fig)
    written.append(write_json(d / "summary.json", result.to_json()))
    if report:
        pdf = Path(out) / f"{kind.name}_report.pdf"
        written.append(_plain_text_retry(lambda: render_kind_report(kind, result, pdf)))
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


def _on_sigterm(signum, frame):
    raise SystemExit(128 + signum)  # unwinds: the staging folder and the lock are removed, the old outputs stay


def run_campaign(campaign: Path, out: Path, settings_for: Callable = lambda k: {}, report: bool = True,
                 progress=None) -> dict:
    """Reduce every experiment folder of ``campaign`` that a registered kind recognises, write each kind's
    outputs, then run the campaign hooks (:mod:`labreduce.campaign.hooks`) and write ``summary.json``.

    The run is written into a staging folder beside ``out`` and swapped in whole at the end, under a lock file
    beside ``out``: a crash, SIGTERM or bad input leaves the previous outputs intact, and a second run on the same
    ``out`` is refused (exit 2) naming the holder.
    """
    campaign = Path(campaign)
    if not campaign.is_dir():
        raise InputError("campaign folder not found", file=campaign, expected="a folder with impact/, cyclone/, "
                         "jet/ ... sub-folders")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out is an existing file", file=out, expected="a folder (new, empty, or a previous "
                         "labreduce output)")
    found = kinds.find_in_campaign(campaign)
    check_output_folder(out, found)
    if not found:
        raise InputError("no experiment folder recognised in the campaign", file=campaign,
                         expected="one of the sub-folders " + ", ".join(
                             sorted({k.dirname + "/" for k in kinds.discover().values()})))
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _on_sigterm) if main_thread else None
    try:
        with folder_lock(out), staged_folder(out) as staging, paths_relative_to(campaign):
            summary = _run_into(campaign, staging, found, settings_for, report, progress)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    return summary


def _run_into(campaign: Path, out: Path, found, settings_for: Callable, report: bool, progress) -> dict:
    results = []
    entries = []
    it = progress(found, desc="reducing", unit="kind") if progress else found
    for kind, folder in it:
        if hasattr(it, "set_description_str"):  # the bar names the experiment being reduced
            it.set_description_str(f"reducing {kind.name} ({kind.dirname}/)")
        res = kind.reduce(folder, **settings_for(kind))
        results.append((kind, res))
        entries.append(write_kind_outputs(kind, res, out, report=report))
    summary = {"labreduce_version": __version__, "campaign": Path(os.path.abspath(campaign)).name,
               "experiments": entries,
               "files": {campaign_path(p, campaign): sha256(p) for _, r in results for p in r.files
                         if Path(p).is_file()}}
    for hook in all_hooks():
        extra = hook(campaign, out, results, report=report)
        if extra:
            summary.update(extra)
    write_json(out / "summary.json", summary)
    return summary
