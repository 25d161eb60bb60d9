"""The one figure style of every report (issue 19): text at least 7 pt as printed, markers as well as colours,
legends outside the data.

Figures are drawn at most :data:`PAGE_WIDTH_IN` wide, so they print at their own size and a font size set here
is the size on the page (:func:`labreduce.reports.checks.figure_text_problems` checks it).
"""
from __future__ import annotations

import itertools
import math

from labreduce.core.format import fmt_number

PAGE_WIDTH_IN = 6.6  # the A4 text width is 180 mm = 7.09 in; slack for labels the tight bounding box adds
MIN_PT = 7.0
LEGEND_PT = 7.0
# ten colours and eight markers: (colour, marker) pairs repeat only after 40 series (lcm of 10 and 8)
COLORS = tuple(f"C{i}" for i in range(10))
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<")
LINESTYLES = ("-", "--", "-.", ":")


def series_style(i: int) -> dict:
    """Colour, marker and line style of the ``i``-th series (0-based): no two of the first 40 look alike."""
    return {"color": COLORS[i % len(COLORS)], "marker": MARKERS[i % len(MARKERS)],
            "linestyle": LINESTYLES[(i // len(COLORS)) % len(LINESTYLES)]}


def series_styles(n: int) -> list[dict]:
    """:func:`series_style` of ``n`` series."""
    return [series_style(i) for i in range(n)]


def legend_outside(ax, fontsize: float = LEGEND_PT, ncol: int | None = None, **kw):
    """A legend to the right of the axes (never over the data); more than 10 entries go under the axes."""
    handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return None
    if len(handles) > 10:  # a long legend beside the axes would squeeze them: under the axes, in columns
        return legend_below(ax, fontsize=fontsize, ncol=ncol or 2, **kw)
    ncol = ncol or 1
    return ax.legend(fontsize=fontsize, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                     frameon=False, ncol=ncol, **kw)


def legend_below(ax, fontsize: float = LEGEND_PT, ncol: int = 3, **kw):
    """A legend under the axes (for wide figures whose width the data need)."""
    handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return None
    return ax.legend(fontsize=fontsize, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False, ncol=ncol,
                     **kw)


def sorted_xy(x, y):
    """``x`` and ``y`` ordered by ``x`` (a line joins its points left to right, never back to the origin)."""
    pairs = sorted(zip(x, y), key=lambda p: p[0])
    return [p[0] for p in pairs], [p[1] for p in pairs]


def cycle_styles():
    """An endless iterator of :func:`series_style` dicts."""
    return (series_style(i) for i in itertools.count())


def readable_log_axis(axis) -> None:
    """Tick labels on a log axis that neither vanish nor collide: over less than 1.5 decades ticks at 1, 2 and 5
    times the powers of ten, all labelled; over more, labels at the powers of ten only (minor ticks unlabelled).
    Call after the data are plotted (it reads the view limits)."""
    from matplotlib.ticker import (FuncFormatter, LogFormatterSciNotation, LogLocator, MaxNLocator,  # with pyplot
                                   NullFormatter)

    lo, hi = sorted(axis.get_view_interval())
    if not (lo > 0 and hi > lo):
        return
    decades = math.log10(hi / lo)
    if decades < 1.5:
        # within a decade or so the powers of ten are too few to label: a few round values, printed short
        # ("2.5×10⁻³"), so that neither do labels vanish nor collide
        axis.set_major_locator(MaxNLocator(nbins=4, steps=[1, 2, 2.5, 5, 10]))
        axis.set_major_formatter(FuncFormatter(lambda v, _: fmt_number(v, 2) if v > 0 else ""))
    else:
        axis.set_major_locator(LogLocator(base=10, numticks=8))
        axis.set_major_formatter(LogFormatterSciNotation())
    axis.set_minor_formatter(NullFormatter())
