"""The frame of a kind's PDF report: title page, methods (equation index, settings), the result's own sections
in the template's order, and the flags page.

:func:`render_kind_report` frames the ``report_sections()`` of a reduced experiment kind; wording, section order
and logo come from ``templates/report/*.toml`` (:mod:`labreduce.reports.templates`).

Optional hooks a result may define (duck-typed): ``materials() -> list[str]``, ``date_range() -> (first, last)``
(ISO dates), ``title_lines() -> list[str]`` (extra title-page lines), ``setting_meanings`` (dict: setting -> what
it means; a kind may also give ``ExperimentKind.extra["setting_meanings"]``). Without ``materials()`` the
``material`` fields of ``summary_rows()`` are used, without ``date_range()`` their ``*date*`` fields. Raw-file
paths are printed relative to the campaign, so the text is the same on every machine.
"""
from __future__ import annotations

import fnmatch
import os
import re
import warnings
from pathlib import Path
from types import SimpleNamespace

import pandas as pd

from labreduce import __version__
from labreduce.core.document import Equation, Paragraph, Section, Table
from labreduce.core.format import fmt_measured, fmt_value, format_unit, label, split_unit_suffix
from labreduce.core.io import atomic_path
from labreduce.reports.render import new_pdf, render_appendix, render_sections, title_page
from labreduce.reports.templates import fill, load_template, logo_path


def flags_section(flags, template: dict | None = None, figure_problems=()) -> Section:
    """The page of every flag, warning and exclusion (and any figure whose axes lack a label with a unit)."""
    t = (template or load_template())["flags"]
    rows = [{"kind": f.kind, "level": f.level, "where": f.where, "message": f.message} for f in flags]
    rows += [{"kind": "report", "level": "warning", "where": f"figure: {cap[:60]}", "message": msg}
             for cap, msg in figure_problems]
    if not rows:
        return Section(t["title"], [Paragraph(t["none"])], new_page=True)
    df = pd.DataFrame(rows)
    return Section(t["title"], [Paragraph(fill(t["intro"], n_flags=len(rows))),
                                Table(t["caption"], df, placement="body")], new_page=True)


def _equations(sections) -> list[Equation]:
    seen, out = set(), []
    for s in sections:
        for b in s.blocks:
            if isinstance(b, Equation) and (b.number, b.text) not in seen:
                seen.add((b.number, b.text))
                out.append(b)
    return out


def settings_table(settings: dict, meanings: dict | None = None, caption: str = "Settings") -> Table | None:
    if not settings:
        return None
    meanings = meanings or {}
    df = pd.DataFrame([{"setting": k, "value": fmt_value(v), "meaning": meanings.get(k, "")}
                       for k, v in settings.items()])
    return Table(caption, df)


_METHODS_TITLE = re.compile(r"\bmethods?\b", re.I)


def setting_meanings(kind, result, template: dict) -> dict:
    """What each setting means: the kind's ``extra["setting_meanings"]``, the result's ``setting_meanings``, then
    the template's ``[settings]`` (the lab's wording wins)."""
    out = dict((getattr(kind, "extra", None) or {}).get("setting_meanings", {}) or {})
    own = getattr(result, "setting_meanings", None)
    out.update((own() if callable(own) else own) or {})
    out.update(template.get("settings", {}) or {})
    return out


def methods_section(result, sections: list[Section], template: dict, kind=None) -> tuple[Section, list[Section]]:
    """The methods frame: template intro, the reduction's own methods section(s) (a title with the word
    "method(s)"), an index of the equations used in every other section, and the settings table (left out when the
    reduction's methods already hold a table of settings). Returns (methods, the remaining sections)."""
    t = template["methods"]
    ctx = _context(result, template)
    own = [s for s in sections if _METHODS_TITLE.search(s.title) or s.title.strip().lower() == t["title"].lower()]
    rest = [s for s in sections if not any(s is o for o in own)]
    note = template.get("numbers", {}).get("note")
    blocks: list = [Paragraph(fill(t["intro"], **ctx) + (" " + note if note else ""))]
    for s in own:
        blocks += s.blocks
    shown = {(b.number, b.text) for b in blocks if isinstance(b, Equation)}
    others = [e for e in _equations(rest) if (e.number, e.text) not in shown]
    if others:
        df = pd.DataFrame([{"thesis eq.": (f"Eq {e.number}" if e.number else "–"), "equation": e.text}
                           for e in others])
        blocks.append(Table(t["equations_caption"], df, col_widths=[25, 155]))
    has_settings = any(isinstance(b, Table) and "setting" in b.caption.lower() for b in blocks)
    if not has_settings:
        st = settings_table(getattr(result, "settings", {}) or {}, setting_meanings(kind, result, template),
                            t["settings_caption"])
        blocks.append(st if st is not None else Paragraph(t["no_settings"]))
    return Section(t["title"], blocks, new_page=True), rest


