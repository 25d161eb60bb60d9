"""PDF reports: a small document model (sections of paragraphs, equations, tables, figures) and an fpdf2 renderer.

Reductions describe themselves as a list of :class:`Section` (``ReductionResult.report_sections()``);
:func:`render_kind_report` frames them: a title page (campaign, materials, date range of the data, labreduce
version, SHA-256 of every raw file), a methods section (the reduction's own methods blocks, an index of every
:class:`Equation` used with its thesis number, and a table of ``result.settings``), the reduction's sections, and a
page listing every flag. Wording, section order and logo come from ``templates/report/*.toml``
(:mod:`labreduce.reports.templates`); :mod:`labreduce.campaign.report` writes the campaign summary.

Numbers: every number printed goes through :func:`fmt_number` (4 significant digits; see
:mod:`labreduce.core.format`). Reductions writing numbers into :class:`Paragraph` text must use it as well, so
the report prints exactly what a test recomputes from the JSON.

Optional hooks a result may define (duck-typed): ``materials() -> list[str]``, ``date_range() -> (first, last)``
(ISO dates), ``title_lines() -> list[str]`` (extra title-page lines), ``setting_meanings`` (dict: setting -> what
it means; a kind may also give ``ExperimentKind.extra["setting_meanings"]``). Without ``materials()`` the
``material`` fields of ``summary_rows()`` are used, without ``date_range()`` their ``*date*`` fields.

Output is deterministic: fixed creation date (``SOURCE_DATE_EPOCH`` or 2020-01-01), fixed producer, a file /ID
that is a hash of the content, SVG figures with a fixed hash salt, raw-file paths printed relative to the campaign
(so the text is the same on every machine).
"""
from __future__ import annotations

import contextlib
import fnmatch
import io
import logging
import os
import re
import warnings
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pandas as pd

from labreduce import __version__
from labreduce.core.document import Equation, Figure, Paragraph, Section, Table  # noqa: F401
from labreduce.core.format import fmt_interval, fmt_number, fmt_pm, fmt_value  # noqa: F401
from labreduce.reports.templates import fill, load_template, logo_path

__all__ = ["Section", "Paragraph", "Equation", "Table", "Figure", "render_kind_report",
           "render_result_report",
           "new_pdf", "title_page", "flags_section", "methods_section", "render_sections", "fmt_number",
           "fmt_interval", "fmt_pm", "fmt_value", "load_template"]


def fixed_date() -> datetime:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return datetime.fromtimestamp(int(epoch), tz=timezone.utc)
    return datetime(2020, 1, 1, tzinfo=timezone.utc)


def _font_dir() -> Path:
    import matplotlib

    return Path(matplotlib.get_data_path()) / "fonts" / "ttf"


# font files of the families figure text is mapped to (registered on first use: parsing a TTF costs ~0.1 s)
_FIGURE_FONTS = {
    "dejavu": {"": "DejaVuSans.ttf", "B": "DejaVuSans-Bold.ttf", "I": "DejaVuSans-Oblique.ttf",
               "BI": "DejaVuSans-BoldOblique.ttf"},
    "dejavumono": {"": "DejaVuSansMono.ttf", "B": "DejaVuSansMono-Bold.ttf", "I": "DejaVuSansMono-Oblique.ttf",
                   "BI": "DejaVuSansMono-BoldOblique.ttf"},
    "dejavuserif": {"": "DejaVuSerif.ttf", "B": "DejaVuSerif-Bold.ttf", "I": "DejaVuSerif-Italic.ttf",
                    "BI": "DejaVuSerif-BoldItalic.ttf"},
}
_FONT_FAMILY = re.compile(r"font-family:\s*([^;\"]+)")
_BOLD = re.compile(r"font-weight:\s*(bold|bolder|[6-9]00)")
_ITALIC = re.compile(r"font-style:\s*(italic|oblique)")


