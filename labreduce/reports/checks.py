"""Checks of a report as a reader sees it: text extracted from the PDF, pages rendered to pixels, figure axes.

Used by the renderer (a figure whose axes lack a label with a unit is listed on the flags page) and by the tests
(``tests/test_reports_*.py``): every fitted number of the JSON is printed with :func:`~labreduce.reports.fmt_number`
rounding, no page is blank, every flag is listed.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from matplotlib.category import StrCategoryConverter
from matplotlib.text import Text

from labreduce.core.format import fmt_number
from labreduce.core.units import ureg

_BRACKETS = re.compile(r"\[[^\]]+\]")
_PARENS = re.compile(r"\(([^()]+)\)")
_SUP = str.maketrans({"⁰": "0", "¹": "1", "²": "2", "³": "3", "⁴": "4", "⁵": "5", "⁶": "6", "⁷": "7", "⁸": "8",
                      "⁹": "9", "⁻": "-", "·": "*", "µ": "u", "μ": "u", "−": "-"})


def _is_unit(text: str) -> bool:
    """True when ``text`` parses as a unit (pint), or is one of -, –, %, °, 1."""
    t = text.strip().replace("$", "")
    if t in ("-", "–", "%", "°", "1", "‰"):
        return True
    t = re.sub(r"([A-Za-zµμ])([⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)", lambda m: m.group(1) + "^" + m.group(2), t).translate(_SUP)
    t = re.sub(r"\s+", "*", t.strip())
    try:
        ureg.parse_units(t)
        return True
    except Exception:  # noqa: BLE001 - anything pint cannot read is not a unit
        return False


def label_has_unit(label: str) -> bool:
    """True when an axis label names its unit: anything in square brackets (``"R [-]"``, ``"X [J m⁻²]"``), or a
    parenthesised unit pint can read (``"v (m s⁻¹)"``, ``"(µm)"``; not ``"(CFD-DEM, Eq 4-44)"``)."""
    if not label:
        return False
    if _BRACKETS.search(label):
        return True
    return any(_is_unit(m) for m in _PARENS.findall(label))


def _is_number_text(t: str) -> bool:
    t = t.replace("−", "-").replace("$", "").replace("\\mathdefault", "").strip("{}% ")
    if not t:
        return True
    try:
        float(t.replace("{", "").replace("}", ""))
        return True
    except ValueError:
        return bool(re.fullmatch(r"-?[\d.]+\s*(×|\\times)\s*10\^?\{?-?\d+\}?|10\^\{?-?\d+\}?", t))


def is_categorical(axis) -> bool:
    """True when an axis names categories (string ticks: regions, samples), which carry no unit."""
    conv = axis.get_converter() if hasattr(axis, "get_converter") else getattr(axis, "converter", None)
    if isinstance(conv, StrCategoryConverter):
        return True
    locs = axis.get_majorticklocs()
    if len(locs) == 0:
        return False
    try:
        texts = axis.get_major_formatter().format_ticks(locs)
    except Exception:  # noqa: BLE001 - a formatter that cannot format alone: treat as numeric
        return False
    texts = [str(t) for t in texts if str(t).strip()]
    return bool(texts) and not any(_is_number_text(t) for t in texts)


def figure_problems(fig) -> list[str]:
    """Axes of a matplotlib figure whose visible x or y axis has no label, or a label without a unit.

    Axes that are switched off (``ax.axis("off")``), colour bars, axes without data and categorical axes (tick
    labels that are names, not numbers) are not checked; shared axes count as labelled when a sibling is. Returns one message per problem.
    """
    problems = []
    axes = list(fig.get_axes())
    for n, ax in enumerate(axes):
        if not ax.axison or not (ax.lines or ax.collections or ax.patches or ax.images or ax.containers):
            continue
        if getattr(ax, "_colorbar", None) is not None or ax.get_label() == "<colorbar>":
            continue
        name = ax.get_title() or f"axes {n + 1}"
        for which, axis, siblings in (("x", ax.xaxis, ax.get_shared_x_axes().get_siblings(ax)),
                                      ("y", ax.yaxis, ax.get_shared_y_axes().get_siblings(ax))):
            if not axis.get_visible() or is_categorical(axis):
                continue
            labels = [(s.xaxis if which == "x" else s.yaxis).get_label_text() for s in siblings]
            if not any(labels):
                problems.append(f"{name}: {which} axis has no label")
            elif not any(label_has_unit(lab) for lab in labels):
                problems.append(f"{name}: {which} axis label {labels[0]!r} names no unit ([unit] or [-])")
    return problems


MIN_FIGURE_PT = 7.0


def figure_texts(fig):
    """Every visible, non-empty text of a figure (titles, labels, tick labels, legends, annotations)."""
    out = []
    for t in fig.findobj(Text):
        if t.get_visible() and t.get_text().strip() and (t.axes is None or t.axes.get_visible()):
            out.append(t)
    return out


def figure_text_problems(fig, scale: float = 1.0, min_pt: float = MIN_FIGURE_PT) -> list[str]:
    """Texts of a figure smaller than ``min_pt`` as printed (font size x ``scale``, the ratio of the printed to
    the drawn width); one message per distinct size."""
    small: dict[float, str] = {}
    for t in figure_texts(fig):
        pt = float(t.get_fontsize()) * scale
        if pt < min_pt - 1e-6:
            small.setdefault(round(pt, 1), t.get_text()[:30])
    return [f"text {txt!r} printed at {pt:g} pt (minimum {min_pt:g} pt)" for pt, txt in sorted(small.items())]


def pdf_text(path: str | Path) -> str:
    """All text of a PDF, page after page (pypdf extraction, what a reader can copy or search)."""
    from pypdf import PdfReader  # optional (dev extras): only the report tests read PDFs back

    reader = PdfReader(str(path))
    return "\n".join(page.extract_text() or "" for page in reader.pages)


def page_ink(path: str | Path, scale: float = 0.5, footer_mm: float = 14.0) -> list[float]:
    """Fraction of non-white pixels of each page's body (the footer strip excluded), rendered with pypdfium2."""
    import pypdfium2 as pdfium  # optional (dev extras): only the report tests render pages

    doc = pdfium.PdfDocument(str(path))
    out = []
    try:
        for i in range(len(doc)):
            page = doc[i]
            bitmap = page.render(scale=scale, grayscale=True)
            a = np.asarray(bitmap.to_numpy())
            if a.ndim == 3:
                a = a[..., 0]
            height_mm = page.get_height() / 72 * 25.4
            cut = int(round(a.shape[0] * (1 - footer_mm / height_mm)))
            body = a[:cut]
            out.append(float((body < 200).mean()))
            page.close()
    finally:
        doc.close()
    return out


