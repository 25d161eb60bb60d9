"""The campaign summary PDF: one general-statistics table across every experiment (MultiQC's idea), the exported
kernels with their validity ranges, and every flag of the campaign.

The statistics table is built from every result's ``summary_rows()`` (one dict per experiment); the kernel table
from ``kernels.json`` in the output folder when the kernel export wrote one, else from every result's
``kernels()``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd

from labreduce import __version__
from labreduce.campaign.kernels import kernels_from_results
from labreduce.core.format import fmt_interval, fmt_number, fmt_value, format_unit, label, split_unit_suffix
from labreduce.core.io import atomic_path
from labreduce.reports import (Paragraph, Section, Table, format_date_range, key_results, new_pdf,
                               render_appendix, render_kind_report, render_sections, result_date_range,
                               result_materials, title_page)
from labreduce.reports.templates import fill, load_template, logo_path

ID_COLUMNS = ("experiment", "kind", "sample", "material", "run", "id", "name")


STAT_COLUMNS = ["experiment", "material", "condition", "n", "quantity", "value", "unit", "95 % interval"]
_ROW_IDS = ("experiment", "kind", "material", "condition", "sample", "run", "id", "name", "n", "quantity", "value",
            "unit", "ci95_lo", "ci95_hi")


def _split_unit(key: str) -> tuple[str, str]:
    """``"envelope_density_kg_m3"`` -> ``("envelope_density", "kg/m^3")`` by the header-suffix convention."""
    return split_unit_suffix(key)


def _is_missing(v) -> bool:
    return v is None or (isinstance(v, float) and v != v)


def statistics_frame(results) -> pd.DataFrame:
    """One general-statistics table across every experiment (MultiQC's idea), in long form so that every
    experiment type fits the same columns: experiment, material, condition, n, quantity, value, unit, 95 % interval.

    A summary row that names its ``quantity`` (with ``value``, ``unit``, ``ci95_lo``/``ci95_hi``) gives one line;
    a wide row (``{"material": ..., "E_GPa": 41.4, "H_GPa": 2.9}``) gives one line per field, its unit read from
    the header-suffix convention (``_GPa``, ``_kg_m3``, ``_m_s``). Identifying fields (``sample``, ``run``, an
    ``experiment`` that is not the kind's name) go to ``condition``.
    """
    rows = []
    for kind, res in results:
        kname = getattr(kind, "name", str(kind))
        for r in res.summary_rows() or []:
            ident = [str(r[k]) for k in ("sample", "run", "id", "name") if not _is_missing(r.get(k))]
            if not _is_missing(r.get("experiment")) and str(r["experiment"]) != kname:
                ident.insert(0, str(r["experiment"]))
            if not _is_missing(r.get("condition")):
                ident.append(str(r["condition"]))
            base = {"experiment": kname, "material": r.get("material") if not _is_missing(r.get("material")) else
                    None, "condition": ", ".join(ident) or None, "n": r.get("n")}
            if "quantity" in r:
                lo, hi = r.get("ci95_lo"), r.get("ci95_hi")
                ci = fmt_interval(lo, hi) if not (_is_missing(lo) or _is_missing(hi)) else None
                rows.append({**base, "quantity": label(r["quantity"]), "value": r.get("value"),
                             "unit": format_unit(r.get("unit")), "95 % interval": ci})
                continue
            for k, v in r.items():
                if k in _ROW_IDS or _is_missing(v):
                    continue
                q, unit = _split_unit(k)
                rows.append({**base, "quantity": label(q), "value": v, "unit": format_unit(unit),
                             "95 % interval": None})
    if not rows:
        return pd.DataFrame(columns=STAT_COLUMNS)
    df = pd.DataFrame(rows, columns=STAT_COLUMNS, dtype=object)  # object: n stays an integer beside None
    return df.where(df.notna(), None)


def statistics_tables(df: pd.DataFrame, caption: str, max_columns: int = 10) -> list[Table]:
    """Split a wide statistics frame into tables of at most ``max_columns`` columns, each repeating the
    identifying columns (experiment, sample, material ...) so every part reads on its own."""
    if df.empty:
        return []
    ids = [c for c in df.columns if str(c).lower() in ID_COLUMNS][:3]
    rest = [c for c in df.columns if c not in ids]
    per = max(1, max_columns - len(ids))
    chunks = [rest[i:i + per] for i in range(0, len(rest), per)] or [[]]
    out = []
    for n, ch in enumerate(chunks):
        part = df[ids + ch].astype(object).where(df[ids + ch].notna(), None)
        cap = caption if len(chunks) == 1 else f"{caption} (part {n + 1} of {len(chunks)})"
        out.append(Table(cap, part, placement="body"))  # the summary's main table stays in the body
    return out


def load_kernels(out: Path | None, results) -> list[dict]:
    """Kernel entries: ``out/kernels.json`` if present (a list, or a dict with a ``kernels`` list), else every
    result's ``kernels()``."""
    if out is not None and (Path(out) / "kernels.json").is_file():
        try:
            doc = json.loads((Path(out) / "kernels.json").read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            doc = None
        if isinstance(doc, dict):
            doc = doc.get("kernels")
        if isinstance(doc, list):
            return [k for k in doc if isinstance(k, dict)]
    ks = []
    for _, res in results:
        ks += list(res.kernels() or [])
    return ks


def _param_text(name: str, p, se_from_cov=None) -> str:
    if not isinstance(p, dict):
        return f"{name} = {fmt_value(p)}"
    val = fmt_number(p.get("value"))
    err = p.get("stderr", p.get("se"))
    if not isinstance(err, (int, float)):
        err = se_from_cov
    s = f"{name} = {val}"
    if isinstance(err, (int, float)):
        s += f" ± {fmt_number(err)}"
    ci = p.get("ci95")
    if isinstance(ci, (list, tuple)) and len(ci) == 2:
        s += f" [{fmt_number(ci[0])}, {fmt_number(ci[1])}]"
    unit = format_unit(p.get("unit"))
    if unit != "-":
        s += f" {unit}"
    return s


def _validity_text(v) -> str:
    if not isinstance(v, dict) or not v:
        return "–"
    parts = []
    for q, r in v.items():
        if isinstance(r, dict):
            unit = "" if format_unit(r.get("unit")) == "-" else f" {format_unit(r.get('unit'))}"
            parts.append(f"{q}: {fmt_number(r.get('min'))} to {fmt_number(r.get('max'))}{unit}")
        else:
            parts.append(f"{q}: {fmt_value(r)}")
    return "; ".join(parts)


def _covariance_se(cov) -> dict:
    """Standard errors √C_ii from a kernel's covariance block (parameters' own units)."""
    try:
        names, m = cov["names"], cov["matrix"]
        return {n: math.sqrt(m[i][i]) for i, n in enumerate(names) if m[i][i] is not None and m[i][i] >= 0}
    except (TypeError, KeyError, IndexError, ValueError):
        return {}


def kernels_frame(kernels: list[dict]) -> pd.DataFrame:
    rows = []
    for k in kernels:
        params = k.get("parameters") or {}
        se = _covariance_se(k.get("covariance"))
        rows.append({"type": k.get("type", "–"), "material": k.get("material", "–"),
                     "equation": k.get("equation", "–"),
                     "parameters": "; ".join(_param_text(n, p, se.get(n)) for n, p in params.items()) or "–",
                     "validity": _validity_text(k.get("validity")), "source": k.get("source", "–")})
    return pd.DataFrame(rows, columns=["type", "material", "equation", "parameters", "validity", "source"])


def render_campaign_report(campaign: Path, results, dest: Path, *, out: Path | None = None,
                           kernels: list[dict] | None = None, templates: str | Path | None = None) -> Path:
    """Write the campaign summary PDF atomically to ``dest``.

    Parameters
    ----------
    campaign : Path
        The campaign folder (``raw_data``).
    results : list of (ExperimentKind, ReductionResult)
    dest : Path
    out : Path, optional
        The output folder, where a ``kernels.json`` written by the kernel export is looked for.
    kernels : list of dict, optional
        Kernel entries to list (default: :func:`load_kernels`).
    """
    tpl = load_template("summary", templates)
    campaign = Path(campaign)
    files = [Path(p) for _, r in results for p in r.files if Path(p).is_file()]
    flags = [(getattr(k, "name", str(k)), f) for k, r in results for f in r.flags]
    ctx = {"campaign": campaign.name, "version": __version__, "n_kinds": len(results), "n_files": len(files),
           "n_flags": len(flags)}
    tp = tpl["title_page"]
    title = fill(tp["title"], **ctx)
    pdf = new_pdf(title, tpl["document"]["footer"])
    mats = sorted({m for _, r in results for m in result_materials(r)})
    dates = sorted(d for _, r in results for d in (result_date_range(r) or ()))
    cover = ["Reduced: " + ", ".join(f"{k.name} ({len(r.files)} file(s))" for k, r in results),
             f"Materials: {', '.join(mats) if mats else 'not recorded'}",
             f"Data recorded: {format_date_range((dates[0], dates[-1]) if dates else None)}",
             f"labreduce version {__version__}"]
    title_page(pdf, title, fill(tp["subtitle"], **ctx), files, cover,
               root=campaign.parent, intro=fill(tp.get("intro", ""), **ctx), logo=logo_path(tpl),
               logo_width=float(tpl["document"].get("logo_width_mm", 30)), files_heading=tp["files_heading"],
               organisation=tpl["document"].get("organisation", ""))

    keys = []
    for k, r in results:
        kr = key_results(r, limit=2)
        if kr is not None:
            keys += [{"experiment": k.name, **row} for row in kr.to_dict("records")]
    if keys:
        render_sections(pdf, [Section("Key results", [Table(
            "Key results, the first two of each experiment (value ± half-width of the 95 % interval)",
            pd.DataFrame(keys), placement="body")], new_page=False)])

    kinds = pd.DataFrame([{"experiment": k.name, "title": k.title, "folder": f"{k.dirname}/",
                           "files": len(r.files), "flags": len(r.flags),
                           "materials": ", ".join(result_materials(r)) or "–",
                           "dates": format_date_range(result_date_range(r))} for k, r in results],
                         columns=["experiment", "title", "folder", "files", "flags", "materials", "dates"])
    t = tpl["experiments"]
    sections = [Section(t["title"], [Table(t["caption"], kinds)])]

    t = tpl["statistics"]
    stats = statistics_tables(statistics_frame(results), t["caption"], int(t.get("max_columns", 8)))
    sections.append(Section(t["title"], [Paragraph(t["intro"]), *stats] if stats else [Paragraph(t["none"])],
                            new_page=False))

    t = tpl["kernels"]
    ks = kernels if kernels is not None else load_kernels(out, results)
    if ks:
        sections.append(Section(t["title"], [Paragraph(t["intro"]),
                                             Table(t["caption"], kernels_frame(ks), placement="body")]))
    else:
        sections.append(Section(t["title"], [Paragraph(t["none"])]))

    t = tpl["flags"]
    if flags:
        df = pd.DataFrame([{"experiment": k, "kind": f.kind, "level": f.level, "where": f.where,
                            "message": f.message} for k, f in flags])
        sections.append(Section(t["title"], [Paragraph(fill(t["intro"], **ctx)),
                                             Table(t["caption"], df, placement="body")]))
    else:
        sections.append(Section(t["title"], [Paragraph(t["none"])]))
    render_sections(pdf, sections)
    render_appendix(pdf)
    with atomic_path(dest, suffix=".pdf") as tmp:
        pdf.output(str(tmp))
    return Path(dest)


def campaign_kernels(campaign: Path | None, results, out: Path | None = None) -> list[dict]:
    """The kernel entries the summary lists: ``out/kernels.json`` when ``labreduce run`` wrote it, else the same
    checked entries the kernel export would write (``labreduce.campaign.kernels``), else every ``result.kernels()``."""
    if out is not None and (Path(out) / "kernels.json").is_file():
        return load_kernels(out, results)
    return [k.to_dict() for k in kernels_from_results(results, campaign=campaign)]


def render_campaign_reports(campaign: Path, results, out: Path, *, templates: str | Path | None = None,
                            kinds_only: bool = False, kernels: list[dict] | None = None,
                            problems: dict | None = None) -> list[Path]:
    """Write ``<kind>_report.pdf`` for every reduced kind and ``campaign_summary.pdf`` into ``out``.

    ``kinds_only``: skip the per-kind reports' re-rendering (``labreduce run`` already wrote them) and write only
    the campaign summary. ``problems``: filled with ``{report name: [(figure caption, message), ...]}`` for
    figures whose axes lack a label with a unit.
    """
    out = Path(out)
    written = []
    if not kinds_only:
        for kind, res in results:
            found: list = []
            written.append(render_kind_report(kind, res, out / f"{kind.name}_report.pdf", campaign=campaign,
                                              templates=templates, problems=found))
            if problems is not None and found:
                problems[written[-1].name] = found
    ks = kernels if kernels is not None else campaign_kernels(campaign, results, out if kinds_only else None)
    written.append(render_campaign_report(campaign, results, out / SUMMARY_PDF, out=out, kernels=ks,
                                          templates=templates))
    return written


SUMMARY_PDF = "campaign_summary.pdf"