def _svg_fonts(svg: str) -> str:
    """Point every SVG font-family at one DejaVu family the PDF embeds (matplotlib lists fall-backs; fpdf2 needs
    a registered name): mono, serif or sans by the first name and the generic family of the list."""
    def repl(m):
        names = [n.strip().strip("'\"").lower() for n in m.group(1).split(",")]
        first, generic = names[0], names[-1]
        if "mono" in first or generic == "monospace":
            return "font-family: dejavumono"
        if generic == "serif" or ("serif" in first and "sans" not in first):
            return "font-family: dejavuserif"
        return "font-family: dejavu"

    return _FONT_FAMILY.sub(repl, svg)


def _ensure_fonts(pdf, svg: str) -> None:
    """Register the font styles an SVG's text needs that the document does not have yet."""
    fd = _font_dir()
    styles = [""]
    bold, italic = bool(_BOLD.search(svg)), bool(_ITALIC.search(svg))
    styles += ["B"] * bold + ["I"] * italic + ["BI"] * (bold and italic)
    for family in set(_FONT_FAMILY.findall(svg)):
        family = family.strip()
        for style in styles:
            if family in _FIGURE_FONTS and f"{family}{style}" not in pdf.fonts:
                pdf.add_font(family, style, str(fd / _FIGURE_FONTS[family][style]))


def new_pdf(title: str, footer: str | None = None):
    """An fpdf2 document with a Unicode font, fixed metadata and page footers.

    ``footer`` is template text with ``{version}``, ``{title}`` and ``{page}`` placeholders.
    """
    from fpdf import FPDF

    footer = footer or "labreduce {version} · {title} · page {page}"

    class _PDF(FPDF):
        def footer(self):
            self.set_y(-12)
            self.set_font("dejavu", size=7)
            self.set_text_color(120)
            self.cell(0, 8, fill(footer, version=__version__, title=title, page=self.page_no()), align="C")
            self.set_text_color(0)

    pdf = _PDF(format="A4")
    fd = _font_dir()
    pdf.add_font("dejavu", "", str(fd / "DejaVuSans.ttf"))
    pdf.add_font("dejavu", "B", str(fd / "DejaVuSans-Bold.ttf"))
    pdf.add_font("dejavu", "I", str(fd / "DejaVuSans-Oblique.ttf"))
    pdf.add_font("dejavumono", "", str(fd / "DejaVuSansMono.ttf"))
    pdf.set_creation_date(fixed_date())
    pdf.set_producer(f"labreduce {__version__}")
    pdf.set_creator(f"labreduce {__version__}")
    pdf.set_title(title)
    pdf.set_author("labreduce")
    pdf.set_auto_page_break(True, margin=16)
    pdf.set_margins(15, 15, 15)
    pdf.figure_problems = []  # axis-label problems found while rendering figures (reported on the flags page)
    pdf.counters = {"table": 0, "figure": 0}  # "Table n." / "Figure n." before captions
    return pdf


def _fmt(v) -> str:
    return fmt_number(v) if v is None or isinstance(v, (int, float)) or hasattr(v, "dtype") else str(v)


_CELL_PAD = 1.0  # mm each side of a cell's text
_LINE_H = 3.6  # mm per table text line


def _natural_widths(pdf, header: list[str], cells: list[list[str]]) -> list[float]:
    """Each column's width with no wrapping of cells (headers may wrap at spaces), at the current font size."""
    size = pdf.font_size_pt
    nat = []
    for j in range(len(header)):
        pdf.set_font("dejavu", "B", size)
        head = max((pdf.get_string_width(w) for w in header[j].split()), default=0.0)
        pdf.set_font("dejavu", "", size)
        body = max((pdf.get_string_width(r[j]) for r in cells), default=0.0)
        nat.append(max(head, body) + 2 * _CELL_PAD + 0.2)
    return nat


