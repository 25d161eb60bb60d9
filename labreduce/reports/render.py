"""The fpdf2 renderer: lays a report document (:mod:`labreduce.core.document` blocks) out as PDF pages.

:func:`new_pdf` makes a document with the DejaVu fonts, fixed metadata and page footers; :func:`render_sections`
lays out :class:`Section` blocks (paragraphs, equations, tables with repeated header rows, SVG figures);
:func:`title_page` writes the first page with every raw file's SHA-256. Every number printed goes through
:func:`~labreduce.core.format.fmt_number`.

Output is deterministic: fixed creation date (``SOURCE_DATE_EPOCH`` or 2020-01-01), fixed producer, a file /ID
that is a hash of the content, SVG figures with a fixed hash salt.
"""
from __future__ import annotations

import contextlib
import io
import logging
import os
import re
from datetime import datetime, timezone
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt

from labreduce import __version__
from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.format import fmt_number
from labreduce.core.io import savefig_text_safe, sha256
from labreduce.reports.checks import figure_problems
from labreduce.reports.templates import fill


def fixed_date() -> datetime:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return datetime.fromtimestamp(int(epoch), tz=timezone.utc)
    return datetime(2020, 1, 1, tzinfo=timezone.utc)


def _font_dir() -> Path:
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
    from fpdf import FPDF  # heavy (fontTools, cryptography): loaded when a PDF is written, not by every command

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
    for p in figure_problems(f.fig):
        pdf.figure_problems.append((f.caption, p))
    buf = io.BytesIO()
    # text stays text (svg.fonttype "none"): a reader can search and copy axis labels, and fpdf2 parses the SVG
    # several times faster than with every glyph as a path
    with matplotlib.rc_context({"svg.hashsalt": "labreduce", "svg.fonttype": "none"}):
        savefig_text_safe(f.fig, buf, format="svg", metadata={"Date": None, "Creator": None}, bbox_inches="tight")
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
