"""The one table engine of every report: fpdf2's ``FPDF.table()`` with column widths that never break a number.

Layout rules (issue 19):

* every cell is printed through :func:`~labreduce.core.format.fmt_number` (strings as given); float noise, a value
  below 10⁻⁹ of its column's largest magnitude (−1.102×10⁻¹³ beside numbers of order 1), prints as 0;
* a number, a unit in brackets and any cell of at most :data:`SHORT_CELL` characters is one unbreakable token
  (spaces become no-break spaces); longer text wraps at its words, headers wrap at word boundaries only;
* each column is at least as wide as its widest token, so fpdf2 never has to break inside a word;
* a table too wide for the page at 6.5 pt is split into column groups, each repeating the identifying columns
  (the leading text columns: file, run, region), captioned "(columns i–j of n)";
* a table of more than :data:`APPENDIX_ROWS` rows (a per-run listing) is moved to the report's appendix and the
  body says where it went (``Table.placement`` ``"body"`` keeps it in place).

Widths are measured once per text and font style at 1 pt and scaled (text width is linear in the font size), so
the layout costs a dictionary look-up per cell, not a glyph walk.
"""
from __future__ import annotations

import math
import numbers
import re

import numpy as np

from labreduce.core.format import column_label, fmt_number

NBSP = "\u00a0"
SHORT_CELL = 28  # characters: a cell this short never wraps
APPENDIX_ROWS = 40  # rows: a longer table is a listing for the appendix
NOISE = 1e-9  # relative to the column's largest magnitude
SIZES = (7.0, 6.5)  # pt, tried in order; a table that does not fit at the last is split into column groups
PAD = 1.0  # mm each side of a cell's text
LINE_H = 3.4  # mm per text line at 7 pt

_UNIT = re.compile(r"\[[^\]]*\]|\([^)]*\)")
_WIDTHS: dict[tuple[str, str], float] = {}


def text_width(pdf, text: str, style: str = "", size: float = 7.0) -> float:
    """Width (mm) of ``text`` in DejaVu ``style`` at ``size`` pt, measured once per text at 1 pt and scaled."""
    key = (style, text)
    w = _WIDTHS.get(key)
    if w is None:
        family, old_style, old_size = pdf.font_family, pdf.font_style, pdf.font_size_pt
        pdf.set_font("dejavu", style, 10)
        w = _WIDTHS[key] = pdf.get_string_width(text) / 10
        if family:
            pdf.set_font(family, old_style, old_size)
    return w * size


def _is_float(v) -> bool:
    return isinstance(v, (float, np.floating)) and not isinstance(v, bool)


def denoise(values: list) -> list:
    """The column's values with float noise (|v| < 10⁻⁹ × the column's largest finite magnitude) set to 0."""
    mags = [abs(float(v)) for v in values if _is_float(v) and math.isfinite(float(v))]
    if not mags:
        return list(values)
    scale = max(mags)
    return [0.0 if _is_float(v) and math.isfinite(float(v)) and abs(float(v)) < NOISE * scale else v
            for v in values]


def cell_text(v) -> str:
    """One cell as printed: numbers via :func:`fmt_number`, everything else as text."""
    if v is None or isinstance(v, (numbers.Number, np.generic)):
        return fmt_number(v)
    return str(v)


def glue_header(h: str) -> str:
    """A header with its unit (``[m s⁻¹]``, ``(µm)``) made one unbreakable token; it wraps at its other words."""
    return _UNIT.sub(lambda m: m.group(0).replace(" ", NBSP), str(h))


def glue_cell(t: str) -> str:
    """Short cells (a number, a number ± error, an interval) become one unbreakable token."""
    return t.replace(" ", NBSP) if len(t) <= SHORT_CELL and "\n" not in t else t


def min_widths(pdf, header: list[str], cells: list[list[str]], size: float) -> list[float]:
    """Each column's narrowest width: its widest unbreakable token (header in bold, cells regular)."""
    out = []
    for j, h in enumerate(header):
        w = max((text_width(pdf, tok, "B", size) for tok in h.split(" ")), default=0.0)
        for r in cells:
            w = max(w, max((text_width(pdf, tok, "", size) for tok in r[j].split(" ")), default=0.0))
        out.append(w + 2 * PAD + 0.3)
    return out


def natural_widths(pdf, header: list[str], cells: list[list[str]], size: float) -> list[float]:
    """Each column's width with no cell wrapped (the header may wrap at its words)."""
    mins = min_widths(pdf, header, cells, size)
    out = []
    for j, m in enumerate(mins):
        w = max((max((text_width(pdf, line, "", size) for line in r[j].split("\n")), default=0.0)
                 for r in cells), default=0.0)
        out.append(max(m, w + 2 * PAD + 0.3))
    return out