def _column_widths(pdf, header: list[str], cells: list[list[str]], given, avail: float) -> list[float]:
    """Given widths scaled to the page; else each column's natural width (widest cell, longest header word),
    widened evenly to fill the page. When the natural widths do not fit, every column keeps room for its longest
    word and the rest of the page is shared in proportion to how much more each column would need."""
    n = len(header)
    if given:
        tot = float(sum(given))
        return [avail * g / tot for g in given]
    nat = _natural_widths(pdf, header, cells)
    tot = sum(nat)
    if tot <= avail:
        return [w + (avail - tot) / n for w in nat]
    size = pdf.font_size_pt
    mins = []
    for j in range(n):
        # short cells (a number, an interval) stay on one line; long text may wrap at its words
        pieces = [w for r in cells for w in ([r[j]] if len(r[j]) <= 28 else r[j].split())]
        pdf.set_font("dejavu", "", size)
        body = max((pdf.get_string_width(w) for w in pieces), default=0.0)
        pdf.set_font("dejavu", "B", size)
        head = max((pdf.get_string_width(w) for w in header[j].split()), default=0.0)
        mins.append(max(body, head) + 2 * _CELL_PAD + 0.2)
    pdf.set_font("dejavu", "", size)
    if sum(mins) >= avail:
        return [m * avail / sum(mins) for m in mins]
    extra = [max(0.0, a - b) for a, b in zip(nat, mins)]
    spare = avail - sum(mins)
    return [m + (e / sum(extra) * spare if sum(extra) else spare / n) for m, e in zip(mins, extra)]


def _table_row(pdf, texts: list[str], widths: list[float], style: str, size: float, fill: bool) -> None:
    """One table row; cells wrap (multi_cell) and the row takes the height of its tallest cell."""
    pdf.set_font("dejavu", style, size)
    lines = [max(1, len(pdf.multi_cell(w, _LINE_H, t, dry_run=True, output="LINES", padding=(0, _CELL_PAD))))
             if pdf.get_string_width(t) + 2 * _CELL_PAD > w or "\n" in t else 1
             for t, w in zip(texts, widths)]
    h = max(lines) * _LINE_H + 0.8
    x0, y0 = pdf.l_margin, pdf.get_y()
    x = x0
    for t, w, nl in zip(texts, widths, lines):
        if fill:
            pdf.set_fill_color(235)
        pdf.rect(x, y0, w, h, style="DF" if fill else "D")
        pdf.set_xy(x, y0 + 0.4)
        if nl == 1:
            pdf.cell(w, _LINE_H, t, align="C")
        else:
            pdf.multi_cell(w, _LINE_H, t, align="L", padding=(0, _CELL_PAD), new_x="RIGHT", new_y="TOP")
        x += w
    pdf.set_xy(x0, y0 + h)


def _row_height(pdf, texts, widths, style, size) -> float:
    pdf.set_font("dejavu", style, size)
    n = 1
    for t, w in zip(texts, widths):
        if pdf.get_string_width(t) + 2 * _CELL_PAD > w or "\n" in t:
            n = max(n, len(pdf.multi_cell(w, _LINE_H, t, dry_run=True, output="LINES", padding=(0, _CELL_PAD))))
    return n * _LINE_H + 0.8


