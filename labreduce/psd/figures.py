"""Figures of particle size distributions: overlaid volume densities q3* and cumulative Q3 (ISO 9276-1)."""
from __future__ import annotations

import numpy as np

from labreduce.core.errors import InputError
from labreduce.psd.distribution import PSD
from labreduce.reports.figstyle import LEGEND_PT, PAGE_WIDTH_IN, series_style


def _pyplot():
    import matplotlib  # heavy optional plotting dependency, loaded only when a figure is drawn

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # heavy: loaded only when a figure is drawn

    return plt


def overlay_figure(curves: list[tuple[str, PSD]], models: list[tuple[str, np.ndarray, np.ndarray]] = ()):
    """Overlaid q3* = ΔQ3/Δln x (left) and Q3, cumulative undersize (right), in %, of volume-basis PSDs, with the
    fitted models' Q3 (dashed, same colour as their record) when ``models`` gives them.

    ``curves`` is ``[(label, psd), ...]``; ``models`` is ``[(label of the record, x µm, Q fraction), ...]``; a
    class starting at 0 (sieve pan) is drawn from half its upper edge. The legend is under the axes, so the foot
    of every curve stays visible.
    """
    if not curves:
        raise InputError("nothing to plot: no size distribution in the given files", expected="distributions")
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(PAGE_WIDTH_IN, 3.4))
    colour = {}
    for i, (label, v) in enumerate(curves):
        st = series_style(i)
        colour[label] = st["color"]
        e = v.edges_um
        lo = np.where(e[:-1] > 0, e[:-1], e[1] / 2)
        a1.step(np.append(lo, e[-1]), np.append(v.log_density(), 0) * 100, where="post", label=label,
                color=st["color"], linestyle=st["linestyle"])
        a2.plot(np.append(lo[0], e[1:]), np.concatenate([[0], v.cumulative()]) * 100, label=label,
                color=st["color"], marker=st["marker"], ms=2.5, linestyle=st["linestyle"])
    for label, x, q in models:
        a2.plot(x, np.asarray(q) * 100, color=colour.get(label, "k"), linestyle=(0, (4, 2)), lw=1.0,
                label=f"{label[:40]}: fitted model")
    for a in (a1, a2):
        a.set_xscale("log")
        a.set_xlabel("particle size x [µm]")
        a.grid(True, which="both", alpha=0.3)
    a1.set_ylabel("q3* = ΔQ3 / Δln x [%]")
    a2.set_ylabel("Q3, cumulative undersize [%]")
    a2.set_ylim(0, 100)
    handles, labels = a2.get_legend_handles_labels()
    rows = (len(handles) + 1) // 2
    if handles and len(handles) <= 24:
        fig.set_figheight(3.4 + 0.15 * rows)
        fig.legend(handles, labels, fontsize=LEGEND_PT, loc="lower center", ncol=2, frameon=False)
        fig.tight_layout(rect=(0, (0.15 * rows + 0.1) / fig.get_figheight(), 1, 1))
    else:
        fig.tight_layout()
    return fig


def curve_label(file_name: str, p: PSD) -> str:
    """The legend label of one record: file name, record number and sample name (at most 60 characters)."""
    return f"{file_name[:30]} #{p.record} {p.name}"[:60]