def fit_widths(nat: list[float], mins: list[float], avail: float) -> list[float]:
    """Widths filling ``avail``: natural widths widened evenly when they fit; else every column keeps its minimum
    and the rest is shared in proportion to how much more each column would need."""
    n = len(nat)
    if sum(nat) <= avail:
        return [w + (avail - sum(nat)) / n for w in nat]
    extra = [max(0.0, a - b) for a, b in zip(nat, mins)]
    spare = avail - sum(mins)
    return [m + (e / sum(extra) * spare if sum(extra) else spare / n) for m, e in zip(mins, extra)]


def id_columns(header: list[str], cells: list[list[str]], limit: int = 2) -> list[int]:
    """The leading columns that identify a row (text, not numbers), repeated in every column group."""
    ids = []
    for j in range(min(limit, len(header))):
        texts = [r[j] for r in cells]
        if texts and all(_looks_numeric(t) for t in texts if t not in ("–", "")):
            break
        ids.append(j)
    return ids


def _looks_numeric(t: str) -> bool:
    try:
        float(t.replace("×10", "e").translate(str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")))
        return True
    except ValueError:
        return False


def column_groups(mins: list[float], ids: list[int], avail: float) -> list[list[int]]:
    """Columns packed greedily into groups whose minimum widths fit ``avail``, each starting with ``ids``."""
    base = sum(mins[j] for j in ids)
    groups, cur, width = [], [], base
    for j in range(len(mins)):
        if j in ids:
            continue
        if cur and width + mins[j] > avail:
            groups.append(ids + cur)
            cur, width = [], base
        cur.append(j)
        width += mins[j]
    if cur or not groups:
        groups.append(ids + cur)
    return groups


def layout(pdf, header: list[str], cells: list[list[str]], avail: float, given=None):
    """Font size and column groups with their widths: ``(size, [(column indices, widths mm), ...])``."""
    if given:  # the report's proportions, but never narrower than a column's widest number or unit
        tot = float(sum(given))
        mins = min_widths(pdf, header, cells, SIZES[0])
        if sum(mins) <= avail:
            wanted = [max(avail * g / tot, m) for g, m in zip(given, mins)]
            return SIZES[0], [(list(range(len(header))), fit_widths(wanted, mins, avail))]
    for size in SIZES:
        mins = min_widths(pdf, header, cells, size)
        if sum(mins) <= avail:
            nat = natural_widths(pdf, header, cells, size)
            return size, [(list(range(len(header))), fit_widths(nat, mins, avail))]
    size = SIZES[0]
    mins = min_widths(pdf, header, cells, size)
    nat = natural_widths(pdf, header, cells, size)
    out = []
    for g in column_groups(mins, id_columns(header, cells), avail):
        out.append((g, fit_widths([nat[j] for j in g], [mins[j] for j in g], avail)))
    return size, out


def table_cells(df) -> tuple[list[str], list[list[str]]]:
    """Header and cell texts of a DataFrame (float noise removed per column, numbers formatted, short cells and
    units glued)."""
    header = [glue_header(column_label(str(c))) for c in df.columns]  # raw identifiers get their labels
    cols = [denoise(list(df.iloc[:, j])) for j in range(df.shape[1])]
    cells = [[glue_cell(cell_text(cols[j][i])) for j in range(len(cols))] for i in range(len(df))]
    return header, cells


def draw_table(pdf, header: list[str], cells: list[list[str]], widths: list[float], size: float) -> None:
    """One table (or column group) with fpdf2's ``table()``: shaded header row repeated on every page."""
    from fpdf.fonts import FontFace  # loaded with fpdf (see render.new_pdf)

    pdf.set_font("dejavu", "", size)
    pdf.set_draw_color(150)
    pdf.set_line_width(0.15)
    head_style = FontFace(emphasis="BOLD", fill_color=235, size_pt=size)
    width = min(sum(widths), pdf.epw - 1e-6)  # fpdf2 refuses a table a rounding error wider than the page
    bottom = pdf.h - pdf.b_margin
    if pdf.get_y() + 3 * LINE_H * size / 7 + 2 > bottom:
        pdf.add_page()
    with pdf.table(width=width, col_widths=tuple(widths), line_height=LINE_H * size / 7,
                   headings_style=head_style, text_align="CENTER", align="LEFT", padding=(0.4, PAD),
                   repeat_headings=1, first_row_as_headings=True) as t:
        row = t.row()
        for h in header:
            row.cell(h)
        for r in cells:
            row = t.row()
            for j, c in enumerate(r):
                row.cell(c, align="LEFT" if len(c) > SHORT_CELL else "CENTER")
    pdf.set_draw_color(0)
    pdf.set_fill_color(255)