def _render_table(pdf, t: Table) -> None:
    """A table with a shaded header row repeated on every page it runs onto; every value via :func:`_fmt`."""
    df = t.df
    pdf.set_font("dejavu", "B", 8)
    pdf.counters["table"] += 1
    pdf.multi_cell(0, 4.5, f"Table {pdf.counters['table']}. {t.caption}", new_x="LMARGIN", new_y="NEXT")
    pdf.ln(1)
    avail = pdf.w - pdf.l_margin - pdf.r_margin
    header = [str(c) for c in df.columns]
    cells = [[_fmt(v) for v in rec] for rec in df.itertuples(index=False)]
    # the largest of 7, 6.5, 6, 5.5 pt at which every cell fits on one line; else 6 pt (or 7 for few columns)
    # with wrapping
    size = 7 if len(header) <= 8 else 6
    if not t.col_widths:
        for trial in (7.0, 6.5, 6.0, 5.5):
            pdf.set_font("dejavu", "", trial)
            if sum(_natural_widths(pdf, header, cells)) <= avail:
                size = trial
                break
    pdf.set_font("dejavu", "", size)
    widths = _column_widths(pdf, header, cells, t.col_widths, avail)
    pdf.set_draw_color(150)
    pdf.set_line_width(0.15)
    bottom = pdf.h - pdf.b_margin
    head_h = _row_height(pdf, header, widths, "B", size)
    if pdf.get_y() + head_h + _LINE_H + 1 > bottom:
        pdf.add_page()
    _table_row(pdf, header, widths, "B", size, fill=True)
    for row in cells:
        h = _row_height(pdf, row, widths, "", size)
        if pdf.get_y() + h > bottom:
            pdf.add_page()
            _table_row(pdf, header, widths, "B", size, fill=True)
        _table_row(pdf, row, widths, "", size, fill=False)
    pdf.set_draw_color(0)
    pdf.set_fill_color(255)
    pdf.ln(3)


_SVG_SIZE = re.compile(rb'<svg[^>]*?width="([0-9.]+)pt"[^>]*?height="([0-9.]+)pt"', re.S)


@contextlib.contextmanager
def _quiet_svg():
    """fpdf2 logs each SVG tag it skips (matplotlib's <metadata>); nothing a reader needs."""
    log = logging.getLogger("fpdf.svg")
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        log.setLevel(level)


def _render_figure(pdf, f: Figure) -> None:
    import matplotlib
    import matplotlib.pyplot as plt

    from labreduce.reports.checks import figure_problems

    for p in figure_problems(f.fig):
        pdf.figure_problems.append((f.caption, p))
    buf = io.BytesIO()
    # text stays text (svg.fonttype "none"): a reader can search and copy axis labels, and fpdf2 parses the SVG
    # several times faster than with every glyph as a path
    with matplotlib.rc_context({"svg.hashsalt": "labreduce", "svg.fonttype": "none"}):
        f.fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None}, bbox_inches="tight")
    plt.close(f.fig)
    svg = _svg_fonts(buf.getvalue().decode("utf-8"))
    _ensure_fonts(pdf, svg)
    data = svg.encode("utf-8")
    m = _SVG_SIZE.search(data[:2000])
    width_mm = float(m.group(1)) / 72 * 25.4 if m else pdf.epw
    aspect = float(m.group(2)) / float(m.group(1)) if m else 0.75
    w = min(pdf.epw, width_mm)  # natural size, so figure text matches the page text; never wider than the page
    max_h = 150.0
    if w * aspect > max_h:
        w = max_h / aspect
    h = w * aspect
    if pdf.get_y() + h + 12 > pdf.h - pdf.b_margin:
        pdf.add_page()
    # SVG text without an explicit fill takes the document's current colours: reset them to black
    pdf.set_fill_color(0)
    pdf.set_draw_color(0)
    pdf.set_text_color(0)
    with _quiet_svg():
        pdf.image(io.BytesIO(data), x=pdf.l_margin + (pdf.epw - w) / 2, w=w, h=h)
    pdf.set_font("dejavu", "I", 8)
    pdf.counters["figure"] += 1
    pdf.multi_cell(0, 4, f"Figure {pdf.counters['figure']}. {f.caption}", new_x="LMARGIN", new_y="NEXT")
    pdf.ln(3)