def order_sections(sections: list[Section], template: dict, methods: Section, flags: Section) -> list[Section]:
    """Apply the template's ``omit``, ``[sections."title"]`` (intro/title) and ``order`` to the sections.

    ``order`` lists section titles or fnmatch patterns, and the reserved ``"methods"``, ``"flags"`` and ``"*"``
    (every section not claimed by a name, in the reduction's order). Methods and flags are always included.
    """
    def match(title, pat):
        return fnmatch.fnmatch(title.strip().lower(), str(pat).strip().lower())

    omit = template.get("omit", []) or []
    per = {k.strip().lower(): v for k, v in (template.get("sections") or {}).items()}
    body = []
    for s in sections:
        if any(match(s.title, p) for p in omit):
            continue
        cfg = per.get(s.title.strip().lower(), {})
        blocks = ([Paragraph(cfg["intro"])] if cfg.get("intro") else []) + list(s.blocks)
        body.append((s.title, Section(cfg.get("title") or s.title, blocks)))
    order = list(template.get("order") or ["methods", "*", "flags"])
    if "*" not in order:
        order.append("*")
    claimed: dict[int, list[Section]] = {}
    taken: set[int] = set()
    for j, item in enumerate(order):
        if item in ("methods", "flags", "*"):
            continue
        claimed[j] = []
        for i, (orig, s) in enumerate(body):
            if i not in taken and match(orig, item):
                taken.add(i)
                claimed[j].append(s)
    final: list[Section] = []
    for j, item in enumerate(order):
        if item == "methods":
            final.append(methods)
        elif item == "flags":
            final.append(flags)
        elif item == "*":
            final += [s for i, (_, s) in enumerate(body) if i not in taken]
        else:
            final += claimed[j]
    if not any(s is methods for s in final):
        final.insert(0, methods)
    if not any(s is flags for s in final):
        final.append(flags)
    return final


# ------------------------------------------------------------------------------------------ title-page metadata

def result_materials(result) -> list[str]:
    """Materials of a result: ``result.materials()`` if defined, else the ``material`` of its summary rows."""
    fn = getattr(result, "materials", None)
    if callable(fn):
        try:
            return [str(m) for m in fn()]
        except Exception:  # noqa: BLE001 - metadata is optional; never fail a report on it
            pass
    mats: list[str] = []
    try:
        rows = result.summary_rows()
    except Exception:  # noqa: BLE001
        rows = []
    for r in rows:
        m = r.get("material")
        if m not in (None, "") and str(m) not in mats:
            mats.append(str(m))
    return mats


def result_date_range(result) -> tuple[str, str] | None:
    """First and last date of the data: ``result.date_range()`` if defined, else date-like summary-row fields."""
    fn = getattr(result, "date_range", None)
    if callable(fn):
        try:
            dr = fn()
            if dr:
                return str(dr[0]), str(dr[1])
        except Exception:  # noqa: BLE001
            pass
    vals = []
    try:
        rows = result.summary_rows()
    except Exception:  # noqa: BLE001
        rows = []
    for r in rows:
        for k, v in r.items():
            if "date" in str(k).lower() and v not in (None, ""):
                vals.append(v)
    if not vals:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        d = pd.to_datetime(pd.Series([str(v) for v in vals]), errors="coerce", format="mixed").dropna()
    if d.empty:
        return None
    return d.min().date().isoformat(), d.max().date().isoformat()


def format_date_range(dr) -> str:
    if not dr:
        return "not recorded"
    return dr[0] if dr[0] == dr[1] else f"{dr[0]} to {dr[1]}"


def campaign_of(kind, result, campaign: Path | None = None) -> Path | None:
    """The campaign folder: given, or the folder holding ``<kind folder>/`` above the raw files."""
    if campaign is not None:
        return Path(campaign)
    files = [Path(f).resolve() for f in result.files]
    if not files:
        return None
    common = Path(os.path.commonpath([str(f.parent) for f in files]))
    parts = Path(kind.dirname).parts  # e.g. ("characterisation", "porosimetry")
    for p in [common, *common.parents]:
        if p.parts[-len(parts):] == parts:
            return Path(*p.parts[:-len(parts)])
    return common


def _context(result, template, kind=None, campaign=None) -> dict:
    mats = result_materials(result)
    return {"version": __version__, "kind": getattr(kind, "name", getattr(result, "kind", "")),
            "kind_title": getattr(kind, "title", getattr(result, "kind", "")),
            "folder": getattr(kind, "dirname", getattr(result, "kind", "")),
            "campaign": Path(campaign).name if campaign else "–", "n_files": len(result.files),
            "n_flags": len(result.flags), "materials": ", ".join(mats) if mats else "not recorded",
            "date_range": format_date_range(result_date_range(result))}


KEY_RESULTS = 8  # rows of the cover's key-results table
_ROW_IDS = {"experiment", "kind", "material", "condition", "sample", "run", "id", "name", "n", "date"}