MIN_PAGE_PT = 6.0
_BROKEN = (
    # an exponent cut off: 8.101×10⁻ / ⁴, 6.798×1 / 0⁻⁴, 2.5× / 10³
    re.compile(r"×(?:1|10|10[⁻⁺])?[ \t]*\r?\n[ \t]*[0-9⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺]"),
    re.compile(r"\n[ \t]*[⁰¹²³⁴⁵⁶⁷⁸⁹]"),  # a line that starts with a superscript digit: the rest of an exponent
    re.compile(r"\d\.\r?\n\d"),  # 1. / 25 (a comma at a line end is a list, not a decimal)
    re.compile(r"\[[^\]\n]{0,20}\r?\n[^\[\n]{0,20}\]"),  # a unit in brackets split: [m / s⁻¹]
)


def page_characters(path: str | Path):
    """Per page: (page width, height in pt, [(character, font size pt, left, bottom, right, top)]) with pypdfium2,
    and the page's text (lines as the PDF lays them out)."""
    import pypdfium2 as pdfium  # optional (dev extras): only the report tests read pages
    import pypdfium2.raw as raw

    doc = pdfium.PdfDocument(str(path))
    try:
        for i in range(len(doc)):
            page = doc[i]
            tp = page.get_textpage()
            chars = []
            for k in range(tp.count_chars()):
                ch = chr(raw.FPDFText_GetUnicode(tp.raw, k))
                if ch.isspace():
                    continue
                box = tp.get_charbox(k)
                chars.append((ch, float(raw.FPDFText_GetFontSize(tp.raw, k)), *box))
            text = tp.get_text_range()
            yield page.get_width(), page.get_height(), chars, text
            tp.close()
            page.close()
    finally:
        doc.close()