def render_sections(pdf, sections: list[Section]) -> None:
    """Lay ``sections`` out on ``pdf`` (a document from :func:`new_pdf`, or any fpdf2 FPDF with the fonts)."""
    if not hasattr(pdf, "counters"):
        pdf.counters = {"table": 0, "figure": 0}
    if not hasattr(pdf, "figure_problems"):
        pdf.figure_problems = []
    for s in sections:
        limit = 0.6 if s.new_page is False else 0.5
        if s.new_page or pdf.page == 0 or pdf.get_y() > pdf.h * limit:
            pdf.add_page()
        else:
            pdf.ln(6)
        pdf.start_section(s.title)
        pdf.set_font("dejavu", "B", 13)
        pdf.multi_cell(0, 7, s.title, align="L", new_x="LMARGIN", new_y="NEXT")
        pdf.ln(2)
        for b in s.blocks:
            if isinstance(b, Paragraph):
                pdf.set_font("dejavu", "", 9)
                pdf.multi_cell(0, 4.6, b.text, new_x="LMARGIN", new_y="NEXT")
                pdf.ln(2)
            elif isinstance(b, Equation):
                pdf.set_font("dejavumono", "", 8.5)
                num = f"   ({b.number})" if b.number else ""
                pdf.multi_cell(0, 4.6, "    " + b.text + num, new_x="LMARGIN", new_y="NEXT")
                pdf.ln(1)
            elif isinstance(b, Table):
                _render_table(pdf, b)
            elif isinstance(b, Figure):
                _render_figure(pdf, b)
            else:
                raise TypeError(f"unknown report block {type(b).__name__}")


def display_path(path: Path, root: Path | None) -> str:
    """A raw file's path as printed: relative to ``root`` (the campaign's parent) when inside it, so reports read
    the same on every machine; else the file name."""
    p = Path(path)
    if root is not None:
        try:
            return p.resolve().relative_to(Path(root).resolve()).as_posix()
        except ValueError:
            pass
    return p.name


def title_page(pdf, title: str, subtitle: str, files: list[Path], extra: list[str] = (), *,
               root: Path | None = None, intro: str = "", logo: Path | None = None, logo_width: float = 30,
               files_heading: str = "Raw files (SHA-256)", organisation: str = "") -> None:
    """The first page: logo, title, subtitle, extra lines (version, materials, dates), intro, raw files' SHA-256."""
    from labreduce.core.io import sha256

    pdf.add_page()
    if logo is not None:
        pdf.image(str(logo), x=pdf.w - pdf.r_margin - logo_width, y=pdf.t_margin, w=logo_width)
    if organisation:
        pdf.set_font("dejavu", "", 9)
        pdf.multi_cell(0, 5, organisation, new_x="LMARGIN", new_y="NEXT")
    pdf.set_y(max(pdf.get_y(), 40))
    pdf.set_font("dejavu", "B", 20)
    pdf.multi_cell(0, 10, title, align="L", new_x="LMARGIN", new_y="NEXT")
    pdf.set_font("dejavu", "", 11)
    pdf.multi_cell(0, 6, subtitle, align="L", new_x="LMARGIN", new_y="NEXT")
    pdf.ln(4)
    pdf.set_font("dejavu", "", 9)
    for line in extra:
        pdf.multi_cell(0, 5, line, new_x="LMARGIN", new_y="NEXT")
    if intro:
        pdf.ln(3)
        pdf.multi_cell(0, 4.6, intro, new_x="LMARGIN", new_y="NEXT")
    pdf.ln(4)
    files = [Path(f) for f in files if Path(f).is_file()]
    pdf.set_font("dejavu", "B", 9)
    pdf.multi_cell(0, 5, f"{files_heading}: {len(files)} file(s)", new_x="LMARGIN", new_y="NEXT")
    # tighten the list (down to 4.7 pt) so that up to ~75 files stay on the title page
    room = pdf.h - pdf.b_margin - pdf.get_y() - 2
    lh = max(2.6, min(3.6, room / max(1, len(files))))
    pdf.set_font("dejavumono", "", 6.5 * lh / 3.6)
    for f in sorted(files, key=lambda f: display_path(f, root)):
        pdf.multi_cell(0, lh, f"{sha256(f)}  {display_path(f, root)}", new_x="LMARGIN", new_y="NEXT")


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
                                Table(t["caption"], df)], new_page=True)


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


def _fmt_dates(dr) -> str:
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
            "date_range": _fmt_dates(result_date_range(result))}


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
    from labreduce.core.io import atomic_path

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