def key_results(result, limit: int = KEY_RESULTS) -> pd.DataFrame | None:
    """The cover's key results: the first ``limit`` summary rows that name a quantity, each value rounded to its
    uncertainty (:func:`~labreduce.core.format.fmt_measured`; the JSON keeps the exact numbers)."""
    try:
        raw = list(result.summary_rows() or [])
    except Exception:  # noqa: BLE001 - the cover is optional; never fail a report on it
        return None
    rows = []
    for r in raw:
        if "quantity" in r:
            if r.get("value") is not None:
                rows.append(r)
            continue
        # a wide row ({"material": ..., "E_GPa": 41.4}): one result per numeric field, unit from its suffix
        for k, v in r.items():
            if k in _ROW_IDS or isinstance(v, bool) or not isinstance(v, (int, float)) or v != v:
                continue
            q, unit = split_unit_suffix(k)
            rows.append({"quantity": q, "value": v, "unit": unit, "material": r.get("material"),
                         "condition": ", ".join(str(r[i]) for i in ("sample", "run") if r.get(i))})
    out = []
    for r in rows[:limit]:
        ident = ", ".join(str(r[k]) for k in ("material", "condition") if r.get(k) not in (None, ""))
        out.append({"result": label(str(r["quantity"])), "for": ident or "–",
                    "value ± uncertainty (95 % interval)": fmt_measured(r["value"], r.get("se"),
                                                                        r.get("ci95_lo"), r.get("ci95_hi")),
                    "unit": format_unit(r.get("unit"))})
    if not out:
        return None
    more = len(rows) - len(out)
    df = pd.DataFrame(out)
    df.attrs["more"] = more
    return df


def render_kind_report(kind, result, dest: Path, *, campaign: Path | None = None,
                       templates: str | Path | None = None, problems: list | None = None) -> Path:
    """Write the PDF report of one reduced experiment kind atomically to ``dest``.

    Parameters
    ----------
    kind : ExperimentKind
    result : ReductionResult
    dest : Path
        The PDF to write.
    campaign : Path, optional
        The campaign folder (default: inferred from the raw files' location).
    templates : Path, optional
        The templates folder (default: see :mod:`labreduce.reports.templates`).
    problems : list, optional
        Extended with ``(figure caption, message)`` for every figure axis without a label or unit (they are also
        listed on the report's flags page).
    """
    tpl = load_template(kind.name, templates)
    campaign = campaign_of(kind, result, campaign)
    ctx = _context(result, tpl, kind, campaign)
    title = fill(tpl.get("title") or tpl["title_page"]["title"], **ctx)
    pdf = new_pdf(title, tpl["document"]["footer"])
    tp = tpl["title_page"]
    extra = [fill(x, **ctx) for x in tp["lines"]] + list(getattr(result, "title_lines", lambda: [])())
    title_page(pdf, title, fill(tp["subtitle"], **ctx), result.files, extra,
               root=campaign.parent if campaign is not None else None,
               intro=fill(tpl.get("intro") or tp.get("intro") or "", **ctx), logo=logo_path(tpl),
               logo_width=float(tpl["document"].get("logo_width_mm", 30)), files_heading=tp["files_heading"],
               organisation=tpl["document"].get("organisation", ""))
    keys = key_results(result)
    if keys is not None:
        more = keys.attrs.get("more", 0)
        render_sections(pdf, [Section("Key results", [Table(
            "Key results" + (f" (the first {len(keys)}; {more} more in the summary tables)" if more else ""),
            keys, placement="body")], new_page=False)])
    sections = list(result.report_sections())
    methods, rest = methods_section(result, sections, tpl, kind)
    placeholder = Section(tpl["flags"]["title"])
    ordered = order_sections(rest, tpl, methods, placeholder)
    i = next(k for k, s in enumerate(ordered) if s is placeholder)
    render_sections(pdf, ordered[:i])
    # the flags page is built after the figures so axis-label problems found while rendering are listed too
    render_sections(pdf, [flags_section(result.flags, tpl, pdf.figure_problems)])
    if problems is not None:
        problems.extend(pdf.figure_problems)
    render_sections(pdf, ordered[i + 1:])
    render_appendix(pdf)
    with atomic_path(dest, suffix=".pdf") as tmp:
        pdf.output(str(tmp))
    return Path(dest)


def render_result_report(result, dest: Path, *, name: str | None = None, title: str | None = None,
                         campaign: Path | None = None, templates: str | Path | None = None) -> Path:
    """The PDF report of any :class:`~labreduce.core.result.ReductionResult` that is not an experiment kind (a PBM
    run, a work-precision benchmark, ...): the same title page, methods frame and flags page.

    ``name`` picks the template ``templates/report/<name>.toml`` (default ``result.kind``); ``title`` is the
    human title (default: the name).
    """
    name = name or getattr(result, "kind", "result")
    kind = SimpleNamespace(name=name, title=title or name, dirname=name, extra={})
    return render_kind_report(kind, result, dest, campaign=campaign, templates=templates)