def page_problems(path: str | Path, min_pt: float = MIN_PAGE_PT) -> list[str]:
    """What a reader would stumble on, page by page: text smaller than ``min_pt``, characters outside the page,
    a number or a bracketed unit broken across lines. One message per problem kind and page."""
    out = []
    for n, (w, h, chars, text) in enumerate(page_characters(path), start=1):
        small = sorted({round(c[1], 1) for c in chars if c[1] < min_pt - 1e-6})
        if small:
            out.append(f"page {n}: text at {small[0]:g} pt (minimum {min_pt:g} pt)")
        outside = [c[0] for c in chars if c[2] < -0.5 or c[3] < -0.5 or c[4] > w + 0.5 or c[5] > h + 0.5]
        if outside:
            out.append(f"page {n}: {len(outside)} character(s) outside the page ({''.join(outside[:20])!r})")
        for pat in _BROKEN:
            m = pat.search(text)
            if m:
                out.append(f"page {n}: broken across lines: {m.group(0)!r}")
    return out


def blank_pages(path: str | Path, threshold: float = 0.002) -> list[int]:
    """1-based numbers of pages whose body carries (almost) no ink."""
    return [i + 1 for i, ink in enumerate(page_ink(path)) if ink < threshold]


def json_numbers(doc, under: tuple[str, ...] = ("fit", "fits", "parameters")) -> list[float]:
    """Every float nested in ``doc`` below a key named in ``under`` (the fitted numbers of a result's JSON)."""
    found: list[float] = []

    def walk(obj, inside):
        if isinstance(obj, dict):
            for k, v in obj.items():
                walk(v, inside or str(k) in under)
        elif isinstance(obj, (list, tuple)):
            for v in obj:
                walk(v, inside)
        elif inside and isinstance(obj, float):
            found.append(obj)

    walk(doc, False)
    return found


_TOKEN = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:(?:×10|e|E)(?:[⁻⁺]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+|[-+]?\d+))?(?![\w.])")
_SUPER_DIGITS = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺", "0123456789-+")


def parse_printed(token: str) -> float:
    """The value of a number as printed (``"1.235×10⁻⁵"``, ``"1.235e-05"``, ``"0.01235"``)."""
    t = token.replace("×10", "e").translate(_SUPER_DIGITS)
    return float(t)


def number_tokens(text: str) -> set[float]:
    """The values of every number printed in ``text`` (positional, ``e`` or ``×10ⁿ`` notation)."""
    out = set()
    for tok in _TOKEN.findall(text.replace("−", "-")):
        try:
            out.add(parse_printed(tok))
        except ValueError:
            pass
    return out


def missing_numbers(text: str, numbers, sig: int = 4) -> list[tuple[float, str]]:
    """The numbers whose :func:`fmt_number` rounding does not appear in ``text``.

    A printed number matches when its value equals the value of the :func:`fmt_number` string, so ``1.45``,
    ``1.450`` and ``1.45e+00`` all match 1.4501 at 4 significant digits, while ``1.5`` (2 digits) or ``1.4501``
    (5 digits) do not.
    """
    values = number_tokens(text)
    missing = []
    for v in numbers:
        s = fmt_number(v, sig)
        try:
            want = parse_printed(s)
        except ValueError:
            continue  # NaN / None print as "–": nothing to compare
        if want not in values:
            missing.append((v, s))
    return missing
