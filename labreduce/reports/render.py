"""The fpdf2 renderer: lays a report document (:mod:`labreduce.core.document` blocks) out as PDF pages.

:func:`new_pdf` makes a document with the DejaVu fonts, fixed metadata and page footers; :func:`render_sections`
lays out :class:`Section` blocks (paragraphs, equations, tables through :mod:`labreduce.reports.tables`, figures
as the PNG drawn once); :func:`title_page` writes the cover and puts every raw file's SHA-256 in the appendix,
which :func:`render_appendix` writes last with the long listings. Every number printed goes through
:func:`~labreduce.core.format.fmt_number`.

Output is deterministic: fixed creation date (``SOURCE_DATE_EPOCH`` or 2020-01-01), fixed producer, a file /ID
that is a hash of the content, PNG figures with fixed metadata.
"""
from __future__ import annotations

import io
import os
from datetime import datetime, timezone
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import pandas as pd

from labreduce import __version__
from labreduce.core.document import Equation, Figure, Paragraph, Section, Table
from labreduce.core.io import figure_png, png_size, sha256
from labreduce.reports.checks import figure_problems, figure_text_problems
from labreduce.reports.tables import APPENDIX_ROWS, draw_table, layout, table_cells
from labreduce.reports.templates import fill


def fixed_date() -> datetime:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        return datetime.fromtimestamp(int(epoch), tz=timezone.utc)
    return datetime(2020, 1, 1, tzinfo=timezone.utc)


def _font_dir() -> Path:
    return Path(matplotlib.get_data_path()) / "fonts" / "ttf"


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
    pdf.appendix = []  # (label, Table) moved to the appendix, rendered by render_appendix
    return pdf


def _render_table(pdf, t: Table) -> None:
    """A table through the one engine (:mod:`labreduce.reports.tables`): numbers never broken, wide tables split
    into column groups, long listings moved to the appendix (a line in the body says where)."""
    appendix = getattr(pdf, "appendix", None)
    if appendix is not None and not getattr(pdf, "in_appendix", False) and (
            t.placement == "appendix" or (t.placement == "auto" and len(t.df) > APPENDIX_ROWS)):
        pdf.counters["appendix"] = pdf.counters.get("appendix", 0) + 1
        label = f"A{pdf.counters['appendix']}"
        appendix.append((label, t))
        pdf.set_font("dejavu", "I", 8)
        pdf.multi_cell(0, 4.5, f"Table {label} in the appendix: {t.caption} ({len(t.df)} rows).",
                       new_x="LMARGIN", new_y="NEXT")
        pdf.ln(2)
        return
    label = getattr(t, "label", None)
    if label is None:
        pdf.counters["table"] += 1
        label = str(pdf.counters["table"])
    avail = pdf.w - pdf.l_margin - pdf.r_margin
    header, cells = table_cells(t.df)
    size, groups = layout(pdf, header, cells, avail, t.col_widths)
    for n, (cols, widths) in enumerate(groups):
        part = "" if len(groups) == 1 else f" (column group {n + 1} of {len(groups)})"
        pdf.set_font("dejavu", "B", 8)
        if pdf.get_y() + 20 > pdf.h - pdf.b_margin:
            pdf.add_page()
        pdf.multi_cell(0, 4.5, f"Table {label}{'' if n == 0 else ' (continued)'}. {t.caption}{part}",
                       new_x="LMARGIN", new_y="NEXT")
        pdf.ln(1)
        draw_table(pdf, [header[j] for j in cols], [[r[j] for j in cols] for r in cells], widths, size)
        pdf.ln(3)


FIGURE_DPI = 150  # the PNG files and the PDF show the same pixels: each figure is drawn once


def _render_figure(pdf, f: Figure) -> None:
    """A figure as its PNG (drawn once, :func:`~labreduce.core.io.figure_png`), at its natural size (figure
    text as large on the page as it was set, never wider than the page)."""
    png = figure_png(f.fig, dpi=FIGURE_DPI)
    px_w, px_h = png_size(png)
    aspect = px_h / px_w
    w = min(pdf.epw, px_w / FIGURE_DPI * 25.4)
    # the scale the figure is printed at: figure points times it are page points
    scale = w / (px_w / FIGURE_DPI * 25.4)
    for p in figure_problems(f.fig) + figure_text_problems(f.fig, scale):
        pdf.figure_problems.append((f.caption, p))
    plt.close(f.fig)
    max_h = 150.0
    if w * aspect > max_h:
        w = max_h / aspect
    h = w * aspect
    if pdf.get_y() + h + 12 > pdf.h - pdf.b_margin:
        pdf.add_page()
    pdf.image(io.BytesIO(png), x=pdf.l_margin + (pdf.epw - w) / 2, w=w, h=h)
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
    if not hasattr(pdf, "appendix"):
        pdf.appendix = []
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
    rows = [{"file": display_path(f, root), "SHA-256": sha256(f)}
            for f in sorted(files, key=lambda f: display_path(f, root))]
    pdf.set_font("dejavu", "B", 9)
    if not rows:
        pdf.multi_cell(0, 5, f"{files_heading}: none", new_x="LMARGIN", new_y="NEXT")
        return
    provenance = Table(f"{files_heading}: the provenance of this report", pd.DataFrame(rows),
                       placement="appendix")
    if getattr(pdf, "appendix", None) is None:
        pdf.appendix = []
    pdf.counters["appendix"] = pdf.counters.get("appendix", 0) + 1
    label = f"A{pdf.counters['appendix']}"
    pdf.appendix.append((label, provenance))
    pdf.multi_cell(0, 5, f"{files_heading}: {len(rows)} file(s), listed with their SHA-256 in Table {label} of "
                         "the appendix.", new_x="LMARGIN", new_y="NEXT")


def render_appendix(pdf, title: str = "Appendix") -> None:
    """The tables moved out of the body (long listings, the raw files' SHA-256), under their ``A<n>`` labels."""
    moved = list(getattr(pdf, "appendix", None) or [])
    if not moved:
        return
    pdf.appendix = []
    pdf.in_appendix = True
    try:
        pdf.add_page()
        pdf.start_section(title)
        pdf.set_font("dejavu", "B", 13)
        pdf.multi_cell(0, 7, title, align="L", new_x="LMARGIN", new_y="NEXT")
        pdf.ln(2)
        for label, t in moved:
            t.label = label
            _render_table(pdf, t)
    finally:
        pdf.in_appendix = False
