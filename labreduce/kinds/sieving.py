"""Kind-level helpers shared by the tests that sieve mother particles from debris on a cut-off sieve (the impact
and cyclone kinds, thesis Chapters 3 and 4): the feed-cut columns of their workbooks and the Schumann-plot axes.
"""
from __future__ import annotations

import numpy as np

from labreduce.readers.workbook import Column
from labreduce.reports.figstyle import legend_below, readable_log_axis


def feed_cut_columns() -> tuple[Column, Column, Column]:
    """The workbook columns of a feed size cut and its cut-off sieve: feed_lo_um, feed_hi_um, cutoff_um (blank:
    two sieves below feed_lo_um, :func:`labreduce.physics.breakage.cutoff_sieve`)."""
    return (Column("feed_lo", "um", min=0, min_exclusive=True, description="lower sieve of the feed cut"),
            Column("feed_hi", "um", min=0, min_exclusive=True, description="upper sieve of the feed cut"),
            Column("cutoff", "um", min=0, min_exclusive=True, blank_ok=True, required=False, default=np.nan,
                   description="cut-off sieve; blank = two sieves below feed_lo"))


def finish_schumann_axes(fig, ax, title: str, legend_fontsize: float):
    """Log-log axes of a Schumann plot, cumulative undersize [%] against d/d_f (thesis Figs 3-20, 3-26, 4-10);
    returns the laid-out figure."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("d / d_f [-]")
    ax.set_ylabel("cumulative undersize [%]")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    readable_log_axis(ax.xaxis)
    readable_log_axis(ax.yaxis)
    # under the axes, off the data (beside them it would widen the figure past the page and shrink its text)
    legend_below(ax, fontsize=legend_fontsize, ncol=2)
    fig.tight_layout()
    return fig
